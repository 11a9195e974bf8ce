"""Ride metrics of one run: accelerations, tire loads, lift-off, suspension travel, damper energy.

Every function takes the arrays of ONE run over its saved times (time on axis 0) and returns
arrays without a time axis; batches are `jax.vmap` at the edge. Float results are differentiable
(`jax.grad` through `simulate_ride`), except those in `NON_DIFFERENTIABLE_METRICS`: lift-off
counts are integers and lift-off times are counted from the saved samples, piecewise constant in
the parameters (gradient 0 almost everywhere); neither puts NaN into the gradients of the others.
Samples must be uniform in time (as `Scenario.save_times` gives).
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, Int

from .._custom_types import Scalar, ScalarLike
from .._simulate.ride import RideSolution
from .._vehicle.kinds import AnyVehicle
from .iso2631 import _safe_root, time_integral, vibration_dose_value, weighted_rms


def rms(values: Float[Array, " n_time *rest"]) -> Float[Array, "*rest"]:
    """Root mean square over the saved samples (axis 0); gradient 0, not NaN, at a zero signal."""
    return _safe_root(jnp.mean(values**2, axis=0), 0.5)


def peak(values: Float[Array, " n_time *rest"]) -> Float[Array, "*rest"]:
    """max |x| over the saved samples (axis 0)."""
    return jnp.max(jnp.abs(values), axis=0)


def dynamic_load_coefficient(
    tire_force: Float[Array, "n_time n_tire"],
    static_tire_forces: Float[Array, " n_tire"] | None = None,
) -> Float[Array, " n_tire"]:
    """Dynamic tire load coefficient σ(F) / F_static per tire [-].

    σ is the standard deviation over the saved samples (about their mean, ddof 0); `F_static`
    defaults to the first sample (runs start at static equilibrium).
    """
    static = tire_force[0] if static_tire_forces is None else static_tire_forces
    deviation = tire_force - jnp.mean(tire_force, axis=0)[None, :]
    return _safe_root(jnp.mean(deviation**2, axis=0), 0.5) / static


def _off_ground(tire_force):
    # F ≤ 0: a unilateral tire has lost contact; a bilateral one pulls, where a real tire would.
    return tire_force <= 0.0


def liftoff_count(tire_force: Float[Array, "n_time n_tire"]) -> Int[Array, " n_tire"]:
    """Number of contact-loss events per tire: samples with F ≤ 0 that follow one with F > 0
    (plus one if the record starts off the ground). Resolution: one save interval."""
    off = _off_ground(tire_force)
    starts = off[1:] & ~off[:-1]
    return jnp.sum(starts, axis=0) + off[0].astype(starts.dtype)


def liftoff_time(
    tire_force: Float[Array, "n_time n_tire"], dt: ScalarLike
) -> Float[Array, " n_tire"]:
    """Time off the ground per tire [s]: the trapezoid rule on the indicator of F ≤ 0.

    An interval with one end off counts half, so each contact change is placed mid-interval:
    error at most dt/2 per change.
    """
    return time_integral(_off_ground(tire_force).astype(float), dt, "trapezoid")


def any_liftoff_time(tire_force: Float[Array, "n_time n_tire"], dt: ScalarLike) -> Scalar:
    """Time during which at least one tire is off the ground [s] (trapezoid, as `liftoff_time`)."""
    return time_integral(jnp.any(_off_ground(tire_force), axis=1).astype(float), dt, "trapezoid")


def liftoff_onset(ts: Float[Array, " n_time"], tire_force: Float[Array, "n_time n_tire"]) -> Scalar:
    """Time of the first sample at which any tire is off the ground (F ≤ 0) [s]; NaN if none.
    Resolution: one save interval."""
    off = jnp.any(_off_ground(tire_force), axis=1)
    return jnp.where(jnp.any(off), ts[jnp.argmax(off)], jnp.nan)


def separation_intervals(ts, tire_force) -> list[tuple[int, float, float]]:
    """(tire index, start, end) [s] of every interval a tire is off the ground (F ≤ 0), in
    order of start; numpy, after a run. Resolution: one save interval (start: the first sample
    off the ground; end: the first sample back on it, or the record's end)."""
    ts, off = np.asarray(ts), np.asarray(tire_force) <= 0.0
    intervals = []
    for tire in range(off.shape[1]):
        edges = np.diff(np.concatenate([[0], off[:, tire].astype(np.int8), [0]]))
        for start, stop in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
            intervals.append((tire, float(ts[start]), float(ts[min(stop, ts.size - 1)])))
    return sorted(intervals, key=lambda item: (item[1], item[0]))


PerSuspension = Float[Array, " n_suspension"]


def suspension_travel(
    suspension_compression: Float[Array, "n_time n_suspension"],
) -> tuple[PerSuspension, PerSuspension, PerSuspension]:
    """(max compression, max extension, max |travel|) per suspension [m], relative to static.

    Travel is s(t) − s(t_0): the first sample is the static equilibrium. Compression and extension
    are ≥ 0 (0 if the suspension never moves that way).
    """
    travel = suspension_compression - suspension_compression[0][None, :]
    compression = jnp.maximum(jnp.max(travel, axis=0), 0.0)
    extension = jnp.maximum(jnp.max(-travel, axis=0), 0.0)
    return compression, extension, jnp.max(jnp.abs(travel), axis=0)


def dissipated_energy(
    power: Float[Array, "n_time n_element"], dt: ScalarLike, rule: str = "simpson"
) -> Float[Array, " n_element"]:
    """Energy dissipated in each damper over the record, ∫ P dt [J].

    Simpson's rule by default (uniform samples; the save grid, not the solver's steps, sets the
    error): O(dt⁴) where P is smooth, lower across contact changes, and only once the save
    interval resolves P (about ten samples per period of its fastest content, twice the wheel
    hop frequency; coarser, `rule="trapezoid"` can be the better one). `rule="trapezoid"`:
    O(dt²), or better for a record that starts and ends at rest.
    """
    return time_integral(power, dt, rule)


def mean_power(
    power: Float[Array, "n_time n_element"], dt: ScalarLike, rule: str = "simpson"
) -> Float[Array, " n_element"]:
    """Mean power dissipated in each damper over the record [W]: ∫ P dt / T."""
    return dissipated_energy(power, dt, rule) / ((power.shape[0] - 1) * dt)


def _uniform_step(ts):
    if ts.shape[0] < 3:
        raise ValueError(f"ride metrics need at least 3 saved times; got {ts.shape[0]}")
    dt = ts[1] - ts[0]
    spread = jnp.max(jnp.abs(jnp.diff(ts) - dt))
    return eqx.error_if(dt, spread > 1e-6 * dt, "ride metrics need uniformly spaced save times")


METRIC_UNITS = {
    "body_acc_rms": "m/s^2", "body_acc_peak": "m/s^2", "iso2631_wk_rms": "m/s^2",
    "iso2631_wk_vdv": "m/s^1.75", "tire_force_min": "N", "tire_force_max": "N",
    "tire_force_ratio_min": "1", "dynamic_load_coefficient": "1", "liftoff_count": "1",
    "liftoff_time": "s", "liftoff_time_total": "s", "suspension_travel_max": "m",
    "suspension_compression_max": "m", "suspension_extension_max": "m", "energy_dissipated": "J",
    "energy_dissipated_suspension": "J", "energy_dissipated_tire": "J",
    "power_dissipated_mean": "W", "liftoff_onset": "s", "separated_time_r0": "s",
}  # fmt: skip

METRIC_LONG_NAMES = {
    "body_acc_rms": "RMS body centre-of-mass vertical acceleration",
    "body_acc_peak": "peak |body centre-of-mass vertical acceleration|",
    "iso2631_wk_rms": "ISO 2631-1 Wk-weighted RMS body vertical acceleration",
    "iso2631_wk_vdv": "ISO 2631-1 Wk-weighted vibration dose value",
    "tire_force_min": "smallest tire normal force (over tires and samples)",
    "tire_force_max": "largest tire normal force (over tires and samples)",
    "tire_force_ratio_min": "smallest tire force over its static value",
    "dynamic_load_coefficient": "largest standard deviation of a tire force over its static value",
    "liftoff_count": "contact-loss events, summed over the tires",
    "liftoff_time": "time with at least one tire off the ground",
    "liftoff_time_total": "time off the ground, summed over the tires",
    "suspension_travel_max": "largest suspension travel from static",
    "suspension_compression_max": "largest suspension compression from static",
    "suspension_extension_max": "largest suspension extension from static",
    "energy_dissipated": "energy dissipated in all dampers",
    "energy_dissipated_suspension": "energy dissipated in the suspension",
    "energy_dissipated_tire": "energy dissipated in the tire dampers",
    "power_dissipated_mean": "mean power dissipated in all dampers",
    "liftoff_onset": "first saved time with a tire off the ground (NaN: none)",
    "separated_time_r0": "time with a wheel centre farther from the road than at rest",
}  # fmt: skip
assert set(METRIC_LONG_NAMES) == set(METRIC_UNITS)

# metrics whose derivative in the design carries no information: name -> why
_SAMPLED = "counted from the saved samples: piecewise constant in the design, gradient 0"
NON_DIFFERENTIABLE_METRICS = {
    "liftoff_count": "an integer count of contact losses",
    "liftoff_time": _SAMPLED,
    "liftoff_time_total": _SAMPLED,
    "liftoff_onset": "the first saved sample off the ground: " + _SAMPLED,
    "separated_time_r0": _SAMPLED,
}
# metrics for which NaN is a value, not a failure: the event they time did not happen
NAN_MEANS_NONE = frozenset({"liftoff_onset"})
DIFFERENTIABLE_METRICS = tuple(k for k in METRIC_UNITS if k not in NON_DIFFERENTIABLE_METRICS)


def metric_attributes(name: str) -> dict:
    """netCDF attributes of a ride metric: `units`, `long_name`, and `differentiable` ("true" or
    "false", with `gradient_note` saying why not)."""
    attrs = {"units": METRIC_UNITS[name], "long_name": METRIC_LONG_NAMES[name],
             "differentiable": "true"}  # fmt: skip
    if name in NON_DIFFERENTIABLE_METRICS:
        attrs.update(differentiable="false", gradient_note=NON_DIFFERENTIABLE_METRICS[name])
    return attrs


def check_differentiable_metric(name: str, role: str) -> None:
    """Raise a ValueError naming `role` (e.g. "[tune] objective") unless `name` is a ride metric
    with a meaningful gradient (`DIFFERENTIABLE_METRICS`)."""
    if not isinstance(name, str):
        raise ValueError(f"{role} must be the name of a ride metric, one of "
                         f"{list(DIFFERENTIABLE_METRICS)}; got {name!r}")  # fmt: skip
    if name in NON_DIFFERENTIABLE_METRICS:
        raise ValueError(
            f"{role} {name!r} has no gradient to follow ({NON_DIFFERENTIABLE_METRICS[name]}); "
            f"use a differentiable metric, one of {list(DIFFERENTIABLE_METRICS)} (e.g. "
            "tire_force_ratio_min for separation)"
        )
    if name not in METRIC_UNITS:
        raise ValueError(f"{role} must be a ride metric, one of {list(DIFFERENTIABLE_METRICS)}; "
                         f"got {name!r}")  # fmt: skip


def ride_metrics(
    solution: RideSolution,
    vehicle: AnyVehicle,
    static_tire_forces: Float[Array, " n_tire"] | None = None,
) -> dict[str, Array]:
    """The ride metrics of one run, by name, each a scalar array (vmap over runs at the edge).

    **Arguments:**

    - `solution`: one run of `simulate_ride` (uniform save times).
    - `vehicle`: the design simulated; only its structure is read (the body heave coordinate).
    - `static_tire_forces` [N] per tire; default: the first sample (runs start at equilibrium).

    **Returns:** a dict with (units in brackets):

    - `body_acc_rms`, `body_acc_peak` [m/s²]: RMS and max |·| over the saved samples of the body
      centre-of-mass vertical acceleration (q̈ of `vehicle.body_heave`), unweighted.
    - `iso2631_wk_rms` [m/s²], `iso2631_wk_vdv` [m/s^1.75]: the same signal Wk-weighted
      (ISO 2631-1; a transient record, the filter at rest at the start; Simpson over the record).
    - `tire_force_min`, `tire_force_max` [N]: over tires and samples.
    - `tire_force_ratio_min` [-]: min over tires and samples of F / F_static.
    - `dynamic_load_coefficient` [-]: the largest σ(F)/F_static over the tires.
    - `liftoff_count` (integer): contact-loss events, summed over the tires.
    - `liftoff_time` [s]: time during which at least one tire is off the ground (F ≤ 0);
      `liftoff_time_total` [s]: the sum over tires of each tire's time off the ground.
    - `liftoff_onset` [s]: the first saved time with a tire off the ground (NaN: none).
    - `separated_time_r0` [s]: time during which at least one wheel centre is farther from the
      road than at rest, by the tire's free radius (δ < 0): the seed-002 criterion R > R0,
      beside `liftoff_time` (which also counts a damped tire that would pull, δ > 0, F ≤ 0).
    - `suspension_travel_max` [m]: max |s − s_static| over suspensions and samples;
      `suspension_compression_max`, `suspension_extension_max` [m]: the largest each way.
    - `energy_dissipated` [J]: in all dampers (suspension and tire), Simpson over the samples;
      `energy_dissipated_suspension`, `energy_dissipated_tire` [J]: the two parts.
    - `power_dissipated_mean` [W]: `energy_dissipated` over the record's duration.
    """
    dt = _uniform_step(solution.ts)
    heave = vehicle.coordinate_names.index(vehicle.body_heave)
    acc = solution.qdd[:, heave]
    force = solution.tire_force
    static = force[0] if static_tire_forces is None else static_tire_forces
    compression, extension, travel = suspension_travel(solution.suspension_compression)
    e_susp = jnp.sum(dissipated_energy(solution.suspension_power, dt))
    e_tire = jnp.sum(dissipated_energy(solution.tire_damper_power, dt))
    return {
        "body_acc_rms": rms(acc),
        "body_acc_peak": peak(acc),
        "iso2631_wk_rms": weighted_rms(acc, dt, "Wk"),
        "iso2631_wk_vdv": vibration_dose_value(acc, dt, "Wk"),
        "tire_force_min": jnp.min(force),
        "tire_force_max": jnp.max(force),
        "tire_force_ratio_min": jnp.min(force / static[None, :]),
        "dynamic_load_coefficient": jnp.max(dynamic_load_coefficient(force, static)),
        "liftoff_count": jnp.sum(liftoff_count(force)),
        "liftoff_time": any_liftoff_time(force, dt),
        "liftoff_time_total": jnp.sum(liftoff_time(force, dt)),
        "liftoff_onset": liftoff_onset(solution.ts, force),
        "separated_time_r0": time_integral(
            jnp.any(solution.tire_compression < 0.0, axis=1).astype(float), dt, "trapezoid"),
        "suspension_travel_max": jnp.max(travel),
        "suspension_compression_max": jnp.max(compression),
        "suspension_extension_max": jnp.max(extension),
        "energy_dissipated": e_susp + e_tire,
        "energy_dissipated_suspension": e_susp,
        "energy_dissipated_tire": e_tire,
        "power_dissipated_mean": (e_susp + e_tire) / (solution.ts[-1] - solution.ts[0]),
    }
