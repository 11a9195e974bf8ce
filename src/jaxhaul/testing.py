"""Assertions for numerical tests of jaxhaul vehicles (as `numpy.testing` for arrays).

Each helper returns None when its claim holds and raises `AssertionError` otherwise, with a
message that says where the claim fails (quantity, coordinate, time or sample index), the values
compared, by how much and against which tolerance. Arguments that cannot be checked at all
(wrong shapes, a vehicle the check does not cover) raise `ValueError`.

    import jaxhaul as jh
    from jaxhaul import testing as jht

    coarse = jh.simulate_ride(car, road, scenario, jh.SolverSettings(rtol=1e-6))
    fine = jh.simulate_ride(car, road, scenario, jh.SolverSettings(rtol=1e-10, atol=1e-12))
    jht.assert_trajectories_close(coarse, fine, rtol=1e-4, atol={"q": 1e-6, "qd": 1e-5},
                                  fields=("q", "qd"), names=car.coordinate_names)

Everything runs eagerly on the host after the run(s) being checked, in float64 (on once
`jaxhaul` is imported); the helpers are not meant to be traced.
"""

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import ArrayLike

from ._compile import filter_jit, jit
from ._mechanics.euler_lagrange import (
    accelerations,
    generalized_force_balance,
    mass_matrix,
    total_energy,
)
from ._mechanics.suspend import SuspendedSystem
from ._mechanics.system import AbstractLagrangianSystem
from ._road.base import Road
from ._simulate.ride import (
    ride_field, ride_system, RideSolution, simulate_ride, simulate_ride_batch,
)  # fmt: skip
from ._simulate.integrate import solve_end_state
from ._simulate.settings import Scenario, SolverSettings
from ._simulate.status import status_reason
from ._vehicle.base import AbstractRideVehicle, AbstractTruck
from ._vehicle.kinds import AnyVehicle
from ._vehicle.ride_system import ride_core

__all__ = [
    "assert_batch_equals_single",
    "assert_bound_holds",
    "assert_convergence_order",
    "assert_energy_balance",
    "assert_equations_match_sympy",
    "assert_grad_matches_fd",
    "assert_trajectories_close",
]

TRAJECTORY_FIELDS = ("q", "qd", "qdd", "tire_force")
BATCH_FIELDS = ("q", "qd", "qdd", "tire_force", "suspension_power")
_COORDINATE_FIELDS = ("q", "qd", "qdd")
_TIRE_FIELDS = ("tire_force", "tire_compression", "road_height", "tire_damper_power")
_UNITS = {
    "tire_force": "N", "tire_compression": "m", "road_height": "m",
    "suspension_compression": "m", "suspension_power": "W", "tire_damper_power": "W",
}  # fmt: skip


def _g(x) -> str:
    return f"{float(x):.6g}"


def _e(x) -> str:
    return f"{float(x):.3e}"


# ---------------------------------------------------------------- element-wise comparison
def _column_names(field, names, width):
    """Names of the last-axis columns of `field`: from `names` (a sequence for the coordinate
    fields and plain arrays, or a mapping field -> sequence), else tire k / index k."""
    if isinstance(names, Mapping):
        names = names.get(field)
    elif names is not None and field not in _COORDINATE_FIELDS + ("array",):
        names = None
    if names is not None:
        if len(names) != width:
            raise ValueError(f"{len(names)} names {tuple(names)} for {width} columns of {field}")
        return tuple(str(n) for n in names)
    prefix = "tire " if field in _TIRE_FIELDS else ""
    return tuple(f"{prefix}{k}" for k in range(width))


def _worst_mismatch(actual, expected, allowed):
    """(number out of tolerance, flat index of the worst one) or (0, None); NaN = NaN."""
    diff = np.abs(actual - expected)
    both_nan = np.isnan(actual) & np.isnan(expected)
    bad = ~(diff <= allowed) & ~both_nan  # a NaN or inf on one side only is out of tolerance
    if not bad.any():
        return 0, None
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(diff), diff / allowed, np.inf)
    ratio = np.where(bad, np.nan_to_num(ratio, nan=np.inf, posinf=np.inf), -1.0)
    finite_diff = np.where(bad & np.isfinite(diff), diff, np.inf)
    order = np.lexsort((finite_diff.ravel(), ratio.ravel()))  # by ratio, then by |diff|
    return int(bad.sum()), int(order[-1])


