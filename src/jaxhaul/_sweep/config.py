"""The [sweep] table (interface contract): plan, parameters and bounds, validated with clear errors.

```toml
[sweep]
plan = "grid"              # "grid" | "lhs" | "sobol"
samples = 64               # lhs, sobol (sobol: a power of 2)
seed = 0                   # lhs, sobol (default 0)
save_histories = false     # true: q and tire_force per design; or a list of names
[sweep.params]
k_s = { range = [1.0e4, 4.0e4], points = 8 }                   # absolute values
c_s = { scale = [0.5, 2.0], spacing = "log", points = 5 }       # factors on the base value
[sweep.road]               # optional, with [road] type = "iso8608": every design on each road
class = ["A", "B", "C"]    # ISO 8608 classes, crossed with
seed = [1, 2]              # the random phases' seeds
```
"""

import dataclasses
import difflib
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from .._config import (
    build_road, check_keys, contract_names, is_two_track, table_choice, ConfigError,
    parse_config, read_toml, RunConfig,
)  # fmt: skip
from .._models import parameter_aliases, parameter_defaults, resolve_model
from .plan import ROAD_VARIANT, ParamSpec, SweepSpec, plan_designs

PLANS = ("grid", "lhs", "sobol")
SPACINGS = ("linear", "log")
HISTORY_VARIABLES = ("q", "qd", "qdd", "tire_force", "tire_compression", "road_height",
                     "suspension_compression", "suspension_power", "tire_damper_power")  # fmt: skip
DEFAULT_HISTORIES = ("q", "tire_force")
SWEEP_KEYS = ("plan", "samples", "seed", "params", "save_histories", "road")


@dataclasses.dataclass
class SweepConfig:
    """A sweep config: the base run (one design), the [sweep] spec and its design table, and
    the road variants of a `[sweep.road]` table (`RoadVariants`; None: the run's one road)."""

    run: RunConfig
    spec: SweepSpec
    designs: dict[str, np.ndarray]
    roads: "RoadVariants | None" = None

    @property
    def n_designs(self) -> int:
        return len(next(iter(self.designs.values())))


@dataclasses.dataclass(frozen=True)
class RoadVariants:
    """The ISO 8608 roads a sweep crosses its designs with: `labels` per variant ({"class",
    "seed"}), `roads` the Roads stacked along a leading axis (one pytree: a design picks its
    road by index inside the compiled batch)."""

    labels: tuple[dict, ...]
    roads: object


def parse_road_variants(raw: dict, base_dir: Path, two_track: bool = False) -> RoadVariants | None:
    """The `[sweep.road]` table: `class` (list of ISO 8608 classes) and/or `seed` (list of
    integers) of the config's `[road] type = "iso8608"`, crossed: every class with every seed
    (class outer). None without the table."""
    table = raw.get("sweep", {}).get("road")
    if table is None:
        return None
    check_keys(table, ("class", "seed"), "sweep.road")
    road = raw.get("road", {})
    if road.get("type") != "iso8608":
        raise ConfigError("[sweep.road] varies an ISO 8608 road: it needs [road] type = "
                          f"\"iso8608\"; got type = {road.get('type', 'flat')!r}")  # fmt: skip
    classes = table.get("class", [road.get("class", "C")])
    seeds = table.get("seed", [road.get("seed", 0)])
    for key, values in (("class", classes), ("seed", seeds)):
        if not isinstance(values, list) or not values:
            raise ConfigError(f"[sweep.road] {key} must be a non-empty list, e.g. "
                              f"{key} = {['A', 'B', 'C'] if key == 'class' else [1, 2, 3]}")
        if len(set(map(str, values))) != len(values):
            raise ConfigError(f"[sweep.road] {key} lists a value twice: {values}")
    labels, roads = [], []
    for c in classes:
        for s in seeds:
            where = f"sweep.road (class {c!r}, seed {s!r})"
            try:
                roads.append(build_road(road | {"class": c, "seed": s}, base_dir,
                                        two_track=two_track))  # fmt: skip
            except ConfigError as e:
                raise ConfigError(f"[{where}] {e}") from e
            labels.append({"class": str(c), "seed": int(s)})
    stacked = jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *roads)
    return RoadVariants(tuple(labels), stacked)


