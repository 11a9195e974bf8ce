"""Every model a config can name, with the commands that take it and its parameters (name, unit,
description, default, SI): `jaxhaul list --json`. A unit or description the model does not
state is None, never guessed; a parameter without a default (the traction model's) has
default None."""

import dataclasses
import importlib.metadata

from .._models import described, parameter_info, REGISTRY
from .ride import ROAD_TYPES


def _entry(model, parameters, **extra) -> dict:
    return {"name": model.name, "kind": model.kind, "class": model.cls.__name__,
            "commands": list(model.commands), **extra, "parameters": parameters}  # fmt: skip


def _described(cls, names) -> list[dict]:
    """Parameters `names` of a class (a fleet or rail model) with their defaults, units and
    descriptions (`described`)."""
    v = cls()
    return [{"name": k, **described(cls, k), "default": float(getattr(v, k))} for k in names]


def model_catalog() -> dict:
    """Every model of the registry (ride, bench, car, fleet, rail, traction), road types and
    presets."""
    from .._rail.rail_models import model_parameters
    from ..presets import load_preset, preset_names
    from .turn import ARTICULATED_FIELDS, RIGID_FIELDS

    fleet_fields = {"rigid-vehicle": RIGID_FIELDS, "articulated-vehicle": ARTICULATED_FIELDS}
    models = []
    for model in REGISTRY:
        cls = model.cls
        if model.kind in ("ride", "bench", "car"):
            v = cls()
            params = [{"name": k, **info} for k, info in parameter_info(cls).items()]
            models.append(_entry(model, params, coordinates=list(v.coordinate_names),
                                 tires=list(v.tire_names)))  # fmt: skip
        elif model.kind == "fleet":
            v = cls()
            numeric = [k for k in fleet_fields[model.name]
                       if hasattr(v, k) and not isinstance(getattr(v, k), str)]  # fmt: skip
            models.append(_entry(model, _described(cls, numeric),
                                 coordinates=list(v.coordinate_names)))  # fmt: skip
        elif model.kind == "rail":
            models.append(_entry(model, _described(cls, model_parameters(cls)),
                                 description=model.description,
                                 coordinates=list(cls().coordinate_names)))  # fmt: skip
        else:  # traction: no defaults, a config gives every value
            params = [{"name": k, **described(cls, k), "default": None} for k in cls.parameter_info]
            tables = [f.name for f in dataclasses.fields(cls) if f.name not in cls.parameter_info]
            models.append(_entry(model, params, parameter_tables=tables))
    presets = [{"name": n, "model": (p := load_preset(n))["model"],
                "description": p.get("description", "")} for n in preset_names()]  # fmt: skip
    return {"jaxhaul": importlib.metadata.version("jaxhaul"), "models": models,
            "road_types": dict(ROAD_TYPES), "presets": presets}
