"""Ride metrics: exact values on synthetic records, gradients through the solver, batches,
lift-off, and damper energy against an independent integration."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import jaxhaul as jh
from jaxhaul._analysis.metrics import (
    any_liftoff_time,
    dissipated_energy,
    dynamic_load_coefficient,
    liftoff_count,
    liftoff_time,
    peak,
    ride_metrics,
    rms,
    suspension_travel,
)

SETTINGS = jh.SolverSettings(rtol=1e-10, atol=1e-12)
SCENARIO = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)
SMALL_BUMP = jh.make_road(jh.CosineBump(0.02, 1.0, 2.0))  # the wheel stays on the road
FLIGHT_BUMP = jh.make_road(jh.CosineBump(0.12, 0.5, 2.0))  # at 15 m/s the wheel flies
INTEGER_METRICS = ("liftoff_count",)
CONTRACT = ("body_acc_rms", "body_acc_peak", "tire_force_min", "tire_force_max", "liftoff_time",
            "suspension_travel_max", "energy_dissipated")  # fmt: skip


@eqx.filter_jit
def _metrics(car, road, scenario):
    return ride_metrics(jh.simulate_ride(car, road, scenario, SETTINGS), car)


def _float_metrics(c_s, road, scenario):
    metrics = _metrics(jh.QuarterCar(c_s=c_s), road, scenario)
    return {k: v for k, v in metrics.items() if k not in INTEGER_METRICS}


_jacobian = eqx.filter_jit(jax.jacrev(_float_metrics))


def test_metrics_on_a_synthetic_record():
    dt = 0.1
    force = jnp.array([[5.0, 5.0], [0.0, 6.0], [0.0, 4.0], [3.0, 0.0], [0.0, 5.0], [2.0, 5.0]])
    assert [int(n) for n in liftoff_count(force)] == [2, 1]
    # trapezoid on the off-ground indicator (each change placed mid-interval): tire 0 is off at
    # samples 1-2 and 4 -> (1/2 + 1 + 1/2) + (1/2 + 1/2) = 3 dt; tire 1 at sample 3 -> 1 dt;
    # any tire: samples 1-4 -> 4 dt. Exact sums of tenths: rounding only (1e-14).
    np.testing.assert_allclose(liftoff_time(force, dt), [0.3, 0.1], rtol=1e-14)
    np.testing.assert_allclose(any_liftoff_time(force, dt), 0.4, rtol=1e-14)
    s = jnp.array([[0.1], [0.13], [0.05], [0.1]])  # static 0.1: +0.03 compression, 0.05 extension
    compression, extension, travel = suspension_travel(s)
    extremes = [compression[0], extension[0], travel[0]]
    np.testing.assert_allclose(extremes, [0.03, 0.05, 0.05], rtol=1e-12)
    t = jnp.arange(400) * 0.01  # 4 s, whole periods of 2 Hz: mean and std of a sine are exact
    f = 1000.0 + 300.0 * jnp.sin(2 * jnp.pi * 2.0 * t)
    np.testing.assert_allclose(dynamic_load_coefficient(f[:, None], jnp.array([1000.0])),
                               [0.3 / math.sqrt(2)], rtol=1e-12)  # fmt: skip
    np.testing.assert_allclose(rms(f - 1000.0), 300.0 / math.sqrt(2), rtol=1e-12)
    values = jnp.array([[1.0, 0.5], [-3.0, 0.2], [2.0, -0.7]])
    np.testing.assert_allclose(peak(values), [3.0, 0.7], rtol=0)


def test_ride_metrics_has_the_contract_variables_as_scalars():
    metrics = _metrics(jh.QuarterCar(), SMALL_BUMP, SCENARIO)
    assert set(CONTRACT) <= set(metrics)
    assert all(jnp.shape(v) == () for v in metrics.values())
    assert jnp.issubdtype(metrics["liftoff_count"].dtype, jnp.integer)
    assert int(metrics["liftoff_count"]) == 0 and float(metrics["liftoff_time"]) == 0.0
    assert float(metrics["tire_force_min"]) > 0.0
    # a ride run starts at rest: Wk can only lower this record's RMS a little (|Wk| ≤ 1.06)
    rms_, wk_rms = float(metrics["body_acc_rms"]), float(metrics["iso2631_wk_rms"])
    assert 0.5 * rms_ < wk_rms < 1.1 * rms_


def test_gradients_of_every_float_metric_match_central_differences():
    c_s, h = 1500.0, 1.0
    grads = _jacobian(c_s, SMALL_BUMP, SCENARIO)
    plus = _float_metrics(c_s + h, SMALL_BUMP, SCENARIO)
    minus = _float_metrics(c_s - h, SMALL_BUMP, SCENARIO)
    for name, grad in grads.items():
        if name == "liftoff_onset":  # NaN: nothing lifts off on this bump; its gradient is 0
            assert np.isnan(float(plus[name])) and float(grad) == 0.0
            continue
        fd = (float(plus[name]) - float(minus[name])) / (2 * h)
        # rtol 1e-4: central-difference truncation ~ (h/c_s)² = 4e-7 (the metrics vary on the
        # scale c_s), and the solver's noise: the runs at c_s ± h take the same steps (no event
        # or lift-off to flip a decision), so their errors e differ by a smooth function of c_s
        # and add e'(c_s) ~ e / c_s to the difference quotient: the global error's relative
        # size, <= 2 N rtol = 2e-7 per 1e3 accepted steps, of the derivative's scale metric/c_s.
        # The peaks and extremes keep their argmax sample over ±h (no lift-off on this bump), so
        # they are smooth there too. atol for the metrics that are constant in c_s (tire damper
        # energy with c_t = 0: rounding-level values; lift-off times: 0).
        np.testing.assert_allclose(grad, fd, rtol=1e-4, atol=1e-12, err_msg=name)
    assert float(grads["energy_dissipated"]) != 0.0 and float(grads["iso2631_wk_rms"]) != 0.0


def test_liftoff_is_detected_and_gradients_stay_finite_through_it():
    flight = jh.Scenario(speed=15.0, duration=1.5, save_every=0.005)
    metrics = _metrics(jh.QuarterCar(), FLIGHT_BUMP, flight)
    assert float(metrics["tire_force_min"]) == 0.0  # the wheel really leaves the road
    assert int(metrics["liftoff_count"]) >= 1 and float(metrics["liftoff_time"]) > 0.0
    # the quarter car has one tire: both lift-off times agree exactly
    assert float(metrics["liftoff_time_total"]) == float(metrics["liftoff_time"])
    grads = _jacobian(1500.0, FLIGHT_BUMP, flight)
    assert all(np.isfinite(float(g)) for g in grads.values())
    small = _metrics(jh.QuarterCar(), jh.make_road(jh.CosineBump(0.01, 0.5, 2.0)), flight)
    assert int(small["liftoff_count"]) == 0 and float(small["liftoff_time"]) == 0.0


def test_vmap_over_a_batch_equals_per_design_metrics():
    c_s = jnp.array([800.0, 1500.0, 3000.0])
    cars = eqx.filter_vmap(lambda c: jh.QuarterCar(c_s=c))(c_s)
    batch = jh.simulate_ride_batch(cars, SMALL_BUMP, SCENARIO, SETTINGS)
    batched = jax.jit(jax.vmap(lambda s: ride_metrics(s, jh.QuarterCar())))(batch)
    single = jax.jit(lambda s: ride_metrics(s, jh.QuarterCar()))
    assert all(v.shape == (3,) for v in batched.values())
    steps = int(jnp.max(batch.num_steps))
    bound = 4 * steps * SETTINGS.rtol
    stiffness = float(jh.QuarterCar().k_t / jh.QuarterCar().m_u)  # [1/s²]
    assert bound < 1e-5  # the check stays far below a design's effect (c_s x2: tens of %)
    for i, c in enumerate(c_s):
        one = single(jax.tree_util.tree_map(lambda x: x[i], batch))
        alone = _metrics(jh.QuarterCar(c_s=c), SMALL_BUMP, SCENARIO)
        for name in batched:
            # the same samples: vmap of the metrics changes only the op order (1e-12)
            np.testing.assert_allclose(
                batched[name][i], one[name], rtol=1e-12, atol=1e-12, err_msg=name
            )
            # a separate solve: vmap may flip step decisions, so batch and single runs are not
            # bitwise equal; each is within its global bound of the exact solution (per step
            # sqrt(4) (rtol |x| + atol), summed over the N accepted steps of this damped run),
            # so they differ by at most 2 x 2 N rtol relative, plus the atols, 2 x 2 N atol in
            # the states, which reach the accelerations through at most k_t / m_u (the tire
            # forces and travels take them within the rtol term: k_t 4 N atol << 4 N rtol F)
            np.testing.assert_allclose(batched[name][i], alone[name], rtol=bound,
                                       atol=4 * steps * SETTINGS.atol * stiffness,
                                       err_msg=name)  # fmt: skip


def _reference_dissipation(car, height, length, position, speed, duration):
    """Hand-derived bilateral quarter car with the dissipated energies as extra states (scipy)."""
    g = jh.GRAVITY
    names = ("m_s", "m_u", "k_s", "k_t", "c_s", "c_t")
    ms, mu, ks, kt, cs, ct = (float(getattr(car, n)) for n in names)

    def road(t):
        u = (speed * t - position) / length
        inside = 0.0 <= u <= 1.0
        h = 0.5 * height * (1 - np.cos(2 * np.pi * u)) if inside else 0.0
        hd = 0.5 * height * 2 * np.pi / length * speed * np.sin(2 * np.pi * u) if inside else 0.0
        return h, hd

    def rhs(t, y):
        zs, zu, vs, vu = y[:4]
        h, hd = road(t)
        f_s = ks * (zu - zs) + cs * (vu - vs)
        f_t = kt * (h - zu) + ct * (hd - vu)
        powers = [cs * (vu - vs) ** 2, ct * (hd - vu) ** 2]
        return [vs, vu, f_s / ms - g, (f_t - f_s) / mu - g, *powers]

    zu0 = -(ms + mu) * g / kt
    y = np.array([zu0 - ms * g / ks, zu0, 0.0, 0.0, 0.0, 0.0])  # static equilibrium
    t_on, t_off = position / speed, (position + length) / speed
    for a, b in ((0.0, t_on), (t_on, t_off), (t_off, duration)):  # split at the road's kinks
        y = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-13, atol=1e-15).y[:, -1]
    return y[4], y[5]


def test_energy_dissipated_matches_an_independent_integration_and_converges():
    car = jh.QuarterCar(tire_contact="bilateral", c_t=200.0)
    scenario = jh.Scenario(speed=10.0, duration=0.4, save_every=0.001)  # ends mid-oscillation
    road = jh.make_road(jh.CosineBump(0.05, 1.0, 2.0))
    solution = jh.simulate_ride(car, road, scenario, SETTINGS)
    metrics = ride_metrics(solution, car)
    e_susp, e_tire = _reference_dissipation(car, 0.05, 1.0, 2.0, 10.0, 0.4)
    power = jnp.concatenate([solution.suspension_power, solution.tire_damper_power], axis=1)
    # Allowance from the run itself: (1) quadrature. A rule that converges (error(2 dt) >=
    # 2 error(dt), order >= 1; checked below to be ~4) has error(dt) <= |S(2 dt) - S(dt)|, the
    # same samples integrated at both spacings. (2) the samples: each accepted step keeps the
    # local error below sqrt(4) (atol + rtol |x|), summed over N steps (damped: no
    # amplification) that is <= 2 N rtol relative on the velocities (atol 1e-12 is below rtol
    # |v| wherever c v^2 contributes), i.e. 4 N rtol on the powers c v^2. (3) the reference:
    # DOP853 at rtol 1e-13 on the same equations, 1e-12 relative.
    steps = int(solution.num_steps)
    for k, (got, ref) in enumerate([(metrics["energy_dissipated_suspension"], e_susp),
                                    (metrics["energy_dissipated_tire"], e_tire)]):  # fmt: skip
        coarse = float(dissipated_energy(power[::2, k:k + 1], 0.002, "simpson")[0])
        fine = float(dissipated_energy(power[:, k:k + 1], 0.001, "simpson")[0])
        allowance = abs(coarse - fine) + (4 * steps * SETTINGS.rtol + 1e-12) * abs(ref)
        np.testing.assert_allclose(got, ref, rtol=0, atol=allowance)
        assert allowance < 1e-4 * abs(ref)  # a check that can fail: far below a wrong c or v²
    # the total is the sum of the parts (rounding)
    np.testing.assert_allclose(metrics["energy_dissipated"],
                               metrics["energy_dissipated_suspension"]
                               + metrics["energy_dissipated_tire"], rtol=1e-14)  # fmt: skip

    def error(rule, step):
        energy = jnp.sum(dissipated_energy(power[::step], 0.001 * step, rule))
        return abs(float(energy) / (e_susp + e_tire) - 1)

    # observed orders (dt = 2 ms -> 1 ms): trapezoid 2.0, Simpson 4.1; ±0.5 as for solver orders
    assert abs(math.log2(error("trapezoid", 2) / error("trapezoid", 1)) - 2) < 0.5
    assert abs(math.log2(error("simpson", 2) / error("simpson", 1)) - 4) < 0.5
    assert error("simpson", 1) < 0.01 * error("trapezoid", 1)


def _synthetic_solution(ts):
    n = ts.shape[0]
    z1, z2 = jnp.zeros((n, 1)), jnp.zeros((n, 2))
    return jh.RideSolution(ts, z2, z2, z2, z1 + 1.0, z1, z1, z1, z1, z1,
                           status=jnp.array(0), num_steps=jnp.array(0))  # fmt: skip


def test_non_uniform_save_times_are_refused():
    ts = jnp.linspace(0.0, 1.0, 11)
    assert float(ride_metrics(_synthetic_solution(ts), jh.QuarterCar())["body_acc_rms"]) == 0.0
    with pytest.raises(Exception, match="uniformly spaced save times"):
        ride_metrics(_synthetic_solution(ts.at[5].add(1e-3)), jh.QuarterCar())
    with pytest.raises(ValueError, match="at least 3 saved times"):
        ride_metrics(_synthetic_solution(ts[:2]), jh.QuarterCar())


def test_separation_intervals_onset_and_r0_time_on_a_known_record():
    from jaxhaul._analysis.metrics import liftoff_onset, separation_intervals

    ts = np.arange(8) * 0.1
    force = np.array([[1, 1], [0, 1], [0, 1], [1, 0], [1, 0], [1, 1], [0, 1], [0, 1]], float)
    # tire 0 off at samples 1-2 and 6-7 (open at the end), tire 1 at samples 3-4
    intervals = separation_intervals(ts, force)
    assert [i for i, _, _ in intervals] == [0, 1, 0]
    np.testing.assert_allclose([(a, b) for _, a, b in intervals],
                               [(0.1, 0.3), (0.3, 0.5), (0.6, 0.7)])  # fmt: skip
    assert float(liftoff_onset(jnp.asarray(ts), jnp.asarray(force))) == pytest.approx(0.1)
    assert np.isnan(float(liftoff_onset(jnp.asarray(ts), jnp.ones((8, 2)))))


def test_metrics_without_a_gradient_are_marked_and_refused_as_objectives():
    from jaxhaul._analysis.metrics import (DIFFERENTIABLE_METRICS, metric_attributes,
                                           METRIC_UNITS, NON_DIFFERENTIABLE_METRICS)  # fmt: skip

    # every metric counted from the saved samples, and nothing else
    assert set(NON_DIFFERENTIABLE_METRICS) == {"liftoff_count", "liftoff_time",
                                               "liftoff_time_total", "liftoff_onset",
                                               "separated_time_r0"}  # fmt: skip
    assert set(DIFFERENTIABLE_METRICS) | set(NON_DIFFERENTIABLE_METRICS) == set(METRIC_UNITS)
    attrs = metric_attributes("liftoff_time")
    assert attrs["units"] == "s" and attrs["differentiable"] == "false"
    assert "piecewise constant" in attrs["gradient_note"]
    assert metric_attributes("energy_dissipated")["differentiable"] == "true"
    with pytest.raises(ValueError, match="objective 'liftoff_onset' has no gradient"):
        jh.TuneProblem(vehicle=jh.QuarterCar(), roads=jh.make_road(jh.FlatProfile()),
                       scenario=jh.Scenario(duration=0.1), params={"c_s": (1e3, 2e3)},
                       objective="liftoff_onset")  # fmt: skip
