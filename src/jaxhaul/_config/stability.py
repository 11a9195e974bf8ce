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

from . import check_keys, read_toml
from .family import json_ready, scenario_speeds
from .._rail.rail_models import build_rail_vehicle
from .._rail.stability import stability_over_speeds


def parse_stability_config(raw: dict, base_dir: Path = Path(".")):
    """(system, speeds) from a stability config; ConfigError names the field."""
    check_keys(raw, ("vehicle", "scenario"), "top level")
    system, _ = build_rail_vehicle(raw.get("vehicle"), base_dir)
    scenario = raw.get("scenario", {})
    return system, scenario_speeds(scenario)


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
