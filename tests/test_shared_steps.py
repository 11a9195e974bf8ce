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

from .helpers import ALL_VEHICLES, finite_difference_grad, global_error_bound
from .helpers_constrained import integrated_state_size, output_gaps, state_gap

EPS = float(np.finfo(float).eps)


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
    steps = int(reference.stats["num_steps"])
    assert int(fused.stats["num_steps"]) == steps
    assert int(fused.stats["num_rejected_steps"]) == int(reference.stats["num_rejected_steps"])
    # the same arithmetic in another order: rounding only. Each step's update y + h Σ b_i k_i
    # over the 7 stages rounds differently by at most (7 + 1) eps |y|, and the damped
    # oscillator carries earlier differences forward without growth: N (7 + 1) eps max|y|
    allowed = (steps + int(reference.stats["num_rejected_steps"])) * 8 * EPS
    np.testing.assert_allclose(fused.ys, reference.ys, rtol=0,
                               atol=allowed * float(np.max(np.abs(reference.ys))))  # fmt: skip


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
    x0s = jnp.stack([jnp.ones(4), jnp.zeros(4)], axis=1)
    settings = jh.SolverSettings(rtol=1e-8, atol=1e-10, max_steps=100_000)
    exact = jnp.cos(omegas[:, None] * ts[None, :])
    # Global error of each oscillator against cos(w t): every design's RMS scaled error is at
    # most 1 per step, so its local errors are at most sqrt(2) (rtol + atol) in x (|x| <= 1) and
    # sqrt(2) (rtol w + atol) in v (|v| <= w). The undamped oscillator keeps the energy norm
    # sqrt(w² δx² + δv²) of an error: the N local errors add, and the position error is that
    # norm over w.
    w = np.asarray(omegas)
    local_x = global_error_bound(1, 2, settings, 1.0)
    local_v = global_error_bound(1, 2, settings, w)
    for poison in (False, True):  # design 1 turns NaN after 0.5 s
        traj = _integrate_oscillators(jnp.asarray(poison), ts, x0s, settings)
        assert traj.result == dfx.RESULTS.successful
        assert traj.q.shape == (4, 41, 1)
        keep = np.array([0, 2, 3] if poison else [0, 1, 2, 3])
        allowed = int(traj.num_steps) * np.hypot(local_x, local_v / w)[keep, None]
        error = np.abs(np.asarray(traj.q[keep, :, 0]) - np.asarray(exact[keep]))
        assert np.all(error <= allowed), (error.max(axis=1), allowed[:, 0])
        if poison:
            assert not np.all(np.isfinite(traj.q[1]))


class _Oscillators(eqx.Module):
    """x'' = −w² x per design; design 1 turns NaN after 0.5 s when `poison` (an array, so
    both variants share one compiled solve)."""

    omegas: jax.Array
    poison: jax.Array

    def __call__(self, t, xs):
        acc = -(self.omegas**2) * xs[:, 0]
        acc = acc.at[1].set(jnp.where(self.poison & (t > 0.5), jnp.nan, acc[1]))
        return jnp.stack([xs[:, 1], acc], axis=1)


@eqx.filter_jit
def _integrate_oscillators(poison, ts, x0s, settings):
    return integrate_shared(_Oscillators(jnp.array([1.0, 3.0, 10.0, 30.0]), poison), ts, x0s,
                            settings)  # fmt: skip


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
        frozen, direct, terms = _force_balances(system, jnp.asarray(t), q, qd)
        # the same forces from the same road heights: rounding only. Each generalized force
        # sums at most n_terms contributions (gravity, suspensions, tires) of at most `terms`
        # each, so two orders of summation differ by at most n_terms eps terms per addition
        n_terms = system.n_dof + 2 * len(vehicle.tire_names)
        allowed = n_terms**2 * EPS * np.asarray(terms)
        assert np.all(np.abs(np.asarray(frozen) - np.asarray(direct)) <= allowed)


@eqx.filter_jit
def _force_balances(system, t, q, qd):
    """f with the road input frozen at t, f itself, and the size of the terms f sums:
    |f(t, 0, 0)| (gravity and the road under the tires) + |∂f/∂q| |q| + |∂f/∂q̇| |q̇|."""
    frozen = on_road_input(system, road_input_at(system, t))
    f = lambda x, v: generalized_force_balance(system, t, x, v)  # noqa: E731
    f_q, f_qd = jax.jacfwd(f, argnums=(0, 1))(q, qd)
    terms = jnp.abs(f(jnp.zeros_like(q), jnp.zeros_like(qd))) + jnp.abs(f_q) @ jnp.abs(q)
    terms = terms + jnp.abs(f_qd) @ jnp.abs(qd)
    return generalized_force_balance(frozen, t, q, qd), f(q, qd), terms


def test_free_travel_has_no_road_input():
    truck = jh.PlanarDumpTruck()
    system = jh.ride_system(truck, jh.make_road(jh.FlatProfile()), jh.Scenario(drive="torque"))
    assert road_input_at(system, 0.0) is None
    assert on_road_input(system, None) is system


