"""The bench stand (seed 002): separation onset, amplitudes and traces against closed forms."""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr
from scipy.optimize import brentq

import jaxhaul as jh
from jaxhaul._analysis.bench import bench_run, bench_sweep, BENCH_SETTINGS, bench_settle_time
from jaxhaul._mechanics.euler_lagrange import normal_form
from jaxhaul._config.bench import parse_bench_config
from jaxhaul._config import ConfigError
from jaxhaul._vehicle.quarter_bench import QuarterBench, bench_speed, bench_support

from .helpers import cf_label_problems, compiles, finite_difference_grad
from .helpers_solver_bounds import EPS, fd_allowance, global_error, two_step_allowance

CAR = QuarterBench(c_t=200.0)  # tire damping on: force and R > R0 criteria differ slightly
AMPLITUDE = 0.05


def _linear_response(car, f):
    """Steady state of the linear (always in contact) quarter car on h = A sin(2 pi f t):
    complex amplitudes of (z_s, z_u) and of the dynamic tire force k_t (h - z_u) + c_t h' ..."""
    w = 2 * np.pi * f
    m = np.diag([float(car.m_s), float(car.m_u)])
    ks, cs, kt, ct = (float(car.k_s), float(car.c_s), float(car.k_t), float(car.c_t))
    k = np.array([[ks, -ks], [-ks, ks + kt]])
    c = np.array([[cs, -cs], [-cs, cs + ct]])
    rhs = np.array([0.0, kt + 1j * w * ct]) * AMPLITUDE
    z = np.linalg.solve(-(w**2) * m + 1j * w * c + k, rhs)
    force = (kt + 1j * w * ct) * (AMPLITUDE - z[1])
    return z, force


def _static_force(car):
    return (float(car.m_s) + float(car.m_u)) * float(jh.GRAVITY)


def _closed_form_onset(car):
    def margin(f):
        return 1.0 - abs(_linear_response(car, f)[1]) / _static_force(car)

    fs = np.geomspace(0.5, 25.0, 400)
    i = int(np.flatnonzero(np.array([margin(f) for f in fs]) <= 0)[0])
    return brentq(margin, fs[i - 1], fs[i], xtol=1e-12)


SWEEP_RANGE, SWEEP_POINTS = (0.5, 25.0), 24  # the CLI test below runs the same shapes


@pytest.fixture(scope="module")
def sweep():
    return bench_sweep(CAR, AMPLITUDE, np.geomspace(*SWEEP_RANGE, SWEEP_POINTS))


def test_separation_onset_matches_the_linear_closed_form(sweep):
    expected = _closed_form_onset(CAR)
    # Sources of error: the window minimum sampled at 200 points per period (the force minimum
    # is overestimated by up to 1 - cos(pi/200) = 1.2e-4 of the dynamic amplitude), residual
    # transients (1e-6) and rtol 1e-8. The margin's slope near onset is ~0.4 per Hz, so the
    # onset is good to ~3e-4 Hz: 2e-4 relative.
    assert sweep.onset_hz == pytest.approx(expected, rel=2e-4)
    assert 4.0 < expected < 7.0  # the test is about a real crossing inside the range


def test_below_onset_the_outputs_are_the_linear_steady_state(sweep):
    report = sweep.report()
    f0 = _static_force(CAR)
    assert report["static_tire_force"] == pytest.approx(f0, rel=1e-10)
    for i, f in enumerate(report["frequencies_hz"]):
        if f > 0.9 * sweep.onset_hz:
            break
        z, force = _linear_response(CAR, f)
        # sampled extrema of sinusoids: 1.2e-4 relative of the amplitude (see above), plus 1e-6
        assert report["min_force_ratio"][i] == pytest.approx(1 - abs(force) / f0, abs=2e-4)
        assert report["body_disp_amplitude"][i] == pytest.approx(abs(z[0]), rel=2e-4)
        assert report["body_acc_amplitude"][i] == pytest.approx(
            (2 * np.pi * f) ** 2 * abs(z[0]), rel=2e-4
        )
        assert report["separated_fraction"][i] == 0.0 and report["separated_fraction_r0"][i] == 0.0


