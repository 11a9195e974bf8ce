"""Gradient-based tuning over a family (jaxhaul._analysis.tune, `jaxhaul tune`)."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._analysis.tune import (
    aggregate,
    TuneProblem,
    family_metrics,
    to_design,
    to_unconstrained,
    tune,
)
from jaxhaul._config.tune import parse_tune_config
from jaxhaul._config import ConfigError

from .helpers import cf_label_problems

# A 5 cm cosine bump at 10 m/s: the 1.5 s record holds the bump (0.2-0.3 s) and the decay.
ROAD = jh.make_road(jh.CosineBump(0.05, 1.0, 2.0))
SCENARIO = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)
BOUNDS = (100.0, 6000.0)


@pytest.fixture(scope="module")
def grid_search():
    """body_acc_rms and travel over 60 log-spaced c_s (one vmapped batch)."""
    cs = np.geomspace(*BOUNDS, 60)
    run = jax.jit(lambda g: family_metrics(jh.QuarterCar(), [ROAD], SCENARIO,
                                           jh.SolverSettings(), {}, g))  # fmt: skip
    m = run({"c_s": cs})
    return cs, np.asarray(m["body_acc_rms"]), np.asarray(m["suspension_travel_max"])


def _problem(**kw):
    return TuneProblem(vehicle=jh.QuarterCar(), roads=ROAD, scenario=SCENARIO,
                       params={"c_s": BOUNDS}, log=("c_s",), objective="body_acc_rms", **kw)  # fmt: skip


def test_tuned_damping_reaches_the_grid_search_optimum(grid_search):
    cs, acc, _ = grid_search
    i = int(np.argmin(acc))
    assert 0 < i < len(cs) - 1  # an interior optimum: the bump's ringing vs. its harshness
    result = tune(_problem(), iterations=40, learning_rate=0.2)
    tuned = result.report()["tuned"]["objective"]
    # below: no design beats the true minimum f*, and the grid's best lies within half a grid
    # step h/2 (in log c_s) of it, so f(best) - f* <= f'' (h/2)^2 / 2, with f'' estimated at
    # run time from the grid's second difference at its best (twice it: f'' varies over the
    # step). Each run's own error: a global-error bound of accepted steps x rtol (the damped
    # car does not amplify errors), at most 1e4 steps (Tsit5 at rtol 1e-8 on the 11 Hz wheel
    # hop takes steps of 0.3 ms or more) x 1e-8: 1e-4 relative each, 2e-4 for the two.
    h = np.log(cs[1] / cs[0])
    curvature = (acc[i - 1] - 2 * acc[i] + acc[i + 1]) / h**2
    assert curvature > 0
    assert tuned >= acc[i] - 2 * curvature * (h / 2) ** 2 / 2 - 2e-4 * acc[i]
    # above: the requirement on the tuner, its best of 40 Adam iterates within 1 % of the optimum
    assert tuned <= acc[i] * 1.01
    assert result.report()["baseline"]["objective"] > acc[i] * 1.1  # default c_s is far off


def test_travel_constraint_is_respected(grid_search):
    cs, acc, travel = grid_search
    limit = 0.055
    assert travel[np.argmin(acc)] > limit * 1.1  # the unconstrained optimum violates it
    result = tune(_problem(constraints={"suspension_travel_max": limit}, penalty=1e4),
                  iterations=40, learning_rate=0.2)  # fmt: skip
    tuned = result.tuned_metrics
    # 0.5 %: a quadratic penalty of weight w balances the objective's relative slope s at a
    # relative violation v = s / (2 w); s is estimated at run time from the grid (the relative
    # change of body_acc_rms per relative change of travel between the two grid points around
    # the limit), and the tuner is required to come within 0.5 % of the limit beyond that.
    above = int(np.argmax(travel <= limit))  # first grid point (c_s rising) within the limit
    assert 0 < above and travel[above] <= limit < travel[above - 1]
    slope = abs(np.log(acc[above] / acc[above - 1]) / np.log(travel[above] / travel[above - 1]))
    allowed = slope / (2 * 1e4)
    assert allowed < 5e-3  # the penalty's balance is below the tuner's allowance
    assert float(tuned["suspension_travel_max"][0]) <= limit * (1 + allowed + 5e-3)
    # and it is the constrained optimum, not any feasible design: the best feasible grid point
    feasible = travel <= limit
    assert float(tuned["body_acc_rms"][0]) <= acc[feasible].min() * 1.01  # 1 %: as above


def test_reparameterization_stays_in_bounds_and_family_gradient_is_finite():
    u = jnp.linspace(-40.0, 40.0, 81)
    for log in (False, True):
        x = to_design(u, 200.0, 4000.0, log)
        assert bool(jnp.all((x >= 200.0) & (x <= 4000.0)))
        # round trip: 1e-9 relative (float64 logit/sigmoid of interior values)
        back = to_design(to_unconstrained(1234.0, 200.0, 4000.0, log), 200.0, 4000.0, log)
        np.testing.assert_allclose(float(back), 1234.0, rtol=1e-9)
    # aggregates: the smooth max lies within tau*log(n) below the max, cvar spans mean..max
    v = jnp.array([1.0, 2.0, 4.0, 3.0])
    worst = float(aggregate(v, "worst", temperature=0.1))
    assert 4.0 - 0.1 * np.log(4) - 1e-12 <= worst <= 4.0
    np.testing.assert_allclose(float(aggregate(v, "cvar", cvar_fraction=1.0)), 2.5, rtol=1e-12)
    np.testing.assert_allclose(float(aggregate(v, "cvar", cvar_fraction=0.25)), 4.0, rtol=1e-12)
    np.testing.assert_allclose(float(aggregate(v, "cvar", cvar_fraction=0.375)), 11 / 3, rtol=1e-12)

    # the family gradient (a vmapped grid of 4 members, cvar, two constraints, two design
    # parameters) is checked on the CLI's run: test_cli_writes_results_and_plots


# Through the CLI, the whole family: a grid of 4 members (speed x payload m_s), cvar over them,
# two constraints that bind at the baseline and one that does not, two design parameters (one
# on a log scale), held-out members.
CONFIG = """
[vehicle]
model = "quarter-car"
[road]
type = "bump"
height = 0.05
length = 1.0
position = 2.0
[scenario]
duration = 1.5
save_every = 0.005
[tune]
params = { c_s = [300.0, 5000.0], k_s = [1.5e4, 3.0e4] }
log = ["c_s"]
aggregate = "cvar"
cvar_fraction = 0.5
members = { speed = [8.0, 12.0], m_s = [250.0, 350.0] }
held_out = { speed = [10.0], m_s = [300.0] }  # between the members on both keys
iterations = 4
learning_rate = 0.2
[tune.constraints]
suspension_travel_max = 0.05
dynamic_load_coefficient = 0.2
tire_force_ratio_min = 0.0
"""


def test_cli_writes_results_and_plots(tmp_path, capsys):
    from jaxhaul._cli import main

    config = tmp_path / "tune.toml"
    config.write_text(CONFIG)
    out = tmp_path / "r.nc"
    assert main(["tune", str(config), "--json", "--out", str(out), "--plot", str(tmp_path / "p")]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert "tune: " in captured.err and "eval" in captured.err  # the progress, on stderr
    _check_tune_file(out, report)
    for key in ("baseline", "tuned", "objective_history", "held_out"):
        assert key in report
    assert len(report["objective_history"]) == 5
    assert len(report["tuned"]["members"]) == 4 and len(report["held_out"]["tuned"]["members"]) == 1
    assert all(row["status"] == 0 for row in report["baseline"]["members"])
    # the family's loss and gradient: finite at every iterate, the constraints binding at the
    # baseline (penalty > 0). Adam's first update is -lr g / (|g| + eps) per component: a
    # design parameter moves iff its gradient component is finite (a non-finite gradient skips
    # the update) and non-zero
    losses = report["loss_history"]
    assert all(x is not None for x in losses) and report["penalty_history"][0] > 0
    for name, history in report["param_history"].items():
        assert history[1] != history[0], name
    # the best iterate is the one of least loss (objective + penalty), never worse than the start
    assert losses[report["best_iteration"]] == min(losses) <= losses[0]
    assert report["tuned"]["design"] == {k: h[report["best_iteration"]]
                                         for k, h in report["param_history"].items()}  # fmt: skip
    assert (tmp_path / "p" / "tune_history.png").stat().st_size > 0
    assert (tmp_path / "p" / "tune_members.png").stat().st_size > 0
    assert (tmp_path / "p" / "tune_response.png").stat().st_size > 10_000  # two traces drawn


def _check_tune_file(path, report):
    """The netCDF results file (`--out r.nc`) holds the printed report's numbers, exactly, with
    units a CF reader parses: the parameters' from `jaxhaul list`, the metric's, members' dims."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        assert cf_label_problems(ds) == []
        history = [np.nan if v is None else v for v in report["objective_history"]]
        np.testing.assert_array_equal(ds.objective_history.values, history)
        assert ds.objective_history.attrs["units"] == "m/s^2"  # iso2631_wk_rms
        for name, values in report["param_history"].items():
            np.testing.assert_array_equal(ds[f"param_history__{name}"].values, values)
            assert float(ds[f"tuned_design__{name}"]) == report["tuned"]["design"][name]
        assert ds.tuned_design__c_s.attrs["units"] == "N s/m"
        assert ds.tuned_design__k_s.attrs["units"] == "N/m"
        rows = report["tuned"]["members"]
        np.testing.assert_array_equal(ds.speed.values, [r["speed"] for r in rows])
        np.testing.assert_array_equal(ds.tuned__iso2631_wk_rms.values,
                                      [r["iso2631_wk_rms"] for r in rows])  # fmt: skip
        held = report["held_out"]["tuned"]["members"]
        np.testing.assert_array_equal(ds.held_out_member__m_s.values, [r["m_s"] for r in held])
        assert ds.held_out_member__m_s.attrs["units"] == "kg"  # a member's vehicle parameter
        assert int(ds.best_iteration) == report["best_iteration"]


