"""The one registry of models (interface contract): every name a config can give, its kind,
its class and the commands that take it; and the parameter tables of the vehicle classes."""

import dataclasses
import importlib
from collections.abc import Callable

from ._vehicle.adaptive_car import AdaptiveCar
from ._vehicle.base import AbstractRideVehicle
from ._vehicle.kinds import AnyVehicle
from ._vehicle.planar_truck import PlanarDumpTruck
from ._vehicle.quarter_bench import QuarterBench
from ._vehicle.quarter_car import QuarterCar
from ._vehicle.spatial_truck import SpatialDumpTruck

RIDE_COMMANDS = ("simulate", "sweep", "modes", "lipschitz", "bound", "tune", "calibrate")


def _lazy(module: str, name: str) -> Callable[[], type]:
    """A class loaded on first use (the fleet, rail and traction models: their modules are
    imported only by the commands that run them)."""
    return lambda: getattr(importlib.import_module(f"jaxhaul.{module}"), name)


def _locomotive() -> type:
    from ._general.locomotive import mine_locomotive_class

    return mine_locomotive_class()


@dataclasses.dataclass(frozen=True)
class ModelEntry:
    """A model a config can name: its kind, its class (`load`, called on first use), the
    commands that take it, and why the others refuse it."""

    name: str
    kind: str  # ride, bench, car, fleet, rail, traction
    load: Callable[[], type]
    commands: tuple[str, ...]
    description: str = ""
    refusal: str = ""  # said by a command not in `commands`

    @property
    def cls(self) -> type:
        return self.load()


# The one registry: `jaxhaul list`, the config loaders and every command read it.
REGISTRY: tuple[ModelEntry, ...] = (
    ModelEntry("quarter-car", "ride", lambda: QuarterCar, RIDE_COMMANDS),
    ModelEntry("planar-dump-truck", "ride", lambda: PlanarDumpTruck, RIDE_COMMANDS),
    ModelEntry("spatial-dump-truck", "ride", lambda: SpatialDumpTruck, RIDE_COMMANDS),
    ModelEntry("quarter-bench", "bench", lambda: QuarterBench, ("bench", *RIDE_COMMANDS)),
    ModelEntry("adaptive-car", "car", lambda: AdaptiveCar, ("simulate", "sweep"),
               refusal="the constrained car is not supported: its linearization about a "
                       "steady run is not built yet (simulate and sweep run it)"),
    ModelEntry("rigid-vehicle", "fleet", _lazy("_fleet.rigid", "RigidVehicle"), ("turn",)),
    ModelEntry("articulated-vehicle", "fleet", _lazy("_fleet.articulated", "ArticulatedVehicle"),
               ("turn",)),
    ModelEntry("wheelset", "rail", _lazy("_rail.wheelset", "Wheelset"),
               ("stability", "simulate", "sweep"),
               "a conical wheelset on linear creep, held by lateral and yaw springs (2 dof)"),
    ModelEntry("mine-locomotive", "rail", _locomotive, ("stability", "simulate", "sweep"),
               "four-axle bogie mine locomotive from its description, 69 coordinates "
               "(presets/descriptions/mine_locomotive.toml)"),
    ModelEntry("mine-locomotive", "traction", _lazy("_rail.traction", "LocomotiveTraction"),
               ("traction",)),
)  # fmt: skip


def registered(*, kind: str | None = None, command: str | None = None) -> list[ModelEntry]:
    """The registry's entries of a kind, or that a command takes (registry order)."""
    return [m for m in REGISTRY if (kind is None or m.kind == kind)
            and (command is None or command in m.commands)]  # fmt: skip


def model_names(*, kind: str | None = None, command: str | None = None) -> list[str]:
    """The names of `registered(kind=..., command=...)`, each once."""
    return list(dict.fromkeys(m.name for m in registered(kind=kind, command=command)))


def model_class(name: str, kind: str) -> type:
    """The class of the registered model `name` of `kind` (KeyError if there is none)."""
    for m in REGISTRY:
        if m.name == name and m.kind == kind:
            return m.cls
    raise KeyError(f"no {kind} model {name!r}; {kind} models: {model_names(kind=kind)}")


def check_command(name: str, command: str) -> None:
    """Raise ValueError when the registered model `name` does not run `jaxhaul command` (its
    refusal, and the models that do); a user's model by import path is a ride model."""
    entries = [m for m in REGISTRY if m.name == name]
    if not entries or any(command in m.commands for m in entries):
        return
    why = "; ".join(m.refusal for m in entries if m.refusal)
    raise ValueError(f"model {name!r}: `jaxhaul {command}` does not run it"
                     + (f" ({why})" if why else "")
                     + f"; models it runs: {model_names(command=command)}")


# the models `[vehicle] model` names in the ride pipeline (simulate, sweep, the ride analyses)
MODELS: dict[str, type[AnyVehicle]] = {m.name: m.cls for m in REGISTRY
                                       if m.kind in ("ride", "bench", "car")}  # fmt: skip

