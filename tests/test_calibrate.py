"""Calibration (`jaxhaul._analysis.calibrate`, `jaxhaul calibrate`): round trip on synthetic
data, coverage of the Gauss-Newton standard errors, identifiability warnings, CLI and config."""

import json

import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._analysis.calibrate import (
    CalibrationProblem, gauss_newton_statistics, identifiability_warnings,
)  # fmt: skip
from jaxhaul._config.calibrate import parse_calibrate_config, read_data_csv
from jaxhaul._config import ConfigError

from .helpers import cf_label_problems, study_file

TRUE = {"c_s": 1500.0, "k_s": 2.0e4}
SIGMA = np.array([0.2, 100.0])  # body acc [m/s²] ~10% of its std (2.0), tire force [N] ~11% (900)
OUTPUTS = ["body_acc", "tire_force:tire"]


@pytest.fixture(scope="module")
def truth():
    car = jh.QuarterCar(**TRUE)
    road = jh.make_road(jh.CosineBump(0.05, 1.0, 2.0))
    scenario = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)
    sol = jh.simulate_ride(car, road, scenario)
    ts = np.asarray(sol.ts)[::4]  # data every 0.02 s: the model grid is 4x finer
    clean = np.stack([np.asarray(sol.qdd)[::4, 0], np.asarray(sol.tire_force)[::4, 0]], axis=1)
    problem = CalibrationProblem(car, road, scenario, params=["c_s", "k_s"], outputs=OUTPUTS)
    return {"car": car, "road": road, "scenario": scenario, "ts": ts, "clean": clean,
            "problem": problem}  # fmt: skip


def _noisy(truth, seed):
    rng = np.random.default_rng(seed)
    return truth["clean"] + rng.normal(size=truth["clean"].shape) * SIGMA


def test_round_trip(truth):
    result = truth["problem"].fit(truth["ts"], _noisy(truth, 0), noise=SIGMA,
                                  initial={"c_s": 1000.0, "k_s": 3.0e4})  # fmt: skip
    assert result.converged and result.status == 0
    for name, value in TRUE.items():
        # 3 se: a correct estimator with correct se misses this in ~0.3% of seeds
        assert abs(result.estimates[name] - value) <= 3 * result.std_errors[name], name
        assert result.std_errors[name] < 0.05 * value  # informative data: a few % at most
    # s² ~ χ²_ν/ν with ν = 150: sd 0.115, so [0.6, 1.4] is > 3 sd either side
    assert 0.6 < result.residual_variance < 1.4
    assert result.warnings == []  # well-posed: must not warn
    # two parameters: the column-scaled normal matrix is [[1, c], [c, 1]], c the cosine of J's
    # columns, so cond = (1 + |c|) / (1 - |c|) and the estimates' correlation is -c: the
    # identity to rounding (eigenvalues 1 ± c of a 2x2 in float64, relative 1e-12 x cond), and
    # no warning (|correlation| <= 0.99) bounds cond by 1.99 / 0.01 = 199
    c = abs(result.correlation[0, 1])
    np.testing.assert_allclose(result.condition_number, (1 + c) / (1 - c), rtol=1e-9)
    assert result.condition_number <= 199
    report = result.report()
    json.dumps(report)  # JSON-ready
    assert report["log_space"] == {"c_s": True, "k_s": True}


def test_coverage(truth):
    # 20 noise draws; each |est - true| <= 1.96 se is Bernoulli(0.95) if the se are right:
    # P(≤ 15 of 20) = 0.3%, so the band [0.8, 1] fails rarely for correct se, while se too
    # small by half (coverage ~0.68) fails with probability ~0.9. Start at the truth: the
    # well-conditioned optimum does not depend on the start, and it saves LM steps.
    hits = {n: 0 for n in TRUE}
    draws = 20
    for seed in range(1, draws + 1):
        r = truth["problem"].fit(truth["ts"], _noisy(truth, seed), noise=SIGMA)
        assert r.converged
        for n, v in TRUE.items():
            hits[n] += abs(r.estimates[n] - v) <= 1.96 * r.std_errors[n]
    for n in TRUE:
        assert 0.8 <= hits[n] / draws <= 1.0, (n, hits[n])


