"""`jaxhaul tune CONFIG.toml [--json] [--out RESULT.json] [--plot DIR]`: gradient-based tuning
of design parameters over a family of members (docs/tuning.md).

```toml
[vehicle]
model = "quarter-car"
[road]
type = "bump"
height = 0.05
length = 1.0
position = 2.0
[scenario]
duration = 2.0                 # one duration for every member
save_every = 0.005
[tune]
params = { c_s = [500.0, 5000.0], k_s = [1e4, 4e4] }   # bounds [lo, hi]
log = ["c_s"]                  # tuned on a log scale (optional)
objective = "iso2631_wk_rms"   # any ride_metrics key
aggregate = "mean"             # "mean" | "worst" (smooth max) | "cvar"
# cvar_fraction = 0.25         # "cvar": the mean of the worst fraction of the members
# temperature = 0.05           # "worst": τ = temperature · the baseline's mean metric
members = { speed = [5.0, 10.0, 15.0], m_s = [250.0, 350.0] }   # a grid
held_out = { speed = [12.5], m_s = [300.0] }                     # checked, not tuned on
constraints = { tire_force_ratio_min = 0.1, suspension_travel_max = 0.08 }
iterations = 100
learning_rate = 0.1
penalty = 100.0
# roads = [{ type = "bump", height = 0.03, length = 1.0, position = 2.0 }]  # replaces [road]
```
"""

import dataclasses
import math
from pathlib import Path

import numpy as np

from . import (
    check_keys, table_integer, table_number, table_text, build_road, ConfigError, is_two_track,
    read_toml, single_ride_run,
)  # fmt: skip
from .._models import parameter_defaults, STRUCTURAL_FIELDS
from .._analysis.metrics import check_differentiable_metric
from .._analysis.tune import AGGREGATES, CONSTRAINTS, TuneProblem

TUNE_KEYS = ("params", "log", "objective", "aggregate", "cvar_fraction", "temperature",
             "members", "held_out", "constraints", "iterations", "learning_rate", "penalty",
             "roads")  # fmt: skip

def metric_key(table: dict, key: str, where: str, default: str) -> str:
    """A ride metric named by `table[key]` that has a gradient to follow (tune's objective,
    bound's metric): a ConfigError naming `[where] key` otherwise."""
    name = table_text(table, key, where, "a ride metric") if key in table else default
    try:
        check_differentiable_metric(name, f"[{where}] {key}")
    except ValueError as e:
        raise ConfigError(str(e)) from e
    return name


@dataclasses.dataclass
class TuneConfig:
    model: str
    problem: TuneProblem
    iterations: int
    learning_rate: float


def _is_num(x):
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _bounds(value, name):
    if not isinstance(value, list) or len(value) != 2 or not all(_is_num(b) for b in value):
        raise ConfigError(f"[tune] params.{name} must be [lo, hi] (two numbers); got {value!r}")
    lo, hi = float(value[0]), float(value[1])
    if not lo < hi:
        raise ConfigError(f"[tune] params.{name} must satisfy lo < hi; got [{lo:g}, {hi:g}]")
    return lo, hi


def _grid(table, where, allowed):
    check_keys(table, allowed, where)
    out = {}
    for name, values in table.items():
        values = values if isinstance(values, list) else [values]
        if not values or not all(_is_num(v) for v in values):
            raise ConfigError(f"[{where}] {name} must be a number or a list of numbers; "
                              f"got {table[name]!r}")  # fmt: skip
        if name == "speed" and any(v < 0 for v in values):
            raise ConfigError(f"[{where}] speed must be >= 0 m/s; got {values!r}")
        out[name] = [float(v) for v in values]
    return out


