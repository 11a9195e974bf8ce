"""Time simulation of a rail vehicle over its track, with the wheel-rail quantities as outputs
(normal loads, creepages, creep forces, lateral positions, flange forces), for one design or a
batch of designs in one vmapped solve; results as an xarray Dataset."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from .._compile import filter_jit
from .._simulate.integrate import integrate
from .._simulate.settings import SolverSettings
from .._models import described
from .._simulate.dataset import LABELS, per_entry_units
from .._simulate.status import NON_FINITE, status_reason

OUTPUTS = {  # name: (unit, long name); per wheel (wheelset, side) unless noted
    "normal_load_n": ("N", "wheel-rail normal load"),
    "creepage_x": ("1", "longitudinal creepage"),
    "creepage_y": ("1", "lateral creepage"),
    "creep_force_x_n": ("N", "longitudinal creep force on the wheel"),
    "creep_force_y_n": ("N", "lateral creep force on the wheel"),
    "lateral_position_m": ("m", "wheelset lateral position on the track (per wheelset)"),
    "flange_force_n": ("N", "flange contact force on the wheelset (per wheelset)"),
}


def rail_vehicle_of(system):
    """The described rail vehicle under `system` (itself or a `SuspendedSystem`'s)."""
    return system.innermost




def initial_state(system, initial: dict[str, float] | None = None):
    """x0 = (q0, 0) with the named coordinates set [m or rad]; the others at the static
    equilibrium on the perfect track (zero)."""
    initial = initial or {}
    unknown = sorted(set(initial) - set(system.coordinate_names))
    if unknown:
        raise ValueError(f"initial values for {unknown}, which are not coordinates of the model "
                         f"({', '.join(system.coordinate_names)})")  # fmt: skip
    q0 = jnp.asarray([float(initial.get(n, 0.0)) for n in system.coordinate_names])
    return jnp.concatenate([q0, jnp.zeros_like(q0)])


@filter_jit
def _run(system, ts, x0, settings):
    traj = integrate(system, ts, x0, settings, throw=False)
    vehicle = rail_vehicle_of(system)

    def outputs(t, q, qd):
        return vehicle.contact_outputs(t, *system.full_state(t, q, qd))

    return traj, jax.vmap(outputs)(traj.ts, traj.q, traj.qd)


def simulate_rail(system, duration: float, samples: int = 501, *, initial=None,
                  settings: SolverSettings = SolverSettings(rtol=1e-6, atol=1e-9),
                  batched: bool = False):
    """Run `system` for `duration` [s], saving `samples` states, from `initial` coordinates.

    With `batched`, `system` carries a leading design axis on its parameter arrays (built with
    `eqx.filter_vmap` over the constructor or by stacking) and each design is solved by `vmap`:
    a failed design is flagged in `status` and does not stop the others.

    **Returns:** (trajectory, outputs dict of arrays (`OUTPUTS`)).
    """
    ts = jnp.linspace(0.0, float(duration), int(samples))
    x0 = initial_state(system, initial)
    if not batched:
        return _run(system, ts, x0, settings)
    return eqx.filter_vmap(lambda s: _run(s, ts, x0, settings))(system)


def rail_dataset(system, trajectory, outputs, *, design_params=None, attrs=None) -> xr.Dataset:
    """A Dataset with dims (`design`,) `time`, `coordinate`, `wheelset`, `side`."""
    vehicle = rail_vehicle_of(system)
    status = np.asarray(jnp.asarray(trajectory.result._value)).copy()
    finite = np.isfinite(np.asarray(trajectory.q)).reshape(*status.shape, -1).all(-1)
    status = np.where((status == 0) & ~finite, NON_FINITE, status)
    batched = status.ndim == 1
    lead = ("design",) if batched else ()
    ts = np.asarray(trajectory.ts[0] if batched else trajectory.ts)
    units = dict(zip(vehicle.coordinate_names, vehicle.coordinate_units, strict=True))
    names = list(system.coordinate_names)
    per_coordinate = [units[n] for n in names]

    rates = [f"{u}/s" for u in per_coordinate]
    data = {
        "q": ((*lead, "time", "coordinate"), np.asarray(trajectory.q),
              per_entry_units("generalized coordinates", per_coordinate, "coordinate_unit")),
        "qd": ((*lead, "time", "coordinate"), np.asarray(trajectory.qd),
               per_entry_units("generalized velocities", rates, "coordinate_rate_unit")),
        "status": (lead, status, LABELS["status"]),
        "num_steps": (lead, np.asarray(trajectory.num_steps), LABELS["num_steps"]),
    }  # fmt: skip
    for key, (unit, long_name) in OUTPUTS.items():
        value = np.asarray(outputs[key])
        dims = (*lead, "time", "wheelset", "side")[: value.ndim]
        data[key] = (dims, value, {"units": unit, "long_name": long_name})
    coords = {"time": ("time", ts, LABELS["time"]),
              "coordinate": ("coordinate", names, LABELS["coordinate"]),
              "coordinate_unit": ("coordinate", per_coordinate, LABELS["coordinate_unit"]),
              "coordinate_rate_unit": ("coordinate", rates, LABELS["coordinate_rate_unit"]),
              "wheelset": ("wheelset", [w.name for w in vehicle.description.wheelsets],
                           {"units": "1", "long_name": "wheelset"}),
              "side": ("side", ["left", "right"], {"units": "1", "long_name": "rail side"})}
    for name, values in (design_params or {}).items():
        unit = described(type(vehicle), name)["unit"]  # where the vehicle's table states it
        coords[name] = ("design", np.asarray(values, dtype=float),
                        {"long_name": f"design parameter {name}"}
                        | ({"units": unit} if unit else {}))  # fmt: skip
    ds = xr.Dataset({k: xr.Variable(d, v, a) for k, (d, v, a) in data.items()}, coords=coords)
    why = [status_reason(int(s)) for s in np.atleast_1d(status)]
    ds["reason"] = (lead, np.asarray(why if batched else why[0], dtype=str), LABELS["reason"])
    ds.attrs.update({"model_kind": "rail", "speed_m_s": float(np.ravel(vehicle.speed)[0]),
                     "Conventions": "CF-1.10", "producer": "jaxhaul", **(attrs or {})})
    return ds