def test_identifiability_warns_on_scaling_symmetry(truth):
    # Scaling every mass, stiffness and damper of the quarter car by λ leaves its motion (and
    # the static deflections m g / k) unchanged: body acceleration alone cannot determine all
    # five, J has an exact null direction (all log-parameters +1). Statistics only (no fit).
    params = ["m_s", "m_u", "k_s", "k_t", "c_s"]
    problem = CalibrationProblem(truth["car"], truth["road"], truth["scenario"], params=params,
                                 outputs=["body_acc"])  # fmt: skip
    r = problem.fit(truth["ts"], truth["clean"][:, :1], noise=[0.2], solve=False)
    # exact symmetry: J v = 0 for v = (1, ..., 1) but for the sensitivities' solver error,
    # relative ~rtol = 1e-8 of each column, so the scaled J's singular values span at least
    # ~1e7 and cond (their ratio squared) > 1e14; the warning's limit is 1e8
    assert r.condition_number > 1e8
    assert any("ill-conditioned" in w for w in r.warnings)


def test_correlation_warning_and_statistics():
    rng = np.random.default_rng(3)
    a = rng.normal(size=200)
    b = a + 0.02 * rng.normal(size=200)  # nearly collinear columns: corr ≈ -0.9998
    J = np.stack([a, b, rng.normal(size=200)], axis=1)
    r = rng.normal(size=200)
    st = gauss_newton_statistics(J, r, dp_dtheta=np.array([2.0, 1.0, 1.0]))
    assert st["condition_number"] < 1e8  # ill-posed by correlation, not by cond alone
    w = identifiability_warnings(["a", "b", "c"], st["condition_number"], st["correlation"])
    assert w == [w_ for w_ in w if "a and b are not separately identifiable" in w_] and len(w) == 1
    # the chain rule: covariance in p = D C_θ D; same as inverting the normal matrix directly
    s2 = r @ r / (200 - 3)
    cov_theta = s2 * np.linalg.inv(J.T @ J)
    D = np.diag([2.0, 1.0, 1.0])
    # two float64 inverses of normal matrices with cond ~ 2 / (1 - 0.9998) = 1e4 (the
    # column scaling only lowers it): each relative error ~ eps x cond = 2e-12, within 1e-8
    np.testing.assert_allclose(st["covariance"], D @ cov_theta @ D, rtol=1e-8)
    # a zero column (a parameter the outputs do not see) is singular: infinite cond, no cov
    st0 = gauss_newton_statistics(np.stack([a, 0 * a], axis=1), r, np.ones(2))
    assert st0["condition_number"] == np.inf and np.isnan(st0["covariance"]).all()


def test_stationarity_is_zero_at_the_least_squares_optimum_and_a_cosine_elsewhere():
    rng = np.random.default_rng(4)
    J, y = rng.normal(size=(50, 3)), rng.normal(size=50)
    x = np.linalg.lstsq(J, y, rcond=None)[0]
    # at the optimum r is orthogonal to range(J): |J_iᵀ r| / (‖J_i‖ ‖r‖) is rounding only, the
    # backward error of the QR solve, ~ eps cond(J) with cond(J) ~ 2 for a Gaussian 50 x 3
    # (ratio of its singular values, sqrt(50) ± sqrt(3)): 1e-13 is 500 times that
    st = gauss_newton_statistics(J, y - J @ x, np.ones(3))
    assert st["stationarity"] < 1e-13
    # one column, residuals (a, b): the cosine |a + b| / (sqrt(2) sqrt(a² + b²)), exactly
    st = gauss_newton_statistics(np.ones((2, 1)), np.array([3.0, 1.0]), np.ones(1))
    assert st["stationarity"] == pytest.approx(4.0 / (np.sqrt(2.0) * np.sqrt(10.0)), rel=1e-15)


CONFIG = """
[vehicle]
model = "quarter-car"
[road]
type = "bump"
height = 0.05
length = 1.0
position = 2.0
[scenario]
speed = 10.0
duration = 1.5
save_every = 0.005
[calibrate]
params = {params}
initial = {{ c_s = 1200.0 }}
outputs = ["qdd:z_s"]
noise = {{ "qdd:z_s" = 0.2 }}
"""


def _write(tmp_path, ts, acc, params='["c_s"]'):
    cfg = tmp_path / "cal.toml"
    cfg.write_text(CONFIG.format(params=params))
    csv = tmp_path / "data.csv"
    csv.write_text("time,qdd:z_s\n" + "".join(f"{t:.6f},{a:.9g}\n" for t, a in zip(ts, acc)))
    return cfg, csv


