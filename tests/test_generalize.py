"""The designer's bound: from N computed designs to the whole box, checked on a dense sample."""

import numpy as np
import pytest
from scipy.stats import qmc

import jaxhaul as jh
from jaxhaul._analysis.generalize import (
    check_bound, gronwall_factor, local_bounds, metric_bound, MetricBound,
)  # fmt: skip
from jaxhaul._analysis.metrics import ride_metrics

from .helpers import cf_label_problems, study_file

LO, HI = np.array([1000.0, 1.5e4]), np.array([3000.0, 3.0e4])  # c_s [N s/m], k_s [N/m]
SCENARIO = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)


def _metric(name, bump):
    road = jh.make_road(jh.CosineBump(bump, 1.0, 2.0))

    def metric(p):
        car = jh.QuarterCar(c_s=p[0], k_s=p[1])
        return ride_metrics(jh.simulate_ride(car, road, SCENARIO), car)[name]

    return metric


def _designs(n, seed):
    return qmc.scale(qmc.Sobol(2, seed=seed).random(n), LO, HI)


def test_the_bound_holds_on_a_dense_sample_for_a_smooth_metric():
    metric = _metric("body_acc_rms", 0.02)  # a 2 cm bump: the wheel stays on the road
    # 1.5: the designs' largest gradient underestimates the box's (16 designs); the safety
    # factor is part of the statement
    bound = metric_bound(metric, _designs(16, 0), LO, HI, safety=1.5)
    check = check_bound(bound, metric, _designs(64, 1), LO, HI)  # independent points
    assert check["holds"] and bound.consistent, check
    assert bound.lower <= check["values"].min() and check["values"].max() <= bound.upper
    # 16 scrambled Sobol points are a (0, 4, 2)-net: each 1/4 x 1/4 square of the grid holds
    # one, so every point of the unit square is within its diagonal, sqrt(2)/4 = 0.354
    assert 0 < bound.covering_radius <= np.sqrt(2) / 4


def test_the_bound_fails_for_a_metric_that_jumps():
    # lift-off time on a 10 cm bump that throws the wheel off at every design: the metric
    # counts 5 ms save samples off the ground, a step function of p with zero gradient almost
    # everywhere and jumps between; the dense sample shows the bound failing and check_bound
    # reports it (docs/lipschitz_failures.md)
    metric = _metric("liftoff_time", 0.10)
    bound = metric_bound(metric, _designs(16, 0), LO, HI, safety=1.5)
    check = check_bound(bound, metric, _designs(64, 1), LO, HI)
    assert not check["holds"] and check["violations"] > 0 and check["worst_excess"] > 0
    assert not bound.consistent  # the designs already refute the constant (zero gradients)


def test_gronwall_is_vacuous_for_stiff_tires():
    assert gronwall_factor(1.0, 1.0) == pytest.approx(np.e - 1.0, rel=1e-12)
    assert gronwall_factor(5800.0, 1.0) == float("inf")  # L_x of a quarter car's tire: useless
    assert gronwall_factor(5800.0, 1e-3) > 50 * 1e-3  # even over a millisecond: e^5.8 - 1


BOUND_CONFIG = """
[vehicle]
model = "quarter-car"
[road]
type = "bump"
height = 0.02
length = 1.0
position = 2.0
[scenario]
speed = 10.0
duration = 1.5
save_every = 0.005
[bound]
metric = "body_acc_rms"
param_box = { c_s = [1000.0, 3000.0], k_s = [1.5e4, 3.0e4] }
designs = 4
budget = 6
check = 8
dense = 1024
safety = 1.5
"""


