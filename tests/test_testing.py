"""jaxhaul.testing: each assertion passes on a true claim and fails, with a message that says
where and by how much, on a false one."""

import dataclasses
import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import sympy as sp

import jaxhaul as jh
import jaxhaul.testing as jht

from .helpers import compiles
from .helpers_batchsweep import pair_allowances, sensitivities

CAR = jh.QuarterCar()
BUMP = jh.make_road(jh.CosineBump(0.05, 1.0, 3.0))  # 5 cm: the tire lifts off (F = 0)
SCENARIO = jh.Scenario(speed=10.0, duration=1.0, save_every=0.005)
TIGHT = jh.SolverSettings(rtol=1e-10, atol=1e-12)
DEFAULT = jh.SolverSettings()  # rtol 1e-8, atol 1e-9


@functools.cache
def ride(settings=TIGHT, vehicle=CAR):
    # throw=False, as `assert_batch_equals_single` runs its single designs: one compiled program
    return jh.simulate_ride(vehicle, BUMP, SCENARIO, settings, throw=False)


@functools.cache
def _sensitivities():
    return sensitivities(CAR, BUMP, SCENARIO)


# ---------------------------------------------------------------- trajectories
def test_trajectories_close_passes_between_solver_tolerances():
    # two solutions of one ride: each within its global-error bound N sqrt(n) (atol + rtol
    # max|y|) (N its accepted steps; the car is damped, its flow does not amplify errors), q̈ and
    # the tire force through the field's sensitivity (helpers_batchsweep); atol = the sum
    atol = pair_allowances(ride(DEFAULT), ride(TIGHT), _sensitivities(),
                           DEFAULT.rtol, DEFAULT.atol, TIGHT.rtol, TIGHT.atol)  # fmt: skip
    jht.assert_trajectories_close(ride(DEFAULT), ride(TIGHT), rtol=0.0, atol=atol,
                                  names=CAR.coordinate_names)  # fmt: skip


def test_trajectories_close_fails_and_names_field_coordinate_and_time():
    # rtol 1e-12, no atol: far below the default run's ~1e-8 error, so q must fail
    with pytest.raises(AssertionError) as info:
        jht.assert_trajectories_close(ride(DEFAULT), ride(TIGHT), rtol=1e-12,
                                      names=CAR.coordinate_names)  # fmt: skip
    message = str(info.value)
    assert "trajectories not close" in message
    for field in ("q", "qd", "qdd", "tire_force"):
        assert f"\n  {field}[" in message
    assert "tire_force[tire 0]" in message
    pattern = (r"q\[z_[su]\] at time index \d+ \(t = [\d.]+ s\): actual -?[\d.e+-]+, expected "
               r"-?[\d.e+-]+, \|diff\| [\d.e+-]+ > allowed [\d.e+-]+ \(atol 0 \+ rtol 1e-12")
    with pytest.raises(AssertionError, match=pattern):
        jht.assert_trajectories_close(ride(DEFAULT), ride(TIGHT), rtol=1e-12, fields=("q",),
                                      names=CAR.coordinate_names)  # fmt: skip


def test_trajectories_close_on_arrays_reports_the_worst_element():
    ts = np.linspace(0.0, 0.05, 11)
    expected = np.stack([np.sin(ts), np.cos(ts)], axis=1)
    actual = expected.copy()
    actual[3, 1] += 1e-3  # the one element off: 1e-3 against an allowed ~1e-6
    actual[5, 0] += 1e-9  # within tolerance: not reported
    # rtol 1e-6: float64 data equal up to the injected errors
    jht.assert_trajectories_close(expected.copy(), expected, rtol=1e-6)
    pattern = (r"array\[z_u\] at time index 3 \(t = 0.015 s\): actual 1.00089, expected "
               r"0.999888, \|diff\| 1.000e-03 > allowed 9.999e-07 \(atol 0 \+ rtol 1e-06 \* "
               r"\|expected\|\); 1 of 22 elements out of tolerance")
    with pytest.raises(AssertionError, match=pattern):
        jht.assert_trajectories_close(actual, expected, rtol=1e-6, names=("z_s", "z_u"), ts=ts)


# ---------------------------------------------------------------- energy balance
def test_energy_balance_holds_over_a_bump_with_liftoff():
    run = ride(DEFAULT)
    assert float(jnp.min(run.tire_force)) == 0.0  # the tire leaves the road
    # the residual comes from the run's state error: E is quadratic in the deviations from
    # equilibrium (springs, masses; gravity linear), so δE / E <= 2 δx / x, and the works
    # over each interval start from the run's states: as much again. δx <= N sqrt(n) (atol +
    # rtol x) (helpers_batchsweep) with x the bump height 5 cm, the scale of the deviations.
    x, n_state = 0.05, 4
    rtol = 2 * 2 * float(run.num_steps) * np.sqrt(n_state) * (DEFAULT.atol / x + DEFAULT.rtol)
    jht.assert_energy_balance(CAR, BUMP, SCENARIO, run, rtol=rtol)


