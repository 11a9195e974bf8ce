"""Ride results as labelled xarray Datasets (the interface contract's result files)."""

import json
from collections.abc import Mapping

import jax
import numpy as np
import xarray as xr
from jaxtyping import ArrayLike

from .._models import parameter_defaults, parameter_labels
from .._vehicle.kinds import AnyVehicle
from .ride import RideSolution
from .status import status_reasons

# units and long names of the labels and bookkeeping variables every result file has
LABELS = {
    "status": {"units": "1", "long_name": "0 = ok, else see reason"},
    "reason": {"units": "1", "long_name": "why the run failed (empty: it did not)"},
    "num_steps": {"units": "1", "long_name": "accepted solver steps"},
    "time": {"units": "s", "long_name": "time"},
    "coordinate": {"units": "1", "long_name": "generalized coordinate"},
    "coordinate_unit": {"units": "1", "long_name": "unit of each coordinate"},
    "coordinate_rate_unit": {"units": "1", "long_name": "unit of each coordinate's rate"},
    "coordinate_acc_unit": {"units": "1", "long_name": "unit of each coordinate's acceleration"},
    "tire": {"units": "1", "long_name": "tire"},
    "suspension": {"units": "1", "long_name": "suspension"},
    "constraint": {"units": "1", "long_name": "constraint"},
    "design": {"units": "1", "long_name": "design index"},
    "separation": {"units": "1", "long_name": "separation interval index"},
}

# the saved histories: name -> (label dim, units, long name); None: per coordinate
HISTORIES = {
    "q": ("coordinate", None, "generalized coordinates"),
    "qd": ("coordinate", None, "generalized velocities"),
    "qdd": ("coordinate", None, "generalized accelerations"),
    "tire_force": ("tire", "N", "tire normal force (> 0 pushing the wheel up)"),
    "tire_compression": ("tire", "m", "tire compression (> 0 compressed)"),
    "road_height": ("tire", "m", "road irregularity under each tire"),
    "suspension_compression": ("suspension", "m", "suspension compression (> 0 compressed)"),
    "suspension_power": ("suspension", "W",
                         "power dissipated in each suspension (damper and dry friction)"),
    "tire_damper_power": ("tire", "W", "power dissipated in tire damping"),
}  # fmt: skip
_UNIT_COORDINATES = {"q": "coordinate_unit", "qd": "coordinate_rate_unit",
                     "qdd": "coordinate_acc_unit"}  # fmt: skip


def coordinate_units(vehicle) -> dict[str, np.ndarray]:
    """The unit of each coordinate, its rate and its acceleration, in coordinate order: the
    per-entry units of q, q̇ and q̈ (`coordinate_unit`, `coordinate_rate_unit`, ...)."""
    units = list(vehicle.coordinate_units)
    return {"coordinate_unit": np.array(units),
            "coordinate_rate_unit": np.array([f"{u}/s" for u in units]),
            "coordinate_acc_unit": np.array([f"{u}/s^2" for u in units])}  # fmt: skip


def history_attributes(name: str, vehicle) -> dict:
    """`units` and `long_name` of a saved history (`HISTORIES`). q, q̇, q̈: the coordinates'
    unit when they share one, else (CF has no mixed unit) a text listing the units and
    `units_per_entry` naming the coordinate variable with each one (`coordinate_units`)."""
    _, units, long_name = HISTORIES[name]
    if units is not None:
        return {"units": units, "long_name": long_name}
    label = _UNIT_COORDINATES[name]
    return per_entry_units(long_name, coordinate_units(vehicle)[label], label)


def per_entry_units(long_name: str, per_entry, label: str) -> dict:
    """`units` and `long_name` of a variable over `coordinate` whose entries have the units
    `per_entry`: the one unit if they share it, else (CF has no mixed unit) a text listing them
    and `units_per_entry` naming the coordinate variable `label` that holds each one."""
    units = list(dict.fromkeys(str(u) for u in per_entry))
    if len(units) == 1:
        return {"units": units[0], "long_name": long_name}
    return {"units": " or ".join(units) + f" ({label})", "long_name": long_name,
            "units_per_entry": label}


