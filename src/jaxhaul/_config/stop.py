"""`jaxhaul stop CONFIG.toml [--json] [--out RESULT.json] [--plot DIR]`: straight-line stops of
the underground fleet presets (models-underground.md, interface), batched over a family.

```toml
[vehicle]
preset = "lhd/cat-cl215"            # or presets = ["lhd/cat-cl215", "haul-truck/*"], or "*"
load = "loaded"                     # "loaded" | "empty", or a list of both
# [vehicle.overrides]               # fleet_vehicle overrides (assumptions, derived values)
# [vehicle.params]
# m_r = 0.0                         # kg, rotating inertias' equivalent mass (presets: 0)
[scenario]
speed = [2.0, 4.4704, 6.0]          # m/s; a number or a list
[road]
grade = [-0.125, 0.0, 0.125]        # rise over run in the travel direction, negative downhill
[brake]
delay = "msha"                      # s (number or list), or "msha": the M-1 class response + 1 s
mu = 0.6                            # friction-limited braking on all wheels (default: preset's)
# split_front = 0.6                 # fixed brake split (front share): braking until an axle locks
# deceleration = 3.0                # m/s^2, prescribed brake deceleration, instead of mu
rolling_resistance = 0.03           # default: the preset's
# [proximity]
# detection_distance = 12.0         # m: does the machine stop short of a person detected there?
# [sweep.params]                    # another way to give the family (a grid with the lists):
# speed = { range = [1.0, 6.0], points = 6, spacing = "linear" }
```
The family is the Cartesian product of every listed value; one compiled, vmapped call runs it.
"""

import dataclasses
import itertools
import math
from pathlib import Path

import numpy as np

from . import ConfigError, check_keys, table_choice, read_toml
from .family import (
    check_family_size, fleet_preset_names, json_ready, number_value, sweep_values, values,
    vehicle_loads,
)  # fmt: skip
from .._fleet.stopping import (
    MSHA_CLASS_LABELS, STOP_REASONS, friction_brake_force, gap_margin, msha_limit_m,
    msha_response_time_s, split_brake_force, stop_batch, time_to_close,
)  # fmt: skip
from .._fleet.vehicle import fleet_vehicle

MAX_GRADE = 1.0  # rise over run (45 deg): a grade beyond it is percent written for a fraction
SWEEPABLE = ("speed", "grade", "delay", "mu", "deceleration", "rolling_resistance", "m_r",
             "split_front")  # fmt: skip


@dataclasses.dataclass
class StopConfig:
    """A parsed stop config: the members of the family (one dict per member, inputs in SI) and
    the options."""

    members: list[dict]
    axes: dict[str, list]
    braking: str  # "friction" | "deceleration"
    detection_distance: float | None


def _vehicles(table: dict) -> tuple[list[str], list[str], dict, float | list]:
    check_keys(table, ("preset", "presets", "load", "overrides", "params"), "vehicle")
    if ("preset" in table) == ("presets" in table):
        raise ConfigError("[vehicle] give exactly one of preset = \"<category>/<model>\" or "
                          "presets = [...] (see `jaxhaul list`)")  # fmt: skip
    key = "preset" if "preset" in table else "presets"
    names = table[key] if isinstance(table[key], list) else [table[key]]
    if not names:
        raise ConfigError(f"[vehicle] {key} is an empty list: name at least one preset "
                          f"(see `jaxhaul list`)")  # fmt: skip
    names = fleet_preset_names(names, key)
    loads = vehicle_loads(table)
    overrides = table.get("overrides", {})
    if not isinstance(overrides, dict):
        raise ConfigError(f"[vehicle.overrides] must be a table; got {overrides!r}")
    params = table.get("params", {})
    check_keys(params, ("m_r",), "vehicle.params")
    m_r = values(params, "m_r", "vehicle.params", 0.0, nonnegative=True)
    return names, loads, overrides, m_r