def test_config_reads_the_smooth_max():
    import tomllib

    raw = tomllib.loads(CONFIG)
    raw["tune"].update({"aggregate": "worst", "temperature": 0.1})
    problem = parse_tune_config(raw).problem
    assert (problem.aggregate, problem.temperature) == ("worst", 0.1)
    assert list(problem.params) == ["c_s", "k_s"] and problem.log == ("c_s",)


@pytest.mark.parametrize("patch, field", [
    ({"params": {"c_x": [1.0, 2.0]}}, "c_x"),
    ({"params": {"c_s": [5000.0, 300.0]}}, "params.c_s"),
    ({"objective": "comfort"}, "objective"),
    ({"objective": "liftoff_time"}, r"\[tune\] objective 'liftoff_time' has no gradient"),
    ({"aggregate": "median"}, "aggregate"),
    ({"members": {"speeds": [1.0]}}, "speeds"),
    ({"members": {"c_s": [1.0]}}, "members.c_s"),
    ({"constraints": {"travel": 0.1}}, "travel"),
    ({"log": ["m_u"]}, "log"),
    ({"iterations": -1}, "iterations"),
    ({"cvar_fraction": 2.0}, "cvar_fraction"),
    ({"learning_rate": "fast"}, "learning_rate"),
])  # fmt: skip
def test_config_errors_name_the_field(patch, field):
    import tomllib

    raw = tomllib.loads(CONFIG)
    raw["tune"].update(patch)
    with pytest.raises(ConfigError, match=field):
        parse_tune_config(raw)


def test_the_table_says_when_the_best_design_is_the_last_iterate():
    from jaxhaul._cli.tune import convergence_notes

    (note,) = convergence_notes({"loss_history": [3.0, 2.0, 1.5], "best_iteration": 2})
    assert "not converged" in note and "-25 %" in note  # (1.5 - 2) / 2
    assert convergence_notes({"loss_history": [3.0, 1.0, 1.5], "best_iteration": 1}) == []
    assert convergence_notes({"loss_history": [3.0], "best_iteration": 0}) == []
