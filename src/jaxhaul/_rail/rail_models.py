"""Rail models by name (models-rail.md, interface) and the `[vehicle]` table of the rail
commands (`stability`, and `simulate` with a rail model): the model, its sub-model and its
parameters.

```toml
[vehicle]
model = "mine-locomotive"      # "wheelset", "mine-locomotive", or a description file (.toml)
submodel = "lateral"           # described vehicles: "full" (default), "vertical", "lateral"
[vehicle.params]               # any parameter of the model (SI)
k_pz = 1.2e6
```
"""

import dataclasses
import functools
from pathlib import Path

from .._config import ConfigError, check_keys, table_number, table_text
from .._general.description import DescriptionError
from .._general.rail_vehicle import AbstractDescribedRailVehicle, described_rail_vehicle
from .._general.submodels import SUBMODELS, submodel, submodel_coordinates
from .._models import model_class, model_names

DESCRIPTIONS = Path(__file__).resolve().parent.parent / "presets" / "descriptions"
_FIXED = ("speed", "track", "arrays",  # set by the analysis, the [track] table, prepared()
          "contact_mode")  # and by contact events (flanges held over a step)


@functools.cache
def _described_wheelset_class():
    return described_rail_vehicle(DESCRIPTIONS / "restrained_wheelset.toml",
                                  class_name="DescribedWheelset")  # fmt: skip


def rail_model_class(model: str, base_dir: Path = Path("."), *, described=False) -> type:
    """The class of a rail model name, or of a description file (relative to `base_dir`).

    `described`: the `wheelset` as its description (`restrained_wheelset.toml`: the same
    equations, tested, plus the wheel-rail outputs and a track), for time runs."""
    if model == "wheelset" and described:
        return _described_wheelset_class()
    if model in model_names(kind="rail"):
        return model_class(model, "rail")
    if isinstance(model, str) and model.endswith(".toml"):
        path = Path(model) if Path(model).is_absolute() else Path(base_dir) / model
        try:
            return described_rail_vehicle(path)
        except DescriptionError as e:
            raise ConfigError(f"[vehicle] model = {model!r}: {e}") from e
    raise ConfigError(f"[vehicle] model must be one of {model_names(kind='rail')} or a rail "
                      f"vehicle description file (*.toml); got {model!r}")  # fmt: skip


def model_parameters(cls) -> tuple[str, ...]:
    """The design parameters of a rail model class (its float fields but speed and track)."""
    return tuple(f.name for f in dataclasses.fields(cls) if f.name not in _FIXED)


def build_rail_vehicle(vehicle, base_dir: Path = Path("."), **fixed):
    """(system, model name) from a `[vehicle]` table; `fixed` sets speed or track (a `track`
    makes it a time run: described models only, `rail_model_class(described=True)`)."""
    if not isinstance(vehicle, dict) or "model" not in vehicle:
        raise ConfigError(f"[vehicle] model is required: one of {model_names(kind='rail')} or a "
                          f"description file")  # fmt: skip
    check_keys(vehicle, ("model", "params", "submodel"), "vehicle")
    model = table_text(vehicle, "model", "vehicle", "a rail model or a description file")
    cls = rail_model_class(model, base_dir, described="track" in fixed)
    params = vehicle.get("params", {})
    check_keys(params, model_parameters(cls), "vehicle.params")
    defaults = {f.name: f.default for f in dataclasses.fields(cls)}
    values = {k: table_number(params, k, "vehicle.params", positive=float(defaults[k]) > 0)
              for k in params}  # fmt: skip
    name = vehicle.get("submodel", "full")
    if name != "full" and not issubclass(cls, AbstractDescribedRailVehicle):
        raise ConfigError(f"[vehicle] submodel: {vehicle['model']!r} has no sub-models "
                          f"(described vehicles do)")  # fmt: skip
    system = cls(**values, **fixed)
    if name != "full":
        if not isinstance(name, str) or name not in SUBMODELS:
            raise ConfigError(f"[vehicle] submodel must be one of {list(SUBMODELS)}; got "
                              f"{name!r}")  # fmt: skip
        if not submodel_coordinates(system.description, name):
            raise ConfigError(f"[vehicle] submodel {name!r} of {vehicle['model']!r} keeps no "
                              f"coordinates; its coordinates are {system.coordinate_names}")
        system = submodel(system, name)
    return system, vehicle["model"]