def test_cli(truth, tmp_path, capsys):
    # the fixture's record (0.02 s), body acceleration only, on a data clock running TAU ahead
    # of the model's (data time = model time + TAU): c_s and the offset are fitted together
    tau = 0.013  # [s], between two model save points (0.005 s): found by interpolation
    ts = truth["ts"] + tau
    acc = truth["clean"][:, 0] + np.random.default_rng(7).normal(size=len(ts)) * 0.2
    keep = ts <= truth["scenario"].duration  # the data must lie inside the simulated span
    cfg, csv = _write(tmp_path, ts[keep], acc[keep], params='["c_s", "time_shift"]')
    from jaxhaul._cli import main

    assert main(["calibrate", str(cfg), str(csv), "--json", "--plot", str(tmp_path / "plots")]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert "calibrate: fitting c_s, time_shift" in captured.err and "done in" in captured.err
    assert json.loads((tmp_path / "cal.calibrate.json").read_text()) == report  # results file
    for key in ("estimates", "std_errors", "correlation", "condition_number", "warnings", "cost"):
        assert key in report
    for name, value in (("c_s", TRUE["c_s"]), ("time_shift", tau)):
        est, se = report["estimates"][name], report["std_errors"][name]
        assert abs(est - value) <= 3 * se, (name, est, se)  # 3 se: see test_round_trip
    assert report["std_errors"]["time_shift"] < 2e-3  # the bump's edges fix the clock to ms
    assert report["warnings"] == [] and report["noise_source"] == {"qdd:z_s": "given"}
    # the first-order optimality is reported: a cosine, so within [0, 1] (Cauchy-Schwarz); its
    # value at a least-squares optimum is tested on closed forms below the statistics test
    assert report["converged"] and 0.0 <= report["stationarity"] <= 1.0
    # the netCDF form (--out r.nc): one variable per parameter and output, each in its unit
    ds = study_file(tmp_path, "calibrate", "quarter-car", report)
    assert cf_label_problems(ds) == []
    for name, unit in (("c_s", "N s/m"), ("time_shift", "s")):
        assert float(ds[f"estimate__{name}"]) == report["estimates"][name]
        assert float(ds[f"std_error__{name}"]) == report["std_errors"][name]
        assert ds[f"estimate__{name}"].attrs["units"] == unit
    assert float(ds.rms_residual__qdd_z_s) == report["rms_residual"]["qdd:z_s"]
    assert ds.rms_residual__qdd_z_s.attrs["units"] == "m s-2"
    np.testing.assert_array_equal(ds.correlation.values, report["correlation"])
    for name in ("calibration_fit.png", "calibration_residuals.png"):
        assert (tmp_path / "plots" / name).stat().st_size > 0


def test_config_errors(tmp_path):
    ts = np.linspace(0.0, 1.5, 41)
    cfg, csv = _write(tmp_path, ts, np.sin(ts))
    from jaxhaul._config import read_toml

    raw = read_toml(cfg)
    columns = read_data_csv(csv)
    assert parse_calibrate_config(raw, columns).params == ["c_s"]

    bad = {**raw, "calibrate": {**raw["calibrate"], "params": ["c_z"]}}
    with pytest.raises(ConfigError, match=r"\[calibrate.params\] unknown key 'c_z'"):
        parse_calibrate_config(bad, columns)
    bad = {**raw, "calibrate": {**raw["calibrate"], "outputs": ["tire_force:tire"]}}
    with pytest.raises(ConfigError, match=r"outputs: column 'tire_force:tire' missing"):
        parse_calibrate_config(bad, columns)
    bad = {**raw, "calibrate": {**raw["calibrate"], "noise": {"qdd:z_u": 1.0}}}
    with pytest.raises(ConfigError, match=r"calibrate.noise"):
        parse_calibrate_config(bad, columns)
    with pytest.raises(ConfigError, match=r"strictly increasing"):
        parse_calibrate_config(raw, {**columns, "time": columns["time"][::-1]})
    with pytest.raises(ConfigError, match=r"no 'time' column"):
        parse_calibrate_config(raw, {"qdd:z_s": columns["qdd:z_s"]})
    long = {**columns, "time": columns["time"] * 2}
    with pytest.raises(ConfigError, match=r"duration >= 3"):
        parse_calibrate_config(raw, long)
    (tmp_path / "bad.csv").write_text("time,qdd:z_s\n0.0,abc\n")
    with pytest.raises(ConfigError, match=r"column 'qdd:z_s': not a number"):
        read_data_csv(tmp_path / "bad.csv")
