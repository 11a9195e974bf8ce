"""`jaxhaul ramp CONFIG.toml [--json] [--out RESULT.json] [--plot DIR]`: the steady full-throttle
speed of the underground fleet presets up a ramp, from the powertrain model (engine curve, gears,
rotating inertias; `jaxhaul._fleet.powertrain`), beside the rule-based `eta P / (m g (sin theta +
f_r cos theta))` of the presets (docs/underground_powertrain.md).

```toml
[vehicle]
preset = "lhd/cat-cl215"            # or presets = ["lhd/cat-cl215", "haul-truck/mean"]
load = "loaded"                     # "loaded" | "empty", or a list of both
# [vehicle.overrides]               # fleet_vehicle overrides (assumptions, derived values)
[road]
grade = [0.0, 0.142857, 0.2]        # rise over run, uphill; a number or a list
# rolling_resistance = 0.03         # default: the preset's (number or list)
# [powertrain]                      # overrides of the powertrain rules (powertrain_parameters)
# rated_speed_rpm = 2100.0
# n_gears = 4
# gear_ratios = [3.0, 2.0, 1.4, 1.0]
# drag_area = 0.0                   # C_d A [m^2] (0: no drag, the default at these speeds)
```
The family is every (preset, load, grade, rolling resistance); one compiled, vmapped call runs it.
Exit status 0, or 3 when some member cannot climb its grade in any gear.
"""

import dataclasses
import itertools
from pathlib import Path

import numpy as np

from . import ConfigError, check_keys, read_toml
from .._fleet.derived import ramp_speed
from .._fleet.powertrain import (
    AIR_DENSITY, DERIVED_POWERTRAIN, POWERTRAIN_ASSUMPTIONS, RPM, drivetrain, powertrain_parameters,
    ramp_speed_model, stack_drivetrains,
)  # fmt: skip
from .stop import _vehicles
from .family import (
    check_family_size, json_ready, number_value, values,
)  # fmt: skip
from .._fleet.vehicle import fleet_vehicle

BATCH_GEARS = 5  # gears padded to at least this (the presets' most): fewer compiled programs
POWERTRAIN_KEYS = (*POWERTRAIN_ASSUMPTIONS, *DERIVED_POWERTRAIN, "drag_area", "air_density")


@dataclasses.dataclass
class RampConfig:
    """A parsed ramp config: the members (one dict per member, SI) and the powertrain overrides."""

    members: list[dict]
    axes: dict[str, list]
    vehicles: dict  # preset -> fleet_vehicle dict
    powertrains: dict  # preset -> powertrain_parameters dict
    overrides: dict  # the [powertrain] overrides of the rules
    drag_area: float
    air_density: float


def parse_ramp_config(raw: dict) -> RampConfig:
    """Validate a ramp config dict (see the module docstring); ConfigError names the field."""
    check_keys(raw, ("vehicle", "road", "powertrain"), "top level")
    if "vehicle" not in raw:
        raise ConfigError("[vehicle] table is required (preset = \"<category>/<model>\")")
    if "params" in raw["vehicle"]:
        raise ConfigError("[vehicle.params] is not used by `jaxhaul ramp` (the rotating inertias "
                          "come from the powertrain; override them in [powertrain])")
    names, loads, overrides, _ = _vehicles(raw["vehicle"])
    road = raw.get("road", {})
    check_keys(road, ("grade", "rolling_resistance"), "road")
    grades = values(road, "grade", "road", None)
    rolling = (values(road, "rolling_resistance", "road", None, nonnegative=True)
               if "rolling_resistance" in road else [None])  # fmt: skip
    table = raw.get("powertrain", {})
    check_keys(table, POWERTRAIN_KEYS, "powertrain")
    powertrain = {k: v for k, v in table.items() if k not in ("drag_area", "air_density")}
    drag_area = number_value(table.get("drag_area", 0.0), "powertrain", "drag_area",
                              nonnegative=True)  # fmt: skip
    air_density = number_value(table.get("air_density", AIR_DENSITY), "powertrain",
                                "air_density", positive=True)  # fmt: skip
    vehicles, powertrains = {}, {}
    for name in names:
        try:
            vehicles[name] = fleet_vehicle(name, overrides)
        except (TypeError, ValueError) as e:
            raise ConfigError(f"[vehicle.overrides] {e}") from e
        try:
            powertrains[name] = powertrain_parameters(vehicles[name], powertrain)
        except (TypeError, ValueError) as e:
            raise ConfigError(f"[powertrain] {name}: {e}") from e
    check_family_size({"presets": len(names), "loads": len(loads), "grade": len(grades),
                       "rolling_resistance": len(rolling)})  # fmt: skip
    members = []
    for name, load, grade, rr in itertools.product(names, loads, grades, rolling):
        v = vehicles[name]
        d, asm = v["derived"], v["assumptions"]
        members.append({
            "preset": name, "load": load, "grade": grade, "m": d[f"m_{load}"],
            "rolling_resistance": asm["rolling_resistance"] if rr is None else rr,
            "gross_power": v["si"]["gross_power"], "efficiency":
            powertrains[name]["values"]["efficiency"], "max_speed": d["max_speed"],
        })  # fmt: skip
    axes = {"preset": names, "load": loads, "grade": grades, "rolling_resistance": rolling}
    return RampConfig(members, axes, vehicles, powertrains, powertrain, drag_area, air_density)


