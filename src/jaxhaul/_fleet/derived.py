"""Derivation rules: what a dynamic model needs and seed 003's tables lack, from what they give.

Each rule is one function whose docstring states it once with its reasoning; its constants are
in `presets/underground/assumptions.toml`, each with its reason. `derive` applies them in order,
and any assumption or derived value given in `overrides` replaces the rule's value, so the
values after it use the override. SI throughout; gravity `G = 9.80665 m/s^2` (standard).
"""

import math
from collections.abc import Callable, Mapping

G = 9.80665  # m/s^2, standard gravity (CGPM 1901)
WEIGHT_BASES = ("loaded", "empty", "no payload")
STEERING_KINDS = ("articulated", "all-wheel", "ackerman", "skid-steer")


def masses(m_printed: float, weight_basis: str, payload_fraction: float) -> tuple[float, float]:
    """(loaded, empty) mass [kg] from the printed operating weight [kg].

    The seed does not say whether its operating weights are loaded or empty; each category
    states its `weight_basis`. `"loaded"`: printed = loaded, empty = loaded (1 - payload_fraction);
    `"empty"`: printed = empty, loaded = empty / (1 - payload_fraction); `"no payload"` (drill
    rigs, bolters): loaded = empty = printed. `payload_fraction` = payload / loaded mass.
    """
    if weight_basis == "loaded":
        return m_printed, m_printed * (1.0 - payload_fraction)
    if weight_basis == "empty":
        return m_printed / (1.0 - payload_fraction), m_printed
    if weight_basis == "no payload":
        return m_printed, m_printed
    raise ValueError(f"weight_basis must be one of {WEIGHT_BASES}; got {weight_basis!r}")


def axle_path_radius(inner_radius: float, width: float) -> float:
    """Radius of the axle centres' path at full lock [m]: `R_axle = R_in + width / 2`.

    An articulated vehicle with the joint midway between its axles runs both axle centres on
    one circle; each frame is square to the radius through its axle, so the point of the body
    nearest the turn centre is the inner side at an axle, half the width inside the axle centre.
    The printed inner turning radius `R_in` is taken as that point's radius.
    """
    return inner_radius + 0.5 * width


def wheelbase_articulated(axle_radius: float, articulation_max: float) -> float:
    """Wheelbase [m] of an articulated vehicle: `L = 2 R_axle tan(gamma_max / 2)`.

    With axle-to-joint distances `L_f = L_r = L / 2` (joint midway) and articulation angle
    `gamma`, the steady front-axle radius is `R = (L_f cos(gamma) + L_r) / sin(gamma)`
    (models-underground.md), which for `L_f = L_r` is `(L / 2) / tan(gamma / 2)`; solved for `L`
    at full lock `gamma_max` [rad] with `R = R_axle`.
    """
    return 2.0 * axle_radius * math.tan(0.5 * articulation_max)


def joint_distances(wheelbase: float) -> tuple[float, float]:
    """Axle-to-joint distances `(L_f, L_r) = (L / 2, L / 2)` [m]: the joint midway, as the
    wheelbase rule assumes (an equal split makes the two axles track the same circle)."""
    return 0.5 * wheelbase, 0.5 * wheelbase


def outer_overhang(outer_radius: float, axle_radius: float, width: float) -> float:
    """Overhang of the outermost corner beyond its axle [m]: `sqrt(R_out^2 - (R_axle + w/2)^2)`.

    The outer corner lies `width / 2` outside the axle's path and the overhang ahead of (or
    behind) the axle, square to the radius; the printed outer turning radius `R_out` is its
    radius. NaN when `R_out < R_axle + width / 2` (the radii do not fit the rule; flagged).
    """
    square = outer_radius**2 - (axle_radius + 0.5 * width) ** 2
    return math.sqrt(square) if square >= 0.0 else math.nan


def wheelbase_from_length(length: float, ratio: float) -> float:
    """Wheelbase [m] of a rigid-frame vehicle (the shuttle cars, for which the seed prints no
    turning radii): `L = ratio * length`."""
    return ratio * length


def loaded_front_share(share_empty: float, payload_front_share: float, m_empty: float,
                       payload: float) -> float:  # fmt: skip
    """Front axle's share of the loaded weight, by moments about the rear axle:
    `(share_empty m_empty + payload_front_share m_payload) / (m_empty + m_payload)`."""
    return (share_empty * m_empty + payload_front_share * payload) / (m_empty + payload)


def cog_to_front_axle(wheelbase: float, front_share: float) -> float:
    """CoG to front axle `a` [m] from the static axle loads: the seed's `F_f = d_r m g / L` gives
    `d_r = share_f L`, and `a = d_f = L - d_r = (1 - share_f) L`."""
    return (1.0 - front_share) * wheelbase


def axle_loads(mass: float, front_share: float) -> tuple[float, float]:
    """Static axle loads `(W_f, W_r) = (share_f m g, (1 - share_f) m g)` [N] on the level."""
    return front_share * mass * G, (1.0 - front_share) * mass * G


