"""`jaxhaul turn CONFIG.toml [--json] [--out RESULT.json] [--plot DIR]`: steady turning of the
rigid and articulated vehicles (models-underground.md, interface), batched over a family.

```toml
[vehicle]
preset = "shuttle-car/mean"          # or presets = [..., "lhd/*"], or model = "rigid-vehicle" |
load = "loaded"                      #   "articulated-vehicle" (with [vehicle.params])
# [vehicle.overrides]                # fleet_vehicle overrides (assumptions, derived values)
# [vehicle.params]                   # model fields (SI), e.g. C_alpha_f = 3.0e5, tire_model
[scenario]
speed = [1.0, 3.0]                   # m/s; a number or a list
steer_deg = [10.0, 20.0]             # rigid vehicles: front steer angle (all-wheel: rear -steer)
# articulation_deg = 35.0            # articulated vehicles: articulation angle
# [body]                             # swept path without a preset: overall dimensions [m]
# front_overhang = 1.5               # ahead of the front axle
# rear_overhang = 1.5                # behind the rear axle
# width = 2.4
# [sweep.params]                     # a grid over any of the above, as in `jaxhaul stop`
# steer_deg = { range = [5.0, 30.0], points = 6 }
```
The family is the Cartesian product of every listed value; one compiled, vmapped call runs it.
"""

import dataclasses
import itertools
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from . import ConfigError, check_keys, table_choice, read_toml
from .._fleet.articulated import ArticulatedVehicle
from .._fleet.rigid import RIGID_STEERING, RigidVehicle
from .family import (
    check_family_size, fleet_preset_names, json_ready, sweep_values, values, vehicle_loads,
)  # fmt: skip
from .._fleet.turning import (
    TURN_REASONS, characteristic_speeds, kinematic_radii, offtracking_exact, radii_report,
    rigid_swept_path, steady_turn_batch, understeer_gradient_formula,
)  # fmt: skip
from .._fleet.vehicle import fleet_vehicle
from .._models import model_names

RIGID_FIELDS = tuple(f.name for f in dataclasses.fields(RigidVehicle)
                     if f.name not in ("steer", "steer_time", "drive_torque"))  # fmt: skip
RIGID_STATIC = ("steering", "tire_model")
ARTICULATED_INPUTS = ("gamma_final", "ramp_time", "drive_f", "drive_r", "speed_gain",
                      "target_speed")  # fmt: skip
ARTICULATED_FIELDS = (*(f.name for f in dataclasses.fields(ArticulatedVehicle)
                        if f.name not in (*ARTICULATED_INPUTS, "contact_mode")),
                      "wheels")  # fmt: skip (contact_mode: held by contact events)
ARTICULATED_STATIC = ("tire_model", "wheels")
BODY_KEYS = ("front_overhang", "rear_overhang", "width")


@dataclasses.dataclass
class TurnConfig:
    """A parsed turn config: one dict per member (model, its parameters, the scenario)."""

    model: str
    members: list[dict]
    axes: dict[str, list]


def rigid_params_from_preset(v: dict, load: str) -> dict:
    """`RigidVehicle` fields from a fleet preset (`fleet_vehicle`) at `load` ("loaded" or
    "empty"): the derived mass, inertia, geometry and stiffnesses, and the preset's steering."""
    d, asm = v["derived"], v["assumptions"]
    if v["steering"] not in RIGID_STEERING:
        raise ConfigError(f"preset {v['name']!r}: steering {v['steering']!r} has no rigid-vehicle "
                          f"model (rigid-vehicle takes {RIGID_STEERING})")  # fmt: skip
    return {
        "m": d[f"m_{load}"], "I_z": d[f"I_z_{load}"], "L": d["L"], "a": d[f"a_{load}"],
        "h_cg": d["h_cg"], "track": d["track"],
        "C_alpha_f": d[f"C_alpha_f_{load}"], "C_alpha_r": d[f"C_alpha_r_{load}"],
        "C_l_f": d[f"C_l_f_{load}"], "C_l_r": d[f"C_l_r_{load}"],
        "mu": asm["mu"], "rolling_resistance": asm["rolling_resistance"], "R_w": d["R_w"],
        "I_w_f": d["I_w"], "I_w_r": d["I_w"], "steering": v["steering"],
    }  # fmt: skip


def preset_body(v: dict) -> dict:
    """Overall body of a rigid preset for the swept path: the overhangs split the length beyond
    the wheelbase equally (the seed gives no axle positions)."""
    overhang = 0.5 * (v["si"]["length"] - v["derived"]["L"])
    return {"front_overhang": overhang, "rear_overhang": overhang, "width": v["si"]["width"]}