def test_above_onset_the_wheel_separates_and_never_pulls(sweep):
    r = sweep.runs
    above = np.asarray(sweep.frequencies) > 1.1 * sweep.onset_hz
    assert np.all(np.asarray(r.separated_fraction)[above] > 0.05)
    assert np.all(np.asarray(r.min_force_ratio)[above] == 0.0)
    assert float(np.min(np.asarray(r.tire_force))) >= 0.0  # a tire transmits no tension
    assert np.all(np.asarray(r.status) == 0)


def test_another_design_and_amplitude_reuse_the_compiled_sweep(sweep):
    # the design's numbers, the amplitude and the settling time are traced: one program per
    # car structure and frequency count, however many designs a study sweeps
    with compiles() as compiled:
        other = bench_sweep(QuarterBench(c_t=200.0, c_s=1800.0), 0.04,
                            np.geomspace(*SWEEP_RANGE, SWEEP_POINTS))  # fmt: skip
    assert sum(compiled.values()) == 0, compiled
    assert np.all(np.asarray(other.runs.status) == 0)


def test_a_failed_frequency_is_masked_not_read_as_separated(sweep):
    # a step budget that the frequencies below the onset meet and those above it do not: the
    # failed runs' outputs are not results (their separated fraction read 1.0 once), so the
    # report gives null for them and the onset search leaves them out, saying so
    f = np.asarray(sweep.frequencies)
    steps = np.asarray(sweep.runs.num_steps)
    # the budget halfway between the most steps below the onset and the fewest above it: the
    # runs above fail on their accepted steps alone (max_steps counts the rejected ones too)
    low, high = steps[f < sweep.onset_hz].max(), steps[f > sweep.onset_hz].min()
    assert high > low
    budget = int((low + high) // 2)
    settings = dataclasses.replace(BENCH_SETTINGS, max_steps=budget)
    cut = bench_sweep(CAR, AMPLITUDE, f, settings=settings)
    failed = np.asarray(cut.runs.status) != 0
    assert failed.any() and not failed.all()  # the check is real
    assert np.all(failed[f > sweep.onset_hz])
    report = cut.report()
    for name in ("separated_fraction", "min_force_ratio", "body_acc_amplitude", "force_margin"):
        assert [v is None for v in report[name]] == list(failed), name
    assert all(report["separated_fraction"][i] == 0.0 for i in np.flatnonzero(~failed))
    # no bracket is left: no onset is claimed, and the notes say why
    assert cut.onset_hz is None
    assert any(f"{int(failed.sum())} frequencies failed" in note for note in cut.notes)


def test_separation_is_resolved_not_stepped_over():
    # a fast return onto the support inside one step would leave the wheel in free flight: the
    # separated fraction and the force must not change when steps and samples are halved.
    # Settling for MIN_SETTLE_PERIODS periods only (settle 0): a stepped-over return needs no
    # steady state to show
    f, settle, periods = 12.0, 0.0, 5
    fine_settings = jh.SolverSettings(rtol=1e-11, atol=1e-12)
    base = bench_run(CAR, AMPLITUDE, f, settle, periods, 200)
    fine = bench_run(CAR, AMPLITUDE, f, settle, periods, 400, fine_settings)
    assert int(base.status) == 0 and int(fine.status) == 0
    # each run's global error (damped: accepted steps x one step's local error, per state
    # component), summed: what the two may differ by
    error = _run_error(base, BENCH_SETTINGS) + _run_error(fine, fine_settings)
    e_z, e_v = float(error[1]), float(error[3])  # the wheel's height and rate
    # F = k_t δ + c_t δ' in contact (δ the support less z_u), 0 off: k_t e_z + c_t e_v, except
    # at samples within e_z of a landing (δ = 0), where the damped tire's force jumps
    e_force = float(CAR.k_t) * e_z + float(CAR.c_t) * e_v
    force_base, force_fine = np.asarray(base.tire_force), np.asarray(fine.tire_force)[::2]
    landing = np.abs(np.asarray(fine.wheel_support_distance)[::2]) <= e_z
    assert landing.sum() <= 2 * (periods + 1)  # at most a sample per switch: the check is real
    np.testing.assert_allclose(force_base[~landing], force_fine[~landing], rtol=0, atol=e_force)
    assert e_force < 1e-3 * float(np.max(force_fine))  # a missed return is a missed impulse
    # separated fraction (force <= 0 over the window's samples): on the common sample times
    # the two runs classify a sample differently only where it is ambiguous, within e_z of a
    # landing or a force within e_force of 0 in either run
    common = slice(0, periods * 200)
    ambiguous = landing | ((force_fine > 0) & (force_fine <= e_force)) | (
        (force_base > 0) & (force_base <= e_force))
    fine_mask = np.asarray(fine.tire_force)[: periods * 400] <= 0.0
    fine_common = float(np.mean(fine_mask[::2]))
    assert float(base.separated_fraction) == pytest.approx(
        fine_common, abs=ambiguous[common].sum() / (periods * 200) + 1e-15)
    # and the fine run's own fraction over twice the samples: each separated interval holds
    # c samples of it and floor or ceil(c / 2) of the common ones, so <= 1/2 sample an interval
    intervals = int(np.sum(np.diff(fine_mask.astype(int)) == 1) + fine_mask[0])
    assert intervals >= periods - 1  # the wheel separates about every period
    assert float(fine.separated_fraction) == pytest.approx(
        fine_common, abs=intervals / (periods * 400) + 1e-15)


def _run_error(run, settings):
    """The run's global-error bound per state component (z_s, z_u, ż_s, ż_u) from its own
    accepted steps and window states."""
    xs = np.concatenate([np.asarray(run.q), np.asarray(run.qd)], axis=1)
    return global_error(run.num_steps, settings.rtol, settings.atol, xs)


# central differences of the margin in c_s at 1500 N s/m; 3 periods at 100 samples and
# MIN_SETTLE_PERIODS periods of settling (settle 0): the cost of the test, not its accuracy
# (a derivative of the run needs no steady state). One compiled program per settings gives the
# run, the margin and its derivative, shared by both frequencies (traced) and the differences:
# reverse mode (jax.value_and_grad, the default adjoint) with events, forward mode (jax.jvp,
# adjoint "forward": the derivative of the same discrete solution) for the check without them
GRAD_C_S, GRAD_H = 1500.0, 0.5


def _margin_run(c_s, f, settings):
    return bench_run(QuarterBench(c_s=c_s, c_t=200.0), AMPLITUDE, f, 0.0, 3, 100, settings)


@eqx.filter_jit
def _margin_and_derivative(c_s, f, settings):
    """(margin, d margin / d c_s, run)."""
    if settings.adjoint == "forward":
        run, d_run = jax.jvp(lambda c: _margin_run(c, f, settings), (c_s,), (jnp.ones_like(c_s),))
        return run.force_margin, d_run.force_margin, run

    def margin_and_run(c):
        run = _margin_run(c, f, settings)
        return run.force_margin, run

    (margin, run), grad = jax.value_and_grad(margin_and_run, has_aux=True)(c_s)
    return margin, grad, run


def _margin_gradient_error(f, contact_events, adjoint="reverse"):
    """|grad / fd - 1| of the force margin and its allowance (`fd_allowance`), with the run."""
    # rtol 1e-11 / atol 1e-12: one step's local error in the margin (value_error below, from
    # these settings) over h |grad| must stay far below the 1e-4 the allowance is required to
    # meet; the allowance itself is derived from them, not fixed
    settings = jh.SolverSettings(rtol=1e-11, atol=1e-12, contact_events=contact_events,
                                 adjoint=adjoint)  # fmt: skip
    f = jnp.asarray(f)
    _, grad, run = _margin_and_derivative(jnp.asarray(GRAD_C_S), f, settings)
    grad = float(grad)
    fd = finite_difference_grad(
        lambda c: float(_margin_and_derivative(jnp.asarray(c), f, settings)[0]), GRAD_C_S, GRAD_H)
    assert np.isfinite(grad)
    # one step's local error in the margin (k_t δ + c_t δ') / F_static: sqrt(4) (rtol |x| +
    # atol) in z_u and ż_u, with |z| < 1 m (static compression 0.13 m, support 0.05 m, flights
    # of cm) and |ż| < 2π 20 Hz x 1 m (motions below 1 m at the support's frequency or the
    # wheel-hop mode's, ~10 Hz)
    e_z = 2 * (settings.rtol * 1.0 + settings.atol)
    e_v = 2 * (settings.rtol * 2 * np.pi * 20.0 + settings.atol)
    value_error = (float(CAR.k_t) * e_z + float(CAR.c_t) * e_v) / float(run.static_tire_force)
    return abs(grad / fd - 1), fd_allowance(GRAD_C_S, GRAD_H, grad, value_error), run


@pytest.mark.parametrize("f", [
    3.0,  # below the onset (about 5 Hz)
    9.0,  # above it: the wheel lands and lifts off every period
])  # fmt: skip
def test_gradient_of_the_force_margin_wrt_damping_matches_finite_differences(f):
    # the sampled minimum's argmin is piecewise constant in c_s; above onset steps end at the
    # contact changes (saltation at the damped landing, every step stored)
    error, allowed, run = _margin_gradient_error(f, contact_events=True)
    separates = float(run.separated_fraction) > 0.0
    assert separates == (f > 5.0) and (float(run.min_force_ratio) > 0.0) == (f < 5.0)
    assert allowed < 1e-4, allowed
    assert error < allowed, (error, allowed)


def test_without_contact_events_the_gradient_above_onset_is_biased():
    # the check that the test above can fail: stepping over the damped tire's landings loses
    # the saltation term (the force jumps by c_t δ' there): off by more than the allowance
    # the loss is the discrete solution's, so either mode shows it: forward mode compiles less
    error, allowed, _ = _margin_gradient_error(9.0, contact_events=False, adjoint="forward")
    assert error > allowed, (error, allowed)


def test_config_errors_name_the_field():
    base = {"vehicle": {"model": "quarter-bench"},
            "scenario": {"amplitude": 0.05, "frequencies": {"range": [1.0, 10.0], "points": 4}}}
    config = parse_bench_config(base)
    assert config.frequencies[0] == 1.0 and config.frequencies.size == 4
    np.testing.assert_allclose(np.diff(np.log(config.frequencies)), np.log(10.0) / 3)  # log
    bad = {**base, "scenario": {"amplitude": 0.05, "frequencies": {"range": [10.0, 1.0]}}}
    with pytest.raises(ConfigError, match=r"scenario.frequencies\] range"):
        parse_bench_config(bad)
    with pytest.raises(ConfigError, match="bench support is the road"):
        parse_bench_config({**base, "road": {"type": "flat"}})
    with pytest.raises(ConfigError, match="quarter-bench"):
        parse_bench_config({**base, "vehicle": {"model": "quarter-car"}})
    one = {"vehicle": {"model": "quarter-bench"}, "scenario": {"amplitude": 0.05, "frequency": 9.0}}
    with pytest.raises(ConfigError, match="remove the \\[road\\] table"):
        jh.parse_config({**one, "road": {"type": "flat"}})
    with pytest.raises(ConfigError, match="frequencies is for `jaxhaul bench`"):
        jh.parse_config({**one, "scenario": base["scenario"]})
    with pytest.raises(ConfigError, match="frequency must be > 0"):
        jh.parse_config({**one, "scenario": {"amplitude": 0.05, "frequency": 0.0}})
    # the hard switch: a structure of the bench's damper, read from [vehicle]
    on_off = {**one, "vehicle": {"model": "quarter-bench", "damper_law": "skyhook",
                                 "control_switch": "on-off", "params": {"control_rate": 500.0}}}
    vehicle = jh.parse_config(on_off).vehicle
    assert vehicle.control_switch == "on-off" and float(vehicle.control_rate) == 500.0
    with pytest.raises(ConfigError, match="control_switch must be one of"):
        jh.parse_config({**one, "vehicle": {"model": "quarter-bench", "control_switch": "hard"}})
    with pytest.raises(ConfigError, match="control_switch: model 'quarter-car' has no on-off"):
        jh.parse_config({"vehicle": {"model": "quarter-car", "control_switch": "on-off"}})


def test_simulate_and_sweep_run_the_bench_at_one_support_motion(tmp_path):
    from jaxhaul._cli import main

    config = tmp_path / "bench_run.toml"
    config.write_text(
        '[vehicle]\nmodel = "quarter-bench"\n'
        '[scenario]\namplitude = 0.05\nfrequency = 9.0\nduration = 2.0\nsave_every = 0.002\n'
        '[sweep]\nplan = "grid"\n[sweep.params]\nc_s = { range = [1000.0, 3000.0], points = 3 }\n'
    )
    assert main(["simulate", str(config), "--out", str(tmp_path / "run.nc")]) == 0
    ds = xr.open_dataset(tmp_path / "run.nc")
    t = ds["time"].values
    # the support under the tire is the bench's motion A sin(2 pi f t): the same function
    # rounded differently; the phase 2 pi f t (up to 2 pi 9 x 2 s) is a product of three
    # factors (3 eps of itself, either way), and A sin is A-Lipschitz, plus eps A for the sine
    # and the product by A in each
    eps = np.finfo(float).eps
    np.testing.assert_allclose(ds["road_height"].values[:, 0], 0.05 * np.sin(2 * np.pi * 9.0 * t),
                               atol=0.05 * eps * (6 * 2 * np.pi * 9.0 * 2.0 + 4))  # fmt: skip
    assert float(ds["tire_force"].min()) == 0.0  # 9 Hz is above the onset: the wheel separates
    assert float(ds["liftoff_time"]) > 0.05 and float(ds["separated_time_r0"]) > 0.05
    assert 0.0 < float(ds["liftoff_onset"]) < 2.0
    assert main(["sweep", str(config), "--out", str(tmp_path / "sweep.nc"), "--quiet"]) == 0
    sweep = xr.open_dataset(tmp_path / "sweep.nc")
    assert sweep.sizes["design"] == 3 and np.all(sweep["status"].values == 0)
    assert np.all(sweep["liftoff_time"].values > 0.0)


def test_cli_prints_the_contract_json(tmp_path, capsys, sweep):
    # in-process (`jaxhaul._cli.main`), over the sweep fixture's frequency count: the batched
    # program compiled for the fixture (same car structure and shapes) runs this one too
    from jaxhaul._cli import main

    config = tmp_path / "bench.toml"
    config.write_text(
        '[vehicle]\nmodel = "quarter-bench"\n[scenario]\namplitude = 0.05\n'
        f"frequencies = {{ range = [{SWEEP_RANGE[0]}, {SWEEP_RANGE[1]}], points = {SWEEP_POINTS} }}\n"
    )
    out = tmp_path / "bench.nc"
    assert main(["bench", str(config), "--json", "--plot", str(tmp_path / "plots"),
                 "--out", str(out)]) == 0  # fmt: skip
    report = json.loads(capsys.readouterr().out)
    import xarray as xr

    with xr.open_dataset(out) as ds:  # the netCDF form: the outputs over the frequencies
        assert cf_label_problems(ds) == []
        np.testing.assert_array_equal(ds.frequency.values, report["frequencies_hz"])
        np.testing.assert_array_equal(ds.min_force_ratio.values, report["min_force_ratio"])
        assert float(ds.onset_hz) == report["onset_hz"] and ds.onset_hz.attrs["units"] == "Hz"
    for key in ("frequencies_hz", "min_force_ratio", "separated_fraction", "body_acc_amplitude",
                "body_disp_amplitude", "onset_hz"):  # fmt: skip
        assert key in report
    assert len(report["frequencies_hz"]) == SWEEP_POINTS
    # the onset's error budget: see test_separation_onset_matches_the_linear_closed_form
    assert report["onset_hz"] == pytest.approx(_closed_form_onset(QuarterBench()), rel=2e-4)
    assert (tmp_path / "plots" / "bench_traces.png").stat().st_size > 10_000


@pytest.mark.parametrize("law, switch", [
    ("factory", "smooth"), ("skyhook", "smooth"), ("groundhook", "smooth"), ("skyhook", "on-off"),
])  # fmt: skip
def test_adaptive_suspension_keeps_the_energy_balance(law, switch):
    """ΔE + W_dissipated = W_road with the seed-002 elements on: progressive spring with a bump
    stop (engaged over the bump), adaptive damper and dry friction, the wheel lifting off; the
    on-off damper's control as the ride system resolves it (`switch_controls`)."""
    from .test_energy import _balance, _check_balance, _ride_powers

    # s is measured from the spring-free length: the static compression is about 0.13 m here,
    # so a 0.16 m clearance engages the stop over the bump
    car = QuarterBench(c_s=500.0, c_max=4000.0, damper_law=law, control_width=0.05,
                       friction=150.0, friction_width=0.01, k_s3=1.0e5, bump_clearance=0.16,
                       bump_rate=1.0e5, c_t=80.0, control_switch=switch)  # fmt: skip
    road = jh.make_road(jh.CosineBump(0.1, 0.6, 1.0))
    scenario = jh.Scenario(speed=12.0, duration=1.5)
    system = jh.ride_system(car, road, scenario)
    x0, ok = jh.initial_state(car, road, scenario)
    assert bool(ok)
    ts = jnp.linspace(0.0, 1.5, 301)
    balance = _balance(system, _ride_powers(system, system, lambda t, q, qd: (q, qd)), x0, ts)
    w_diss, w_in = balance.w_diss, balance.w_in
    q, qd = np.split(balance.x, 2, axis=1)  # the balance's own run
    assert float(jnp.max(jax.vmap(car.suspension_compression)(q))) > 0.16  # the stop is reached
    assert float(jnp.min(jax.vmap(system.tire_forces)(ts, q, qd))) == 0.0  # the wheel lifts off
    scale = float(np.max(np.abs(w_in)))
    assert scale > 10.0
    # every element dissipates: W_diss never decreases by more than the error bounds of two
    # of its samples (`_balance`)
    assert float(np.min(np.diff(w_diss))) >= -2 * balance.w_diss_error
    # the solver's bound on ΔE + W_diss - W_in, as for the plain models (tests/test_energy.py)
    _check_balance(balance, scale)


# -- the on-off damper (Karnopp's hard switch, `control_switch = "on-off"`): the skyhook corner
# of docs/bench.md (c_s = 200, c_max = 10000 N s/m) on the 50 mm bench
ON_OFF = QuarterBench(c_s=200.0, c_max=10000.0, damper_law="skyhook", control_switch="on-off")


def _switch_rate(system, t, x, u):
    """ġ at state x with the on-off damper's control held at u, from that system's own
    accelerations (the test's, not `switch_controls`'s)."""
    held = dataclasses.replace(system, switch_control=jnp.full(1, u))
    n = system.n_dof
    qdd = normal_form(held)(t, x)[n:]
    return jax.jvp(system.vehicle.switch_guards, (x[:n], x[n:]), (x[n:], qdd))[1][0]


def test_the_on_off_skyhook_slides_with_its_equivalent_control():
    # at 2 Hz the body comes to rest in the sky while the support moves: where the hard side
    # drives g = −ż_s ṡ down and the soft side drives it up, the control is Filippov's
    # equivalent control with the layer's restoring rate: ġ = −α g exactly
    run = bench_run(ON_OFF, AMPLITUDE, 2.0, 0.0, 3, 100)
    assert int(run.status) == 0
    system = jh.ride_system(ON_OFF, bench_support(AMPLITUDE),
                            jh.Scenario(speed=bench_speed(jnp.asarray(2.0))))  # fmt: skip
    xs = jnp.concatenate([run.q, run.qd], axis=1)
    n = system.n_dof

    def check(t, x):
        soft, stiff = _switch_rate(system, t, x, 0.0), _switch_rate(system, t, x, 1.0)
        u, in_layer = system.switch_controls(t, x[:n], x[n:])
        g = ON_OFF.switch_guards(x[:n], x[n:])[0]
        rate = _switch_rate(system, t, x, u[0])
        # the terms ġ = −(z̈_s ṡ + ż_s s̈) is summed from, at their largest (u = 1): each
        # acceleration's force terms in absolute value (spring, damper at c_max, tire, weight)
        z, zd = x[:n], x[n:]
        s_, sd = z[1] - z[0], zd[1] - zd[0]
        inner = jnp.abs(ON_OFF.k_s * s_) + jnp.abs(ON_OFF.c_max * sd)
        body = (inner + ON_OFF.m_s * jh.GRAVITY) / ON_OFF.m_s
        wheel = (inner + jnp.abs(system.tire_forces(t, z, zd)[0])
                 + ON_OFF.m_u * jh.GRAVITY) / ON_OFF.m_u  # fmt: skip
        terms = jnp.abs(sd) * body + jnp.abs(zd[0]) * (body + wheel)
        return soft, stiff, in_layer[0], g, rate, terms

    soft, stiff, in_layer, g, rate, terms = map(np.asarray,
                                                jax.jit(jax.vmap(check))(run.ts, xs))  # fmt: skip
    sliding = in_layer & (soft > 0) & (stiff < 0)
    assert sliding.sum() >= 10  # the check is real: samples inside the sliding layer
    # ġ is affine in u, so the identity is exact in real arithmetic. In floats: each of the
    # three ġ evaluations (the test's at u, the control's at 0 and 1) rounds each force term
    # formed by autodiff of Π, D and Q (≤ 10 operations), the division by the mass, the
    # products with the rates and their sum: ≤ 25 eps of `terms`; α g adds the control's own
    # few roundings of the same terms. 4 x 25 eps x terms
    alpha = float(ON_OFF.control_rate)
    scale = np.abs(soft) + np.abs(stiff)
    assert np.all(np.abs(rate + alpha * g)[sliding] <= 100 * EPS * terms[sliding])
    # and the body is held: in the layer 0 < α g + a < a + b (the layer's definition, a =
    # ġ(0), b = −ġ(1) while sliding), so |g| = |ż_s ṡ| < (|ġ(0)| + |ġ(1)|) / α
    assert np.all(np.abs(g[sliding]) <= scale[sliding] / alpha)


ON_OFF_SETTINGS = dataclasses.replace(BENCH_SETTINGS, rtol=1e-10, atol=1e-12, adjoint="forward")


@eqx.filter_jit
def _on_off_end_state(c_max):
    """(d/dc_max of (z_s, z_u, ż_s) at the end of 3 periods at 2 Hz, (those, run)) by forward
    mode (the smaller program; the layer's control is the same in either mode)."""

    def end(c):
        run = bench_run(dataclasses.replace(ON_OFF, c_max=c), AMPLITUDE, 2.0, 0.0, 3, 100,
                        ON_OFF_SETTINGS)  # fmt: skip
        outputs = jnp.stack([run.q[-1, 0], run.q[-1, 1], run.qd[-1, 0]])
        return outputs, (outputs, run)

    return jax.jacfwd(end, has_aux=True)(c_max)


def test_gradient_through_the_on_off_skyhook_matches_central_differences():
    # through the sliding layers (u clipped at its edges: continuous, kinked) the derivative
    # of the end state in c_max against central differences at h and 10 h
    # (`two_step_allowance`). The noise: at the layer's kinks a change of c_max changes many
    # of the error control's decisions, not one (the differences at h and 10 h differ by
    # 1.2e-4 relative, 40 local errors over h), so each evaluation is bounded by the run's
    # global error instead (`global_error`, rtol 1e-10)
    c_max, h = 10000.0, 100.0
    jac, (_, run) = _on_off_end_state(jnp.asarray(c_max))
    assert int(run.status) == 0

    def fd(step):
        up = _on_off_end_state(jnp.asarray(c_max + step))[1][0]
        down = _on_off_end_state(jnp.asarray(c_max - step))[1][0]
        return np.asarray(up - down) / (2 * step)

    fd_h, fd_10h = fd(h), fd(10 * h)
    xs = np.concatenate([np.asarray(run.q), np.asarray(run.qd)], axis=1)
    e = global_error(run.num_steps, ON_OFF_SETTINGS.rtol, ON_OFF_SETTINGS.atol, xs)
    for k, (name, index) in enumerate((("z_s", 0), ("z_u", 1), ("z_s rate", 2))):
        grad = float(jac[k])
        allowed = two_step_allowance(grad, float(fd_h[k]), float(fd_10h[k]), h, float(e[index]))
        assert allowed < 1e-2, (name, allowed)  # the allowance itself small: a real check
        assert abs(grad / fd_h[k] - 1) < allowed, (name, grad, fd_h[k], allowed)


def test_the_on_off_skyhook_corner_needs_few_steps():
    # a logistic switch of width w has a layer whose explicit step is ~ w²: at 10 Hz the
    # skyhook corner with w = 0.01 m/s took 753264 steps for the bench's settle and window
    # (docs/bench.md, measured); the on-off switch's layer has the rate α alone
    settle = bench_settle_time(ON_OFF)
    assert settle > 40.0  # the lightly damped passive corner's 1e-6 settling: 425 periods
    settings = dataclasses.replace(BENCH_SETTINGS, max_steps=100_000)
    run = bench_run(ON_OFF, AMPLITUDE, 10.0, settle, 5, 200, settings)
    assert int(run.status) == 0  # within the 1e5 steps
    assert float(run.separated_fraction) > 0.1  # the wheel leaves the support at 10 Hz


def test_console_script_runs_the_bench(tmp_path):
    """`jaxhaul bench` as a user runs it: the installed console script, in a process of its own
    (the numbers are checked in-process above); two frequencies, a short settle."""
    config = tmp_path / "bench.toml"
    config.write_text('[vehicle]\nmodel = "quarter-bench"\n[scenario]\namplitude = 0.05\n'
                      "frequencies = { range = [3.0, 9.0], points = 2 }\nsettle = 0.5\n"
                      "periods = 2\nsamples_per_period = 50\n")  # fmt: skip
    script = Path(sys.executable).parent / "jaxhaul"  # what installing the package puts there
    out = subprocess.run([str(script), "bench", str(config), "--json"], capture_output=True,
                         text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["frequencies_hz"] == [3.0, 9.0] and all(s == 0 for s in report["status"])
    assert report["separated_fraction"][1] > 0.0  # 9 Hz is above the onset (about 5 Hz)
