"""Batches equal single runs; gradients through the solver match finite differences."""

import dataclasses
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh

from .helpers import finite_difference_grad
from .helpers_solver_bounds import fd_allowance
from .helpers_batchsweep import assert_pair_close, pair_allowances, sensitivities

SETTINGS = jh.SolverSettings(rtol=1e-10, atol=1e-12)


def _planar(f):
    return jh.PlanarDumpTruck(c_s1=1.2e6 * f, mu_s2=1.2e5 / f)


def test_batch_equals_single_runs_and_has_batch_shapes():
    # 1 s over a 2 cm wave and a 20 cm bump (at 5 m, reached at 0.5 s), default tolerances
    road = jh.make_road(jh.SumProfile((jh.Harmonic(0.02, 7.0), jh.CosineBump(0.2, 2.0, 5.0))))
    scenario = jh.Scenario(speed=10.0, duration=1.0, save_every=0.02)
    settings = jh.SolverSettings()  # rtol 1e-8, atol 1e-9
    factors = jnp.array([0.5, 1.0, 1.7])
    batch = jh.simulate_ride_batch(eqx.filter_vmap(_planar)(factors), road, scenario, settings)
    assert batch.q.shape == (3, 51, 5) and batch.tire_force.shape == (3, 51, 2)
    assert batch.status.shape == (3,) and np.all(np.asarray(batch.status) == 0)
    for i in range(3):
        truck = _planar(factors[i])  # traced factor: one compiled single run for the three
        single = jh.simulate_ride(truck, road, scenario, settings)
        design = jax.tree_util.tree_map(lambda x: x[i], batch)
        # vmap fuses ops differently; rounding then flips step accept/reject decisions, so the
        # two are two solutions of one problem, each within its global-error bound
        # N sqrt(n) (atol + rtol max|y|) (helpers_batchsweep), q̈ and tire forces through the
        # field's sensitivity at equilibrium: the allowance is the sum of the two bounds.
        allowed = pair_allowances(single, design, sensitivities(truck, road, scenario),
                                  settings.rtol, settings.atol)  # fmt: skip
        assert_pair_close(design, single, allowed, what=f"design {i}: ")


# One compiled batch for the failure tests: 3 quarter cars, 0.5 s over a 5 cm bump at 3 m
BUMP = jh.make_road(jh.CosineBump(0.05, 1.0, 3.0))
SHORT = jh.Scenario(speed=10.0, duration=0.5, save_every=0.01)
# max_steps 2000: ample for k_t 2e5 N/m (steps capped at 10 ms), too few for 2e11 N/m (Tsit5's
# stability limit ~3.5 / ω, ω = sqrt(2e11 / 40) = 7e4 rad/s: ~1e4 steps in 0.5 s)
BUDGET = dataclasses.replace(jh.SolverSettings(), max_steps=2000)


def _cars(**values):
    (name, v), = values.items()
    return eqx.filter_vmap(lambda x: jh.QuarterCar(**{name: x}))(jnp.array(v))


def test_failed_design_is_flagged_and_does_not_disturb_the_others():
    cars, k_t = _cars(k_t=[2e5, 2e11, 3e5]), jnp.array([2e5, 2e11, 3e5])
    batch = jh.simulate_ride_batch(cars, BUMP, SHORT, BUDGET)
    assert [int(s) for s in batch.status] == [0, 1, 0]
    assert "max steps" in jh.status_reason(int(batch.status[1]))
    # as a labelled dataset (README), the design values given as a JAX array
    ds = jh.to_dataset(batch, cars, design_params={"k_t": k_t})
    assert ds.sizes["design"] == 3 and list(ds.status.values) == [0, 1, 0]
    assert "max steps" in str(ds.reason.values[1]) and list(ds.k_t.values) == [2e5, 2e11, 3e5]
    # the same batch with the failing design replaced by a good one (same shape: no recompile)
    alone = jh.simulate_ride_batch(_cars(k_t=[2e5, 2e5, 3e5]), BUMP, SHORT, BUDGET)
    assert [int(s) for s in alone.status] == [0, 0, 0]
    np.testing.assert_array_equal(np.asarray(batch.q)[[0, 2]], np.asarray(alone.q)[[0, 2]])