def _locate(field, shape, flat, names, ts):
    """'q[z_u] at time index 57 (t = 0.285 s)': axis −2 (or 0 of a 1-D series) is time, the
    last axis the column, leading axes designs."""
    index = np.unravel_index(flat, shape)
    if len(shape) == 1:
        where, time_index, batch = field, index[0], ()
    else:
        column = _column_names(field, names, shape[-1])[index[-1]]
        where, time_index, batch = f"{field}[{column}]", index[-2], index[:-2]
    if batch:
        where = f"design {', '.join(str(i) for i in batch)}: {where}"
    where += f" at time index {time_index}"
    if ts is not None:
        where += f" (t = {_g(np.asarray(ts)[time_index])} s)"
    return where


def _mismatch_message(field, actual, expected, rtol, atol, names, ts, tolerance=None):
    """None when |actual − expected| ≤ atol + rtol |expected| everywhere, else the message."""
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    if actual.shape != expected.shape:
        return f"{field}: shapes differ, actual {actual.shape} vs expected {expected.shape}"
    allowed = atol + rtol * np.abs(expected)
    count, flat = _worst_mismatch(actual, expected, allowed)
    if count == 0:
        return None
    a, e, tol = actual.ravel()[flat], expected.ravel()[flat], allowed.ravel()[flat]
    unit = f" {_UNITS[field]}" if field in _UNITS else ""
    tolerance = tolerance or f"atol {_g(atol)} + rtol {_g(rtol)} * |expected|"
    return (
        f"{_locate(field, actual.shape, flat, names, ts)}: actual {_g(a)}{unit}, expected "
        f"{_g(e)}{unit}, |diff| {_e(abs(a - e))}{unit} > allowed {_e(tol)}{unit} "
        f"({tolerance}); {count} of {actual.size} elements out of tolerance"
    )


def assert_trajectories_close(
    actual: RideSolution | Any,
    expected: RideSolution | Any,
    *,
    rtol: float = 1e-7,
    atol: float | Mapping[str, float] = 0.0,
    names: Sequence[str] | Mapping[str, Sequence[str]] | None = None,
    fields: Sequence[str] = TRAJECTORY_FIELDS,
    ts=None,
) -> None:
    """Two runs agree element-wise: |actual − expected| ≤ atol + rtol |expected|.

    **Arguments:**

    - `actual`, `expected`: two `RideSolution`s (compared field by field, `fields`, on the same
      save times), or two arrays (n_time, n) (or (n_time,), or (n_design, n_time, n)).
    - `rtol` [-]; `atol` in each field's units [m, m/s, m/s², N, ...]: one value for all, or a
      mapping field -> atol (missing fields: 0), as the fields mix units.
    - `names`: column names of q, qd, qdd and of plain arrays (e.g. `vehicle.coordinate_names`),
      or a mapping field -> names; default: the column index ("tire k" for tire fields).
    - `fields`: the `RideSolution` fields compared (default q, qd, qdd, tire_force).
    - `ts` [s]: save times of plain arrays, for the message (solutions carry their own).

    The message names the field, the column and the time (index and value) of the worst
    element (largest |diff| / allowed), both values, |diff| and the allowed difference.
    """
    atols = atol if isinstance(atol, Mapping) else None

    def atol_of(field):
        return float(atols.get(field, 0.0)) if atols is not None else float(atol)

    if isinstance(actual, RideSolution) != isinstance(expected, RideSolution):
        raise ValueError("compare two RideSolutions or two arrays, not one of each")
    if not isinstance(expected, RideSolution):
        message = _mismatch_message("array", actual, expected, rtol, atol_of("array"), names, ts)
        if message is not None:
            raise AssertionError(f"arrays not close: {message}")
        return
    ts_a, ts_e = np.asarray(actual.ts), np.asarray(expected.ts)
    if ts_a.shape != ts_e.shape or not np.allclose(ts_a, ts_e, rtol=1e-12, atol=1e-12):
        raise AssertionError(
            f"save times differ: actual {ts_a.shape[-1]} from {_g(ts_a.min())} to "
            f"{_g(ts_a.max())} s, expected {ts_e.shape[-1]} from {_g(ts_e.min())} to "
            f"{_g(ts_e.max())} s"
        )
    ts_e = ts_e if ts_e.ndim == 1 else ts_e.reshape(-1, ts_e.shape[-1])[0]
    messages = []
    for field in fields:
        a, e = getattr(actual, field), getattr(expected, field)
        message = _mismatch_message(field, a, e, rtol, atol_of(field), names, ts_e)
        if message is not None:
            messages.append(message)
    if messages:
        raise AssertionError("trajectories not close:\n  " + "\n  ".join(messages))