def test_energy_balance_fails_for_the_wrong_damper():
    # the run's dampers dissipate half the energy that a car with c_s doubled would
    wrong = dataclasses.replace(CAR, c_s=2 * CAR.c_s)
    pattern = (r"energy balance fails at t = [\d.]+ s \(time index \d+ of 201\): residual "
               r"ΔE \+ W_dissipated − W_input = -?[\d.e+]+ J .*of the energy scale [\d.e+]+ J; "
               r"allowed [\d.e+-]+ J \(rtol 1e-06")
    with pytest.raises(AssertionError, match=pattern):
        jht.assert_energy_balance(wrong, BUMP, SCENARIO, ride(DEFAULT))


def test_energy_balance_refuses_what_it_does_not_cover():
    with pytest.raises(ValueError, match="covers ride vehicles"):
        jht.assert_energy_balance(jh.AdaptiveCar(), BUMP, SCENARIO, ride(DEFAULT))


# ---------------------------------------------------------------- gradients
def _noisy_sin(x):
    """sin(x) with deterministic 1e-11 'solver noise' that its gradient does not see."""

    @jax.custom_jvp
    def f(x):
        return jnp.sin(x) + 1e-11 * jnp.sin(1e7 * x)

    f.defjvp(lambda primals, tangents: (f(*primals), jnp.cos(primals[0]) * tangents[0]))
    return f(x)


@jax.custom_jvp
def _wrong_in_component_1(x):
    return jnp.sum(x**2 * jnp.arange(1.0, 4.0))


@_wrong_in_component_1.defjvp
def _wrong_jvp(primals, tangents):
    (x,), (dx,) = primals, tangents
    weights = jnp.array([1.0, 2.5, 3.0])  # 2.5 where d/dx_1 has 2: 25 % too large
    return _wrong_in_component_1(x), jnp.sum(2 * x * weights * dx)


def test_grad_matches_fd_passes_with_step_selection():
    # rtol 1e-6: Richardson's estimate errs by O(h⁴ f⁽⁵⁾) ~ (6e-6)⁴ relative at h ~ eps^(1/3) |x|
    # and by rounding eps |f| / h ~ 2e-11 relative: both far below 1e-6
    jht.assert_grad_matches_fd(lambda x: jnp.sum(jnp.sin(x) * jnp.exp(x[::-1])),
                               jnp.array([0.3, -1.2, 2.0]), rtol=1e-6)  # fmt: skip
    jht.assert_grad_matches_fd(lambda x: x**3 * jnp.log(x), 1500.0, rtol=1e-6)
    # with noise 1e-11 the ladder picks h ~ 1e-4 (noise / h ~ 1e-7), inside rtol 1e-6
    jht.assert_grad_matches_fd(_noisy_sin, 0.7, rtol=1e-6)


def test_grad_matches_fd_fails_for_a_tiny_step_on_noise():
    # h = 1e-8: the 1e-11 noise becomes 1e-3 in the difference, far above rtol 1e-6
    pattern = (r"x = 0.7: jax.grad 0.764842, finite difference [\d.]+ \(h = 1.000e-08, central "
               r"difference\), \|diff\| [\d.e+-]+, relative error [\d.e+-]+ > rtol 1e-06")
    with pytest.raises(AssertionError, match=pattern):
        jht.assert_grad_matches_fd(_noisy_sin, 0.7, rtol=1e-6, h=1e-8)


def test_grad_matches_fd_fails_for_a_wrong_custom_gradient():
    x = jnp.array([0.5, 2.0, -1.0])
    # rtol 1e-6 against a 25 % error: only component 1 is wrong and reported
    pattern = (r"gradient does not match finite differences:\n  component 1 \(x\[1\] = 2\): "
               r"jax.grad 10, finite difference 8 \(h = [\d.e+-]+, Richardson .*\), .*relative "
               r"error 2.500e-01 > rtol 1e-06$")
    with pytest.raises(AssertionError, match=pattern):
        jht.assert_grad_matches_fd(_wrong_in_component_1, x, rtol=1e-6)


