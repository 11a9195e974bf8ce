"""Lipschitz constants of the normal form (jaxhaul._analysis.lipschitz, `jaxhaul lipschitz`)."""

import argparse
import json

import jax
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._analysis.lipschitz import lipschitz_constants
from jaxhaul._cli.lipschitz import add_lipschitz_parser
from jaxhaul._config.lipschitz import parse_lipschitz_config
from jaxhaul._config import ConfigError
from jaxhaul._road.base import FlatProfile, make_road
from jaxhaul._vehicle.quarter_bench import QuarterBench

from .helpers import cf_label_problems, study_file

FLAT = make_road(FlatProfile())
SCENARIO = jh.Scenario(duration=1.0)
FAST = dict(samples=256, ascent_steps=30, bootstrap=30)


def _quarter_car_matrix(m_s, m_u, k_s, k_t, c_s, c_t):
    M = np.diag([m_s, m_u])
    K = np.array([[k_s, -k_s], [-k_s, k_s + k_t]])
    C = np.array([[c_s, -c_s], [-c_s, c_s + c_t]])
    return np.block([[np.zeros((2, 2)), np.eye(2)],
                     [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])  # fmt: skip


def test_linear_quarter_car_is_exact():
    p = dict(m_s=320.0, m_u=45.0, k_s=2.2e4, k_t=1.9e5, c_s=1.7e3, c_t=150.0)
    car = jh.QuarterCar(tire_contact="bilateral", **p)
    result = lipschitz_constants(car, FLAT, SCENARIO, **FAST)
    exact = np.linalg.norm(_quarter_car_matrix(**p), 2)
    # dF/dx is the same constant matrix at every sample, so the max is that matrix's norm up to
    # float64 rounding in autodiff and the SVD (~1e-15 relative): 1e-10 leaves ample margin.
    np.testing.assert_allclose(result.state["lower"], exact, rtol=1e-10)
    assert result.state["upper"] == result.state["lower"]
    assert result.state["method"].startswith("exact")
    assert result.parameters == {**result.parameters, "lower": 0.0, "upper": 0.0}
    assert sum(result.terms.values()) == pytest.approx(1.0, abs=1e-12)  # shares: rounding only
    assert max(result.terms, key=result.terms.get) == "tire spring"  # k_t / m_u dominates


def test_lower_never_exceeds_upper_nonlinear():
    bench = QuarterBench(friction=200.0, friction_width=0.01, k_s3=1e6)
    result = lipschitz_constants(
        bench, FLAT, SCENARIO, state_box={"z_s_dot": [-0.05, 0.05], "z_u_dot": [-0.05, 0.05]},
        param_box={"k_s": [1.5e4, 2.5e4]}, samples=1000, ascent_steps=30, bootstrap=30,
    )  # fmt: skip
    for r in (result.state, result.parameters):
        assert r["lower"] >= r["sampled"] > 0
        assert r["upper"] is None or r["upper"] >= r["lower"]
    # the friction term makes L_x depend on x, so no "exact" claim may be made
    assert not result.state["method"].startswith("exact")


def test_smoothed_friction_constant_grows_as_one_over_width():
    """L_x near ṡ = 0 is dominated by friction / (width · m_u): widths 0.01 -> 0.001 give ~10x."""
    constants = []
    for width in (0.01, 0.001):
        bench = QuarterBench(friction=1e4, friction_width=width, tire_contact="bilateral")
        box = {"z_s_dot": [-width, width], "z_u_dot": [-width, width]}
        r = lipschitz_constants(bench, FLAT, SCENARIO, state_box=box, samples=256,
                                ascent_steps=100, bootstrap=10)  # fmt: skip
        constants.append(r.state["lower"])
        assert r.terms["suspension friction"] > 0.8  # P / v_f = 1e6-1e7 N s/m dominates c_s
    # the ratio is (c_s + P/0.001) / (c_s + P/0.01) = 9.99 where the damping block dominates,
    # less the spring blocks (k_t/m_u ~ 5e3 against 3e4-3e5): within 2 % of 10.
    assert constants[1] / constants[0] == pytest.approx(10.0, rel=0.02)


CONFIG = """
[vehicle]
model = "quarter-car"
[scenario]
duration = 1.0
[lipschitz]
samples = 256
ascent_steps = 10
bootstrap = 20
state_box = { z_s_dot = [-1.5, 1.5] }
param_box = { c_s = [1000.0, 2000.0] }
"""


def _main(argv):
    parser = argparse.ArgumentParser(prog="jaxhaul")
    add_lipschitz_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_prints_contract_json(tmp_path, capsys):
    path = tmp_path / "lip.toml"
    path.write_text(CONFIG)
    assert _main(["lipschitz", str(path), "--json", "--plot", str(tmp_path / "plots")]) == 0
    report = json.loads(capsys.readouterr().out)
    assert json.loads((tmp_path / "lip.lipschitz.json").read_text()) == report  # results file
    for name in ("lipschitz_norms.png", "lipschitz_terms.png"):
        assert (tmp_path / "plots" / name).stat().st_size > 10_000, name
    assert report["norm"] == "2"
    for key in ("state", "parameters"):
        assert set(report[key]) >= {"lower", "upper"}
        assert isinstance(report[key]["lower"], float)
        assert report[key]["upper"] is None or report[key]["upper"] >= report[key]["lower"]
    assert sum(report["terms"].values()) == pytest.approx(1.0, abs=1e-12)  # rounding only
    assert report["state_box"]["z_s_dot"] == {"lo": -1.5, "hi": 1.5, "default": False}
    assert report["state_box"]["z_u"]["default"] is True
    assert any("default state box" in n for n in report["notes"])
    # the netCDF form (--out r.nc): the constants as scalars, the terms over a dim
    ds = study_file(tmp_path, "lipschitz", "quarter-car", report)
    assert cf_label_problems(ds) == []
    assert float(ds.state__lower) == report["state"]["lower"]
    assert float(ds.parameters__lower) == report["parameters"]["lower"]
    assert ds.state__lower.attrs["units"] == "s-1"
    assert dict(zip(ds.term.values, ds.terms.values)) == report["terms"]


@pytest.mark.parametrize("table, field", [
    ("state_box = { z_w = [0.0, 1.0] }", "z_w"),
    ("param_box = { k_z = [1.0, 2.0] }", "k_z"),
    ("param_box = { k_s = [3.0, 2.0] }", "k_s"),
    ("state_box = { z_u_dot = [1.0] }", "z_u_dot"),
    ("samples = 0", "samples"),
    ("samples = 2.5", "samples"),
    ("sample = 10", "sample"),
])  # fmt: skip
def test_config_errors_name_the_field(table, field):
    import tomllib

    raw = tomllib.loads(f"[vehicle]\nmodel = \"quarter-car\"\n[lipschitz]\n{table}\n")
    with pytest.raises(ConfigError, match=field):
        parse_lipschitz_config(raw)


def test_key_makes_it_reproducible():
    car = jh.QuarterCar()
    box = {"k_s": [1.5e4, 2.5e4]}
    kw = dict(samples=64, ascent_steps=0, bootstrap=10, key=jax.random.PRNGKey(3))
    a = lipschitz_constants(car, FLAT, SCENARIO, param_box=box, **kw)
    b = lipschitz_constants(car, FLAT, SCENARIO, param_box=box, **kw)
    assert a.state["lower"] == b.state["lower"]
    assert a.parameters["lower"] == b.parameters["lower"]