def test_bound_cli_states_the_bound_and_checks_it(tmp_path, capsys):
    import json

    path = tmp_path / "bound.toml"
    path.write_text(BOUND_CONFIG)
    from jaxhaul._cli import main

    assert main(["bound", str(path), "--json", "--plot", str(tmp_path / "plots")]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert "bound: " in captured.err and "design" in captured.err  # the progress bar
    assert json.loads((tmp_path / "bound.bound.json").read_text()) == report
    # adaptive designs: 6 added to 4 Sobol ones (tolerance 0: the whole budget)
    assert report["designs"] == 10 and report["adaptive"]["added"] == 6
    gaps = report["adaptive"]["gap_history"]
    assert len(gaps) == 7
    _check_adaptive_steps(report, gaps)
    c = report["check"]
    # the bound at each independent point brackets the value computed there (smooth metric)
    assert c["points"] == 8 and c["holds"] and report["consistent"], report["statement"]
    for s in c["samples"]:
        assert s["lower"] <= s["value"] <= s["upper"]
        assert report["lower"] <= s["value"] <= report["upper"]
    assert "holds at all 8 independent points" in report["statement"]
    # the 4 Sobol designs are a (0, 2, 2)-net, one per quarter of the square, so every point is
    # within a quarter's diagonal, sqrt(2)/2; added designs only bring points closer
    assert 0 < report["covering_radius"] <= np.sqrt(2) / 2
    for name in ("bound_check.png", "bound_gap.png"):
        assert (tmp_path / "plots" / name).stat().st_size > 10_000, name
    # the netCDF form (--out r.nc): the designs and check points as dims, the box as coordinates
    ds = study_file(tmp_path, "bound", "quarter-car", report)
    assert cf_label_problems(ds) == []
    rows = report["design_points"]
    np.testing.assert_array_equal(ds.body_acc_rms.values, [r["body_acc_rms"] for r in rows])
    np.testing.assert_array_equal(ds.k_s.values, [r["k_s"] for r in rows])
    assert (ds.k_s.attrs["units"], ds.body_acc_rms.attrs["units"]) == ("N/m", "m/s^2")
    np.testing.assert_array_equal(ds.check__value.values, [s["value"] for s in c["samples"]])
    np.testing.assert_array_equal(ds.adaptive__gap_history.values, gaps)
    assert (float(ds.upper), float(ds.lower)) == (report["upper"], report["lower"])


def _check_adaptive_steps(report, gaps):
    """Each added design is the dense point where the previous bound was loosest, and each gap
    obeys the bound's algebra. The bound after k designs is rebuilt from the report (designs,
    values, gradient norms; L = safety x the largest norm so far) on the dense points of
    `adapt_designs` (uniform, seed + 1) and of `metric_bound` (uniform, seed)."""
    names = list(report["param_box"])
    lo = np.array([report["param_box"][k][0] for k in names])
    hi = np.array([report["param_box"][k][1] for k in names])
    rows = report["design_points"]
    designs = np.array([[r[k] for k in names] for r in rows])
    values = np.array([r[report["metric"]] for r in rows])
    norms = np.array([r["gradient_norm"] for r in rows])
    uniform = np.random.default_rng(1).uniform  # seed 0 + 1: the candidates
    candidates = lo + (hi - lo) * uniform(size=(1024, 2))
    dense = lo + (hi - lo) * np.random.default_rng(0).uniform(size=(1024, 2))  # the gaps' points
    first = len(designs) - report["adaptive"]["added"]
    lipschitz = [1.5 * norms[:n].max() for n in range(first, len(designs) + 1)]
    for k, n in enumerate(range(first, len(designs) + 1)):
        bound = MetricBound(designs[:n], values[:n], norms[:n], float(lipschitz[k]), 1.5, 0.0, 0.0,
                            0.0, 0.0)  # fmt: skip
        low, up = local_bounds(bound, dense, lo, hi)
        # the same float64 arithmetic on the same points as adapt_designs: equal to rounding
        # (a max of ~1024 differences of O(1) values: a few ulps of the largest, 1e-12 rel.)
        assert abs((up - low).max() - gaps[k]) <= 1e-12 * max(abs(values).max(), 1.0), k
        if n < len(designs):  # the next design is the candidate of the largest upper - lower
            low_c, up_c = local_bounds(bound, candidates, lo, hi)
            np.testing.assert_array_equal(designs[n], candidates[np.argmax(up_c - low_c)])
        if k:
            # more designs and a larger L: at every point the upper bound rises by at most
            # (L' - L) times the distance to a design (<= the unit square's diagonal, sqrt 2)
            # and the lower one falls by as much, so gap' <= gap + 2 sqrt(2) (L' - L)
            grow = 2 * np.sqrt(2) * (lipschitz[k] - lipschitz[k - 1])
            assert gaps[k] <= gaps[k - 1] + grow + 1e-12 * max(abs(values).max(), 1.0), k
    assert report["lipschitz"] == lipschitz[-1]


@pytest.mark.parametrize("table, field", [
    ("metric = \"liftoff_count\"\nparam_box = { c_s = [1.0, 2.0] }", "metric"),
    ("param_box = { c_z = [1.0, 2.0] }", "c_z"),
    ("param_box = { c_s = [2.0, 1.0] }", "c_s"),
    ("param_box = {}", "param_box"),
    ("param_box = { c_s = [1.0, 2.0] }\ndesigns = 1", "designs"),
    ("param_box = { c_s = [1.0, 2.0] }\nsafety = 0", "safety"),
    ("metric = \"liftoff_count\"\nparam_box = { c_s = [1.0, 2.0] }",
     r"\[bound\] metric 'liftoff_count' has no gradient"),
])  # fmt: skip
def test_bound_config_errors_name_the_field(table, field):
    import tomllib

    from jaxhaul._config.bound import parse_bound_config
    from jaxhaul._config import ConfigError

    raw = tomllib.loads(f"[vehicle]\nmodel = \"quarter-car\"\n[bound]\n{table}\n")
    with pytest.raises(ConfigError, match=field):
        parse_bound_config(raw)


@pytest.mark.parametrize("vehicle, message", [
    ({"preset": "adaptive-car"}, "constrained car is not supported"),
    ({"model": "quarter-car", "params": {"c_s": [1000.0, 2000.0]}}, "several designs"),
])  # fmt: skip
def test_bound_refuses_the_car_and_design_lists(vehicle, message):
    from jaxhaul._config.bound import parse_bound_config
    from jaxhaul._config import ConfigError

    raw = {"vehicle": vehicle, "bound": {"param_box": {"k_s": [1.0e4, 2.0e4]}}}
    with pytest.raises(ConfigError, match=message):
        parse_bound_config(raw)