def _integer(table: dict, key: str, where: str, minimum: int) -> int:
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"[{where}] {key} must be an integer; got {value!r}")
    if value < minimum:
        raise ConfigError(f"[{where}] {key} must be >= {minimum}; got {value!r}")
    return value


def _bounds(entry: dict, kind: str, where: str) -> tuple[float, float]:
    pair = entry[kind]
    if not isinstance(pair, list) or len(pair) != 2:
        raise ConfigError(f"[{where}] {kind} must be [lo, hi]; got {pair!r}")
    for v in pair:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ConfigError(f"[{where}] {kind} must hold two finite numbers; got {pair!r}")
    lo, hi = float(pair[0]), float(pair[1])
    if not lo < hi:
        raise ConfigError(f"[{where}] {kind} = [lo, hi] needs lo < hi; got {pair!r}")
    return lo, hi


def check_parameter(name: str, base: dict[str, float], where: str) -> None:
    """ConfigError unless `name` is one of the model's parameters (the keys of `base`)."""
    if name not in base:
        hint = difflib.get_close_matches(name, list(base), n=1)
        fix = f" (did you mean {hint[0]!r}?)" if hint else f"; parameters: {', '.join(base)}"
        raise ConfigError(f"{where} unknown parameter {name!r}{fix}")


def parse_param(name: str, entry, plan: str, base: dict[str, float]) -> ParamSpec:
    """One [sweep.params] entry, checked against the model's parameters and the plan."""
    where = f"sweep.params.{name}"
    check_parameter(name, base, "[sweep.params]")
    if not isinstance(entry, dict):
        raise ConfigError(f"[{where}] must be a table such as {{ range = [lo, hi] }} or "
                          f"{{ scale = [lo, hi] }}; got {entry!r}")  # fmt: skip
    check_keys(entry, ("range", "scale", "spacing", "points"), where)
    kinds = [k for k in ("range", "scale") if k in entry]
    if len(kinds) != 1:
        raise ConfigError(f"[{where}] needs exactly one of range = [lo, hi] (absolute) or "
                          f"scale = [lo, hi] (factors on the base value)")  # fmt: skip
    kind = kinds[0]
    lo, hi = _bounds(entry, kind, where)
    spacing = table_choice(entry, "spacing", where, SPACINGS, "linear")
    if spacing == "log" and lo <= 0:
        raise ConfigError(f"[{where}] spacing = \"log\" needs {kind} lo > 0; got {lo!r}")
    if kind == "scale" and base[name] == 0:
        raise ConfigError(f"[{where}] scale multiplies the base value of {name}, which is 0: "
                          f"every design would be 0; use range = [lo, hi]")  # fmt: skip
    points = None
    if plan == "grid":
        if "points" not in entry:
            raise ConfigError(f"[{where}] plan = \"grid\" needs points = N (N >= 2)")
        points = _integer(entry, "points", where, 2)
    elif "points" in entry:
        raise ConfigError(f"[{where}] points is for plan = \"grid\"; plan = \"{plan}\" takes "
                          f"[sweep] samples = N")  # fmt: skip
    return ParamSpec(name, kind, lo, hi, spacing, points)


def _histories(value) -> tuple[str, ...]:
    if isinstance(value, bool):
        return DEFAULT_HISTORIES if value else ()
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"[sweep] save_histories must be true, false or a list of names from "
                          f"{list(HISTORY_VARIABLES)}; got {value!r}")  # fmt: skip
    for v in value:
        if v not in HISTORY_VARIABLES:
            raise ConfigError(f"[sweep] save_histories: unknown variable {v!r}; "
                              f"choose from {list(HISTORY_VARIABLES)}")  # fmt: skip
    return tuple(dict.fromkeys(value))