def body_masses(mass: float, front_share: float) -> tuple[float, float]:
    """Front and rear body masses of an articulated vehicle [kg]: each body's CoG is taken over
    its own axle, so each body carries its axle's load: `(share_f m, (1 - share_f) m)`."""
    return front_share * mass, (1.0 - front_share) * mass


def cog_height(height: float, ratio: float) -> float:
    """CoG height [m]: `h_cg = ratio * overall height` (same empty and loaded)."""
    return ratio * height


def track_width(width: float, ratio: float) -> float:
    """Track [m]: `t = ratio * overall width`."""
    return ratio * width


def wheel_radius(height: float, ratio: float) -> float:
    """Tire rolling radius [m]: `R_w = ratio * overall height`. Low-profile underground machines
    ride on large tires (a 17.5R25 loader tire is about 1.35 m across on a 2.1 m high loader)."""
    return ratio * height


def wheel_inertia(mass: float, radius: float, ratio: float) -> float:
    """Spin inertia of one axle's two wheels [kg m^2], drivelines excluded:
    `I_w = ratio * m_empty * R_w^2` (tire, rim and hub about 2 % of the empty mass per wheel,
    radius of gyration about 0.6 R_w: 2 x 0.02 x 0.36 = 0.0144)."""
    return ratio * mass * radius**2


def box_inertia(mass: float, side_1: float, side_2: float) -> float:
    """Moment of inertia [kg m^2] of a uniform box about its centre, normal to two sides:
    `m (s1^2 + s2^2) / 12`. Yaw: length and width; roll: width and height; pitch: length and
    height; each articulated body: half the length and the width. A first estimate: ballast
    and bucket at the ends and light canopies on top roughly offset."""
    return mass * (side_1**2 + side_2**2) / 12.0


def cornering_stiffness(axle_load: float, coefficient_per_deg: float) -> float:
    """Cornering stiffness of an axle [N/rad]: `C_alpha = coefficient (180 / pi) W_axle`, the
    seed's `F_y = C_alpha alpha` with a cornering coefficient per degree of slip angle."""
    return coefficient_per_deg * (180.0 / math.pi) * axle_load


def longitudinal_stiffness(axle_load: float, coefficient: float) -> float:
    """Longitudinal stiffness of an axle [N per unit slip]: `C_l = coefficient W_axle`, the slope
    of the seed's piecewise-linear `F_x = C_l s_x` (up to the friction limit)."""
    return coefficient * axle_load


def ramp_speed(power: float, efficiency: float, mass: float, grade: float,
               rolling_resistance: float, max_speed: float) -> float:  # fmt: skip
    """Steady speed up a ramp at full power [m/s]:
    `min(v_max, eta P / (m g (sin(theta) + f_r cos(theta))))`, `theta = atan(grade)`: the seed's
    `(m + m_r) a_x = F_x - R_x - W sin(theta)` at `a_x = 0`, with `F_x v = eta P`."""
    theta = math.atan(grade)
    resistance = mass * G * (math.sin(theta) + rolling_resistance * math.cos(theta))
    return min(max_speed, efficiency * power / resistance)


Step = tuple[tuple[str, ...], Callable[[dict], tuple], str, tuple[str, ...], str]
ART = ("articulated",)
RIGID = tuple(k for k in STEERING_KINDS if k != "articulated")


def _steps() -> list[Step]:
    """The rules in dependency order: (keys produced, rule on the values so far, unit, steering
    kinds it applies to (empty: all), the rule's name)."""
    steps: list[Step] = [
        (("m_loaded", "m_empty"), lambda v: masses(v["operating_weight"], v["weight_basis"],
                                                   v["payload_fraction"]), "kg", (), "masses"),
        (("payload",), lambda v: (v["m_loaded"] - v["m_empty"],), "kg", (), "m_loaded - m_empty"),
        (("articulation_max",), lambda v: (math.radians(v["articulation_max_deg"]),), "rad", ART,
         "radians(articulation_max_deg)"),
        (("R_axle",), lambda v: (axle_path_radius(v["inner_turning_radius"], v["width"]),), "m",
         ART, "axle_path_radius"),
        (("L",), lambda v: (wheelbase_articulated(v["R_axle"], v["articulation_max"]),), "m", ART,
         "wheelbase_articulated"),
        (("L",), lambda v: (wheelbase_from_length(v["length"], v["wheelbase_ratio"]),), "m",
         RIGID, "wheelbase_from_length"),
        (("L_f", "L_r"), lambda v: joint_distances(v["L"]), "m", ART, "joint_distances"),
        (("overhang_outer",), lambda v: (outer_overhang(v["outer_turning_radius"], v["R_axle"],
                                                        v["width"]),), "m", ART, "outer_overhang"),
        (("overhang_other",), lambda v: (v["length"] - v["L"] - v["overhang_outer"],), "m", ART,
         "length - L - overhang_outer"),
        (("front_share_loaded",), lambda v: (loaded_front_share(
            v["front_share_empty"], v["payload_front_share"], v["m_empty"], v["payload"]),), "1",
         (), "loaded_front_share"),
        (("h_cg",), lambda v: (cog_height(v["height"], v["h_cg_ratio"]),), "m", (), "cog_height"),
        (("track",), lambda v: (track_width(v["width"], v["track_ratio"]),), "m", (),
         "track_width"),
        (("R_w",), lambda v: (wheel_radius(v["height"], v["wheel_radius_ratio"]),), "m", (),
         "wheel_radius"),
        (("I_w",), lambda v: (wheel_inertia(v["m_empty"], v["R_w"], v["wheel_inertia_ratio"]),),
         "kg m^2", (), "wheel_inertia"),
        (("max_speed",), lambda v: (v["max_speed_kmh"] / 3.6,), "m/s", (), "max_speed_kmh / 3.6"),
        (("ramp_grade",), lambda v: (1.0 / v["ramp_grade_one_in"],), "1", (),
         "1 / ramp_grade_one_in"),
    ]  # fmt: skip
    for load in ("empty", "loaded"):
        steps += _load_steps(load)
    steps.append((("ramp_speed_loaded",), lambda v: (ramp_speed(
        v["gross_power"], v["drivetrain_efficiency"], v["m_loaded"], v["ramp_grade"],
        v["rolling_resistance"], v["max_speed"]),), "m/s", (), "ramp_speed"))  # fmt: skip
    return steps