def parse_stop_config(raw: dict) -> StopConfig:
    """Validate a stop config dict (see the module docstring); ConfigError names the field."""
    check_keys(raw, ("vehicle", "scenario", "road", "brake", "proximity", "sweep"), "top level")
    if "vehicle" not in raw:
        raise ConfigError("[vehicle] table is required (preset = \"<category>/<model>\")")
    names, loads, overrides, m_r = _vehicles(raw["vehicle"])
    scenario = raw.get("scenario", {})
    check_keys(scenario, ("speed", "grade"), "scenario")
    road = raw.get("road", {})
    check_keys(road, ("grade", "type"), "road")
    if road.get("type", "flat") != "flat":
        raise ConfigError(f"[road] type must be \"flat\" for `jaxhaul stop` (a straight graded "
                          f"road); got {road.get('type')!r}")  # fmt: skip
    if "grade" in scenario and "grade" in road:
        raise ConfigError("grade is given in both [scenario] and [road]; give it once")
    grade_table, grade_where = (scenario, "scenario") if "grade" in scenario else (road, "road")
    axes = {
        "speed": values(scenario, "speed", "scenario", None, positive=True),
        "grade": values(grade_table, "grade", grade_where, 0.0),
        "m_r": m_r,
    }
    brake = raw.get("brake", {})
    check_keys(brake, ("delay", "mu", "deceleration", "rolling_resistance", "split_front"),
                "brake")
    if "mu" in brake and "deceleration" in brake:
        raise ConfigError("[brake] give either mu (friction-limited braking) or deceleration "
                          "(prescribed, m/s^2), not both")  # fmt: skip
    braking = "deceleration" if "deceleration" in brake else "friction"
    if "split_front" in brake and braking != "friction":
        raise ConfigError("[brake] split_front (a fixed brake split, braking until an axle "
                          "locks) needs friction-limited braking (mu), not deceleration")
    axes["split_front"] = [None]
    if "split_front" in brake:
        axes["split_front"] = values(brake, "split_front", "brake", None, nonnegative=True)
        if not all(0.0 <= x <= 1.0 for x in axes["split_front"]):
            raise ConfigError(f"[brake] split_front must be in [0, 1] (the front axle's share "
                              f"of the brake force); got {brake['split_front']!r}")  # fmt: skip
    if braking == "deceleration":
        axes["deceleration"] = values(brake, "deceleration", "brake", None, positive=True)
    else:
        axes["mu"] = values(brake, "mu", "brake", math.nan, positive=True) if "mu" in brake \
            else [None]  # fmt: skip
    if brake.get("delay") == "msha":
        axes["delay"] = ["msha"]
    elif isinstance(brake.get("delay"), str):
        raise ConfigError(f"[brake] delay must be a number [s], a list, or \"msha\"; got "
                          f"{brake['delay']!r}")  # fmt: skip
    else:
        axes["delay"] = values(brake, "delay", "brake", 0.0, nonnegative=True)
    axes["rolling_resistance"] = (
        values(brake, "rolling_resistance", "brake", None, nonnegative=True)
        if "rolling_resistance" in brake else [None]
    )  # fmt: skip
    sweep = raw.get("sweep", {})
    check_keys(sweep, ("plan", "params"), "sweep")
    table_choice(sweep, "plan", "sweep", ("grid",), "grid")
    sweep_params = sweep.get("params", {})
    check_keys(sweep_params, SWEEPABLE, "sweep.params")
    for key, spec in sweep_params.items():
        if (key, braking) in (("mu", "deceleration"), ("split_front", "deceleration"),
                              ("deceleration", "friction")):  # fmt: skip
            raise ConfigError(f"[sweep.params] {key}: the [brake] table uses "
                              f"{braking!r} braking")  # fmt: skip
        axes[key] = sweep_values(spec, key)
    for grade in axes["grade"]:
        if not abs(grade) <= MAX_GRADE:
            raise ConfigError(f"[{grade_where}] grade = {grade!r} is rise over run "
                              f"({100 * grade:g} %): give it as a fraction within "
                              f"+-{MAX_GRADE:g} (45 deg), e.g. 0.1 for 10 %")  # fmt: skip
    proximity = raw.get("proximity", {})
    check_keys(proximity, ("detection_distance",), "proximity")
    detection = proximity.get("detection_distance")
    if detection is not None:
        detection = number_value(detection, "proximity", "detection_distance", positive=True)
    check_family_size({"presets": len(names), "loads": len(loads),
                       **{k: len(v) for k, v in axes.items()}})  # fmt: skip
    members = _members(names, loads, overrides, axes, braking)
    return StopConfig(members, {"preset": names, "load": loads, **axes}, braking, detection)