def load_ramp_config(path: str | Path) -> RampConfig:
    return parse_ramp_config(read_toml(path))


def run_ramp_config(config: RampConfig) -> dict:
    """The family's ramp speeds (model and rule): a dict of per-member lists (JSON-ready)."""
    by_name = {n: drivetrain(v, config.overrides) for n, v in config.vehicles.items()}
    mem = config.members
    n = len(mem)
    padded = max(8, 1 << (n - 1).bit_length())  # batch sizes 8, 16, ...: fewer compiles
    index = list(range(n)) + [0] * (padded - n)
    dts = stack_drivetrains([by_name[mem[i]["preset"]] for i in index], n_gears=BATCH_GEARS)

    def col(key):
        return np.array([mem[i][key] for i in index], dtype=float)

    out = ramp_speed_model(dts, col("m"), col("grade"), col("rolling_resistance"),
                           config.drag_area, config.air_density)  # fmt: skip
    out = {k: np.asarray(v)[:n] for k, v in out.items()}
    rule = [ramp_speed(m["gross_power"], m["efficiency"], m["m"], m["grade"],
                       m["rolling_resistance"], m["max_speed"]) for m in mem]  # fmt: skip
    can = [bool(c) for c in out["can_climb"]]
    report = {
        "ramp_speed_m_s": out["speed"].tolist(),
        "gear": [int(g) + 1 if c else None for g, c in zip(out["gear"], can, strict=True)],
        "engine_speed_rpm": (out["engine_speed"] / RPM).tolist(),
        "engine_power_W": out["engine_power"].tolist(),
        "rule_ramp_speed_m_s": [r if r > 0 else None for r in rule],
        "governed": [bool(g) for g in out["governed"]],
        "can_climb": can,
        "status": [0 if c else 3 for c in can],
        "reason": ["" if c else "cannot climb the grade in any gear (peak traction below the "
                   "resistance)" for c in can],
    }  # fmt: skip
    report["members"] = {k: [m[k] for m in mem] for k in
                         ("preset", "load", "grade", "rolling_resistance", "m")}  # fmt: skip
    report["powertrain"] = {
        name: {k: p["values"][k] for k in ("rated_speed_rpm", "rated_torque", "peak_torque",
                                           "n_gears", "gear_ratios", "final_drive", "efficiency",
                                           "r", "I_e", "I_t", "I_d", "I_w")}
        for name, p in config.powertrains.items()
    }  # fmt: skip
    report["units"] = {"ramp_speed_m_s": "m/s", "engine_speed_rpm": "rpm", "engine_power_W": "W",
                       "grade": "rise over run", "m": "kg", "gear": "1 = first gear",
                       "rated_torque": "N m", "r": "m", "I_e": "kg m^2"}  # fmt: skip
    return json_ready(report)