# ---------------------------------------------------------------- sympy reference
def _quarter_car_energies(k_s_factor=1.0, road=None):
    """T, V, D of the bilateral quarter car: on a flat road, or on A sin(2π (x0 + v t) / λ)."""
    z_s, z_u, v_s, v_u, t = sp.symbols("z_s z_u v_s v_u t", real=True)
    m_s, m_u, k_s, k_t, c_s, c_t = sp.symbols("m_s m_u k_s k_t c_s c_t", positive=True)
    h = 0 if road is None else road.amplitude * sp.sin(2 * sp.pi * road.speed * t / road.wavelength)
    delta = h - z_u
    T = (m_s * v_s**2 + m_u * v_u**2) / 2
    V = jh.GRAVITY * (m_s * z_s + m_u * z_u) + k_s_factor * k_s * (z_u - z_s) ** 2 / 2
    V += k_t * delta**2 / 2
    D = c_s * (v_u - v_s) ** 2 / 2 + c_t * (sp.diff(delta, t) - v_u) ** 2 / 2  # δ̇ = ∂δ/∂t − ż_u
    car = jh.QuarterCar(tire_contact="bilateral", c_t=80.0 if road is not None else 0.0)
    params = {m_s: car.m_s, m_u: car.m_u, k_s: car.k_s, k_t: car.k_t, c_s: car.c_s, c_t: car.c_t}
    return car, T, V, D, (z_s, z_u), (v_s, v_u), t, {s: float(v) for s, v in params.items()}


@dataclasses.dataclass
class _Wave:
    amplitude: float = 0.02
    wavelength: float = 3.0
    speed: float = 10.0


def test_equations_match_sympy_for_the_quarter_car():
    car, T, V, D, q, qd, _, params = _quarter_car_energies()
    system = jh.ride_system(car, jh.make_road(jh.FlatProfile()), SCENARIO)
    # default rtol 1e-9: float64 rounding of sums of ~1e4 N terms leaves ~1e-13 of max |q̈|
    jht.assert_equations_match_sympy(system, T, V, D, q, qd, params=params)


def test_equations_match_sympy_on_a_moving_road():
    wave = _Wave()
    car, T, V, D, q, qd, t, params = _quarter_car_energies(road=wave)
    road = jh.make_road(jh.Harmonic(wave.amplitude, wave.wavelength))
    system = jh.ride_system(car, road, jh.Scenario(speed=wave.speed))
    # default rtol 1e-9, as above; t drawn in [0, 1] s covers several road periods
    jht.assert_equations_match_sympy(system, T, V, D, q, qd, params=params, t=t)


def test_equations_match_sympy_fails_for_a_doubled_spring():
    car, T, V, D, q, qd, _, params = _quarter_car_energies(k_s_factor=2.0)
    system = jh.ride_system(car, jh.make_road(jh.FlatProfile()), SCENARIO)
    # k_s doubled changes q̈ by O(1) relative, far above the default rtol 1e-9
    pattern = (r"q̈\[z_[su]\] differs from the sympy Euler-Lagrange equations at state 0 "
               r"\(t = [\d.]+ s; z_s = -?[\d.e+-]+, z_u = -?[\d.e+-]+; z_s' = -?[\d.e+-]+, "
               r"z_u' = -?[\d.e+-]+\): jaxhaul -?[\d.e+-]+, sympy -?[\d.e+-]+, .* > rtol 1e-09")
    with pytest.raises(AssertionError, match=pattern):
        jht.assert_equations_match_sympy(system, T, V, D, q, qd, params=params)


# ---------------------------------------------------------------- convergence
HARMONIC = jh.make_road(jh.Harmonic(0.01, 5.0))  # smooth: no flat run-in for large steps to skip


@functools.cache
def _body_heave(tol):
    # dtmax 0.1 s: steps set by tol, not by the 5 ms save interval (which would cap the error)
    settings = jh.SolverSettings(rtol=tol, atol=1e-2 * tol, dtmax=0.1)
    return np.asarray(jh.simulate_ride(CAR, HARMONIC, SCENARIO, settings).q[:, 0])


TOLERANCES = (1e-3, 1e-4, 1e-5, 1e-9)


def test_convergence_order_of_an_adaptive_run_in_its_tolerance():
    # Tsit5 under error-per-step control: error ∝ tol^p with p between q/(q+1) = 5/6 (q = 5,
    # the order of the method) and 1 (tolerance proportionality); slack 0.25 allows p >= 0.75
    _body_heave(TOLERANCES[0])
    with compiles() as compiled:  # the tolerances are arrays: one program for all of them
        jht.assert_convergence_order(_body_heave, TOLERANCES, expected_order=1.0, slack=0.25)
    assert compiled["jit(simulate_ride)"] == 0, compiled


