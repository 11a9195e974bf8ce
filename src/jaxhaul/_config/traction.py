"""`jaxhaul traction CONFIG.toml [--json] [--out RESULT.json] [--plot DIR]`: tractive force
against speed, critical speed, torque per axle, motor voltage and train braking distance of a
mine locomotive (models-rail.md, interface; docs/rail_traction.md).

```toml
[vehicle]
model = "mine-locomotive"
[vehicle.params]
adhesive_mass = 10000.0       # kg
n_axles = 2
wheel_radius = 0.34           # m
wheel_power = 42000.0         # W at the wheels
adhesion = 0.17               # or "curtius-kniffler"
[vehicle.motor]               # optional: DC series motors (one per axle unless n_motors)
flux_constant = 0.0205        # N m/A^2 = V s/(rad A)
resistance = 0.2              # ohm, armature + field
gear_ratio = 14.4             # motor speed / axle speed
gear_efficiency = 0.96        # default 1
line_voltage = 250.0          # V, optional (voltage check)
[vehicle.creep]               # optional: torque at a slip velocity (Polach's falling law)
slip_velocity = 0.1           # m/s; ratio = 0.4, decay = 0.6 s/m by default
[scenario]
speeds = { range = [0.5, 6.0], points = 23 }   # m/s; or a list
[braking]                     # optional: train braking distance against the mining rule
trailing_mass = 60000.0       # kg
speed = 3.5                   # m/s
reaction_time = 2.0           # s
grade = -0.005                # rise over run in the travel direction (negative downhill)
cargo = "goods"               # or "people" (limits 40 m and 20 m)
```
"""

import math

import jax.numpy as jnp
import numpy as np

from . import ConfigError, check_keys, table_choice, table_integer, table_number, read_toml
from .family import json_ready, scenario_speeds
from .._models import model_class, model_names
from .._rail.adhesion import parse_adhesion
from .._rail.traction import (
    DCSeriesMotor,
    LocomotiveTraction,
    max_torque_per_axle_at_slip,
    traction_curves,
    voltage_at_jit,
)
from .._rail.train_braking import BRAKING_LIMITS_M, TrainBraking, braking_check

_PARAMS = ("adhesive_mass", "n_axles", "wheel_radius", "wheel_power", "adhesion")
_MOTOR = ("flux_constant", "resistance", "gear_ratio", "gear_efficiency", "n_motors",
          "line_voltage")  # fmt: skip
_CREEP = ("slip_velocity", "ratio", "decay")
_BRAKING = ("trailing_mass", "speed", "reaction_time", "grade", "cargo", "braking_adhesion",
            "braked_trailing_fraction", "rolling_resistance", "rotating_mass_factor")  # fmt: skip
UNITS = {
    "critical_speed_m_s": "m/s", "max_torque_per_axle_nm": "N m", "speeds_m_s": "m/s",
    "tractive_force_n": "N", "adhesion_limit_n": "N", "power_limit_n": "N",
    "adhesion_coefficient": "-", "torque_per_axle_limit_nm": "N m", "motor_voltage_v": "V",
    "motor_current_a": "A", "motor_torque_nm": "N m", "motor_speed_rad_s": "rad/s",
    "line_voltage_speed_m_s": "m/s", "braking_distance_m": "m", "braking_limit_m": "m",
    "line_voltage_v": "V",
}  # fmt: skip


def _motor(table: dict, n_axles: int) -> DCSeriesMotor:
    where = "vehicle.motor"
    check_keys(table, _MOTOR, where)
    eta = table_number(table, "gear_efficiency", where, 1.0, positive=True)
    if eta > 1.0:
        raise ConfigError(f"[{where}] gear_efficiency must be in (0, 1]; got {eta!r}")
    n_m = table_integer(table, "n_motors", where, n_axles, 1)
    line = table.get("line_voltage")
    return DCSeriesMotor(
        flux_constant=table_number(table, "flux_constant", where, positive=True),
        resistance=table_number(table, "resistance", where, nonnegative=True),
        gear_ratio=table_number(table, "gear_ratio", where, positive=True), gear_efficiency=eta,
        n_motors=float(n_m),
        line_voltage=None if line is None else table_number(table, "line_voltage", where,
                                                       positive=True),
    )  # fmt: skip