def fleet_model_listing() -> list[str]:
    """Lines for `jaxhaul list`: the turn models, their coordinates and parameter defaults."""
    from .._fleet.articulated import ArticulatedNoSlip, ArticulatedVehicle

    lines = []
    for name, cls, fields in (("rigid-vehicle", RigidVehicle, RIGID_FIELDS),
                              ("articulated-vehicle", ArticulatedVehicle, ARTICULATED_FIELDS)):
        v = cls()
        params = ", ".join(f"{k}={getattr(v, k):g}" if not isinstance(getattr(v, k), str)
                           else f"{k}={getattr(v, k)}" for k in fields if hasattr(v, k))
        lines += [f"\n  {name}  ({cls.__name__})",
                  f"    coordinates: {', '.join(v.coordinate_names)}",
                  f"    parameters:  {params}"]  # fmt: skip
        if name == "articulated-vehicle":
            lines.append(f"    wheels:      stiff (slip tires, {cls.__name__}) or no-slip "
                         f"({ArticulatedNoSlip.__name__}: constraints)")
    return lines


def _params(table: dict, fields: tuple[str, ...], static: tuple[str, ...]) -> dict:
    check_keys(table, fields, "vehicle.params")
    out = {}
    for key, value in table.items():
        if key in static:
            if not isinstance(value, str):
                raise ConfigError(f"[vehicle.params] {key} must be text; got {value!r}")
            out[key] = value
        else:
            out[key] = values({key: value}, key, "vehicle.params", None)
    return out


def parse_turn_config(raw: dict) -> TurnConfig:
    """Validate a turn config dict (see the module docstring); ConfigError names the field."""
    check_keys(raw, ("vehicle", "scenario", "body", "sweep"), "top level")
    vehicle = raw.get("vehicle")
    if not isinstance(vehicle, dict):
        raise ConfigError("[vehicle] table is required (preset = \"<category>/<model>\" or "
                          "model = \"rigid-vehicle\" | \"articulated-vehicle\")")  # fmt: skip
    check_keys(vehicle, ("preset", "presets", "model", "load", "overrides", "params"), "vehicle")
    names = vehicle.get("presets", vehicle.get("preset"))
    if "preset" in vehicle and "presets" in vehicle:
        raise ConfigError("[vehicle] give preset or presets, not both")
    names = [] if names is None else names if isinstance(names, list) else [names]
    names = fleet_preset_names(names, "preset")
    overrides = vehicle.get("overrides", {})
    if not isinstance(overrides, dict):
        raise ConfigError(f"[vehicle.overrides] must be a table; got {overrides!r}")
    presets = {}
    for name in names:
        try:
            presets[name] = fleet_vehicle(name, overrides)
        except (TypeError, ValueError) as e:
            raise ConfigError(f"[vehicle.overrides] {e}") from e
    models = {v["model"] for v in presets.values()}
    model = vehicle.get("model")
    if model is None:
        if not models:
            raise ConfigError("[vehicle] needs preset = \"<category>/<model>\" or model = "
                              "\"rigid-vehicle\" | \"articulated-vehicle\"")  # fmt: skip
        if len(models) > 1:
            raise ConfigError(f"[vehicle] presets mix models {sorted(models)}; run the rigid and "
                              f"the articulated ones in separate configs")  # fmt: skip
        model = models.pop()
    if model not in model_names(command="turn"):
        raise ConfigError(f"[vehicle] model must be one of {model_names(command='turn')} for "
                          f"`jaxhaul turn`; got {model!r}")  # fmt: skip
    if models and models != {model}:
        raise ConfigError(f"[vehicle] model {model!r} does not fit the presets' model "
                          f"{sorted(models)}")  # fmt: skip
    loads = vehicle_loads(vehicle)
    if model == "rigid-vehicle":
        fields, static, angle = RIGID_FIELDS, RIGID_STATIC, "steer_deg"
    else:
        fields, static, angle = ARTICULATED_FIELDS, ARTICULATED_STATIC, "articulation_deg"
    params = _params(vehicle.get("params", {}), fields, static)
    scenario = raw.get("scenario", {})
    check_keys(scenario, ("speed", "steer_deg", "articulation_deg"), "scenario")
    other = "articulation_deg" if angle == "steer_deg" else "steer_deg"
    if other in scenario:
        raise ConfigError(f"[scenario] {other} is for the "
                          f"{'articulated' if other == 'articulation_deg' else 'rigid'} vehicle; "
                          f"the {model} takes {angle}")  # fmt: skip
    axes = {"speed": values(scenario, "speed", "scenario", None, positive=True),
            angle: values(scenario, angle, "scenario", None)}  # fmt: skip
    for value in axes[angle]:
        if not 0.0 < abs(value) < 90.0:
            raise ConfigError(f"[scenario] {angle} must be nonzero and within +-90 deg; "
                              f"got {value!r}")  # fmt: skip
    body = raw.get("body", {})
    check_keys(body, BODY_KEYS, "body")
    body = {k: values(body, k, "body", None, nonnegative=True)[0] for k in body}
    if body and set(body) != set(BODY_KEYS):
        raise ConfigError(f"[body] needs all of {list(BODY_KEYS)} (m) for the swept path")
    sweep = raw.get("sweep", {})
    check_keys(sweep, ("plan", "params"), "sweep")
    table_choice(sweep, "plan", "sweep", ("grid",), "grid")
    sweep_params = sweep.get("params", {})
    numeric = tuple(f for f in fields if f not in static)
    check_keys(sweep_params, ("speed", angle, *numeric), "sweep.params")
    for key, spec in sweep_params.items():
        if key in ("speed", angle):
            axes[key] = sweep_values(spec, key)
        else:
            params[key] = sweep_values(spec, key)
    check_family_size({"presets": max(len(names), 1), "loads": len(loads) if names else 1,
                       **{k: len(v) for k, v in axes.items()},
                       **{k: len(v) for k, v in params.items() if k not in static}})  # fmt: skip
    members = _members(model, names, presets, loads, params, body, axes, static)
    _check_member_params(members, RigidVehicle if model == "rigid-vehicle" else
                         ArticulatedVehicle)  # fmt: skip
    param_axes = {k: v for k, v in params.items() if k not in static and len(v) > 1}
    return TurnConfig(model, members, {"preset": names, "load": loads, **axes, **param_axes})