def parse_sweep(table, base: dict[str, float], aliases: dict[str, str] | None = None) -> SweepSpec:
    """A SweepSpec from a [sweep] table; `base` maps the model's parameters to the base design,
    `aliases` descriptive names to them (`jaxhaul._models.parameter_aliases`)."""
    check_keys(table, SWEEP_KEYS, "sweep")
    if "plan" not in table:
        raise ConfigError(f"[sweep] plan is required: one of {list(PLANS)}")
    plan = table_choice(table, "plan", "sweep", PLANS, None)
    samples = seed = None
    if plan == "grid":
        for key in ("samples", "seed"):
            if key in table:
                raise ConfigError(f"[sweep] {key} is for plan = \"lhs\" or \"sobol\"; a grid takes "
                                  f"points = N per parameter in [sweep.params]")  # fmt: skip
    else:
        if "samples" not in table:
            raise ConfigError(f"[sweep] plan = \"{plan}\" needs samples = N")
        samples = _integer(table, "samples", "sweep", 1)
        if plan == "sobol" and samples & (samples - 1):
            below = 1 << (samples.bit_length() - 1)
            raise ConfigError(f"[sweep] plan = \"sobol\" needs samples = a power of 2 (Sobol "
                              f"points are balanced only then); got {samples}: use {below} or "
                              f"{2 * below}, or plan = \"lhs\"")  # fmt: skip
        seed = _integer(table, "seed", "sweep", 0) if "seed" in table else 0
    params = contract_names(table.get("params"), aliases or {}, "sweep.params")
    if not isinstance(params, dict) or not params:
        raise ConfigError("[sweep.params] needs at least one parameter, e.g. "
                          "k_s = { range = [1.0e4, 4.0e4], points = 8 }")  # fmt: skip
    specs = tuple(parse_param(name, entry, plan, base) for name, entry in params.items())
    return SweepSpec(plan, specs, samples, seed, _histories(table.get("save_histories", False)))


def base_parameters(config: RunConfig) -> dict[str, float]:
    """The base design of a single-design RunConfig: parameter name -> value."""
    names = parameter_defaults(resolve_model(config.model))
    return {name: float(getattr(config.vehicle, name)) for name in names}


def parse_sweep_config(raw: dict, base_dir: Path = Path(".")) -> SweepConfig:
    """Validate a full config dict with a [sweep] table and build its design table."""
    run = parse_config(raw, base_dir)
    if run.n_designs is not None:
        listed = [k for k, v in raw["vehicle"].get("params", {}).items() if isinstance(v, list)]
        raise ConfigError(f"[vehicle.params] a sweep's base design takes single values; "
                          f"{', '.join(listed)} listed: move them to [sweep.params]")  # fmt: skip
    if "sweep" not in raw:
        raise ConfigError("a sweep config needs a [sweep] table (plan = \"grid\" | \"lhs\" | "
                          "\"sobol\", [sweep.params])")  # fmt: skip
    spec = parse_sweep({k: v for k, v in raw["sweep"].items() if k != "road"},
                       base_parameters(run), parameter_aliases(resolve_model(run.model)))
    designs = plan_designs(spec, base_parameters(run))
    roads = parse_road_variants(raw, base_dir, is_two_track(run.vehicle))
    if roads is not None:  # every design on every road: road variant outer, design inner
        if run.settings.batch_steps == "shared":
            raise ConfigError("[sweep.road] gives each design its own road: it needs "
                              "[solver] batch_steps = \"independent\" (the default)")  # fmt: skip
        n, m = len(next(iter(designs.values()))), len(roads.labels)
        designs = {k: np.tile(v, m) for k, v in designs.items()}
        designs[ROAD_VARIANT] = np.repeat(np.arange(m, dtype=np.float64), n)
    return SweepConfig(run, spec, designs, roads)


def load_sweep(path: str | Path) -> SweepConfig:
    """Read and validate a TOML sweep config file."""
    return parse_sweep_config(read_toml(path), base_dir=Path(path).parent)