def _load_steps(load: str) -> list[Step]:
    """The rules that depend on the load state (`"empty"` or `"loaded"`)."""
    m, share, wf, wr = f"m_{load}", f"front_share_{load}", f"W_f_{load}", f"W_r_{load}"
    return [
        ((f"a_{load}",), lambda v: (cog_to_front_axle(v["L"], v[share]),), "m", (),
         "cog_to_front_axle"),
        ((wf, wr), lambda v: axle_loads(v[m], v[share]), "N", (), "axle_loads"),
        ((f"I_z_{load}",), lambda v: (box_inertia(v[m], v["length"], v["width"]),), "kg m^2", (),
         "box_inertia(m, length, width)"),
        ((f"I_x_{load}",), lambda v: (box_inertia(v[m], v["width"], v["height"]),), "kg m^2", (),
         "box_inertia(m, width, height)"),
        ((f"I_y_{load}",), lambda v: (box_inertia(v[m], v["length"], v["height"]),), "kg m^2", (),
         "box_inertia(m, length, height)"),
        ((f"m_f_{load}", f"m_r_{load}"), lambda v: body_masses(v[m], v[share]), "kg", ART,
         "body_masses"),
        ((f"I_zf_{load}",), lambda v: (box_inertia(v[f"m_f_{load}"], 0.5 * v["length"],
                                                   v["width"]),), "kg m^2", ART,
         "box_inertia(m_f, length / 2, width)"),
        ((f"I_zr_{load}",), lambda v: (box_inertia(v[f"m_r_{load}"], 0.5 * v["length"],
                                                   v["width"]),), "kg m^2", ART,
         "box_inertia(m_r, length / 2, width)"),
        ((f"C_alpha_f_{load}", f"C_alpha_r_{load}"), lambda v: (
            cornering_stiffness(v[wf], v["cornering_coefficient_per_deg"]),
            cornering_stiffness(v[wr], v["cornering_coefficient_per_deg"])), "N/rad", (),
         "cornering_stiffness"),
        ((f"C_l_f_{load}", f"C_l_r_{load}"), lambda v: (
            longitudinal_stiffness(v[wf], v["longitudinal_coefficient"]),
            longitudinal_stiffness(v[wr], v["longitudinal_coefficient"])), "N", (),
         "longitudinal_stiffness"),
    ]  # fmt: skip


def _applies(kinds: tuple[str, ...], steering: str) -> bool:
    return not kinds or steering in kinds


def derived_keys(steering: str) -> dict[str, str]:
    """Derived value name -> unit, for a vehicle of this steering kind."""
    return {k: unit for keys, _, unit, kinds, _ in _steps() if _applies(kinds, steering)
            for k in keys}  # fmt: skip


def derive(si: Mapping[str, float | None], assumptions: Mapping[str, object],
           overrides: Mapping[str, object]) -> tuple[dict, dict]:  # fmt: skip
    """(derived values, provenance) from the SI table values and the assumptions (overrides
    already applied to them); a derived value named in `overrides` replaces its rule's value,
    and the rules after it use the override.

    Provenance of each value: its rule (function name or formula), or `"override"`.
    """
    values: dict = {**si, **assumptions}
    derived, provenance = {}, {}
    steering = str(assumptions["steering"])
    for keys, rule, _, kinds, name in _steps():
        if not _applies(kinds, steering):
            continue
        results = (None,) * len(keys) if all(k in overrides for k in keys) else rule(values)
        for k, r in zip(keys, results, strict=True):
            values[k] = derived[k] = float(overrides[k]) if k in overrides else float(r)
            provenance[k] = "override" if k in overrides else name
    return derived, provenance
