"""Every model a config can name, with the commands that take it and its parameters (name, unit,
description, default, SI): `jaxhaul list --json`. A unit or description the model does not
state is None, never guessed; a parameter without a default (the traction model's) has
default None."""

import dataclasses
import importlib.metadata

from .._models import BENCH_MODELS, CAR_MODELS, MODELS, described, parameter_info
from .ride import ROAD_TYPES

RIDE_COMMANDS = ("simulate", "sweep", "modes", "lipschitz", "bound", "tune", "calibrate")
KIND_COMMANDS = {  # the commands each kind of model runs in (README, docs/models.md)
    "ride": RIDE_COMMANDS,
    "bench": ("bench", "simulate", "sweep"),
    "car": ("simulate", "sweep"),
    "fleet": ("turn",),
    "rail": ("stability", "simulate", "sweep"),
    "traction": ("traction",),
}


def _kind(name: str) -> str:
    return "bench" if name in BENCH_MODELS else "car" if name in CAR_MODELS else "ride"


def _entry(name, kind, cls, parameters, **extra) -> dict:
    return {"name": name, "kind": kind, "class": cls.__name__,
            "commands": list(KIND_COMMANDS[kind]), **extra, "parameters": parameters}  # fmt: skip


def _described(cls, names) -> list[dict]:
    """Parameters `names` of a class (a fleet or rail model) with their defaults, units and
    descriptions (`described`)."""
    v = cls()
    return [{"name": k, **described(cls, k), "default": float(getattr(v, k))} for k in names]


def model_catalog() -> dict:
    """The models (ride, bench, car, fleet, rail, traction), road types and presets."""
    from .._fleet.articulated import ArticulatedVehicle
    from .._fleet.rigid import RigidVehicle
    from .._rail.rail_models import RAIL_MODELS, model_parameters, rail_model_class
    from ..presets import load_preset, preset_names
    from .traction import TRACTION_MODELS
    from .turn import ARTICULATED_FIELDS, RIGID_FIELDS

    models = []
    for name, cls in MODELS.items():
        v = cls()
        params = [{"name": k, **info} for k, info in parameter_info(cls).items()]
        models.append(_entry(name, _kind(name), cls, params,
                             coordinates=list(v.coordinate_names), tires=list(v.tire_names)))
    for name, cls, fields in (("rigid-vehicle", RigidVehicle, RIGID_FIELDS),
                              ("articulated-vehicle", ArticulatedVehicle, ARTICULATED_FIELDS)):
        v = cls()
        numeric = [k for k in fields if hasattr(v, k) and not isinstance(getattr(v, k), str)]
        models.append(_entry(name, "fleet", cls, _described(cls, numeric),
                             coordinates=list(v.coordinate_names)))  # fmt: skip
    for name, text in RAIL_MODELS.items():
        cls = rail_model_class(name)
        models.append(_entry(name, "rail", cls, _described(cls, model_parameters(cls)),
                             description=text, coordinates=list(cls().coordinate_names)))
    for name, cls in TRACTION_MODELS.items():  # no defaults: a config gives every value
        params = [{"name": k, **described(cls, k), "default": None} for k in cls.parameter_info]
        tables = [f.name for f in dataclasses.fields(cls) if f.name not in cls.parameter_info]
        models.append(_entry(name, "traction", cls, params, parameter_tables=tables))
    presets = [{"name": n, "model": (p := load_preset(n))["model"],
                "description": p.get("description", "")} for n in preset_names()]  # fmt: skip
    return {"jaxhaul": importlib.metadata.version("jaxhaul"), "models": models,
            "road_types": dict(ROAD_TYPES), "presets": presets}
