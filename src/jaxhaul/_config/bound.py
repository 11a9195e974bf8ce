"""`jaxhaul bound CONFIG.toml [--json] [--out RESULT.json] [--plot DIR]`: the designer's
statement, a bound on a ride metric over a box of design parameters from N computed designs and
their gradients through the solver, checked on independent points (docs/lipschitz.md).

```toml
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
metric = "body_acc_rms"                                  # a float ride_metrics key
param_box = { c_s = [1000.0, 3000.0], k_s = [1.5e4, 3.0e4] }
designs = 16       # Sobol designs in the box (scrambled with `seed`)
check = 64         # independent Sobol points (another scramble) the bound is checked at; 0: none
dense = 4096       # random box points for the covering radius and the box-wide extremes
safety = 1.5       # L = safety x the designs' largest gradient norm
# tolerance = 0.1  # adaptive: add designs where the bound is loosest until gap <= tolerance
# budget = 8       #   or this many designs were added (default 0: no adaptive designs)
# seed = 0
```
"""

import dataclasses
import math
from pathlib import Path

import numpy as np

from . import (
    check_keys, table_integer, table_number, ConfigError, read_toml, single_ride_run,
)  # fmt: skip
from .._models import parameter_defaults, STRUCTURAL_FIELDS
from .lipschitz import _interval
from .._analysis.metrics import METRIC_UNITS
from .tune import metric_key

CHUNK = 8  # designs per compiled batch (the last one padded); added designs reuse it

BOUND_KEYS = ("metric", "param_box", "designs", "check", "dense", "safety", "tolerance",
              "budget", "seed")  # fmt: skip


@dataclasses.dataclass
class BoundConfig:
    """A parsed bound config: the run config's vehicle, road, scenario and settings, the box."""

    model: str
    vehicle: object
    road: object
    scenario: object
    settings: object
    metric: str
    param_box: dict
    designs: int
    check: int
    dense: int
    safety: float
    tolerance: float | None
    budget: int
    seed: int


def parse_bound_config(raw: dict, base_dir: Path = Path(".")) -> BoundConfig:
    """Validate a bound config dict (see the module docstring)."""
    table, run = single_ride_run(raw, "bound", base_dir,
                                 required="metric = ..., param_box = { c_s = [lo, hi] }",
                                 designs="chooses its designs in [bound] param_box (give "
                                         "single values)")  # fmt: skip
    check_keys(table, BOUND_KEYS, "bound")
    metric = metric_key(table, "metric", "bound", "body_acc_rms")
    names = [k for k in parameter_defaults(type(run.vehicle)) if k not in STRUCTURAL_FIELDS]
    box = table.get("param_box", {})
    check_keys(box, names, "bound.param_box")
    if not box:
        raise ConfigError("[bound] param_box must name at least one parameter: { k_s = [lo, hi] }")
    tolerance = table.get("tolerance")
    if tolerance is not None:
        tolerance = table_number(table, "tolerance", "bound", nonnegative=True)
    return BoundConfig(
        model=run.model, vehicle=run.vehicle, road=run.road, scenario=run.scenario,
        settings=run.settings, metric=metric,
        param_box={k: _interval(v, "bound.param_box", k) for k, v in box.items()},
        designs=table_integer(table, "designs", "bound", 16, 2),
        check=table_integer(table, "check", "bound", 64, 0),
        dense=table_integer(table, "dense", "bound", 4096, 16),
        safety=table_number(table, "safety", "bound", 1.5, positive=True), tolerance=tolerance,
        budget=table_integer(table, "budget", "bound", 0, 0),
        seed=table_integer(table, "seed", "bound", 0, 0),
    )  # fmt: skip


def load_bound_config(path: str | Path) -> BoundConfig:
    return parse_bound_config(read_toml(path), base_dir=Path(path).parent)


def bound_metric(config: BoundConfig):
    """p (n_p,) in SI, `param_box` order -> the metric of that design (NaN for a failed run)."""
    from .._analysis.gradient import settings_for_gradient
    from .._analysis.tune import family_metrics

    names = list(config.param_box)
    # forward-mode runs for a few parameters: `run_bound_config` differentiates by forward mode
    settings = settings_for_gradient(config.settings, len(names))

    def metric(p):
        design = {k: p[i] for i, k in enumerate(names)}
        m = family_metrics(config.vehicle, [config.road], config.scenario, settings, design, {})
        return m[config.metric][0]

    return metric