def _members(model, names, presets, loads, params, body, axes, static) -> list[dict]:
    fixed = {k: v for k, v in params.items() if k in static}
    numeric = {k: v for k, v in params.items() if k not in static}
    bases = []
    if names:
        for name, load in itertools.product(names, loads):
            v = presets[name]
            if model == "rigid-vehicle":
                base, shape = rigid_params_from_preset(v, load), preset_body(v)
            else:
                from .._fleet.articulated_turn import articulated_params_from_preset

                base, shape = articulated_params_from_preset(v, load)
            bases.append((name, load, base, body or shape))
    else:
        bases.append(("", "", {}, body))
    keys = list(numeric) + list(axes)
    members = []
    for name, load, base, shape in bases:
        for combo in itertools.product(*(numeric[k] for k in numeric),
                                       *(axes[k] for k in axes)):  # fmt: skip
            p = dict(zip(keys, combo, strict=True))
            members.append({"preset": name, "load": load,
                            "params": {**base, **fixed, **{k: p[k] for k in numeric}},
                            "body": shape, **{k: p[k] for k in axes}})  # fmt: skip
    return members


def _check_member_params(members: list[dict], cls) -> None:
    """Every member's numbers (preset, overrides and [vehicle.params] merged) finite, and those
    of `cls().positive_parameters()` > 0: a ConfigError naming the first that is not, and its
    member, before anything runs."""
    positive = set(cls().positive_parameters())
    for member in members:
        for key, value in member["params"].items():
            if isinstance(value, str):
                continue
            bad = not math.isfinite(value) or (key in positive and value <= 0)
            if bad:
                who = f" (preset {member['preset']!r}, {member['load']})" if member["preset"] \
                    else ""
                rule = "> 0" if key in positive else "finite"
                raise ConfigError(f"[vehicle.params] {key} = {value!r}{who}: must be {rule}; "
                                  f"set it in [vehicle.params] or [vehicle.overrides]")


def load_turn_config(path: str | Path) -> TurnConfig:
    return parse_turn_config(read_toml(path))


def _padded_stack(vehicles: list) -> tuple:
    """The vehicles stacked on a leading axis, padded to a power of two (at least 8) with copies
    of the first, so families of similar size share one compiled program."""
    n = len(vehicles)
    padded = max(8, 1 << (n - 1).bit_length())
    vehicles = vehicles + [vehicles[0]] * (padded - n)
    return jax.tree.map(lambda *xs: jnp.stack(xs), *vehicles), n, padded