def _members(names, loads, overrides, axes, braking) -> list[dict]:
    vehicles = {}
    for name in names:
        try:
            vehicles[name] = fleet_vehicle(name, overrides)
        except (TypeError, ValueError) as e:
            raise ConfigError(f"[vehicle.overrides] {e}") from e
    keys = list(axes)
    members = []
    for name, load in itertools.product(names, loads):
        v = vehicles[name]
        d, asm = v["derived"], v["assumptions"]
        for combo in itertools.product(*(axes[k] for k in keys)):
            p = dict(zip(keys, combo, strict=True))
            m = d[f"m_{load}"]
            delay = msha_response_time_s(d["m_loaded"]) if p["delay"] == "msha" else p["delay"]
            rr = asm["rolling_resistance"] if p["rolling_resistance"] is None \
                else p["rolling_resistance"]  # fmt: skip
            member = {"preset": name, "load": load, "m": m, "m_r": p["m_r"], "grade": p["grade"],
                      "speed": p["speed"], "delay": float(delay), "rolling_resistance": rr,
                      "L": d["L"], "a": d[f"a_{load}"], "h_cg": d["h_cg"],
                      "gross_mass": d["m_loaded"]}  # fmt: skip
            if braking == "friction":
                mu = asm["mu"] if p["mu"] is None else p["mu"]
                member["mu"] = mu
                member["split_front"] = p["split_front"]
                member["brake_force"] = float(
                    friction_brake_force(m, p["grade"], mu) if p["split_front"] is None
                    else split_brake_force(m, p["m_r"], p["grade"], rr, mu, p["split_front"],
                                           d["L"], d[f"a_{load}"], d["h_cg"]))  # fmt: skip
            else:
                member["deceleration"] = p["deceleration"]
                member["brake_force"] = (m + p["m_r"]) * p["deceleration"]
            members.append(member)
    return members


def load_stop_config(path: str | Path) -> StopConfig:
    return parse_stop_config(read_toml(path))


INPUT_KEYS = ("m", "m_r", "grade", "rolling_resistance", "speed", "delay", "brake_force", "L",
              "a", "h_cg")  # fmt: skip


def run_stop_config(config: StopConfig) -> dict:
    """The family's stops and checks: a dict of per-member lists (JSON-ready, NaN -> None)."""
    inputs = {k: np.array([mem[k] for mem in config.members]) for k in INPUT_KEYS}
    out = {k: np.asarray(v) for k, v in stop_batch(**inputs).items()}
    limits = [msha_limit_m(mem["gross_mass"], mem["speed"]) for mem in config.members]
    report = {k: out[k].tolist() for k in out}
    report["status"] = [int(s) for s in out["status"]]
    report["reason"] = [STOP_REASONS[s] for s in report["status"]]
    report["msha_limit_m"] = [lim for lim, _, _ in limits]
    report["msha_weight_class"] = [MSHA_CLASS_LABELS[k] + " lb" for _, k, _ in limits]
    report["msha_limit_printed"] = [printed for _, _, printed in limits]
    report["msha_within_limit"] = [
        None if not np.isfinite(d) else bool(d <= lim)
        for d, (lim, _, _) in zip(out["distance_m"], limits, strict=True)
    ]
    if config.detection_distance is not None:
        margin = np.asarray(gap_margin(out["distance_m"], config.detection_distance))
        report["detection_distance_m"] = config.detection_distance
        report["gap_margin_m"] = margin.tolist()
        report["stops_short"] = [None if not np.isfinite(x) else bool(x > 0) for x in margin]
        report["time_to_close_unbraked_s"] = time_to_close(
            inputs["speed"], inputs["grade"], inputs["rolling_resistance"], inputs["m"],
            inputs["m_r"], config.detection_distance).tolist()  # fmt: skip
    member_keys = ("preset", "load", "speed", "grade", "delay", "rolling_resistance", "m_r", "m",
                   *(("mu", "split_front") if config.braking == "friction" else
                     ("deceleration",)))  # fmt: skip
    report["members"] = {k: [mem[k] for mem in config.members] for k in member_keys}
    report["braking"] = config.braking
    report["units"] = {"distance_m": "m", "time_s": "s", "dead_travel_m": "m",
                       "peak_deceleration": "m/s^2", "mean_deceleration": "m/s^2",
                       "axle_load_front_N": "N", "speed": "m/s", "grade": "rise over run",
                       "delay": "s", "m": "kg"}  # fmt: skip
    return json_ready(report)
