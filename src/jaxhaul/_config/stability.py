"""`jaxhaul stability CONFIG.toml [--json] [--out RESULT.json] [--plot DIR]`: linear stability
of a rail vehicle's steady motion over speed and its critical speed (models-rail.md, interface).

```toml
[vehicle]
model = "wheelset"                   # or "mine-locomotive", or a description file (.toml)
submodel = "full"                    # described vehicles: "full", "vertical", "lateral"
[vehicle.params]                     # the model's fields (SI), e.g.
k_y = 5.0e5                          # N/m
gamma = 0.05                         # equivalent conicity
[scenario]
speeds = { range = [5.0, 120.0], points = 24 }   # m/s; or a list of speeds
```
"""

from pathlib import Path

import numpy as np

from . import ConfigError, check_keys, table_number, read_toml
from .family import json_ready, sweep_values
from .._rail.rail_models import build_rail_vehicle
from .._rail.stability import stability_over_speeds


def parse_stability_config(raw: dict, base_dir: Path = Path(".")):
    """(system, speeds) from a stability config; ConfigError names the field."""
    check_keys(raw, ("vehicle", "scenario"), "top level")
    system, _ = build_rail_vehicle(raw.get("vehicle"), base_dir)
    scenario = raw.get("scenario", {})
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
    return system, speeds


def run_stability(config) -> dict:
    """`jaxhaul stability`'s report of a config (TOML path or dict)."""
    raw = config if isinstance(config, dict) else read_toml(config)
    base_dir = Path(".") if isinstance(config, dict) else Path(config).resolve().parent
    system, speeds = parse_stability_config(raw, base_dir)
    report = stability_over_speeds(system, speeds)
    report["model"] = raw["vehicle"]["model"]
    report["units"] = {"critical_speed_m_s": "m/s", "frequency_hz": "Hz",
                       "max_real_part": "1/s", "eigenvalues": "1/s"}  # fmt: skip
    return json_ready(report)