# ---------------------------------------------------------------- energy balance
_WORK_RTOL, _WORK_ATOL = 1e-11, 1e-13  # re-integration over each save interval (state, J)


def _ride_system_of(vehicle, road, scenario):
    if not isinstance(vehicle, AbstractRideVehicle):
        raise ValueError(
            f"assert_energy_balance covers ride vehicles (jaxhaul.AbstractRideVehicle, run by "
            f"simulate_ride); got {type(vehicle).__name__}, whose input work it cannot form"
        )
    system = ride_system(vehicle, road, scenario)
    if ride_core(system) is None:
        raise ValueError(f"no RideSystem in {type(system).__name__}: input work unknown")
    return system


def _power_rates(system):
    """(t, q, q̇) -> (power dissipated, power input) [W] of a ride system.

    Dissipated: every suspension damper and tire damping (`damper_powers`, as the run reports
    them). Input: the road, Σ F_i ∂δ_i/∂t at fixed coordinates (a road moving under the tires);
    a free X's drive, rolling resistance and drag, Q_X Ẋ; a prescribed coordinate's reaction
    (the force that keeps it at constant speed) times its speed, λ v.
    """
    full, to_full = ride_core(system), system.full_state
    constrained = system.constrained
    field = ride_field(system, full.vehicle)
    truck_free_x = isinstance(full.vehicle, AbstractTruck) and full.longitudinal_free
    suspended = isinstance(system, SuspendedSystem)
    if suspended:
        names = full.coordinate_names
        held = np.asarray([names.index(n) for n in system.suspended])

    def rates(t, q, qd):
        qf, qdf = to_full(t, q, qd)
        p_susp, p_tire = full.damper_powers(t, qf, qdf)
        compression = lambda tau: full.tire_compression(tau, to_full(tau, q, qd)[0])  # noqa: E731
        _, ddt = jax.jvp(compression, (t,), (jnp.ones_like(t),))
        force = full.tire_forces(t, qf, qdf)
        p_in = jnp.sum(force * ddt)
        if truck_free_x:
            p_in = p_in + jnp.dot(full._longitudinal_forces(qdf, force), qdf)
        if suspended:
            if constrained:  # the reaction on X is what remains after the constraint forces
                qdd, lam = field.accelerations(t, jnp.concatenate([q, qd]))
            else:
                qdd = accelerations(system, t, q, qd)
            qdd = system.full_accelerations(qdd)
            balance = mass_matrix(full, t, qf) @ qdd - generalized_force_balance(full, t, qf, qdf)
            if constrained:
                balance = balance - full.constraint_matrix(t, qf).T @ lam
            p_in = p_in + jnp.sum(balance[held] * system.velocity)
        return jnp.sum(p_susp) + jnp.sum(p_tire), p_in

    return rates


