"""`jaxhaul turn` for the articulated vehicle: presets to model parameters, and the family's
steady turns measured from the model (`steady_turn_articulated`) beside the closed forms."""

import math

import jax.numpy as jnp
import numpy as np

from .._config import ConfigError
from .articulated import (
    ArticulatedNoSlip, ArticulatedVehicle, front_axle_radius, rear_axle_radius,
    steady_turn_articulated, swept_path,
)  # fmt: skip
from .turning import TURN_NO_SOLUTION, TURN_OK, radii_report

WHEELS = ("stiff", "no-slip")  # stiff tires (lateral slip) or no-slip constraints


def articulated_params_from_preset(v: dict, load: str) -> tuple[dict, dict]:
    """(`ArticulatedVehicle` fields, body for the swept path) of a fleet preset at `load`: the
    derived body masses and yaw inertias, the joint distances with each body's CoG over its
    axle (the preset rule), the axles' cornering stiffnesses and mu; the body from the printed
    width and the derived overhangs (`overhang_outer` taken at the front)."""
    d = v["derived"]
    params = {
        "m_f": d[f"m_f_{load}"], "m_r": d[f"m_r_{load}"], "I_f": d[f"I_zf_{load}"],
        "I_r": d[f"I_zr_{load}"], "L_f": d["L_f"], "L_r": d["L_r"], "d_f": d["L_f"],
        "d_r": d["L_r"], "C_f": d[f"C_alpha_f_{load}"], "C_r": d[f"C_alpha_r_{load}"],
        "mu": v["assumptions"]["mu"],
    }  # fmt: skip
    body = {"front_overhang": d["overhang_outer"], "rear_overhang": d["overhang_other"],
            "width": v["si"]["width"]}  # fmt: skip
    if not all(math.isfinite(x) and x >= 0 for x in body.values()):
        body = {}  # the printed radii do not fit the rule (flagged by the preset): no swept path
    return params, body


def _vehicle(params: dict):
    params = dict(params)
    wheels = params.pop("wheels", "stiff")
    if wheels not in WHEELS:
        raise ConfigError(f"[vehicle.params] wheels must be one of {list(WHEELS)}; got "
                          f"{wheels!r}")  # fmt: skip
    if wheels == "no-slip":
        for key in ("C_f", "C_r", "mu", "tire_model"):
            params.pop(key, None)
        return ArticulatedNoSlip(**params), wheels
    return ArticulatedVehicle(**params), wheels


def run_articulated(members: list[dict]) -> list[dict]:
    """Steady turns of articulated-vehicle members (one compiled program per wheel treatment
    and tire model): per-member dicts of floats, the model's radii beside the no-slip closed
    forms and, where the member has a body, its swept path."""
    rows = []
    for mem in members:
        vehicle, wheels = _vehicle(mem["params"])
        gamma = math.radians(mem["articulation_deg"])
        out = steady_turn_articulated(vehicle, mem["speed"], gamma)
        front_k = float(front_axle_radius(vehicle.L_f, vehicle.L_r, gamma))
        rear_k = float(rear_axle_radius(vehicle.L_f, vehicle.L_r, gamma))
        row = {
            **radii_report(out, front_k, rear_k),
            "slip_angle_front_deg": math.degrees(float(out["front_slip_angle_rad"])),
            "slip_angle_rear_deg": math.degrees(float(out["rear_slip_angle_rad"])),
            "speed_end_m_s": float(out["speed_m_s"]),
            "wheels": wheels,
        }
        body = mem["body"]
        if body:
            n = vehicle.n_dof
            x = out["x_end"]
            swept = swept_path(out["vehicle"], out["t_end"], x[:n], x[n:],
                               width=body["width"], front_overhang=body["front_overhang"],
                               rear_overhang=body["rear_overhang"])  # fmt: skip
            row |= {k: float(swept[k]) for k in ("outer_radius_m", "inner_radius_m",
                                                 "swept_width_m")}  # fmt: skip
        finite = all(np.isfinite(v) for v in row.values() if isinstance(v, float))
        row["status"] = TURN_OK if finite and bool(jnp.isfinite(out["x_end"]).all()) \
            else TURN_NO_SOLUTION  # fmt: skip
        rows.append(row)
    return rows
