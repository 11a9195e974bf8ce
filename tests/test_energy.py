"""Energy conservation and energy balance (T + Π, dissipated power, work by road and drive)."""

import dataclasses
from typing import NamedTuple

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh

from .helpers import ALL_VEHICLES, flat_road, undamped
from .helpers_solver_bounds import EPS, global_error

TIGHT = jh.SolverSettings(rtol=1e-12, atol=1e-14, method="dopri8")
BALANCE_RTOL, BALANCE_ATOL = 1e-10, 1e-12


def _perturbed_start(system):
    q_eq = jh.static_equilibrium(system).q
    kick = 0.01 * jnp.cos(jnp.arange(system.n_dof) + 1.0)  # every coordinate displaced
    return jnp.concatenate([q_eq + kick, 0.1 * kick[::-1]])


@eqx.filter_jit
def _energy_along(system, ts, xs):
    """E = T + Π along (ts, xs), |∂E/∂x| at each sample and Π (one compiled program, not
    op-by-op dispatch of the vmapped energy)."""
    d = xs.shape[1] // 2
    energy = lambda t, x: jh.total_energy(system, t, x[:d], x[d:])
    e, de = jax.vmap(jax.value_and_grad(energy, argnums=1))(ts, xs)
    potential = jax.vmap(lambda t, x: system.potential_energy(t, x[:d]))(ts, xs)
    return e, jnp.abs(de), potential


def _energy_error(xs, grad_e, error):
    """Bound on the error of E(t) - E(0) (E(0) at the exact start): the state error `error`
    (per component) through |∂E/∂x|, plus float64 rounding of E: each of its terms is rounded to
    eps of itself, and Σ_i |x_i ∂E/∂x_i| bounds the sum of their sizes for E built of products
    of the coordinates (2 x its quadratic terms), a sum of at most 4 m terms over m components."""
    grad_max = np.max(np.asarray(grad_e), axis=0)
    x_max = np.max(np.abs(np.asarray(xs)), axis=0)
    rounding = 4 * xs.shape[1] * EPS * float(np.sum(grad_max * x_max))
    return float(np.sum(grad_max * error)) + rounding


@pytest.mark.parametrize("cls", ALL_VEHICLES)
def test_undamped_free_vibration_conserves_energy(cls):
    vehicle = undamped(cls(tire_contact="bilateral"))
    system = jh.ride_system(vehicle, flat_road(), jh.Scenario(speed=10.0))
    ts = jnp.linspace(0.0, 10.0, 1001)
    traj = jh.integrate(system, ts, _perturbed_start(system), TIGHT)
    xs = jnp.concatenate([traj.q, traj.qd], axis=1)
    energy, grad_e, oscillating = _energy_along(system, ts, xs)
    scale = float(np.ptp(np.asarray(oscillating)))  # energy that moves between T and Π
    drift = float(jnp.max(jnp.abs(energy - energy[0]))) / scale
    # undamped, so errors are not amplified: global state error <= accepted steps x one step's
    # local error (rtol 1e-12, atol 1e-14), through |∂E/∂x| into E. The bound is a real one:
    # below 1e-6 of the oscillating energy, so a non-conservative term doing 1e-6 of it over
    # the 10 s shows
    bound = _energy_error(xs, grad_e, global_error(traj.num_steps, TIGHT.rtol, TIGHT.atol, xs))
    assert bound / scale < 1e-6, bound / scale
    assert drift <= bound / scale, (drift, bound / scale)


class Balance(NamedTuple):
    dE: np.ndarray  # E(t) - E(0) [J]
    w_diss: np.ndarray  # work dissipated [J]
    w_in: np.ndarray  # work put in [J]
    error: float  # bound on |ΔE + W_diss - W_in| from the solver's tolerance [J]
    w_diss_error: float  # the part of it in W_diss [J]
    x: np.ndarray  # the states (q, qd) at the save times


@eqx.filter_jit
def _balance_solve(system, powers, x0, ts):
    field = jh.normal_form(system)
    n = x0.shape[0]

    def rhs(t, y, args):
        x = y[:n]
        p_diss, p_in = powers(t, x)
        return jnp.concatenate([field(t, x), jnp.stack([p_diss, p_in])])

    y0 = jnp.concatenate([x0, jnp.zeros(2)])
    sol = dfx.diffeqsolve(
        dfx.ODETerm(rhs), dfx.Tsit5(), ts[0], ts[-1], None, y0, saveat=dfx.SaveAt(ts=ts),
        stepsize_controller=dfx.PIDController(rtol=BALANCE_RTOL, atol=BALANCE_ATOL, dtmax=1e-3),
        max_steps=100_000,
    )  # fmt: skip
    energy, grad_e, _ = _energy_along(system, ts, sol.ys[:, :n])
    return sol.ys, energy, grad_e, sol.stats["num_accepted_steps"]