def test_non_positive_mass_in_a_batch_is_flagged_not_raised():
    batch = jh.simulate_ride_batch(_cars(m_u=[40.0, -5.0, 40.0]), BUMP, SHORT, BUDGET)
    assert [int(s) for s in batch.status] == [0, 22, 0]
    assert "not positive definite" in jh.status_reason(22)


def _rms_body_acc(car, bump):
    road = jh.make_road(jh.CosineBump(bump, 1.0, 2.0))
    scenario = jh.Scenario(speed=10.0, duration=0.6, save_every=0.005)  # the bump is at 0.2-0.3 s
    solution = jh.simulate_ride(car, road, scenario, SETTINGS)
    return jnp.sqrt(jnp.mean(solution.qdd[:, 0] ** 2)), (solution.tire_force, solution.num_steps)


# one compiled program for the three tests below: (metric, (tire forces, steps)) and the
# gradient with respect to the whole quarter car (unilateral tire; bump height traced). The
# finite differences evaluate it too
_run = eqx.filter_jit(eqx.filter_value_and_grad(_rms_body_acc, has_aux=True))
CAR = jh.QuarterCar()


def _at(c_s, bump):
    return _run(dataclasses.replace(CAR, c_s=jnp.asarray(c_s)), jnp.asarray(bump))


def _rms(c_s, bump):
    return _at(c_s, bump)[0][0]


def _rms_grad(c_s, bump):
    return _at(c_s, bump)[1].c_s


def _force(c_s, bump):
    return _at(c_s, bump)[0][1][0]


def _fd(bump, c_s, h):
    return finite_difference_grad(lambda c: float(_rms(c, bump)), c_s, h)


def test_gradient_through_simulation_matches_central_differences():
    # a 2 cm bump: the tire stays in contact, so the metric is smooth in c_s
    assert float(_force(1500.0, 0.02).min()) > 0.0
    grad, fd = float(_rms_grad(1500.0, 0.02)), _fd(0.02, 1500.0, 10.0)
    # rtol 1e-4 = truncation + noise of the central difference at h = 10 N s/m:
    # truncation h² |f'''| / 6: the metric varies with c_s on the scale of c_s (it enters through
    # the damping ratio), |f'''| ~ 6 |f'| / c_s², so (h / c_s)² = 4.4e-5 relative;
    # noise: the solver's error of f, ~ N rtol |f| (N < 1e3 accepted steps, rtol 1e-10), enters
    # as 2 · 1e-7 |f| / 2h against |f'| ~ |f| / c_s: 1e-7 c_s / h = 1.5e-5 relative.
    np.testing.assert_allclose(grad, fd, rtol=1e-4)


def test_gradient_is_finite_and_correct_across_lift_off():
    value = float(_rms(1500.0, 0.12))
    assert float(_force(1500.0, 0.12).min()) == 0.0  # the wheel really leaves the road
    grad = float(_rms_grad(1500.0, 0.12))
    assert np.isfinite(grad) and np.isfinite(value)
    h = 5.0
    fd, fd_2h = _fd(0.12, 1500.0, h), _fd(0.12, 1500.0, 2 * h)
    # the lift-off instants move with c_s, so the third derivative is not known in advance: the
    # central difference's truncation error (~h²) is estimated at run time by Richardson,
    # |fd(2h) - fd(h)| / 3; noise: the solver's error of f, <= N rtol |f| = 1e-7 |f| (N < 1e3
    # accepted steps, rtol 1e-10), enters fd(h) as 1e-7 |f| / h, and the estimate with half that
    allowed = abs(fd_2h - fd) / 3 + 2 * 1e-7 * abs(value) / h
    assert allowed < 1e-3 * abs(grad), (allowed, grad)  # a check that a wrong gradient fails
    np.testing.assert_allclose(grad, fd, rtol=0, atol=allowed)


