"""`jaxhaul bench CONFIG.toml [--json] [--plot DIR]`: the seed-002 bench stand (interface contract).

```toml
[vehicle]
model = "quarter-bench"          # parameters as the quarter car
[vehicle.params]
c_s = 1500.0
[scenario]
amplitude = 0.05                 # m (the seed's 50 mm irregularity)
frequencies = { range = [0.5, 25.0], points = 32, spacing = "log" }   # Hz; log by default
# settle = 8.0                   # s before measuring (default: slowest mode decayed to 1e-6)
# periods = 5                    # measured whole periods per frequency
# samples_per_period = 200
[solver]
rtol = 1e-8
```
"""

import dataclasses
from pathlib import Path

import numpy as np

from . import (
    check_keys, table_choice, table_integer, table_number, build_solver, build_vehicle,
    ConfigError, read_toml,
)  # fmt: skip
from .._models import model_names

SCENARIO_KEYS = ("amplitude", "frequencies", "settle", "periods", "samples_per_period")


@dataclasses.dataclass
class BenchConfig:
    """A parsed bench config: the car, the support amplitude [m], the frequencies [Hz], the
    measuring options and the solver settings."""

    vehicle: object
    amplitude: float
    frequencies: np.ndarray
    settle: float | None
    periods: int
    samples_per_period: int
    settings: object


def _frequencies(table) -> np.ndarray:
    where = "scenario.frequencies"
    spec = table.get("frequencies")
    if spec is None:
        raise ConfigError("[scenario] frequencies is required, e.g. frequencies = "
                          "{ range = [0.5, 25.0], points = 32 } (Hz)")  # fmt: skip
    if not isinstance(spec, dict):
        raise ConfigError(f"[scenario] frequencies must be a table {{ range = [lo, hi], points = "
                          f"N, spacing = \"log\" }}; got {spec!r}")  # fmt: skip
    check_keys(spec, ("range", "points", "spacing"), where)
    bounds = spec.get("range")
    if (not isinstance(bounds, list) or len(bounds) != 2
            or not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds)):
        raise ConfigError(f"[{where}] range must be [lo, hi] in Hz; got {bounds!r}")
    lo, hi = float(bounds[0]), float(bounds[1])
    if not 0 < lo < hi:
        raise ConfigError(f"[{where}] range must satisfy 0 < lo < hi (Hz); got [{lo}, {hi}]")
    points = table_integer(spec, "points", where, 32, 2)
    spacing = table_choice(spec, "spacing", where, ("log", "linear"), "log")
    return np.geomspace(lo, hi, points) if spacing == "log" else np.linspace(lo, hi, points)


def parse_bench_config(raw: dict) -> BenchConfig:
    """Validate a bench config dict (see the module docstring)."""
    check_keys(raw, ("vehicle", "scenario", "solver", "road"), "top level")
    if "road" in raw:
        raise ConfigError("[road]: the bench support is the road (h = amplitude sin(2 pi f t)); "
                          "remove the [road] table and set [scenario] amplitude and frequencies")
    if "vehicle" not in raw:
        raise ConfigError("[vehicle] table is required (model = \"quarter-bench\")")
    model, vehicle, _, n = build_vehicle(raw["vehicle"])
    if model not in model_names(command="bench"):
        raise ConfigError(f"[vehicle] model must be one of {model_names(command='bench')} for "
                          f"`jaxhaul bench`; got {model!r}")  # fmt: skip
    if n is not None:
        raise ConfigError("[vehicle.params] lists several designs; the bench runs one design "
                          "over a frequency range (give single values)")  # fmt: skip
    table = raw.get("scenario", {})
    check_keys(table, SCENARIO_KEYS, "scenario")
    settle = table.get("settle")
    return BenchConfig(
        vehicle=vehicle,
        amplitude=table_number(table, "amplitude", "scenario", 0.05, positive=True),
        frequencies=_frequencies(table),
        settle=None if settle is None else table_number(table, "settle", "scenario", positive=True),
        periods=table_integer(table, "periods", "scenario", 5, 1),
        samples_per_period=table_integer(table, "samples_per_period", "scenario", 200, 8),
        settings=build_solver(raw.get("solver", {}), contact_events=True),
    )


def load_bench_config(path: str | Path) -> BenchConfig:
    return parse_bench_config(read_toml(path))


def run_bench_config(config: BenchConfig):
    from .._analysis.bench import bench_sweep

    return bench_sweep(
        config.vehicle, config.amplitude, config.frequencies, settle=config.settle,
        periods=config.periods, samples_per_period=config.samples_per_period,
        settings=config.settings,
    )  # fmt: skip