def _creep(table: dict) -> dict:
    where = "vehicle.creep"
    check_keys(table, _CREEP, where)
    ratio = table_number(table, "ratio", where, 0.4, positive=True)
    if ratio > 1.0:
        raise ConfigError(f"[{where}] ratio (mu_inf / mu_0) must be in (0, 1]; got {ratio!r}")
    return {"slip_velocity": table_number(table, "slip_velocity", where, nonnegative=True),
            "ratio": ratio, "decay": table_number(table, "decay", where, 0.6, nonnegative=True)}


def _braking(table: dict, loco: LocomotiveTraction):
    where = "braking"
    check_keys(table, _BRAKING, where)
    fraction = table_number(table, "braked_trailing_fraction", where, 0.0, nonnegative=True)
    if fraction > 1.0:
        raise ConfigError(f"[{where}] braked_trailing_fraction must be in [0, 1]; got "
                          f"{fraction!r}")  # fmt: skip
    k = table_number(table, "rotating_mass_factor", where, 1.0, positive=True)
    if k < 1.0:
        raise ConfigError(f"[{where}] rotating_mass_factor (equivalent / actual mass) must be "
                          f">= 1; got {k!r}")  # fmt: skip
    law = parse_adhesion(table["braking_adhesion"], where, "braking_adhesion") \
        if "braking_adhesion" in table else loco.adhesion  # fmt: skip
    train = TrainBraking(
        locomotive_mass=loco.adhesive_mass,
        trailing_mass=table_number(table, "trailing_mass", where, nonnegative=True),
        braked_trailing_fraction=fraction, braking_adhesion=law,
        grade=table_number(table, "grade", where, 0.0),
        rolling_resistance=table_number(table, "rolling_resistance", where, 0.0, nonnegative=True),
        rotating_mass_factor=k,
        reaction_time=table_number(table, "reaction_time", where, nonnegative=True),
    )  # fmt: skip
    cargo = table_choice(table, "cargo", where, tuple(BRAKING_LIMITS_M), "goods")
    return train, table_number(table, "speed", where, positive=True), cargo


def parse_traction_config(raw: dict):
    """(locomotive, speeds, creep settings or None, (train, speed, cargo) or None) from a
    traction config; ConfigError names the field and the fix."""
    check_keys(raw, ("vehicle", "scenario", "braking"), "top level")
    vehicle = raw.get("vehicle")
    if not isinstance(vehicle, dict) or "model" not in vehicle:
        raise ConfigError(f"[vehicle] model is required: one of {model_names(command='traction')}")
    check_keys(vehicle, ("model", "params", "motor", "creep"), "vehicle")
    names = model_names(command="traction")
    if not isinstance(vehicle["model"], str) or vehicle["model"] not in names:
        raise ConfigError(f"[vehicle] model must be one of {names} for `jaxhaul traction`; got "
                          f"{vehicle['model']!r}")  # fmt: skip
    params = vehicle.get("params", {})
    check_keys(params, _PARAMS, "vehicle.params")
    where = "vehicle.params"
    if "n_axles" not in params:
        raise ConfigError(f"[{where}] n_axles is required (an integer >= 1)")
    if "adhesion" not in params:
        raise ConfigError(f"[{where}] adhesion is required: a number (e.g. 0.17) or "
                          "\"curtius-kniffler\"")  # fmt: skip
    n_axles = table_integer(params, "n_axles", where, None, 1)
    motor = _motor(vehicle["motor"], n_axles) if "motor" in vehicle else None
    loco = model_class(vehicle["model"], "traction")(
        adhesive_mass=table_number(params, "adhesive_mass", where, positive=True),
        n_axles=float(n_axles),
        wheel_radius=table_number(params, "wheel_radius", where, positive=True),
        wheel_power=table_number(params, "wheel_power", where, positive=True),
        adhesion=parse_adhesion(params["adhesion"], where), motor=motor,
    )  # fmt: skip
    creep = _creep(vehicle["creep"]) if "creep" in vehicle else None
    speeds = scenario_speeds(raw.get("scenario", {}))
    braking = _braking(raw["braking"], loco) if "braking" in raw else None
    return loco, speeds, creep, braking