def parse_tune_config(raw: dict, base_dir: Path = Path(".")) -> TuneConfig:
    """Validate a tune config dict (see the module docstring)."""
    table, run = single_ride_run(raw, "tune", base_dir,
                                 required="params = { c_s = [lo, hi] }, ...",
                                 designs="starts from one design (give single values; vary "
                                         "variants in [tune] members)")  # fmt: skip
    check_keys(table, TUNE_KEYS, "tune")
    names = [k for k in parameter_defaults(type(run.vehicle)) if k not in STRUCTURAL_FIELDS]
    if "params" not in table:
        raise ConfigError("[tune] params is required: { name = [lo, hi], ... }")
    check_keys(table["params"], names, "tune.params")
    if not table["params"]:
        raise ConfigError("[tune] params must name at least one design parameter")
    params = {k: _bounds(v, k) for k, v in table["params"].items()}
    log = table.get("log", [])
    if not isinstance(log, list) or not all(isinstance(x, str) for x in log):
        raise ConfigError(f"[tune] log must be a list of parameter names; got {log!r}")
    for name in log:
        if name not in params:
            raise ConfigError(f"[tune] log: {name!r} is not one of params {list(params)}")
        if params[name][0] <= 0:
            raise ConfigError(f"[tune] log: {name!r} needs lo > 0; got {params[name][0]:g}")
    objective = metric_key(table, "objective", "tune", "iso2631_wk_rms")
    agg = table.get("aggregate", "mean")
    if agg not in AGGREGATES:
        raise ConfigError(f"[tune] aggregate must be one of {list(AGGREGATES)}; got {agg!r}")
    cvar = table_number(table, "cvar_fraction", "tune", 0.25, positive=True)
    if cvar > 1:
        raise ConfigError(f"[tune] cvar_fraction must be in (0, 1]; got {cvar!r}")
    temperature = table_number(table, "temperature", "tune", 0.05, positive=True)
    member_keys = ["speed", *names]
    members = _grid(table.get("members", {}), "tune.members", member_keys)
    held = _grid(table.get("held_out", {}), "tune.held_out", member_keys)
    for where, grid in (("members", members), ("held_out", held)):
        for name in grid:
            if name in params:
                raise ConfigError(f"[tune] {where}.{name}: {name} is a design parameter "
                                  f"(in params); it cannot also vary over the family")  # fmt: skip
    constraints = table.get("constraints", {})
    check_keys(constraints, tuple(CONSTRAINTS), "tune.constraints")
    constraints = {k: table_number(constraints, k, "tune.constraints") for k in constraints}
    roads = [run.road]
    if "roads" in table:
        if "road" in raw:
            raise ConfigError("[tune] roads replaces the [road] table: give one or the other")
        if not isinstance(table["roads"], list) or not table["roads"]:
            raise ConfigError(f"[tune] roads must be a non-empty list of road tables; "
                              f"got {table['roads']!r}")  # fmt: skip
        two = is_two_track(run.vehicle)
        roads = [build_road(r, base_dir, two_track=two) for r in table["roads"]]
    problem = TuneProblem(
        vehicle=run.vehicle, roads=roads, params=params, scenario=run.scenario,
        settings=run.settings, log=tuple(log), objective=objective, aggregate=agg,
        cvar_fraction=cvar, temperature=temperature, members=members, held_out=held,
        constraints=constraints,
        penalty=table_number(table, "penalty", "tune", 100.0, nonnegative=True),
    )  # fmt: skip
    return TuneConfig(model=run.model, problem=problem,
                      iterations=table_integer(table, "iterations", "tune", 100, 0),
                      learning_rate=table_number(table, "learning_rate", "tune", 0.1,
                                                 positive=True))  # fmt: skip


def load_tune_config(path: str | Path) -> TuneConfig:
    return parse_tune_config(read_toml(path), base_dir=Path(path).parent)


def run_tune_config(config: TuneConfig, callback=None):
    from .._analysis.tune import tune

    return tune(config.problem, iterations=config.iterations,
                learning_rate=config.learning_rate, callback=callback)  # fmt: skip


def tune_response_runs(problem: TuneProblem, report: dict) -> dict:
    """The baseline and tuned runs at the member with the largest baseline objective (the one the
    tuning had most to gain on), for `jaxhaul.plotting.plot_tune_response`."""
    from .._simulate.ride import simulate_ride
    from ..plotting import member_label

    obj = report["objective"]
    rows = report["baseline"]["members"]
    worst = int(np.argmax([-np.inf if r[obj] is None else r[obj] for r in rows]))
    member = {k: rows[worst][k] for k in problem.members}
    road = problem.roads[rows[worst].get("road", 0)]
    scenario = problem.scenario
    if "speed" in member:
        scenario = dataclasses.replace(scenario, speed=member.pop("speed"))
    sides = []
    for side in ("baseline", "tuned"):
        vehicle = dataclasses.replace(problem.vehicle, **report[side]["design"], **member)
        sol = simulate_ride(vehicle, road, scenario, problem.settings, throw=False)
        heave = vehicle.coordinate_names.index(vehicle.body_heave)
        sides.append((side, np.asarray(sol.ts), np.asarray(sol.qdd)[:, heave],
                      np.asarray(sol.tire_force)))  # fmt: skip
    label = member_label(rows[worst], [k for k in rows[worst] if k in problem.members],
                         member_units(type(problem.vehicle), rows[worst]))  # fmt: skip
    from .._analysis.metrics import METRIC_LONG_NAMES

    return {"title": f"member with the largest baseline {METRIC_LONG_NAMES.get(obj, obj)}: "
                     f"{label}",
            "heave": vehicle.body_heave, "tires": list(vehicle.tire_names),
            "sides": sides}  # fmt: skip


def member_units(cls: type, row: dict) -> dict[str, str]:
    """The unit of each key of a tune member row (`speed`, a vehicle parameter), for labels."""
    from .._models import described

    return {k: "m/s" if k == "speed" else described(cls, k)["unit"] or "" for k in row}