# fields that choose a structure (static), not design numbers; arrays: prepared()
STRUCTURAL_FIELDS = ("tire_contact", "kinematics", "damper_law", "control_switch", "arrays")


def parameter_defaults(cls: type[AnyVehicle]) -> dict[str, float]:
    """Design parameters of a vehicle class and their documented defaults (SI)."""
    return {
        f.name: float(f.default)
        for f in dataclasses.fields(cls)
        if f.name not in STRUCTURAL_FIELDS and f.default is not dataclasses.MISSING
    }


# what a parameter is, told by its unit (`jaxhaul list`): unit -> kind
KINDS = {
    "kg": "mass", "kg m^2": "inertia", "m": "length", "m^2": "area", "N/m": "stiffness",
    "N/m^3": "stiffness (cubic)", "N s/m": "damping", "N m/rad": "torsional stiffness",
    "N m s/rad": "torsional damping", "N": "force", "N m": "torque", "m/s": "speed",
    "rad": "angle", "deg": "angle", "s": "time", "1": "ratio", "W": "power", "kW": "power",
    "N/rad": "cornering stiffness", "rad/s": "angular speed", "rpm": "angular speed",
    "Pa": "pressure", "N/m^2": "pressure",
    "m/s^2": "acceleration", "V": "voltage", "A": "current", "ohm": "resistance", "1/s": "rate",
}  # fmt: skip


def parameter_aliases(cls: type) -> dict[str, str]:
    """Descriptive names a config may use for a class's confusable parameters: alias ->
    contract name (`parameter_aliases` of the class; none if it states none)."""
    return dict(getattr(cls, "parameter_aliases", {}))


def described(cls: type, name: str) -> dict:
    """{"unit", "kind", "description"} of parameter `name` from its class's `parameter_info`
    table (any model class: ride, fleet, rail), the kind told by the unit (`KINDS`), and
    "alias" where the class gives one; None for what the class does not state."""
    unit, description = getattr(cls, "parameter_info", {}).get(name, (None, None))
    out = {"unit": unit, "kind": KINDS.get(unit), "description": description}
    alias = [a for a, n in parameter_aliases(cls).items() if n == name]
    return out | ({"alias": alias[0]} if alias else {})


def parameter_info(cls: type[AnyVehicle]) -> dict[str, dict]:
    """Design parameters of a vehicle class: name -> {"unit", "kind", "description", "default"}
    (SI; and "alias" where it has one),
    `described` (a user's class without the table: unit and description None)."""
    return {name: {**described(cls, name), "default": default}
            for name, default in parameter_defaults(cls).items()}  # fmt: skip


def parameter_labels(cls: type[AnyVehicle], name: str) -> dict[str, str]:
    """A design parameter's netCDF `units` and `description` where its class describes it
    (`parameter_info`), else nothing: no unit is guessed."""
    info = described(cls, name)
    return {} if info["unit"] is None else {"units": info["unit"],
                                            "description": info["description"]}  # fmt: skip


def resolve_model(name: str) -> type[AnyVehicle]:
    """The vehicle class of a registered model name, or of a user's model given by import path,
    "package.module:ClassName" (an `AbstractRideVehicle` subclass whose fields all have
    defaults). Raises ValueError naming what is wrong."""
    if not isinstance(name, str):
        raise ValueError(f"model must be text: one of {list(MODELS)} or an import path "
                         f"'package.module:ClassName'; got {name!r}")  # fmt: skip
    if name in MODELS:
        return MODELS[name]
    if ":" not in name:
        raise ValueError(f"model must be one of {list(MODELS)} or an import path "
                         f"'package.module:ClassName'; got {name!r}")  # fmt: skip
    module_name, _, attr = name.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise ValueError(f"model {name!r}: cannot import {module_name!r} ({e}); is it installed "
                         f"or on PYTHONPATH (the config's folder is searched too)?") from e  # fmt: skip
    cls = getattr(module, attr, None)
    if not (isinstance(cls, type) and issubclass(cls, AbstractRideVehicle)):
        raise ValueError(f"model {name!r}: {module_name}.{attr} is not a jaxhaul vehicle class "
                         f"(a subclass of jaxhaul.AbstractRideVehicle)")  # fmt: skip
    missing = [f.name for f in dataclasses.fields(cls) if f.default is dataclasses.MISSING
               and f.default_factory is dataclasses.MISSING]  # fmt: skip
    if missing:
        raise ValueError(f"model {name!r}: every field needs a default (the documented "
                         f"representative vehicle); {', '.join(missing)} have none")  # fmt: skip
    return cls


def model_name(vehicle: AnyVehicle) -> str:
    for name, cls in MODELS.items():
        if type(vehicle) is cls:
            return name
    if not type(vehicle).__module__.startswith("jaxhaul."):
        return f"{type(vehicle).__module__}:{type(vehicle).__qualname__}"
    raise ValueError(f"not a registered model: {type(vehicle).__name__}")
