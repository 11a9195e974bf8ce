"""Gradient-based tuning over a family (jaxhaul._analysis.tune, `jaxhaul tune`)."""

import argparse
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
from jaxhaul._analysis.tune_cli import add_tune_parser, parse_tune_config
from jaxhaul._config import ConfigError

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
    # 1 %: the grid steps c_s by 7 %, so near the smooth minimum the grid's best is within
    # ~0.1 % of the true minimum; the rest is room for Adam's last iterate (40 steps).
    assert tuned <= acc[i] * 1.01
    assert tuned >= acc[i] * 0.99
    assert result.report()["baseline"]["objective"] > acc[i] * 1.1  # default c_s is far off


def test_travel_constraint_is_respected(grid_search):
    cs, acc, travel = grid_search
    limit = 0.055
    assert travel[np.argmin(acc)] > limit * 1.1  # the unconstrained optimum violates it
    result = tune(_problem(constraints={"suspension_travel_max": limit}, penalty=1e4),
                  iterations=40, learning_rate=0.2)  # fmt: skip
    tuned = result.tuned_metrics
    # 0.5 % slack: a quadratic penalty of weight 1e4 balances the objective's relative slope
    # (~0.3) at a relative violation of order 1e-4; 0.5 % leaves room for the last Adam steps.
    assert float(tuned["suspension_travel_max"][0]) <= limit * 1.005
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

    problem = TuneProblem(
        vehicle=jh.QuarterCar(), roads=ROAD, scenario=SCENARIO,
        params={"c_s": BOUNDS, "k_s": (1.5e4, 3e4)}, log=("c_s",), aggregate="cvar",
        cvar_fraction=0.5, members={"speed": [8.0, 12.0], "m_s": [250.0, 350.0]},
        constraints={"suspension_travel_max": 0.05, "dynamic_load_coefficient": 0.2},
    )  # fmt: skip
    u0 = jnp.asarray(problem.unconstrained(problem.baseline_design()))
    (loss, (obj, pen, m)), g = jax.jit(jax.value_and_grad(
        problem.loss_fn(problem_grid(problem), 1.0, 1.0), has_aux=True))(u0)  # fmt: skip
    assert m["body_acc_rms"].shape == (4,)
    assert np.isfinite(float(loss)) and float(pen) > 0
    assert bool(jnp.all(jnp.isfinite(g))) and bool(jnp.all(g != 0))


def problem_grid(problem):
    from jaxhaul._analysis.tune import member_grid

    return member_grid(problem.members)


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
params = { c_s = [300.0, 5000.0] }
log = ["c_s"]
aggregate = "worst"
members = { speed = [8.0, 12.0] }
held_out = { speed = [10.0] }
constraints = { suspension_travel_max = 0.08, tire_force_ratio_min = 0.0 }
iterations = 4
learning_rate = 0.2
"""


def _cli(argv):
    parser = argparse.ArgumentParser()
    add_tune_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_writes_results_and_plots(tmp_path, capsys):
    config = tmp_path / "tune.toml"
    config.write_text(CONFIG)
    out = tmp_path / "r.json"
    assert _cli(["tune", str(config), "--json", "--out", str(out), "--plot", str(tmp_path / "p")]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report == json.loads(out.read_text())
    for key in ("baseline", "tuned", "objective_history", "held_out"):
        assert key in report
    assert len(report["objective_history"]) == 5
    assert len(report["tuned"]["members"]) == 2 and len(report["held_out"]["tuned"]["members"]) == 1
    assert report["tuned"]["objective"] <= report["baseline"]["objective"]  # the best iterate
    assert (tmp_path / "p" / "tune_history.png").stat().st_size > 0
    assert (tmp_path / "p" / "tune_members.png").stat().st_size > 0
    assert (tmp_path / "p" / "tune_response.png").stat().st_size > 10_000  # two traces drawn


@pytest.mark.parametrize("patch, field", [
    ({"params": {"c_x": [1.0, 2.0]}}, "c_x"),
    ({"params": {"c_s": [5000.0, 300.0]}}, "params.c_s"),
    ({"objective": "comfort"}, "objective"),
    ({"aggregate": "median"}, "aggregate"),
    ({"members": {"speeds": [1.0]}}, "speeds"),
    ({"members": {"c_s": [1.0]}}, "members.c_s"),
    ({"constraints": {"travel": 0.1}}, "travel"),
    ({"log": ["k_s"]}, "log"),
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