def _line_voltage_speed(loco, speeds, voltage):
    """First grid crossing of the line voltage by the motor voltage, refined by Brent's method
    (to 1e-10 m/s); None if the voltage stays on one side over the grid."""
    excess = np.asarray(voltage) - float(loco.motor.line_voltage)
    k = np.nonzero((excess[:-1] <= 0) & (excess[1:] > 0))[0]
    if not k.size:
        return None
    i = int(k[0])

    def f(v):
        return float(voltage_at_jit(loco, jnp.asarray(v))) - float(loco.motor.line_voltage)

    from scipy.optimize import brentq  # here: scipy.optimize costs 0.4 s at import

    return float(brentq(f, speeds[i], speeds[i + 1], xtol=1e-10, rtol=1e-14))


def traction_report(loco, speeds, creep=None, braking=None) -> dict:
    """The `jaxhaul traction` report of a parsed config (floats and lists)."""
    out = traction_curves(loco, jnp.asarray(speeds))
    v_star = float(out["critical_speed_m_s"])
    closed = float(out["critical_speed_closed_form_m_s"])
    report = {
        "critical_speed_m_s": v_star,
        "critical_speed_in_range": bool(speeds[0] <= v_star <= speeds[-1]),
        "critical_speed_closed_form_m_s": closed if math.isfinite(closed) else None,
        "max_torque_per_axle_nm": float(out["max_torque_per_axle_nm"]),
        "adhesion_law": type(loco.adhesion).__name__,
        "speeds_m_s": speeds.tolist(),
    }
    for key in ("tractive_force_n", "adhesion_limit_n", "power_limit_n", "adhesion_coefficient",
                "torque_per_axle_limit_nm"):  # fmt: skip
        report[key] = np.asarray(out[key]).tolist()
    if creep is not None:
        torque = max_torque_per_axle_at_slip(loco, v_star, **creep)
        report["creep"] = {"slip_velocity_m_s": creep["slip_velocity"], "ratio": creep["ratio"],
                           "decay_s_m": creep["decay"],
                           "max_torque_per_axle_at_slip_nm": float(torque)}  # fmt: skip
    if loco.motor is not None:
        motor = {k: np.asarray(v) for k, v in out["motor"].items()}
        report["motor_voltage_v"] = motor["voltage_v"].tolist()
        report["motor_current_a"] = motor["current_a"].tolist()
        report["motor_torque_nm"] = motor["torque_nm"].tolist()
        report["motor_speed_rad_s"] = motor["speed_rad_s"].tolist()
        if loco.motor.line_voltage is not None:
            line = float(loco.motor.line_voltage)
            report["line_voltage_v"] = line
            report["voltage_exceeds_line"] = (motor["voltage_v"] > line).tolist()
            report["line_voltage_speed_m_s"] = _line_voltage_speed(loco, speeds,
                                                                   motor["voltage_v"])
    if braking is not None:
        report["braking"] = braking_check(*braking)
    return report


def run_traction(config) -> dict:
    """`jaxhaul traction`'s report of a config (TOML path or dict)."""
    raw = config if isinstance(config, dict) else read_toml(config)
    report = traction_report(*parse_traction_config(raw))
    report["model"] = raw["vehicle"]["model"]
    report["units"] = dict(UNITS)
    return json_ready(report)
