"""Contact changes as events (`SolverSettings.contact_events`): the same values as stepping over
them, steps that end at the switches, gradients through lift-off right to the solver tolerance."""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._force.tire import contact_guard, tire_damper_force, tire_elastic_energy, tire_force
from jaxhaul._simulate.contact_events import contact_modes
from jaxhaul._mechanics.euler_lagrange import normal_form

from .helpers import finite_difference_grad
from .helpers_solver_bounds import (EPS, central_difference_check, fd_allowance, global_error,
                                    local_error, ride_output_noise, ride_outputs)

SETTINGS = jh.SolverSettings(rtol=1e-10, atol=1e-12, contact_events=False)  # steps over switches
# 50 stored states of a run of 855 steps: the reverse pass recomputes nearly every step,
# and the gradient test below checks that the recomputed steps are the original ones
EVENTS = dataclasses.replace(SETTINGS, contact_events=True, checkpoints=50)
BUMP_HEIGHT, BUMP_LENGTH, SPEED = 0.12, 1.0, 10.0
BUMP = jh.make_road(jh.CosineBump(BUMP_HEIGHT, BUMP_LENGTH, 2.0))  # lifts the wheel off
SCENARIO = jh.Scenario(speed=SPEED, duration=1.5, save_every=0.005)
CAR = jh.QuarterCar(c_t=200.0)
MODE_TOL = 1e-12  # [m]: contact_modes decides by the guard's sign where |g| exceeds this


@pytest.fixture(scope="module")
def runs():
    """The quarter car over the bump stepping over the switches and with them as events: one
    pair of runs for the tests below."""
    return jh.simulate_ride(CAR, BUMP, SCENARIO, SETTINGS), jh.simulate_ride(CAR, BUMP, SCENARIO,
                                                                             EVENTS)  # fmt: skip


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


def _state_error(sol):
    """Per-component bound on a run's global error in (q, qd): damped, so accepted steps x one
    step's local error (rtol 1e-10, atol 1e-12). A step across a switch (the plain run) is
    accepted by the same error control."""
    xs = np.concatenate([np.asarray(sol.q), np.asarray(sol.qd)], axis=1)
    return global_error(sol.num_steps, SETTINGS.rtol, SETTINGS.atol, xs)


def test_values_are_those_of_stepping_over_the_switches(runs):
    plain, events = runs
    assert float(plain.tire_force.min()) == 0.0  # the wheel leaves the road
    assert int(events.status) == 0 and int(plain.status) == 0
    # both are accurate to the tolerance: each within its global-error bound of the exact
    # solution, so they differ by at most the sum of the two bounds, per coordinate
    error = _state_error(plain) + _state_error(events)
    n = plain.q.shape[1]
    for name, e in (("q", error[:n]), ("qd", error[n:])):
        a, b = np.asarray(getattr(plain, name)), np.asarray(getattr(events, name))
        assert np.all(np.abs(b - a) <= e), (name, np.max(np.abs(b - a), axis=0), e)
    # the tire force max(0, k_t δ + c_t δ') is Lipschitz in the wheel's height and rate (δ is
    # the road less z_u): it inherits k_t e_z + c_t e_ż
    e_force = float(CAR.k_t) * error[1] + float(CAR.c_t) * error[n + 1]
    np.testing.assert_allclose(events.tire_force, plain.tire_force, rtol=0, atol=e_force)
    # and the bounds are real: a step over a landing without its error control is off by
    # c_t δ' (~100 N) in the force
    assert e_force < 1e-3 * float(np.max(plain.tire_force))


@eqx.filter_jit
def _guards_and_modes(system, ts, xs):
    field = normal_form(system)
    n = system.n_dof

    def guard_and_mode(t, x):
        g = system.contact_guards(t, x[:n], x[n:])
        return g, contact_modes(field, t, x, field(t, x), MODE_TOL)

    return jax.vmap(guard_and_mode)(ts, xs)