def _designs(Vehicle):
    base = Vehicle()
    names = {"QuarterCar": ("k_s", "c_s"), "PlanarDumpTruck": ("c_s1", "mu_s2"),
             "SpatialDumpTruck": ("c_s1", "mu_s2")}[Vehicle.__name__]  # fmt: skip
    factors = np.linspace(0.6, 1.6, 3)
    rows = jnp.asarray([[float(getattr(base, n)) * f for n in names] for f in factors])
    return base, names, rows


@pytest.mark.parametrize("Vehicle", [jh.QuarterCar, jh.PlanarDumpTruck,
                                     pytest.param(jh.SpatialDumpTruck, marks=pytest.mark.slow)])
def test_shared_steps_agree_with_independent_runs(Vehicle):
    # (the spatial truck's shared batch is slow to compile; its road input under shared steps,
    # the one part of the path the planar truck does not take, is checked fast by
    # test_road_under_prescribed_travel_replaced_by_its_input_gives_the_same_equations)
    base, names, rows = _designs(Vehicle)
    road = jh.make_road(jh.SumProfile((jh.Harmonic(0.01, 4.0), jh.CosineBump(0.08, 1.0, 5.0))),
                        track="right")  # fmt: skip
    scenario = jh.Scenario(speed=8.0, duration=2.0, save_every=0.01)
    settings = jh.SolverSettings(rtol=1e-10, atol=1e-12)

    def make(row):
        return dataclasses.replace(base, **{n: row[i] for i, n in enumerate(names)})

    shared = eqx.filter_jit(simulate_ride_shared)(make, rows, road, scenario, settings)
    n_designs = rows.shape[0]
    assert shared.q.shape[0] == n_designs and shared.status.shape == (n_designs,)
    n_state, free = integrated_state_size(base, road, scenario)
    for i in range(n_designs):
        single = jh.simulate_ride(make(rows[i]), road, scenario, settings)
        assert int(shared.status[i]) == int(single.status) == 0
        # two solutions at rtol 1e-10 with different steps: each within its global error bound
        # (helpers_constrained: N steps x sqrt(n) (rtol |x| + atol) per state component), the
        # outputs within those bounds times their Lipschitz constants
        design = jax.tree_util.tree_map(lambda x: x[i], shared)
        dq, dqd = state_gap([design, single], settings, free, n_state)
        allowed = output_gaps(make(rows[i]), road, scenario, single, dq, dqd) | {"q": dq, "qd": dqd}
        for name in ("q", "qd", "qdd", "tire_force", "suspension_power"):
            a, b = np.asarray(getattr(design, name)), np.asarray(getattr(single, name))
            diff = np.max(np.abs(a - b), axis=0)
            assert np.all(diff <= allowed[name]), (name, diff, allowed[name])


def test_simulate_ride_batch_with_shared_steps_flags_a_too_stiff_design():
    road = jh.make_road(jh.CosineBump(0.05, 1.0, 3.0))
    scenario = jh.Scenario(speed=10.0, duration=1.0, save_every=0.01)
    settings = jh.SolverSettings(max_steps=2000, batch_steps="shared")
    cars = eqx.filter_vmap(lambda k: jh.QuarterCar(k_t=k))(jnp.array([2e5, 2e11, 3e5]))
    batch = jh.simulate_ride_batch(cars, road, scenario, settings)
    # shared steps: the stiff design exhausts the steps of the whole batch, and says so
    assert [int(s) for s in batch.status] == [1, 1, 1]
    # without it (the same batch size: the same compiled program) every design succeeds
    ok = eqx.filter_vmap(lambda k: jh.QuarterCar(k_t=k))(jnp.array([2e5, 2.5e5, 3e5]))
    assert [int(s) for s in jh.simulate_ride_batch(ok, road, scenario, settings).status] == [0] * 3


def test_gradient_through_shared_steps_matches_central_differences():
    road = jh.make_road(jh.CosineBump(0.02, 1.0, 2.0))
    scenario = jh.Scenario(speed=10.0, duration=1.0, save_every=0.01)
    settings = jh.SolverSettings(rtol=1e-10, atol=1e-12)
    base = jh.QuarterCar()

    def run(scale):
        rows = jnp.stack([1500.0 * scale, 1800.0 * scale])[:, None]
        sol = simulate_ride_shared(lambda r: dataclasses.replace(base, c_s=r[0]), rows, road,
                                   scenario, settings)  # fmt: skip
        return jnp.sum(jnp.sqrt(jnp.mean(sol.qdd[:, :, 0] ** 2, axis=1))), sol.num_steps[0]

    run = jax.jit(jax.value_and_grad(run, has_aux=True))  # one program, the differences' too
    (value, steps), grad = run(1.0)
    value, steps, grad = float(value), int(steps), float(grad)
    h = 1e-3
    fd, fd_2h = (finite_difference_grad(lambda s: float(run(s)[0][0]), 1.0, k * h) for k in (1, 2))
    # central differences: truncation h² f'''/6, and 4x that at 2h, so (fd(2h) − fd(h)) / 3
    # estimates it; noise: each value carries the solver's error, which the steps make jump
    # with the parameter by up to its bound N sqrt(n) rtol |f| (n = 4 states per design),
    # so 2 of them over 2h
    truncation = abs(fd_2h - fd) / 3
    noise = global_error_bound(steps, 4, settings, abs(value)) / h
    assert abs(grad - fd) <= truncation + noise, (grad, fd, truncation, noise)