@filter_jit
def _interval_works(system, ts, xs):
    """Work dissipated and put in over each save interval [J], (n_time − 1, 2), integrated with
    the state from each saved state of the run (so the integrand's kinks, contact changes and
    road features between samples, cost steps, not accuracy)."""
    field = ride_field(system, ride_core(system).vehicle)  # constrained: by multipliers
    rates = _power_rates(system)
    n = xs.shape[1]

    def rhs(t, y):
        x = y[:n]
        return jnp.concatenate([field(t, x), jnp.stack(rates(t, x[: n // 2], x[n // 2 :]))])

    def one(t0, t1, x0):
        y1, _ = solve_end_state(rhs, t0, t1, jnp.concatenate([x0, jnp.zeros(2)]),
                                rtol=_WORK_RTOL, atol=_WORK_ATOL, max_steps=16_384, throw=True)
        return y1[n:]

    return jax.vmap(one)(ts[:-1], ts[1:], xs[:-1])


def assert_energy_balance(
    vehicle: AnyVehicle,
    road: Road,
    scenario: Scenario,
    solution: RideSolution,
    *,
    rtol: float = 1e-6,
    atol: float = 0.0,
) -> None:
    """E(t) − E(0) + W_dissipated(t) − W_input(t) ≈ 0 at every save time of one ride run.

    E = T + Π [J] (`jaxhaul.total_energy`) from the run's saved states. W_dissipated [J]: the
    suspension dampers and tire damping (the powers the run reports); W_input [J]: the road
    moving under the tires (Σ F ∂δ/∂t), a free X's drive torque, rolling resistance and drag
    (drive "torque"), and the reaction that holds a prescribed X at its speed (drive "speed":
    the work of grade and of an offset body centre of mass, `h_cg`). The powers are integrated
    over each save interval from the run's state at its start (Tsit5, rtol 1e-11), so the
    residual measures the run's own error, not a quadrature of its samples.

    **Arguments:**

    - `vehicle`, `road`, `scenario`: those of the run (any `AbstractRideVehicle`, either
      drive; other systems, as `AdaptiveCar`, raise `ValueError`: their input work is not
      formed here).
    - `solution`: one run of `simulate_ride` (not a batch), status 0.
    - `rtol` [-]: allowed |residual| over the energy scale, the largest of |E − E(0)|,
      W_dissipated and |W_input| over the run; `atol` [J] added to it. A run's residual is of
      the order of its solver tolerance times the energy scale (1e-6 covers the default
      `SolverSettings`, rtol 1e-8, with a margin).

    The message gives the time of the worst residual, the residual [J], its ratio to the energy
    scale and the allowed residual.
    """
    system = _ride_system_of(vehicle, road, scenario)
    q = np.asarray(solution.q)
    if q.ndim != 2 or q.shape[1] != len(vehicle.coordinate_names):
        raise ValueError(
            f"solution.q must be (n_time, {len(vehicle.coordinate_names)}) for coordinates "
            f"{vehicle.coordinate_names} (one run, not a batch); got shape {q.shape}"
        )
    status = int(solution.status)
    if status != 0:
        raise AssertionError(f"the run failed (status {status}: {status_reason(status)}); no "
                             f"balance")  # fmt: skip
    ts = jnp.asarray(solution.ts)
    free = np.asarray([vehicle.coordinate_names.index(n) for n in system.coordinate_names])
    q, qd = jnp.asarray(solution.q)[:, free], jnp.asarray(solution.qd)[:, free]
    energy = jax.vmap(lambda t, q_, qd_: total_energy(system, t, q_, qd_))(ts, q, qd)
    works = _interval_works(system, ts, jnp.concatenate([q, qd], axis=1))
    works = np.concatenate([np.zeros((1, 2)), np.cumsum(np.asarray(works), axis=0)])
    delta_e = np.asarray(energy - energy[0])
    w_diss, w_in = works[:, 0], works[:, 1]
    residual = delta_e + w_diss - w_in
    scale = max(np.max(np.abs(delta_e)), np.max(np.abs(w_diss)), np.max(np.abs(w_in)))
    allowed = atol + rtol * scale
    k = int(np.argmax(np.where(np.isfinite(residual), np.abs(residual), np.inf)))
    if np.abs(residual[k]) <= allowed:
        return
    ratio = abs(residual[k]) / scale if scale > 0 else math.inf
    raise AssertionError(
        f"energy balance fails at t = {_g(ts[k])} s (time index {k} of {ts.shape[0]}): residual "
        f"ΔE + W_dissipated − W_input = {_e(residual[k])} J (ΔE {_e(delta_e[k])} J, "
        f"W_dissipated {_e(w_diss[k])} J, W_input {_e(w_in[k])} J), {_e(ratio)} of the energy "
        f"scale {_e(scale)} J; allowed {_e(allowed)} J (rtol {_g(rtol)}, atol {_g(atol)} J)"
    )


# ---------------------------------------------------------------- gradients
_FD_STEPS = 6  # candidate steps eps^(1/3) max(|x_i|, 1) · 4^k, k = −1 … 4
_CBRT_EPS = float(np.finfo(float).eps) ** (1 / 3)


def _central(f, x, i, h):
    """(f(x + h e_i) − f(x − h e_i)) / 2h, h rounded to a representable step; x 0-d or 1-d."""
    plus, minus = x.ravel().copy(), x.ravel().copy()
    plus[i] += h
    minus[i] -= h
    value = lambda y: float(f(jnp.asarray(y.reshape(x.shape))))  # noqa: E731
    step = (plus[i] - minus[i]) / 2
    return (value(plus) - value(minus)) / (2 * step), step


def _fd_component(f, x, i, h):
    """(estimate, step, note) for component i: a given step, or the best of a ladder."""
    if h is not None:
        d, step = _central(f, x, i, h)
        return d, step, "central difference"
    h0 = _CBRT_EPS * max(abs(float(x.ravel()[i])), 1.0) / 4
    ladder = [_central(f, x, i, h0 * 4.0**k) for k in range(_FD_STEPS)]
    spreads = [abs(ladder[k][0] - ladder[k + 1][0]) for k in range(_FD_STEPS - 1)]
    k = int(np.argmin(spreads))
    (d, step), (d4, _) = ladder[k], ladder[k + 1]
    estimate = (16.0 * d - d4) / 15.0  # Richardson: central differences err ∝ h²
    note = f"Richardson of central differences at h and 4h, which differ by {_e(spreads[k])}"
    return estimate, step, note


def assert_grad_matches_fd(
    f: Callable,
    x: ArrayLike,
    *,
    rtol: float = 1e-6,
    atol: float = 0.0,
    h: float | None = None,
) -> None:
    """`jax.grad(f)(x)` agrees with central finite differences of f, per component of x.

    **Arguments:**

    - `f`: a scalar function of a float or of a 1-D array (jax-differentiable; it may run a
      simulation).
    - `x`: the point, a float or a 1-D array (units of f's argument).
    - `rtol` [-], `atol` [units of ∂f/∂x]: |grad − fd| ≤ atol + rtol |fd| per component.
    - `h`: the step (units of x) of one plain central difference. None (default): steps
      h0 · 4^k, k = −1 … 4, h0 = eps^(1/3) max(|x_i|, 1) (the central difference's
      truncation-rounding balance), are tried; the pair of successive estimates that agree best
      gives the Richardson estimate (16 D(h) − D(4h)) / 15. Functions with noise above rounding
      (an adaptive solve at rtol 1e-10: about 1e-10 relative) pick the larger steps by themselves.

    The message gives the component, x there, both derivatives, the step, the relative error
    and the tolerance.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim > 1:
        raise ValueError(f"x must be a float or a 1-D array; got shape {x.shape}")
    # one compiled program for the gradient (an eager grad of a function that runs a simulation
    # compiles and runs its pieces separately)
    grad = np.asarray(jit(jax.grad(f))(jnp.asarray(x)), dtype=float)
    if grad.shape != x.shape:
        raise ValueError(f"jax.grad(f) has shape {grad.shape}, x has shape {x.shape}")
    failures = []
    for i in range(x.size):
        fd, step, note = _fd_component(f, x, i, h)
        g = float(grad.ravel()[i])
        allowed = atol + rtol * abs(fd)
        if abs(g - fd) <= allowed:
            continue
        relative = abs(g - fd) / abs(fd) if fd != 0 else math.inf
        which = f"x = {_g(x)}" if x.ndim == 0 else f"component {i} (x[{i}] = {_g(x[i])})"
        failures.append(
            f"{which}: jax.grad {_g(g)}, finite difference {_g(fd)} (h = {_e(step)}, {note}), "
            f"|diff| {_e(abs(g - fd))}, relative error {_e(relative)} > rtol {_g(rtol)}"
            + (f" (atol {_g(atol)})" if atol else "")
        )
    if failures:
        raise AssertionError("gradient does not match finite differences:\n  "
                             + "\n  ".join(failures))  # fmt: skip


# ---------------------------------------------------------------- sympy reference
def _sympy_accelerations(T, V, D, q, qd, t, params):
    """A numpy function (t, q, q̇) -> (M, f) of M q̈ = f from T, V, D in plain symbols."""
    import sympy as sp

    if params:
        T, V, D = (sp.sympify(e).subs(params) for e in (T, V, D))
    L = sp.sympify(T) - sp.sympify(V)
    momenta = [sp.diff(L, v) for v in qd]
    M = sp.Matrix([[sp.diff(p, v) for v in qd] for p in momenta])
    f = []
    for i, (x, p) in enumerate(zip(q, momenta)):
        term = sp.diff(L, x) - sum(sp.diff(p, y) * v for y, v in zip(q, qd)) - sp.diff(D, qd[i])
        if t is not None:
            term -= sp.diff(p, t)
        f.append(term)
    f = sp.Matrix(f)
    time = t if t is not None else sp.Symbol("_t")
    free = (M.free_symbols | f.free_symbols) - set(q) - set(qd) - {time}
    if free:
        raise ValueError(f"symbols without a value: {sorted(map(str, free))} (give params)")
    return sp.lambdify([time, *q, *qd], [M, f], modules="numpy", cse=True)


def assert_equations_match_sympy(
    system: AbstractLagrangianSystem,
    T,
    V,
    D,
    q: Sequence,
    qd: Sequence,
    *,
    params: Mapping | None = None,
    t=None,
    n_states: int = 5,
    seed: int = 0,
    q_scale: ArrayLike | Sequence[float] = 0.1,
    qd_scale: ArrayLike | Sequence[float] = 1.0,
    t_range: tuple[float, float] = (0.0, 1.0),
    rtol: float = 1e-9,
) -> None:
    """jaxhaul's q̈ of `system` equals the Euler-Lagrange q̈ of a sympy T, V, D at random states.

    From L = T − V and the Rayleigh function D (no other generalized forces),
    M q̈ = ∂L/∂q − (∂²L/∂q̇∂q) q̇ − ∂²L/∂q̇∂t − ∂D/∂q̇ with M = ∂²T/∂q̇², solved numerically, is
    compared with `jaxhaul.accelerations(system, t, q, q̇)`.

    **Arguments:**

    - `system`: the jaxhaul system (e.g. `jh.ride_system(vehicle, road, scenario)`; bilateral
      tires for a polynomial V).
    - `T`, `V` [J], `D` [W]: sympy expressions in plain symbols `q`, `qd` (one per coordinate,
      in `system.coordinate_names` order), the time symbol `t` if they depend on time, and
      parameter symbols given values in `params` (symbol -> number).
    - `n_states`, `seed`: random states drawn uniformly, q in ±`q_scale`, q̇ in ±`qd_scale`
      (per coordinate or one value; units of q, q̇), t in `t_range` [s].
    - `rtol` [-]: |q̈_jaxhaul − q̈_sympy| ≤ rtol max |q̈_sympy| per coordinate (norm-relative:
      the equations sum terms of the size of the largest ones in a different order, so rounding
      leaves ~1e-13 of that size; a modelling error is usually above 1e-6).

    The message names the coordinate and the state (t, q, q̇) and gives both q̈.
    """
    n = system.n_dof
    if len(q) != n or len(qd) != n:
        raise ValueError(
            f"{len(q)} q and {len(qd)} qd symbols for {n} coordinates {system.coordinate_names}"
        )
    reference = _sympy_accelerations(T, V, D, list(q), list(qd), t, dict(params or {}))
    rng = np.random.default_rng(seed)
    q_scale = np.broadcast_to(np.asarray(q_scale, dtype=float), (n,))
    qd_scale = np.broadcast_to(np.asarray(qd_scale, dtype=float), (n,))
    names = system.coordinate_names
    for k in range(n_states):
        tk = rng.uniform(*t_range)
        qk, qdk = rng.uniform(-1, 1, n) * q_scale, rng.uniform(-1, 1, n) * qd_scale
        M, f = (np.asarray(a, dtype=float) for a in reference(tk, *qk, *qdk))
        expected = np.linalg.solve(M, f.ravel())
        actual = np.asarray(accelerations(system, jnp.asarray(tk), jnp.asarray(qk),
                                          jnp.asarray(qdk)))  # fmt: skip
        allowed = rtol * np.max(np.abs(expected))
        diff = np.abs(actual - expected)
        if np.all(diff <= allowed):
            continue
        i = int(np.argmax(np.where(np.isfinite(diff), diff, np.inf)))
        state = ", ".join(f"{m} = {_g(a)}" for m, a in zip(names, qk))
        rates = ", ".join(f"{m}' = {_g(a)}" for m, a in zip(names, qdk))
        raise AssertionError(
            f"q̈[{names[i]}] differs from the sympy Euler-Lagrange equations at state {k} "
            f"(t = {_g(tk)} s; {state}; {rates}): jaxhaul {_g(actual[i])}, sympy "
            f"{_g(expected[i])}, |diff| {_e(diff[i])} > rtol {_g(rtol)} * max|q̈| "
            f"{_e(np.max(np.abs(expected)))} = {_e(allowed)}"
        )


# ---------------------------------------------------------------- convergence
def assert_convergence_order(
    run: Callable[[float], Any],
    tolerances: Sequence[float],
    expected_order: float,
    *,
    slack: float = 0.25,
    reference=None,
) -> None:
    """The error of `run(tol)` falls at least as tol^(expected_order − slack).

    Errors are max |run(tol) − reference| (over the elements of an array result), the
    reference being the result at the finest tolerance (give it 10x or more below the others,
    or its own error enters the finest of them) unless `reference` is given. The observed
    order is the least-squares slope of log error against log tol; the check is
    observed ≥ expected_order − slack.

    For adaptive solvers "order" is in the tolerance, not in the step: error ∝ tol^p. With
    error-per-step control p is about 1 (tolerance proportionality; between q/(q+1) and 1 for
    a method of order q), so `expected_order=1` with a slack of ~0.25 is the usual claim.

    **Arguments:**

    - `run`: tol -> a scalar or an array (e.g. a metric of `simulate_ride` with
      `SolverSettings(rtol=tol, atol=...)`).
    - `tolerances`: at least 3 (2 with `reference`), any order (sorted here, coarse first).
    - `expected_order`, `slack` [-].

    The message lists the error at each tolerance and the orders between successive ones.
    """
    tols = sorted((float(tol) for tol in tolerances), reverse=True)
    if len(tols) < (2 if reference is not None else 3) or len(set(tols)) != len(tols):
        raise ValueError(f"need at least {2 if reference is not None else 3} distinct "
                         f"tolerances; got {tolerances}")  # fmt: skip
    results = [np.asarray(run(tol), dtype=float) for tol in tols]
    if reference is None:
        ref, tols, results = results[-1], tols[:-1], results[:-1]
        against = f"the result at the finest tolerance {_g(sorted(map(float, tolerances))[0])}"
    else:
        ref, against = np.asarray(reference, dtype=float), "the given reference"
    errors = np.array([np.max(np.abs(r - ref)) for r in results])
    orders = [math.nan] + [
        float(np.log(errors[k] / errors[k + 1]) / np.log(tols[k] / tols[k + 1]))
        if errors[k] > 0 and errors[k + 1] > 0 else math.nan
        for k in range(len(tols) - 1)
    ]  # fmt: skip
    table = "\n".join(
        f"    tol {tol:9.3e}   error {err:10.4e}" + ("" if math.isnan(p) else f"   order {p:6.3f}")
        for tol, err, p in zip(tols, errors, orders)
    )
    if not np.all(np.isfinite(errors)) or np.any(errors <= 0):
        raise AssertionError(
            f"convergence order cannot be estimated: errors against {against} must be finite "
            f"and > 0 (use coarser tolerances or a reference):\n{table}"
        )
    observed = float(np.polyfit(np.log(tols), np.log(errors), 1)[0])
    if observed >= expected_order - slack:
        return
    raise AssertionError(
        f"observed convergence order {observed:.3f} (fit of log error on log tol) < expected "
        f"{_g(expected_order)} − slack {_g(slack)} = {_g(expected_order - slack)}; errors "
        f"against {against}:\n{table}"
    )


# ---------------------------------------------------------------- batches
def _n_designs(batched):
    sizes = {np.shape(leaf)[0] if np.ndim(leaf) else None
             for leaf in jax.tree_util.tree_leaves(eqx.filter(batched, eqx.is_array))}  # fmt: skip
    if len(sizes) != 1 or None in sizes:
        raise ValueError(f"every array field of the batched vehicle needs the same leading "
                         f"design axis; got leading sizes {sorted(map(str, sizes))}")  # fmt: skip
    return sizes.pop()


def assert_batch_equals_single(
    batched_vehicle: AbstractRideVehicle,
    road: Road,
    scenario: Scenario = Scenario(),
    settings: SolverSettings = SolverSettings(),
    *,
    rtol: float = 1e-6,
    fields: Sequence[str] = BATCH_FIELDS,
) -> None:
    """`simulate_ride_batch` gives each design what `simulate_ride` gives it alone.

    To a tolerance, not bitwise: under `vmap` XLA fuses differently, rounding flips a few step
    accept/reject decisions, and the runs then agree to the solver tolerance accumulated over
    the steps (shared steps, `settings.batch_steps="shared"`, differ more: steps sized by the
    whole batch).

    **Arguments:**

    - `batched_vehicle`: designs with a leading batch axis on every array field
      (`eqx.filter_vmap` of a constructor).
    - `road`, `scenario`, `settings`: as for both calls.
    - `rtol` [-]: allowed |batch − single| over each field's max |single| for that design
      (1e-6 covers the default solver rtol 1e-8 accumulated over thousands of steps).
    - `fields`: the `RideSolution` fields compared.

    Statuses must be equal. The message names the design, the field, the coordinate and the
    time of the worst element.
    """
    n = _n_designs(batched_vehicle)
    batch = simulate_ride_batch(batched_vehicle, road, scenario, settings)
    names = {"q": batched_vehicle.coordinate_names, "qd": batched_vehicle.coordinate_names,
             "qdd": batched_vehicle.coordinate_names}  # fmt: skip
    names.update({f: batched_vehicle.tire_names for f in _TIRE_FIELDS})
    names.update({f: batched_vehicle.suspension_names
                  for f in ("suspension_compression", "suspension_power")})  # fmt: skip
    failures = []
    for i in range(n):
        design = jax.tree_util.tree_map(lambda x: x[i], batched_vehicle)
        single = simulate_ride(design, road, scenario, settings, throw=False)
        status_b, status_s = int(batch.status[i]), int(single.status)
        if status_b != status_s:
            failures.append(f"design {i}: status in the batch {status_b} "
                            f"({status_reason(status_b)}), alone {status_s} "
                            f"({status_reason(status_s)})")  # fmt: skip
            continue
        for field in fields:
            b, s = np.asarray(getattr(batch, field)[i]), np.asarray(getattr(single, field))
            scale = float(np.max(np.abs(s))) if s.size else 0.0
            tolerance = f"rtol {_g(rtol)} * max|single {field}| {_g(scale)}"
            message = _mismatch_message(field, b, s, 0.0, rtol * scale, names, single.ts,
                                        tolerance)  # fmt: skip
            if message is not None:
                message = message.replace("actual", "batch").replace("expected", "single")
                failures.append(f"design {i} of {n}: {message}")
    if failures:
        raise AssertionError("batch and single runs differ:\n  " + "\n  ".join(failures))


# ---------------------------------------------------------------- generalization bounds
def assert_bound_holds(
    bound: ArrayLike,
    values: ArrayLike,
    *,
    params=None,
    names: Sequence[str] | None = None,
    atol: float = 0.0,
    what: str = "value",
) -> None:
    """Every sampled value is at most `bound` (+ `atol`): an upper bound claimed over a
    parameter box, checked on a dense sample of it.

    **Arguments:**

    - `bound`: the claimed upper bound (scalar, or one per sample), in the values' units.
    - `values` (n_sample,): the metric at each sample; NaN counts as a violation (a failed run
      does not support the claim).
    - `params`: the samples' parameters, (n_sample, n_param) with `names`, or a mapping
      name -> (n_sample,); for the message only.
    - `atol`: allowed excess, in the values' units (e.g. the metric's numerical error).
    - `what`: the metric's name in the message.

    The message gives how many samples violate, the worst (largest excess) with its index and
    parameters, its value and the excess.
    """
    values = np.asarray(values, dtype=float)
    if values.ndim != 1:
        raise ValueError(f"values must be 1-D (n_sample,); got shape {values.shape}")
    bound = np.broadcast_to(np.asarray(bound, dtype=float), values.shape)
    columns = None
    if isinstance(params, Mapping):
        names = tuple(params)
        columns = np.stack([np.asarray(params[n], dtype=float) for n in names], axis=1)
    elif params is not None:
        columns = np.asarray(params, dtype=float).reshape(values.shape[0], -1)
        width = columns.shape[1]
        names = tuple(names) if names is not None else tuple(f"p{k}" for k in range(width))
        if len(names) != columns.shape[1]:
            raise ValueError(f"{len(names)} names for {columns.shape[1]} parameter columns")
    if columns is not None and columns.shape[0] != values.shape[0]:
        raise ValueError(f"params have {columns.shape[0]} samples, values {values.shape[0]}")
    excess = values - bound
    bad = ~(excess <= atol)
    if not bad.any():
        return
    worst = int(np.argmax(np.where(np.isnan(excess), np.inf, excess)))
    at = ""
    if columns is not None:
        at = " (" + ", ".join(f"{n} = {_g(v)}" for n, v in zip(names, columns[worst])) + ")"
    n_nan = int(np.isnan(values).sum())
    if np.isnan(excess[worst]):
        how = " (no value: a failed or undefined sample)"
    else:
        relative = abs(excess[worst] / bound[worst]) if bound[worst] != 0 else math.inf
        how = f", excess {_e(excess[worst])} ({_e(relative)} of the bound)"
    raise AssertionError(
        f"bound {what} <= {_g(bound[worst])} violated by {int(bad.sum())} of {values.size} "
        f"samples" + (f" ({n_nan} NaN)" if n_nan else "") + f"; worst: sample {worst}{at} with "
        f"{what} {_g(values[worst])}{how}" + (f"; allowed excess {_g(atol)}" if atol else "")
    )
