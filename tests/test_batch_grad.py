"""Batches equal single runs; gradients through the solver match finite differences."""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import jaxhaul as jh

from jaxhaul.testing import assert_batch_equals_single, assert_grad_matches_fd

from .helpers import finite_difference_grad

SETTINGS = jh.SolverSettings(rtol=1e-10, atol=1e-12)


def _planar_batch(factors):
    return eqx.filter_vmap(lambda f: jh.PlanarDumpTruck(c_s1=1.2e6 * f, mu_s2=1.2e5 / f))(factors)


def test_batch_equals_single_runs_and_has_batch_shapes():
    road = jh.make_road(jh.SumProfile((jh.Harmonic(0.02, 7.0), jh.CosineBump(0.2, 2.0, 15.0))))
    scenario = jh.Scenario(speed=10.0, duration=2.0, save_every=0.02)
    factors = jnp.array([0.5, 1.0, 1.7])
    batch = jh.simulate_ride_batch(_planar_batch(factors), road, scenario, SETTINGS)
    assert batch.q.shape == (3, 101, 5) and batch.tire_force.shape == (3, 101, 2)
    assert batch.status.shape == (3,) and np.all(np.asarray(batch.status) == 0)
    # vmap fuses ops differently; rounding then flips a few step accept/reject decisions
    # (1140 vs 1150 steps seen), so the two agree to the solver tolerance, not bitwise:
    # 1e-7 of each output's scale covers rtol 1e-10 accumulated over ~1000 steps.
    assert_batch_equals_single(_planar_batch(factors), road, scenario, SETTINGS, rtol=1e-7)


def test_failed_design_is_flagged_and_does_not_disturb_the_others():
    road = jh.make_road(jh.CosineBump(0.05, 1.0, 3.0))
    scenario = jh.Scenario(speed=10.0, duration=1.0, save_every=0.01)
    good = dataclasses.replace(jh.SolverSettings(), max_steps=2000)
    cars = eqx.filter_vmap(lambda k: jh.QuarterCar(k_t=k))(jnp.array([2e5, 2e11, 3e5]))
    batch = jh.simulate_ride_batch(cars, road, scenario, good)  # 2e11 N/m: too stiff for 2000 steps
    assert [int(s) for s in batch.status] == [0, 1, 0]
    assert "max steps" in jh.status_reason(int(batch.status[1]))
    alone = jh.simulate_ride_batch(
        jax.tree_util.tree_map(lambda x: x[jnp.array([0, 2])], cars), road, scenario, good
    )
    np.testing.assert_array_equal(np.asarray(batch.q)[[0, 2]], np.asarray(alone.q))


def _rms_body_acc(c_s, contact="unilateral", bump=0.02):
    car = jh.QuarterCar(c_s=c_s, tire_contact=contact)
    road = jh.make_road(jh.CosineBump(bump, 1.0, 2.0))
    scenario = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)
    solution = jh.simulate_ride(car, road, scenario, SETTINGS)
    return jnp.sqrt(jnp.mean(solution.qdd[:, 0] ** 2))


def test_gradient_through_simulation_matches_central_differences():
    # a 2 cm bump: the tire stays in contact, so the metric is smooth in c_s
    # 1e-4: central-difference truncation (h²) and solver noise (1e-10 / h) are both below it
    assert_grad_matches_fd(_rms_body_acc, 1500.0, rtol=1e-4, h=1.0)


def test_gradient_with_respect_to_the_whole_vehicle():
    road = jh.make_road(jh.Harmonic(0.02, 5.0))
    scenario = jh.Scenario(speed=10.0, duration=1.0, save_every=0.01)

    def loss(truck):
        solution = jh.simulate_ride(truck, road, scenario, SETTINGS)
        return jnp.mean(solution.tire_force[:, 0] ** 2) * 1e-10

    truck = jh.PlanarDumpTruck(tire_contact="bilateral")
    grads = eqx.filter_jit(eqx.filter_grad(loss))(truck)
    assert isinstance(grads, jh.PlanarDumpTruck)
    h = 1e-4 * float(truck.c_w1)
    fd = finite_difference_grad(
        lambda c: float(loss(dataclasses.replace(truck, c_w1=c))), float(truck.c_w1), h
    )
    np.testing.assert_allclose(grads.c_w1, fd, rtol=1e-4)


def test_gradient_is_finite_and_correct_across_lift_off():
    value = _rms_body_acc(1500.0, bump=0.12)
    force = jh.simulate_ride(
        jh.QuarterCar(), jh.make_road(jh.CosineBump(0.12, 1.0, 2.0)),
        jh.Scenario(speed=10.0, duration=1.5, save_every=0.005), SETTINGS,
    ).tire_force  # fmt: skip
    assert float(force.min()) == 0.0  # the wheel really leaves the road
    grad = jax.jit(jax.grad(lambda c: _rms_body_acc(c, bump=0.12)))(1500.0)
    assert np.isfinite(grad) and np.isfinite(value)
    fd = finite_difference_grad(lambda c: float(_rms_body_acc(c, bump=0.12)), 1500.0, 1.0)
    # 1e-3: the contact kink makes the metric only piecewise smooth in c_s; FD straddles it
    np.testing.assert_allclose(grad, fd, rtol=1e-3)


def test_non_positive_mass_in_a_batch_is_flagged_not_raised():
    road = jh.make_road(jh.CosineBump(0.05, 1.0, 3.0))
    scenario = jh.Scenario(speed=10.0, duration=0.5, save_every=0.01)
    cars = eqx.filter_vmap(lambda m: jh.QuarterCar(m_u=m))(jnp.array([40.0, -5.0]))
    batch = jh.simulate_ride_batch(cars, road, scenario)
    assert int(batch.status[0]) == 0 and int(batch.status[1]) == 22
    assert "not positive definite" in jh.status_reason(22)
