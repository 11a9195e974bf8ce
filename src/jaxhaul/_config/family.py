"""Config lists and reports shared by the family commands (`stop`, `turn`, `ramp`,
`stability`): numbers or lists of numbers, sweep grids, and the JSON report they print."""

import math

import numpy as np

from .ride import ConfigError, check_keys, table_choice, table_number


LOADS = ("loaded", "empty")  # a fleet preset's two weights
MAX_MEMBERS = 100_000  # members of one family command's run: all in one batch, in memory


def check_family_size(sizes: dict) -> None:
    """A ConfigError, before any member is built, when the family the lists make (their
    product: every combination is a member) exceeds `MAX_MEMBERS`; `sizes`: list name -> length."""
    n = math.prod(sizes.values())
    if n > MAX_MEMBERS:
        listed = ", ".join(f"{k} {v}" for k, v in sizes.items() if v > 1)
        raise ConfigError(f"the family has {n} members ({listed}); one run takes at most "
                          f"{MAX_MEMBERS} (all in one batch): shorten the lists, or split the "
                          f"family into several configs")  # fmt: skip


def number_value(value, where: str, key: str, *, positive=False, nonnegative=False) -> float:
    """`value` (of `key` in [where]) as a finite float, checked as `_config.table_number` does."""
    return table_number({key: value}, key, where, positive=positive, nonnegative=nonnegative)


def values(table: dict, key: str, where: str, default, **checks) -> list:
    """A number or a non-empty list of numbers -> list of floats; a missing key: [default]."""
    if key not in table:
        if default is None:
            raise ConfigError(f"[{where}] {key} is required")
        return [default]
    value = table[key]
    items = value if isinstance(value, list) else [value]
    if not items:
        raise ConfigError(f"[{where}] {key} must be a number or a non-empty list of numbers")
    return [number_value(v, where, key, **checks) for v in items]


def sweep_values(spec, key: str) -> list[float]:
    """A `[sweep.params]` entry: `{ range = [lo, hi], points = N, spacing }` or
    `{ values = [...] }` -> list of floats."""
    where = f"sweep.params.{key}"
    if not isinstance(spec, dict):
        raise ConfigError(f"[{where}] must be a table {{ range = [lo, hi], points = N }} or "
                          f"{{ values = [...] }}; got {spec!r}")  # fmt: skip
    check_keys(spec, ("range", "points", "spacing", "values"), where)
    if "values" in spec:
        return values(spec, "values", where, None)
    bounds = spec.get("range")
    if not isinstance(bounds, list) or len(bounds) != 2:
        raise ConfigError(f"[{where}] range must be [lo, hi]; got {bounds!r}")
    lo, hi = (number_value(b, where, "range") for b in bounds)
    points = spec.get("points", 5)
    if isinstance(points, bool) or not isinstance(points, int) or points < 1:
        raise ConfigError(f"[{where}] points must be an integer >= 1; got {points!r}")
    spacing = table_choice(spec, "spacing", where, ("linear", "log"), "linear")
    if spacing == "log":
        if not 0 < lo <= hi:
            raise ConfigError(f"[{where}] a log spacing needs 0 < lo <= hi; got [{lo}, {hi}]")
        return [float(x) for x in np.geomspace(lo, hi, points)]
    return [float(x) for x in np.linspace(lo, hi, points)]


def json_ready(x):
    """A report with NaN and inf as None (JSON null), recursively."""
    if isinstance(x, dict):
        return {k: json_ready(v) for k, v in x.items()}
    if isinstance(x, list):
        return [json_ready(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def vehicle_loads(table: dict) -> list[str]:
    """[vehicle] load: "loaded" (default), "empty", or a non-empty list of them."""
    loads = table.get("load", "loaded")
    loads = loads if isinstance(loads, list) else [loads]
    if not loads:
        raise ConfigError(f"[vehicle] load is an empty list: give one of {list(LOADS)} or a "
                          f"list of them")  # fmt: skip
    for load in loads:
        if load not in LOADS:
            raise ConfigError(f"[vehicle] load must be one of {list(LOADS)} or a list of them; "
                              f"got {load!r}")  # fmt: skip
    return loads


def scenario_speeds(scenario: dict) -> np.ndarray:
    """[scenario] speeds of the rail commands: a list or a sweep grid of at least 2 increasing
    positive speeds [m/s]."""
    check_keys(scenario, ("speeds",), "scenario")
    if "speeds" not in scenario:
        raise ConfigError("[scenario] speeds is required: { range = [lo, hi], points = N } or a "
                          "list [m/s]")  # fmt: skip
    spec = scenario["speeds"]
    speeds = [table_number({"speeds": v}, "speeds", "scenario", positive=True) for v in spec] \
        if isinstance(spec, list) else sweep_values(spec, "speeds")  # fmt: skip
    speeds = np.asarray(speeds, dtype=float)
    if speeds.size < 2 or np.any(speeds <= 0) or np.any(np.diff(speeds) <= 0):
        raise ConfigError("[scenario] speeds must be at least 2 increasing positive speeds [m/s]")
    return speeds


def fleet_preset_names(names: list, key: str) -> list[str]:
    """[vehicle] `key` (preset or presets): fleet preset names or patterns, expanded."""
    from .._fleet.vehicle import expand_preset_names

    for name in names:
        if not isinstance(name, str):
            raise ConfigError(f"[vehicle] presets must be preset names (text, see `jaxhaul "
                              f"list`); got {name!r}")  # fmt: skip
    try:
        names = expand_preset_names(names)
    except ValueError as e:
        raise ConfigError(f"[vehicle] {key}: {e}") from e
    return names
