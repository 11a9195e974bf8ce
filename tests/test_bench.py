"""The bench stand (seed 002): separation onset, amplitudes and traces against closed forms."""

import json
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr
from scipy.optimize import brentq

import jaxhaul as jh
from jaxhaul._analysis.bench import bench_run, bench_sweep, settle_time
from jaxhaul._analysis.bench_cli import parse_bench_config
from jaxhaul._config import ConfigError
from jaxhaul._vehicle.quarter_bench import QuarterBench

from .helpers import finite_difference_grad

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


@pytest.fixture(scope="module")
def sweep():
    return bench_sweep(CAR, AMPLITUDE, np.geomspace(0.5, 25.0, 24))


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


def test_separation_is_resolved_not_stepped_over():
    # a fast return onto the support inside one step would leave the wheel in free flight: the
    # separated fraction and the force must not change when steps and samples are halved
    f = 12.0
    settle = settle_time(CAR)
    base = bench_run(CAR, AMPLITUDE, f, settle, 5, 200)
    fine = bench_run(CAR, AMPLITUDE, f, settle, 5, 400,
                     jh.SolverSettings(rtol=1e-11, atol=1e-12))  # fmt: skip
    # one sample of 1000 (the coarser resolution) in the separated fraction
    assert float(base.separated_fraction) == pytest.approx(float(fine.separated_fraction),
                                                           abs=1.5e-3)  # fmt: skip
    np.testing.assert_allclose(base.tire_force, fine.tire_force[::2], rtol=0,
                               atol=1e-6 * float(np.max(fine.tire_force)))  # fmt: skip


@pytest.mark.parametrize("f", [
    3.0,  # below the onset (about 5 Hz)
    9.0,  # above it: the wheel lands and lifts off every period
])  # fmt: skip
def test_gradient_of_the_force_margin_wrt_damping_matches_finite_differences(f):
    # central difference: h = 0.5 N s/m gives truncation ~h^2 f''' and solver noise 1e-11/h;
    # the sampled minimum's argmin is piecewise constant in c_s. Measured: 1e-6 below onset,
    # 5e-8 above (steps ended at the contact changes, saltation at the damped landing, every
    # step stored), so 1e-5 relative
    assert _margin_gradient_error(f, contact_events=True) < 1e-5


def test_without_contact_events_the_gradient_above_onset_is_biased():
    # the check that the test above can fail: stepping over the damped tire's landings loses
    # the saltation term (the force jumps by c_t δ' there): 0.86 % measured
    assert _margin_gradient_error(9.0, contact_events=False) > 1e-3


def _margin_gradient_error(f, **settings):
    settle = settle_time(CAR)
    settings = jh.SolverSettings(rtol=1e-11, atol=1e-12, **settings)

    def margin(c_s):  # 3 periods at 100 samples: the cost of the test, not its accuracy
        car = QuarterBench(c_s=c_s, c_t=200.0)
        return bench_run(car, AMPLITUDE, f, settle, 3, 100, settings).force_margin

    margin = jax.jit(margin)  # one forward program for both differences (bench_run is eager)
    grad = float(jax.jit(jax.grad(margin))(1500.0))
    fd = finite_difference_grad(lambda c: float(margin(c)), 1500.0, 0.5)
    assert np.isfinite(grad)
    return abs(grad / fd - 1)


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
    # the support under the tire is the bench's motion A sin(2 pi f t)
    np.testing.assert_allclose(ds["road_height"].values[:, 0], 0.05 * np.sin(2 * np.pi * 9.0 * t),
                               atol=1e-12)  # fmt: skip
    assert float(ds["tire_force"].min()) == 0.0  # 9 Hz is above the onset: the wheel separates
    assert float(ds["liftoff_time"]) > 0.05 and float(ds["separated_time_r0"]) > 0.05
    assert 0.0 < float(ds["liftoff_onset"]) < 2.0
    assert main(["sweep", str(config), "--out", str(tmp_path / "sweep.nc"), "--quiet"]) == 0
    sweep = xr.open_dataset(tmp_path / "sweep.nc")
    assert sweep.sizes["design"] == 3 and np.all(sweep["status"].values == 0)
    assert np.all(sweep["liftoff_time"].values > 0.0)


def test_cli_prints_the_contract_json(tmp_path):
    config = tmp_path / "bench.toml"
    config.write_text(
        '[vehicle]\nmodel = "quarter-bench"\n'
        '[scenario]\namplitude = 0.05\nfrequencies = { range = [2.0, 9.0], points = 6 }\n'
    )
    out = subprocess.run([sys.executable, "-m", "jaxhaul", "bench", str(config), "--json",
                          "--plot", str(tmp_path / "plots")],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    for key in ("frequencies_hz", "min_force_ratio", "separated_fraction", "body_acc_amplitude",
                "body_disp_amplitude", "onset_hz"):  # fmt: skip
        assert key in report
    assert len(report["frequencies_hz"]) == 6
    assert report["onset_hz"] == pytest.approx(_closed_form_onset(QuarterBench()), rel=2e-4)
    assert (tmp_path / "plots" / "bench_traces.png").stat().st_size > 10_000


@pytest.mark.parametrize("law", ["factory", "skyhook", "groundhook"])
def test_adaptive_suspension_keeps_the_energy_balance(law):
    """ΔE + W_dissipated = W_road with the seed-002 elements on: progressive spring with a bump
    stop (engaged over the bump), adaptive damper and dry friction, the wheel lifting off."""
    from .test_energy import _balance, _ride_powers

    # s is measured from the spring-free length: the static compression is about 0.13 m here,
    # so a 0.16 m clearance engages the stop over the bump
    car = QuarterBench(c_s=500.0, c_max=4000.0, damper_law=law, control_width=0.05,
                       friction=150.0, friction_width=0.01, k_s3=1.0e5, bump_clearance=0.16,
                       bump_rate=1.0e5, c_t=80.0)  # fmt: skip
    road = jh.make_road(jh.CosineBump(0.1, 0.6, 1.0))
    scenario = jh.Scenario(speed=12.0, duration=1.5)
    system = jh.ride_system(car, road, scenario)
    x0, ok = jh.initial_state(car, road, scenario)
    assert bool(ok)
    ts = jnp.linspace(0.0, 1.5, 301)
    dE, w_diss, w_in = _balance(system, _ride_powers(system, system, lambda t, q, qd: (q, qd)),
                                x0, ts)  # fmt: skip
    sol = jh.simulate_ride(car, road, scenario)
    assert float(jnp.max(sol.suspension_compression)) > 0.16  # the bump stop is reached
    assert float(jnp.min(sol.tire_force)) == 0.0  # and the wheel lifts off
    scale = float(jnp.max(jnp.abs(w_in)))
    assert scale > 10.0
    assert float(jnp.min(jnp.diff(w_diss))) >= -1e-9 * scale  # every element dissipates
    # 1e-7 of the work scale, as for the plain models (tests/test_energy.py)
    np.testing.assert_allclose(dE + w_diss, w_in, rtol=0, atol=1e-7 * scale)
