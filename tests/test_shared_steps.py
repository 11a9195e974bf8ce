"""Batches integrated as one system (shared steps) and the fused Runge-Kutta step they use."""

import dataclasses

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._mechanics.euler_lagrange import generalized_force_balance
from jaxhaul._simulate.fused_rk import FusedERK
from jaxhaul._simulate.integrate import integrate_shared, worst_design_rms
from jaxhaul._simulate.ride import simulate_ride_shared
from jaxhaul._vehicle.ride_system import on_road_input, road_input_at

from .helpers import ALL_VEHICLES, finite_difference_grad


def _forced_oscillator(t, y, args):
    return jnp.stack([y[1], -4.0 * y[0] - 0.1 * y[1] + jnp.sin(3.0 * t)])


@pytest.mark.parametrize("method, generic", [("tsit5", dfx.Tsit5()), ("dopri5", dfx.Dopri5())])
def test_fused_step_takes_the_steps_of_the_diffrax_method_it_mirrors(method, generic):
    ts = jnp.linspace(0.0, 10.0, 101)

    def solve(solver):
        return dfx.diffeqsolve(
            dfx.ODETerm(_forced_oscillator), solver, 0.0, 10.0, None, jnp.array([1.0, 0.0]),
            saveat=dfx.SaveAt(ts=ts), stepsize_controller=dfx.PIDController(rtol=1e-8, atol=1e-10),
        )  # fmt: skip

    fused, reference = solve(FusedERK(method)), solve(generic)
    assert int(fused.stats["num_steps"]) == int(reference.stats["num_steps"])
    assert int(fused.stats["num_rejected_steps"]) == int(reference.stats["num_rejected_steps"])
    # the same arithmetic in another order: rounding only (1e-12 of values of order 1)
    np.testing.assert_allclose(fused.ys, reference.ys, rtol=0, atol=1e-12)


def test_fused_step_rejects_an_unknown_method():
    with pytest.raises(ValueError, match="tsit5"):
        FusedERK("euler")


def test_worst_design_norm_takes_the_worst_finite_design():
    errors = jnp.array([[3.0, 4.0], [0.0, 1.0], [jnp.nan, 1.0]])
    assert float(worst_design_rms(errors)) == pytest.approx(np.sqrt(12.5))


def test_shared_steps_meet_every_designs_tolerance_and_survive_a_nan_design():
    # undamped oscillators x'' = -w² x from x = 1: exact solution cos(w t)
    omegas = jnp.array([1.0, 3.0, 10.0, 30.0])
    ts = jnp.linspace(0.0, 2.0, 41)

    def field(poison):
        def batch_field(t, xs):
            acc = -(omegas**2) * xs[:, 0]
            if poison:  # design 1 turns NaN after 0.5 s
                acc = acc.at[1].set(jnp.where(t > 0.5, jnp.nan, acc[1]))
            return jnp.stack([xs[:, 1], acc], axis=1)

        return batch_field

    x0s = jnp.stack([jnp.ones(4), jnp.zeros(4)], axis=1)
    settings = jh.SolverSettings(rtol=1e-8, atol=1e-10, max_steps=100_000)
    exact = jnp.cos(omegas[:, None] * ts[None, :])
    for poison in (False, True):
        traj = integrate_shared(field(poison), ts, x0s, settings)
        assert traj.result == dfx.RESULTS.successful
        assert traj.q.shape == (4, 41, 1)
        keep = np.array([0, 2, 3] if poison else [0, 1, 2, 3])
        # global error of a 5th-order method at rtol 1e-8 over up to 10 periods: below 1e-6
        np.testing.assert_allclose(traj.q[keep, :, 0], exact[keep], rtol=0, atol=1e-6)
        if poison:
            assert not np.all(np.isfinite(traj.q[1]))


def _random_state(key, n):
    k1, k2 = jax.random.split(key)
    return 0.02 * jax.random.normal(k1, (n,)), 0.3 * jax.random.normal(k2, (n,))


@pytest.mark.parametrize("Vehicle", ALL_VEHICLES)
def test_road_under_prescribed_travel_replaced_by_its_input_gives_the_same_equations(Vehicle):
    profile = jh.SumProfile((jh.Harmonic(0.02, 3.7), jh.CosineBump(0.05, 1.0, 4.0)))
    road = jh.make_road(profile, grade=0.05, track="left")
    vehicle = Vehicle(tire_contact="unilateral")
    system = jh.ride_system(vehicle, road, jh.Scenario(speed=7.0, x0=1.5))
    for i, t in enumerate((0.0, 0.37, 0.61)):  # 0.61 s: the bump is under a tire
        q, qd = _random_state(jax.random.PRNGKey(i), system.n_dof)
        frozen = on_road_input(system, road_input_at(system, t))
        np.testing.assert_allclose(
            generalized_force_balance(frozen, t, q, qd),
            generalized_force_balance(system, t, q, qd),
            rtol=1e-12, atol=1e-9,  # N: rounding of forces up to 1e6 N
        )


