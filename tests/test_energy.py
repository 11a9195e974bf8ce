"""Energy conservation and energy balance (T + Π, dissipated power, work by road and drive)."""

import dataclasses

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh

from .helpers import ALL_VEHICLES, flat_road, undamped

TIGHT = jh.SolverSettings(rtol=1e-12, atol=1e-14, method="dopri8")


def _perturbed_start(system):
    q_eq = jh.static_equilibrium(system).q
    kick = 0.01 * jnp.cos(jnp.arange(system.n_dof) + 1.0)  # every coordinate displaced
    return jnp.concatenate([q_eq + kick, 0.1 * kick[::-1]])


@pytest.mark.parametrize("cls", ALL_VEHICLES)
def test_undamped_free_vibration_conserves_energy(cls):
    vehicle = undamped(cls(tire_contact="bilateral"))
    system = jh.ride_system(vehicle, flat_road(), jh.Scenario(speed=10.0))
    ts = jnp.linspace(0.0, 10.0, 1001)
    traj = jh.integrate(system, ts, _perturbed_start(system), TIGHT)
    energy = jax.vmap(lambda t, q, qd: jh.total_energy(system, t, q, qd))(ts, traj.q, traj.qd)
    oscillating = jax.vmap(lambda q: system.potential_energy(0.0, q))(traj.q)
    scale = float(np.ptp(np.asarray(oscillating)))  # energy that moves between T and Π
    drift = float(jnp.max(jnp.abs(energy - energy[0]))) / scale
    assert drift < 1e-8, drift


def _balance(system, powers, x0, ts):
    """Integrate x with the cumulative dissipated and input work as two extra states."""
    field = jh.normal_form(system)
    n = x0.shape[0]

    def rhs(t, y, args):
        x = y[:n]
        p_diss, p_in = powers(t, x)
        return jnp.concatenate([field(t, x), jnp.stack([p_diss, p_in])])

    y0 = jnp.concatenate([x0, jnp.zeros(2)])
    sol = dfx.diffeqsolve(
        dfx.ODETerm(rhs), dfx.Tsit5(), ts[0], ts[-1], None, y0, saveat=dfx.SaveAt(ts=ts),
        stepsize_controller=dfx.PIDController(rtol=1e-10, atol=1e-12, dtmax=1e-3),
        max_steps=100_000,
    )  # fmt: skip
    x, w_diss, w_in = sol.ys[:, :n], sol.ys[:, n], sol.ys[:, n + 1]
    d = n // 2
    energy = jax.vmap(lambda t, x: jh.total_energy(system, t, x[:d], x[d:]))(ts, x)
    return energy - energy[0], w_diss, w_in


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
    dE, w_diss, w_in = _balance(system, _ride_powers(system, full, to_full), x0, ts)
    scale = float(jnp.max(jnp.abs(w_in)))
    assert scale > 10.0  # the road does real work
    # 1e-7 of the work scale: three integrals at solver tolerance 1e-10 across contact kinks
    np.testing.assert_allclose(dE + w_diss, w_in, rtol=0, atol=1e-7 * scale)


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
    dE, w_diss, w_in = _balance(system, powers, x0, ts)
    scale = float(jnp.max(jnp.abs(dE)))
    assert scale > 1e4
    np.testing.assert_allclose(dE + w_diss, w_in, rtol=0, atol=1e-7 * scale)