def test_every_step_ends_on_the_right_side_of_the_switches(runs):
    # the modes chosen at the saved states agree with the switching law wherever the guard is
    # clear of zero: no sample is integrated in the wrong contact state
    sol = runs[1]
    system = jh.ride_system(CAR, BUMP, SCENARIO)
    xs = jnp.concatenate([sol.q, sol.qd], axis=1)
    g, mode = _guards_and_modes(system, sol.ts, xs)
    # clear of zero: beyond MODE_TOL plus the rounding of g = min(δ, δ + (c/k) δ') computed
    # twice (a sum of two terms, 2 eps of their sizes each time); |δ'| <= |ż_u| + the road's
    # rate, at most v π H / L on the cosine bump
    rate = np.max(np.abs(np.asarray(sol.qd[:, 1]))) + SPEED * np.pi * BUMP_HEIGHT / BUMP_LENGTH
    size = np.max(np.abs(np.asarray(sol.tire_compression))) + float(CAR.c_t / CAR.k_t) * rate
    clear = np.abs(np.asarray(g)) > MODE_TOL + 4 * EPS * size
    np.testing.assert_array_equal(np.asarray(mode)[clear], (np.asarray(g) > 0)[clear])
    assert (~np.asarray(mode)).any() and np.asarray(mode).any()  # both states occur


def _wheel_after_landing(c_s, settings):  # the wheel's height 0.5 s after the bump: sees landing
    return jh.simulate_ride(jh.QuarterCar(c_s=c_s, c_t=200.0), BUMP, SCENARIO, settings).q[-1, 1]


@eqx.filter_jit
def _landing_grad(c_s, settings):
    """d z_u / d c_s: reverse mode, or forward mode for `adjoint = "forward"` (the same
    discrete solution's derivative; forward mode compiles less)."""
    if settings.adjoint == "forward":
        one = jnp.ones_like(c_s)
        return jax.jvp(lambda c: _wheel_after_landing(c, settings), (c_s,), (one,))[1]
    return jax.grad(_wheel_after_landing)(c_s, settings)


def _gradient_error(settings, runs):
    """|grad / fd - 1| at c_s = 1500 N s/m (h = 0.5) and its allowance (`fd_allowance`): the
    value error at a flipped step is one step's local error in z_u. The differences call
    simulate_ride itself: the programs compiled for `runs` (same car structure and settings;
    `checkpoints` is for reverse mode only)"""
    grad = float(_landing_grad(jnp.asarray(1500.0), settings))
    forward = EVENTS if settings.contact_events else SETTINGS
    fd = finite_difference_grad(lambda c: float(_wheel_after_landing(jnp.asarray(c), forward)),
                                1500.0, 0.5)  # fmt: skip
    xs = np.concatenate([np.asarray(runs[0].q), np.asarray(runs[0].qd)], axis=1)
    value_error = float(local_error(settings.rtol, settings.atol, xs)[1])
    return abs(grad / fd - 1), fd_allowance(1500.0, 0.5, grad, value_error)


@pytest.mark.parametrize("contact_events", [True, False])
def test_gradient_across_lift_off(contact_events, runs):
    # without events by forward mode: the missing saltation is the discrete solution's, and
    # forward mode compiles less (reverse mode would need every step stored, `checkpoints`)
    settings = EVENTS if contact_events else dataclasses.replace(SETTINGS, adjoint="forward")
    error, allowed = _gradient_error(settings, runs)
    assert allowed < 1e-4  # the allowance is tight enough to see the missing saltation below
    if contact_events:
        assert error < allowed, (error, allowed)
    else:
        # the saltation at the damped landing is missing when a step crosses it: the gradient
        # is off by more than the difference's allowance, so the test above can fail
        assert error > allowed, (error, allowed)


IMPLICIT = dataclasses.replace(EVENTS, method="kvaerno5", rtol=1e-8, atol=1e-10)