def run_rigid(members: list[dict]) -> list[dict]:
    """Steady turns of rigid-vehicle members, one compiled call per group of static fields
    (steering, tire model); per-member dicts of floats."""
    results: list = [None] * len(members)
    groups: dict = {}
    for i, mem in enumerate(members):
        p = mem["params"]
        groups.setdefault((p.get("steering", "ackerman"), p.get("tire_model", "fiala")),
                          []).append(i)  # fmt: skip
    for idx in groups.values():
        vehicles = [RigidVehicle(**members[i]["params"], steer=math.radians(
            members[i]["steer_deg"])) for i in idx]  # fmt: skip
        stacked, n, padded = _padded_stack(vehicles)
        speeds = jnp.asarray([members[i]["speed"] for i in idx] + [members[idx[0]]["speed"]]
                             * (padded - n))  # fmt: skip
        out = {k: np.asarray(v)[:n] for k, v in steady_turn_batch(stacked, speeds).items()}
        for j, i in enumerate(idx):
            results[i] = _rigid_member_report(vehicles[j], members[i], {k: v[j] for k, v in
                                                                        out.items()})  # fmt: skip
    return results


def _rigid_member_report(vehicle: RigidVehicle, member: dict, out: dict) -> dict:
    delta_f, delta_r = (float(d) for d in vehicle.steer_angles(1e9))
    front_k, rear_k = (float(r) for r in kinematic_radii(vehicle.L, delta_f, delta_r))
    k_model = float(out["understeer_gradient"])
    k_formula = float(understeer_gradient_formula(vehicle))
    v_char, v_crit = (float(s) for s in characteristic_speeds(vehicle.L, k_model))
    report = {
        **radii_report(out, front_k, rear_k),
        "cog_radius_m": float(out["cog_radius_m"]),
        "offtracking_exact_formula_m": float(offtracking_exact(front_k, vehicle.L))
        if vehicle.steering == "ackerman" else 0.0,
        "understeer_gradient_deg_per_g": math.degrees(k_model),
        "understeer_gradient_formula_deg_per_g": math.degrees(k_formula),
        "characteristic_speed_m_s": v_char,
        "critical_speed_m_s": v_crit,
        "lateral_acceleration_g": float(out["lateral_acceleration"]) / 9.80665,
        "yaw_rate_rad_s": float(out["yaw_rate"]),
        "slip_angle_front_deg": math.degrees(float(out["slip_angle_front"])),
        "slip_angle_rear_deg": math.degrees(float(out["slip_angle_rear"])),
        "drive_torque_N_m": float(out["drive_torque"]),
        "normal_load_front_N": float(out["normal_load_front"]),
        "normal_load_rear_N": float(out["normal_load_rear"]),
        "status": int(out["status"]),
    }
    body = member["body"]
    if body and report["status"] == 0:
        turn = {k: jnp.asarray(out[k]) for k in ("yaw_rate", "sideslip_velocity")}
        outer, inner, width = (float(x) for x in rigid_swept_path(
            vehicle, member["speed"], turn, body["front_overhang"], body["rear_overhang"],
            body["width"]))  # fmt: skip
        report |= {"outer_radius_m": outer, "inner_radius_m": inner, "swept_width_m": width}
    return report


def run_turn_config(config: TurnConfig) -> dict:
    """The family's steady turns: a dict of per-member lists (JSON-ready, NaN -> None)."""
    if config.model == "rigid-vehicle":
        rows = run_rigid(config.members)
    else:
        from .._fleet.articulated_turn import run_articulated

        rows = run_articulated(config.members)
    keys = list(dict.fromkeys(k for row in rows for k in row))
    report = {k: [row.get(k, math.nan) for row in rows] for k in keys}
    report["reason"] = [TURN_REASONS.get(s, "") for s in report["status"]]
    angle = "steer_deg" if config.model == "rigid-vehicle" else "articulation_deg"
    member_keys = ("preset", "load", "speed", angle)
    report["members"] = {k: [mem[k] for mem in config.members] for k in member_keys}
    for key in config.axes:
        if key not in member_keys:
            report["members"][key] = [mem["params"].get(key) for mem in config.members]
    report["model"] = config.model
    report["units"] = {"front_axle_radius_m": "m", "offtracking_m": "m", "speed": "m/s",
                       angle: "deg", "understeer_gradient_deg_per_g": "deg/g",
                       "characteristic_speed_m_s": "m/s", "swept_width_m": "m",
                       "lateral_acceleration_g": "g"}  # fmt: skip
    return json_ready(report)