def test_free_travel_has_no_road_input():
    truck = jh.PlanarDumpTruck()
    system = jh.ride_system(truck, jh.make_road(jh.FlatProfile()), jh.Scenario(drive="torque"))
    assert road_input_at(system, 0.0) is None
    assert on_road_input(system, None) is system


def _designs(Vehicle):
    base = Vehicle()
    names = {"QuarterCar": ("k_s", "c_s"), "PlanarDumpTruck": ("c_s1", "mu_s2"),
             "SpatialDumpTruck": ("c_s1", "mu_s2")}[Vehicle.__name__]  # fmt: skip
    factors = np.linspace(0.6, 1.6, 5)
    rows = jnp.asarray([[float(getattr(base, n)) * f for n in names] for f in factors])
    return base, names, rows


@pytest.mark.parametrize("Vehicle", ALL_VEHICLES)
def test_shared_steps_agree_with_independent_runs(Vehicle):
    base, names, rows = _designs(Vehicle)
    road = jh.make_road(jh.SumProfile((jh.Harmonic(0.01, 4.0), jh.CosineBump(0.08, 1.0, 5.0))),
                        track="right")  # fmt: skip
    scenario = jh.Scenario(speed=8.0, duration=2.0, save_every=0.01)
    settings = jh.SolverSettings(rtol=1e-10, atol=1e-12)

    def make(row):
        return dataclasses.replace(base, **{n: row[i] for i, n in enumerate(names)})

    shared = eqx.filter_jit(simulate_ride_shared)(make, rows, road, scenario, settings)
    assert shared.q.shape[0] == 5 and shared.status.shape == (5,)
    for i in range(5):
        single = jh.simulate_ride(make(rows[i]), road, scenario, settings)
        assert int(shared.status[i]) == int(single.status) == 0
        # two solutions at rtol 1e-10 with different steps: 1e-7 of each output's scale
        for name in ("q", "qd", "tire_force", "suspension_power"):
            a, b = np.asarray(getattr(shared, name)[i]), np.asarray(getattr(single, name))
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-7 * np.abs(b).max(), err_msg=name)


def test_simulate_ride_batch_with_shared_steps_flags_a_too_stiff_design():
    road = jh.make_road(jh.CosineBump(0.05, 1.0, 3.0))
    scenario = jh.Scenario(speed=10.0, duration=1.0, save_every=0.01)
    settings = jh.SolverSettings(max_steps=2000, batch_steps="shared")
    cars = eqx.filter_vmap(lambda k: jh.QuarterCar(k_t=k))(jnp.array([2e5, 2e11, 3e5]))
    batch = jh.simulate_ride_batch(cars, road, scenario, settings)
    # shared steps: the stiff design exhausts the steps of the whole batch, and says so
    assert [int(s) for s in batch.status] == [1, 1, 1]
    ok = jh.simulate_ride_batch(
        jax.tree_util.tree_map(lambda x: x[jnp.array([0, 2])], cars), road, scenario, settings
    )
    assert [int(s) for s in ok.status] == [0, 0]


def test_gradient_through_shared_steps_matches_central_differences():
    road = jh.make_road(jh.CosineBump(0.02, 1.0, 2.0))
    scenario = jh.Scenario(speed=10.0, duration=1.0, save_every=0.01)
    settings = jh.SolverSettings(rtol=1e-10, atol=1e-12)
    base = jh.QuarterCar()

    def objective(scale):
        rows = jnp.stack([1500.0 * scale, 1800.0 * scale])[:, None]
        sol = simulate_ride_shared(lambda r: dataclasses.replace(base, c_s=r[0]), rows, road,
                                   scenario, settings)  # fmt: skip
        return jnp.sum(jnp.sqrt(jnp.mean(sol.qdd[:, :, 0] ** 2, axis=1)))

    objective = jax.jit(objective)  # one forward program for both differences
    grad = jax.jit(jax.grad(objective))(1.0)
    fd = finite_difference_grad(lambda s: float(objective(s)), 1.0, 1e-3)
    # 1e-4: central-difference truncation (h² ~ 1e-6) and solver noise (1e-10 / h) are below it
    np.testing.assert_allclose(grad, fd, rtol=1e-4)