def test_convergence_order_fails_when_claimed_too_high():
    # a claim of order 2 (slack 0.25) against the measured ~1.0
    pattern = (r"observed convergence order [01]\.\d+ \(fit of log error on log tol\) < expected "
               r"2 − slack 0.25 = 1.75; errors against the result at the finest tolerance 1e-09:"
               r"\n    tol 1.000e-03   error [\d.e+-]+\n    tol 1.000e-04   error [\d.e+-]+   "
               r"order  [01]\.\d+")
    with pytest.raises(AssertionError, match=pattern):
        jht.assert_convergence_order(_body_heave, TOLERANCES, expected_order=2.0, slack=0.25)


# ---------------------------------------------------------------- batches
def _cars(c_s):
    return eqx.filter_vmap(lambda c: jh.QuarterCar(c_s=c))(jnp.asarray(c_s))


def test_batch_equals_single_runs():
    cars = _cars([1000.0, 1500.0, 2500.0])
    batch = jh.simulate_ride_batch(cars, BUMP, SCENARIO, DEFAULT)  # the helper's own runs
    rtol = 0.0
    for i in range(3):
        design = jax.tree_util.tree_map(lambda x: x[i], cars)
        single = jh.simulate_ride(design, BUMP, SCENARIO, DEFAULT, throw=False)
        # batch and single: two solutions of one ride, each within its global-error bound
        # (helpers_batchsweep); the helper's rtol is relative to each field's max |single|:
        # the largest of the fields' bounds over their scales
        allowed = pair_allowances(single, jax.tree_util.tree_map(lambda x: x[i], batch),
                                  sensitivities(design, BUMP, SCENARIO), DEFAULT.rtol,
                                  DEFAULT.atol)  # fmt: skip
        for field, allow in allowed.items():
            rtol = max(rtol, allow / float(np.abs(np.asarray(getattr(single, field))).max()))
    jht.assert_batch_equals_single(cars, BUMP, SCENARIO, DEFAULT, rtol=rtol)


def test_batch_equals_single_fails_for_shared_steps_at_a_tight_tolerance():
    # shared steps (sized by the whole batch) are other steps than each design's own: the
    # solutions differ by the truncation error of different step sequences, of the order of
    # the solver tolerance 1e-8, far above rtol 1e-12 (rounding alone gives ~1e-16 per step)
    shared = dataclasses.replace(DEFAULT, batch_steps="shared")
    pattern = (r"batch and single runs differ:\n  design 0 of 3: q\[z_[su]\] at time index \d+ "
               r"\(t = [\d.]+ s\): batch -?[\d.e+-]+, single -?[\d.e+-]+, \|diff\| [\d.e+-]+ > "
               r"allowed [\d.e+-]+ \(rtol 1e-12 \* max\|single q\| 0.1\d+\)")
    with pytest.raises(AssertionError, match=pattern):
        jht.assert_batch_equals_single(_cars([1000.0, 1500.0, 2500.0]), BUMP, SCENARIO, shared,
                                       rtol=1e-12)  # fmt: skip


# ---------------------------------------------------------------- generalization bounds
def _static_tire_deflection():
    """(m_s + m_u) g / k_t [m] on a 20 x 20 grid of sprung mass and tire stiffness."""
    m_s, k_t = np.meshgrid(np.linspace(250.0, 400.0, 20), np.linspace(1.5e5, 2.5e5, 20))
    m_s, k_t = m_s.ravel(), k_t.ravel()
    return (m_s + 40.0) * jh.GRAVITY / k_t, {"m_s": m_s, "k_t": k_t}


def test_bound_holds_on_a_dense_sample():
    values, params = _static_tire_deflection()
    exact = 440.0 * jh.GRAVITY / 1.5e5  # the supremum, at the heaviest body on the softest tire
    # atol 1e-15 m: rounding of the sample at the corner against the closed form
    jht.assert_bound_holds(exact, values, params=params, atol=1e-15)


def test_bound_fails_and_reports_the_worst_sample():
    values, params = _static_tire_deflection()
    values[7] = np.nan  # a failed run counts against the claim
    pattern = (r"bound static deflection <= 0.027 violated by \d+ of 400 samples \(1 NaN\); "
               r"worst: sample 7 \(m_s = 305.263, k_t = 150000\) with static deflection nan "
               r"\(no value")
    with pytest.raises(AssertionError, match=pattern):
        jht.assert_bound_holds(0.027, values, params=params, what="static deflection")
    values[7] = 0.0
    pattern = (r"bound static deflection <= 0.027 violated by \d+ of 400 samples; worst: "
               r"sample 19 \(m_s = 400, k_t = 150000\) with static deflection 0.0287662, excess "
               r"1.766e-03 \(6.541e-02 of the bound\)")
    with pytest.raises(AssertionError, match=pattern):
        jht.assert_bound_holds(0.027, values, params=params, what="static deflection")
