"""Contact changes as events (`SolverSettings.contact_events`): the same values as stepping over
them, steps that end at the switches, gradients through lift-off right to the solver tolerance."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._force.tire import contact_guard, tire_damper_force, tire_elastic_energy, tire_force
from jaxhaul._simulate.contact_events import contact_modes
from jaxhaul._mechanics.euler_lagrange import normal_form

from .helpers import finite_difference_grad

SETTINGS = jh.SolverSettings(rtol=1e-10, atol=1e-12)
EVENTS = dataclasses.replace(SETTINGS, contact_events=True, checkpoints=20_000)
BUMP = jh.make_road(jh.CosineBump(0.12, 1.0, 2.0))  # lifts the quarter car's wheel off
SCENARIO = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)


def test_a_held_mode_gives_the_switching_law_where_it_agrees():
    delta = jnp.array([0.01, 0.01, -0.01, 0.002])
    rate = jnp.array([0.1, -0.5, 0.3, -0.2])
    k, c = 2e5, 400.0
    natural = tire_force(delta, rate, k, c, "unilateral")
    engaged = natural > 0
    held = tire_force(delta, rate, k, c, "unilateral", engaged)
    np.testing.assert_array_equal(held, natural)
    # the guard is positive exactly where the tire pushes
    np.testing.assert_array_equal(contact_guard(delta, rate, k, c) > 0, engaged)
    # in a held mode the parts are the linear ones: spring ½ k δ², damper c δ'
    mode = jnp.array([True, False, True, False])
    np.testing.assert_allclose(tire_elastic_energy(delta, k, "unilateral", mode),
                               jnp.where(mode, 0.5 * k * delta**2, 0.0))  # fmt: skip
    np.testing.assert_allclose(tire_damper_force(delta, rate, k, c, "unilateral", mode),
                               jnp.where(mode, c * rate, 0.0))  # fmt: skip


def test_values_are_those_of_stepping_over_the_switches():
    car = jh.QuarterCar(c_t=200.0)
    plain = jh.simulate_ride(car, BUMP, SCENARIO, SETTINGS)
    events = jh.simulate_ride(car, BUMP, SCENARIO, EVENTS)
    assert float(plain.tire_force.min()) == 0.0  # the wheel leaves the road
    assert int(events.status) == 0
    # both are accurate to the tolerance: 1e-6 of each trace's scale (rtol 1e-10 over the
    # ~1e3 steps, and the error of a step across a switch, which the error control bounds)
    for name in ("q", "qd", "tire_force"):
        a, b = np.asarray(getattr(plain, name)), np.asarray(getattr(events, name))
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-6 * np.max(np.abs(a)), err_msg=name)


def test_every_step_ends_on_the_right_side_of_the_switches():
    # the modes chosen at the saved states agree with the switching law wherever the guard is
    # clear of zero: no sample is integrated in the wrong contact state
    car = jh.QuarterCar(c_t=200.0)
    sol = jh.simulate_ride(car, BUMP, SCENARIO, EVENTS)
    system = jh.ride_system(car, BUMP, SCENARIO)
    field = normal_form(system)
    n = system.n_dof
    xs = jnp.concatenate([sol.q, sol.qd], axis=1)

    def guard_and_mode(t, x):
        g = system.contact_guards(t, x[:n], x[n:])
        return g, contact_modes(field, t, x, field(t, x), 1e-12)

    g, mode = jax.vmap(guard_and_mode)(sol.ts, xs)
    clear = np.abs(np.asarray(g)) > 1e-9
    np.testing.assert_array_equal(np.asarray(mode)[clear], (np.asarray(g) > 0)[clear])
    assert (~np.asarray(mode)).any() and np.asarray(mode).any()  # both states occur


@pytest.mark.parametrize("contact_events", [True, False])
def test_gradient_across_lift_off(contact_events):
    settings = EVENTS if contact_events else dataclasses.replace(SETTINGS, checkpoints=20_000)

    def wheel_after_landing(c_s):  # the wheel's height 0.5 s after the bump: sees the landing
        sol = jh.simulate_ride(jh.QuarterCar(c_s=c_s, c_t=200.0), BUMP, SCENARIO, settings)
        return sol.q[-1, 1]

    grad = float(jax.jit(jax.grad(wheel_after_landing))(1500.0))
    fd = finite_difference_grad(lambda c: float(wheel_after_landing(c)), 1500.0, 0.5)
    error = abs(grad / fd - 1)
    if contact_events:
        # measured 3e-8 (central difference h = 0.5 N s/m, rtol 1e-10): 1e-6
        assert error < 1e-6
    else:
        # the saltation at the damped landing is missing when a step crosses it: 2.4e-3
        # measured, so the test above can fail
        assert error > 5e-4


def test_contact_events_with_shared_steps_is_a_clear_error():
    with pytest.raises(jh.ConfigError, match=r"\[solver\] contact_events needs batch_steps"):
        jh.parse_config({"vehicle": {"model": "quarter-car"},
                         "solver": {"contact_events": True, "batch_steps": "shared"}})  # fmt: skip