def _balance(system, powers, x0, ts) -> Balance:
    """Integrate x with the cumulative dissipated and input work as two extra states, and bound
    the balance's error: the solve is damped (dampers, tire damping), so its global error is at
    most accepted steps x one step's local error per component (rtol 1e-10, atol 1e-12 over
    the m = n + 2 states); W_diss and W_in carry theirs directly, ΔE through |∂E/∂x|."""
    ys, energy, grad_e, steps = _balance_solve(system, powers, x0, ts)
    n = x0.shape[0]
    ys = np.asarray(ys)
    error = global_error(steps, BALANCE_RTOL, BALANCE_ATOL, ys)
    bound = _energy_error(ys[:, :n], grad_e, error[:n]) + float(error[n] + error[n + 1])
    energy = np.asarray(energy)
    return Balance(energy - energy[0], ys[:, n], ys[:, n + 1], bound, float(error[n]), ys[:, :n])


def _ride_powers(system, full, to_full):
    """Dissipated power (dampers, tire damping) and input power of the moving road."""

    def powers(t, x):
        d = x.shape[0] // 2
        q, qd = to_full(t, x[:d], x[d:])
        p_s, p_t = full.damper_powers(t, q, qd)
        # road input: Σ F_i ∂δ_i/∂t at fixed (reduced) coordinates
        compression = lambda tau: full.tire_compression(tau, to_full(tau, x[:d], x[d:])[0])
        ddt = jax.jvp(compression, (t,), (jnp.ones_like(t),))[1]
        p_road = jnp.sum(full.tire_forces(t, q, qd) * ddt)
        return jnp.sum(p_s) + jnp.sum(p_t), p_road

    return powers


def _check_balance(balance: Balance, scale: float):
    # the allowance is the solver's bound (see _balance), and a real one: below 1e-5 of the work
    # scale, where a missing or wrong power term is of order one
    assert balance.error < 1e-5 * scale, (balance.error, scale)
    np.testing.assert_allclose(balance.dE + balance.w_diss, balance.w_in, rtol=0,
                               atol=balance.error)  # fmt: skip


@pytest.mark.parametrize("cls", ALL_VEHICLES)
@pytest.mark.parametrize("contact", ["unilateral", "bilateral"])
def test_energy_balance_with_road_input(cls, contact):
    """ΔE + W_dissipated = W_road, driven over a bump that lifts the wheels off."""
    vehicle = cls(tire_contact=contact)
    if cls is jh.QuarterCar:
        vehicle = dataclasses.replace(vehicle, c_t=80.0)
        road, speed = jh.make_road(jh.CosineBump(0.1, 0.6, 1.0)), 12.0
    else:
        road, speed = jh.make_road(jh.CosineBump(0.25, 1.0, 6.0), track="left"), 10.0
    scenario = jh.Scenario(speed=speed, duration=1.5)
    system = jh.ride_system(vehicle, road, scenario)
    x0, ok = jh.initial_state(vehicle, road, scenario)
    if isinstance(system, jh.SuspendedSystem):
        full = system.system
        to_full = lambda t, q, qd: (system.full_coordinates(t, q), system.full_velocities(qd))
    else:
        full, to_full = system, lambda t, q, qd: (q, qd)
    ts = jnp.linspace(0.0, 1.5, 301)
    balance = _balance(system, _ride_powers(system, full, to_full), x0, ts)
    scale = float(np.max(np.abs(balance.w_in)))
    assert scale > 10.0  # the road does real work
    _check_balance(balance, scale)


def test_energy_balance_free_x_with_drive_rolling_resistance_and_grade():
    """ΔE (with gravity on the grade) + W_dissipated = W_drive + W_rolling + W_drag."""
    truck = jh.PlanarDumpTruck(drag_area=8.0)
    road = jh.make_road(jh.Harmonic(0.03, 4.0), grade=0.07)
    scenario = jh.Scenario(speed=6.0, duration=2.0, drive="torque", drive_torque=2.0e5)
    system = jh.ride_system(truck, road, scenario)
    x0, ok = jh.initial_state(truck, road, scenario)
    assert bool(ok)

    def powers(t, x):
        q, qd = x[:5], x[5:]
        p_s, p_t = system.damper_powers(t, q, qd)
        Xd = qd[0]
        rolling = 0.02 * jnp.sum(system.tire_forces(t, q, qd)) * Xd / jnp.sqrt(Xd**2 + 1e-4)
        drag = 0.5 * 1.2 * 8.0 * Xd * jnp.abs(Xd)
        return jnp.sum(p_s) + jnp.sum(p_t), (2.0e5 / 1.35 - rolling - drag) * Xd

    ts = jnp.linspace(0.0, 2.0, 201)
    balance = _balance(system, powers, x0, ts)
    scale = float(np.max(np.abs(balance.dE)))
    assert scale > 1e4
    _check_balance(balance, scale)