def test_an_implicit_method_steps_to_the_switches_too(runs):
    # the event wrapper hides the solver from diffrax, which would give an implicit method's
    # root finder the controller's tolerances: they are given here (a crash before)
    _, events = runs
    implicit = jh.simulate_ride(CAR, BUMP, SCENARIO, IMPLICIT)
    assert int(implicit.status) == 0
    # each run within its global-error bound of the exact solution; the implicit one's steps
    # also carry the root finder's residual, which it stops at the same scaled RMS norm (at
    # most 1), so one step's error is at most twice the local bound
    xs = np.concatenate([np.asarray(implicit.q), np.asarray(implicit.qd)], axis=1)
    error = 2 * global_error(implicit.num_steps, IMPLICIT.rtol, IMPLICIT.atol, xs)
    error = error + _state_error(events)
    n = events.q.shape[1]
    for name, e in (("q", error[:n]), ("qd", error[n:])):
        a, b = np.asarray(getattr(events, name)), np.asarray(getattr(implicit, name))
        assert np.all(np.abs(b - a) <= e), (name, np.max(np.abs(b - a), axis=0), e)
    assert float(implicit.tire_force.min()) == 0.0  # it too sees the wheel leave the road


def test_contact_events_with_shared_steps_is_a_clear_error():
    with pytest.raises(jh.ConfigError, match=r"\[solver\] contact_events needs batch_steps"):
        jh.parse_config({"vehicle": {"model": "quarter-car"},
                         "solver": {"contact_events": True, "batch_steps": "shared"}})  # fmt: skip


# -- gradients with the default settings (contact_events unset: on wherever a tire can switch)
# contact_events left at its default. rtol 1e-10 / atol 1e-12 keep one step's local error (the
# value noise of a central difference, divided by h) far below the truncation of h = 0.5: the
# allowance below is computed from these settings, not fixed
DEFAULT_EVENTS = jh.SolverSettings(rtol=1e-10, atol=1e-12)
OUTPUTS = ("wheel height", "body height", "suspension energy")  # at the end of the run


@eqx.filter_jit
def _outputs_jacobian(c_s, settings):
    """(d outputs / d c_s, (outputs, run)) from one compiled program, which the differences
    evaluate too: (z_u, z_s) at the end and the suspension damper's energy (`ride_outputs`), by
    reverse mode (`jax.jacrev`, the default adjoint), or forward mode (`jax.jacfwd`) for
    `adjoint = "forward"`; both differentiate the same discrete solution."""
    jacobian = jax.jacfwd if settings.adjoint == "forward" else jax.jacrev

    def outputs_and_aux(c):
        outputs, run = ride_outputs(jh.QuarterCar(c_s=c, c_t=200.0), BUMP, SCENARIO, settings,
                                    (1, 0))  # fmt: skip
        return outputs, (outputs, run)

    return jacobian(outputs_and_aux, has_aux=True)(c_s)


def _gradient_check(settings, c_s=1500.0, h=0.5):
    """Per output: |jacrev / fd(h) - 1| and its allowance (`two_step_allowance`, with one step's
    local error as each output's value noise, `ride_output_noise`), with the run."""
    car = jh.QuarterCar(c_s=c_s, c_t=200.0)
    return central_difference_check(
        lambda c: _outputs_jacobian(jnp.asarray(c), settings), c_s, h,
        lambda run: ride_output_noise(car, run, settings, (1, 0), SCENARIO.save_every))


def test_default_settings_resolve_the_switches_and_their_gradients_are_right():
    assert DEFAULT_EVENTS.contact_events is None  # the default: events wherever contacts switch
    errors, allowed, sol = _gradient_check(DEFAULT_EVENTS)
    assert float(sol.tire_force.min()) == 0.0 and int(sol.status) == 0  # the wheel lifts off
    for name, error, limit in zip(OUTPUTS, errors, allowed):
        assert error < limit, (name, error, limit)


def test_without_events_the_default_outputs_gradients_are_off():
    # the same check with contact_events = false: a step over the damped landing misses the
    # saltation term, and the wheel height's gradient fails the same derived allowance (so the
    # test above can fail). By forward mode, which compiles less: the bias is the discrete
    # solution's, whichever mode differentiates it
    off = dataclasses.replace(DEFAULT_EVENTS, contact_events=False, adjoint="forward")
    errors, allowed, _ = _gradient_check(off)
    assert errors[0] > allowed[0], (errors, allowed)