def _sobol(n, lo, hi, seed):
    from scipy.stats import qmc

    # n need not be a power of 2: the balance warning is about integration weights, not covering
    sampler = qmc.Sobol(len(lo), seed=seed)
    return qmc.scale(sampler.random_base2(math.ceil(math.log2(n)))[:n], lo, hi)


def run_bound_config(config: BoundConfig, progress=None) -> dict:
    """Compute the bound (and the check, and adaptive designs) and return the results dict.
    `progress(n)`, if given, is called after each batch of `n` designs is evaluated (of
    `designs + budget + check` in all)."""
    from .._analysis.generalize import (
        adapt_designs, check_bound, designs_evaluator, local_bounds, metric_bound,
    )  # fmt: skip
    from .._analysis.gradient import uses_forward_mode

    lo = np.array([b[0] for b in config.param_box.values()])
    hi = np.array([b[1] for b in config.param_box.values()])
    metric = bound_metric(config)
    designs = _sobol(config.designs, lo, hi, config.seed)
    forward = uses_forward_mode(len(config.param_box), config.settings)  # few parameters
    evaluator = designs_evaluator(metric, min(config.designs, CHUNK), forward=forward)

    def evaluate(points):
        out = evaluator(points)
        if progress is not None:
            progress(len(points))
        return out

    history = None
    if config.budget > 0:
        tol = 0.0 if config.tolerance is None else config.tolerance
        bound, history = adapt_designs(metric, designs, lo, hi, tolerance=tol,
                                       budget=config.budget, dense=config.dense,
                                       seed=config.seed, safety=config.safety,
                                       evaluate=evaluate)  # fmt: skip
    else:
        bound = metric_bound(None, designs, lo, hi, dense=config.dense, seed=config.seed,
                             safety=config.safety, evaluated=evaluate(designs))  # fmt: skip
    names = list(config.param_box)
    unit = METRIC_UNITS.get(config.metric, "")
    finite = bool(np.all(np.isfinite(bound.values)) and np.all(np.isfinite(bound.gradient_norms)))
    report = {
        "metric": config.metric, "units": unit, "norm": "2 (box scaled to [0, 1] per parameter)",
        "param_box": {k: list(v) for k, v in config.param_box.items()},
        **bound.report(), "finite": finite,
        "design_points": [{**{k: float(d[i]) for i, k in enumerate(names)},
                           config.metric: _num(v), "gradient_norm": _num(g)}
                          for d, v, g in zip(bound.designs, bound.values, bound.gradient_norms)],
        "adaptive": None if history is None else {
            "tolerance": config.tolerance, "budget": config.budget,
            "added": len(bound.designs) - config.designs, "gap_history": history},
        "check": None,
    }  # fmt: skip
    if config.check:
        points = _sobol(config.check, lo, hi, config.seed + 1000)
        c = check_bound(bound, metric, points, lo, hi, evaluate=evaluate)
        low, up = local_bounds(bound, points, lo, hi)
        report["check"] = {
            "points": c["points"], "violations": c["violations"], "holds": c["holds"],
            "worst_excess": _num(c["worst_excess"]),
            "min": _num(np.min(c["values"])), "max": _num(np.max(c["values"])),
            "samples": [{**{k: float(p[i]) for i, k in enumerate(names)}, "value": _num(v),
                         "lower": _num(a), "upper": _num(b)}
                        for p, v, a, b in zip(points, c["values"], low, up)],
        }  # fmt: skip
    report["statement"] = statement(report)
    return report


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else None


def statement(report: dict) -> str:
    """The designer's statement in one plain sentence, with its verdict."""
    m, u = report["metric"], report["units"]
    box = ", ".join(f"{k} in [{a:g}, {b:g}]" for k, (a, b) in report["param_box"].items())
    if not report["finite"]:
        return (f"no bound: a design failed (NaN {m} or gradient); see design_points")
    head = (f"over {box}, {m} lies in [{report['lower']:.6g}, {report['upper']:.6g}] {u}, from "
            f"{report['designs']} designs with L = {report['lipschitz']:.4g} {u} per box width "
            f"(safety {report['safety']:g}) and covering radius {report['covering_radius']:.3g}")
    verdicts = []
    if not report["consistent"]:
        verdicts.append("the designs themselves violate L (the metric jumps or its gradient "
                        "misses its variation): the bound is not valid")  # fmt: skip
    c = report["check"]
    if c is not None:
        verdicts.append(f"holds at all {c['points']} independent points" if c["holds"] else
                        f"FAILS at {c['violations']} of {c['points']} independent points "
                        f"(worst excess {c['worst_excess']:.3g} {u})")  # fmt: skip
    return head + ("; " + "; ".join(verdicts) if verdicts else "")