def to_dataset(
    solution: RideSolution,
    vehicle: AnyVehicle,
    *,
    design_params: Mapping[str, ArrayLike] | None = None,
    attrs: dict | None = None,
) -> xr.Dataset:
    """A Dataset with dims (`design`,) `time`, `coordinate`, `tire`, `suspension` (and
    `constraint`, with the variable `multipliers`, for a constrained vehicle).

    A batched solution (leading axis on every array) gets a `design` dim, with the parameters in
    `design_params` as its coordinates.

    **Arguments:**

    - `solution`: from `simulate_ride` or `simulate_ride_batch`.
    - `vehicle`: the (unbatched or batched) vehicle, for names and units.
    - `design_params`: parameter name -> values per design, stored as `design` coordinates.
    - `attrs`: extra global attributes (for example the config text).
    """
    s = jax.tree_util.tree_map(np.asarray, solution)
    batched = s.status.ndim == 1
    lead = ("design",) if batched else ()
    ts = s.ts[0] if batched else s.ts
    heave = vehicle.coordinate_names.index(vehicle.body_heave)

    def var(dims, data, unit, long_name):
        return xr.Variable(lead + dims, data, {"units": unit, "long_name": long_name})

    def history(name, data):
        return xr.Variable(lead + ("time", HISTORIES[name][0]), data,
                           history_attributes(name, vehicle))  # fmt: skip

    data = {
        **{name: history(name, getattr(s, name)) for name in HISTORIES},
        "tire_in_contact": var(("time", "tire"), (s.tire_force > 0).astype(np.int8), "1", "tire transmits force"),
        "power_dissipated": var(("time",), s.suspension_power.sum(-1) + s.tire_damper_power.sum(-1), "W",
                                "total power dissipated"),
        "body_acc": var(("time",), s.qdd[..., heave], "m/s^2", "body centre-of-mass vertical acceleration"),
        "status": xr.Variable(lead, s.status.astype(np.int32), LABELS["status"]),
        "reason": xr.Variable(lead, status_reasons(s.status).astype(str), LABELS["reason"]),
        "num_steps": xr.Variable(lead, s.num_steps.astype(np.int64), LABELS["num_steps"]),
    }  # fmt: skip
    coords = {
        "time": ("time", ts, LABELS["time"]),
        "coordinate": ("coordinate", list(vehicle.coordinate_names), LABELS["coordinate"]),
        **{k: ("coordinate", v, LABELS[k]) for k, v in coordinate_units(vehicle).items()},
        "tire": ("tire", list(vehicle.tire_names), LABELS["tire"]),
        "suspension": ("suspension", list(vehicle.suspension_names), LABELS["suspension"]),
    }
    for name, values in (design_params or {}).items():
        labels = {"long_name": f"design parameter {name}"} | parameter_labels(type(vehicle), name)
        coords[name] = ("design", np.asarray(values), labels)
    if s.multipliers is not None:  # a constrained vehicle: its constraint forces
        coords["constraint"] = ("constraint", list(vehicle.constraint_names),
                                LABELS["constraint"])  # fmt: skip
        data["multipliers"] = var(("time", "constraint"), s.multipliers, "N or N m (by constraint)",
                                  "constraint forces λ along the rows of the constraint matrix")
    if s.tire_longitudinal_force is not None:  # the seed-002 car's friction-limited contact
        data["tire_longitudinal_force"] = var(
            ("time", "tire"), s.tire_longitudinal_force, "N",
            "force of the road on each tire along the road (> 0 forward)")  # fmt: skip
    for name, (value, meta) in design_constants(vehicle, design_params or {}).items():
        data[name] = xr.Variable((), value, meta)
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({"model": type(vehicle).__name__, "tire_contact": vehicle.tire_contact,
                     "kinematics": vehicle.kinematics, "producer": "jaxhaul",
                     "Conventions": "CF-1.10"})  # fmt: skip
    ds.attrs.update(design_attributes(vehicle))
    ds.attrs.update(attrs or {})
    return ds


def design_attributes(vehicle: AnyVehicle) -> dict[str, str]:
    """The resolved design as global attributes (JSON): `vehicle_parameters`, every design
    parameter's value (a list per design for a batch), and `vehicle_parameter_units`, the
    units its class states (`parameter_info`)."""
    names = parameter_defaults(type(vehicle))
    values = {k: np.asarray(getattr(vehicle, k)).tolist() for k in names}
    units = {k: u for k in names if (u := parameter_labels(type(vehicle), k).get("units"))}
    return {"vehicle_parameters": json.dumps(values), "vehicle_parameter_units": json.dumps(units)}


def design_constants(vehicle: AnyVehicle, varying=()) -> dict[str, tuple[float, dict]]:
    """The resolved design as scalar variables: `parameter__<name>` -> (value, attrs with the
    parameter's `units` and `long_name`) for every design parameter not in `varying` (those
    that differ between designs are `design` coordinates). A parameter whose class states no
    unit (a user's vehicle without `parameter_info`) is left to the JSON attributes."""
    out = {}
    for name in parameter_defaults(type(vehicle)):
        labels = parameter_labels(type(vehicle), name)
        value = np.asarray(getattr(vehicle, name)).reshape(-1)  # a batch: one per design
        if name in varying or "units" not in labels or np.any(value != value[0]):
            continue
        out[f"parameter__{name}"] = (float(value[0]), {
            "units": labels["units"], "long_name": f"design parameter {name}: "
                                                  f"{labels['description']}"})  # fmt: skip
    return out


def write_dataset(ds: xr.Dataset, path) -> None:
    """Write to netCDF (netCDF4 engine), with string variables stored as text."""
    ds.to_netcdf(path, engine="netcdf4")