def test_gradient_with_respect_to_the_whole_vehicle():
    # the program above differentiates the whole QuarterCar: a vehicle-shaped gradient with a
    # finite entry per parameter, each the metric's derivative (here k_s against differences)
    (value, (_, steps)), grads = _run(CAR, jnp.asarray(0.02))  # the 2 cm bump: smooth
    assert isinstance(grads, jh.QuarterCar)
    leaves = jax.tree_util.tree_leaves(eqx.filter(grads, eqx.is_array))
    assert len(leaves) == 6 and all(np.isfinite(g) for g in leaves)
    k_s, h = float(CAR.k_s), 1e-2 * float(CAR.k_s)
    small_bump = jnp.asarray(0.02)
    fd = finite_difference_grad(
        lambda k: float(_run(dataclasses.replace(CAR, k_s=jnp.asarray(k)), small_bump)[0][0]),
        k_s, h)  # fmt: skip
    # fd_allowance: truncation (h / k_s)² / 6 for a metric that varies on the scale of k_s (it
    # sets the body's frequency); noise from the solver's error of each value, at most its
    # accepted steps x rtol (damped) times |f|
    value_error = int(steps) * SETTINGS.rtol * abs(float(value))
    allowed = fd_allowance(k_s, h, float(grads.k_s), value_error)
    assert allowed < 1e-3, allowed  # a real check: a wrong term is of order one
    assert abs(float(grads.k_s) / fd - 1) <= allowed, (float(grads.k_s), fd, allowed)


README = Path(__file__).parents[1] / "README.md"


@pytest.mark.slow
def test_the_readme_example_runs_and_its_gradient_matches_central_differences(capsys):
    # the README's Python block as written (the spatial truck over a 0.2 m bump, where a wheel
    # lifts off), then its `peak_body_acc` differentiated across that lift-off against central
    # differences. Slow (a spatial-truck gradient compiles for ~30 s); the fast sibling in
    # `make test` is test_gradient_is_finite_and_correct_across_lift_off (the same path, the
    # quarter car)
    block = README.read_text().split("```python\n", 1)[1].split("```", 1)[0]
    example: dict = {}
    exec(block, example)  # noqa: S102 - the README's own code
    run, grads, truck = example["run"], example["grads"], example["truck"]
    assert run.q.shape == (801, 8) and int(run.status) == 0  # as its comments say
    assert float(run.tire_force.min()) == 0.0  # a wheel lifts off: the switch is in the run
    assert example["ds"].sizes["design"] == 16 and np.all(example["ds"].status.values == 0)
    assert str(float(grads.c_s1)) in capsys.readouterr().out
    # the same function at tolerances where differences resolve the derivative: the noise of a
    # value, at most N rtol |f| (N accepted steps, damped), must be far below h |f'|
    road, scenario = example["road"], example["scenario"]
    settings = jh.SolverSettings(rtol=1e-12, atol=1e-14)  # noise ~1e-8 |f| at ~1e4 steps

    def peak(t):
        sol = jh.simulate_ride(t, road, scenario, settings)
        return jnp.max(jnp.abs(sol.qdd[:, 1])), sol.num_steps

    value_and_grad = eqx.filter_jit(eqx.filter_value_and_grad(peak, has_aux=True))
    (value, steps), tight = value_and_grad(truck)
    noise = int(steps) * settings.rtol * abs(float(value))
    for name in ("c_s1", "mu_s2"):
        x, grad = float(getattr(truck, name)), float(getattr(tight, name))

        def f(v, name=name):
            return float(value_and_grad(dataclasses.replace(truck, **{name: jnp.asarray(v)}))[0][0])

        h = 1e-2 * x  # truncation ~(h / x)² f' (the scale of the design): ~1e-4 relative
        fd, fd_2h = finite_difference_grad(f, x, h), finite_difference_grad(f, x, 2 * h)
        # truncation of fd(h) by Richardson, |fd(2h) - fd(h)| / 3 (the peak's sample and the
        # lift-off instants move with the design, so f''' is not known in advance); noise:
        # each value off by at most `noise`, so noise / h in fd(h), and half that in the
        # estimate (noise / h + noise / 2h, over 3)
        allowed = abs(fd_2h - fd) / 3 + 1.5 * noise / h
        # a wrong gradient fails: stepping over the switches is 0.7-21 % off (issue 18's
        # quarter-car table), a missing saltation term of that order
        assert allowed < 1e-3 * abs(grad), (name, allowed, grad)
        assert abs(grad - fd) <= allowed, (name, grad, fd, allowed)
