"""The flagship description: a four-axle bogie mine locomotive with 69 coordinates (seed 001),
and the TOML writer that ships it as `presets/descriptions/mine_locomotive.toml`.

Coordinates (69):

- frame (car body): x, y, z, roll, pitch, yaw                                    6
- 2 bogie frames: x, y, z, roll, pitch, yaw                                    12
- 4 wheelsets: x, y, z, roll, yaw and the spin (pitch slot)                    24
- 4 axle-hung traction motors: housing y, z, pitch, yaw                        16
- 4 motor rotors (spin) and 4 gear wheels (spin): the transmission members      8
- driver's seat (z), trolley-pole head (z), trailing rake (x, draw gear)        3

Couplings: primary suspension (wheelset-bogie, x, y, z at both axle boxes), secondary
(bogie-frame, x, y, z at both side bearers), the motors hung on their axles (y, z at the axle
and a nose spring to the bogie), the seat on its cushion, the trolley head between its spring
and the contact wire, the draw gear to the rake. Transmission: rotor-gear mesh (ratio i, the
motor speed over the axle's) and gear-wheelset quill. Each motor drives with a torque `T_m`.
Parameter values: a 28 t locomotive on 900 mm gauge with 680 mm wheels (assumed, docs).
"""

import functools
from pathlib import Path

GRAVITY = 9.80665
DESCRIPTION_FILE = Path(__file__).resolve().parent.parent / "presets" / "descriptions" / (
    "mine_locomotive.toml")

PARAMETERS = {
    "m_frame": 14000.0, "I_frame_x": 9.0e3, "I_frame_y": 6.0e4, "I_frame_z": 6.2e4,
    "m_bogie": 2500.0, "I_bogie_x": 1.2e3, "I_bogie_y": 1.6e3, "I_bogie_z": 2.4e3,
    "m_ws": 1100.0, "I_ws_x": 420.0, "I_ws_spin": 60.0, "I_ws_z": 420.0,
    "m_motor": 900.0, "I_motor_y": 120.0, "I_motor_z": 120.0,
    "I_rotor": 4.0, "I_gear": 12.0, "ratio": 6.0,
    "m_seat": 90.0, "m_pole": 25.0, "m_rake": 60000.0,
    "r0": 0.34, "l0": 0.45, "gamma": 0.05, "f11": 6.0e6, "f22": 6.0e6, "mu": 0.17,
    "k_v": 1.2e8, "c_v": 6.0e4, "flange_gap": 0.008, "k_flange": 4.0e7, "c_flange": 4.0e4,
    "k_px": 8.0e6, "k_py": 4.0e6, "k_pz": 1.2e6, "c_pz": 1.2e4,
    "k_sx": 2.0e5, "k_sy": 2.0e5, "k_sz": 6.0e5, "c_sy": 2.0e4, "c_sz": 3.0e4,
    "k_hang": 5.0e8, "k_nose": 2.0e6, "c_nose": 5.0e3,
    "k_mesh": 4.0e5, "k_quill": 1.5e6, "c_torsion": 20.0,
    "k_seat": 4.0e4, "c_seat": 1.2e3, "k_pole": 8.0e3, "k_wire": 2.0e3, "c_pole": 150.0,
    "k_draw": 3.0e6, "c_draw": 2.0e4, "T_m": 0.0,
    "bogie_x": 2.6, "axle_x": 1.0, "b_p": 0.55, "b_s": 0.75, "h_frame": 1.1, "h_bogie": 0.5,
    "nose_x": 0.45,
}  # fmt: skip
# parameter -> (unit, description): `jaxhaul list --json` (the description file holds values only)
PARAMETER_INFO = {
    "m_frame": ("kg", "frame (car body) mass"),
    "I_frame_x": ("kg m^2", "frame roll inertia"), "I_frame_y": ("kg m^2", "frame pitch inertia"),
    "I_frame_z": ("kg m^2", "frame yaw inertia"),
    "m_bogie": ("kg", "bogie frame mass"),
    "I_bogie_x": ("kg m^2", "bogie roll inertia"), "I_bogie_y": ("kg m^2", "bogie pitch inertia"),
    "I_bogie_z": ("kg m^2", "bogie yaw inertia"),
    "m_ws": ("kg", "wheelset mass"), "I_ws_x": ("kg m^2", "wheelset roll inertia"),
    "I_ws_spin": ("kg m^2", "wheelset spin inertia"), "I_ws_z": ("kg m^2", "wheelset yaw inertia"),
    "m_motor": ("kg", "axle-hung traction motor housing mass"),
    "I_motor_y": ("kg m^2", "motor housing pitch inertia"),
    "I_motor_z": ("kg m^2", "motor housing yaw inertia"),
    "I_rotor": ("kg m^2", "motor rotor spin inertia"),
    "I_gear": ("kg m^2", "gear wheel spin inertia"),
    "ratio": ("1", "gear ratio, motor speed over the axle's"),
    "m_seat": ("kg", "driver's seat with the driver"), "m_pole": ("kg", "trolley-pole head mass"),
    "m_rake": ("kg", "trailing rake mass"),
    "r0": ("m", "centred wheel rolling radius"),
    "l0": ("m", "half the contact-point distance (about half the gauge)"),
    "gamma": ("1", "equivalent conicity"),
    "f11": ("N", "Kalker longitudinal creep coefficient per wheel"),
    "f22": ("N", "Kalker lateral creep coefficient per wheel"),
    "mu": ("1", "wheel-rail friction coefficient"),
    "k_v": ("N/m", "wheel-rail vertical contact stiffness"),
    "c_v": ("N s/m", "wheel-rail vertical contact damping"),
    "flange_gap": ("m", "flange clearance"), "k_flange": ("N/m", "flange contact stiffness"),
    "c_flange": ("N s/m", "flange contact damping"),
    "k_px": ("N/m", "primary suspension longitudinal stiffness per axle box"),
    "k_py": ("N/m", "primary suspension lateral stiffness per axle box"),
    "k_pz": ("N/m", "primary suspension vertical stiffness per axle box"),
    "c_pz": ("N s/m", "primary suspension vertical damping per axle box"),
    "k_sx": ("N/m", "secondary suspension longitudinal stiffness per side bearer"),
    "k_sy": ("N/m", "secondary suspension lateral stiffness per side bearer"),
    "k_sz": ("N/m", "secondary suspension vertical stiffness per side bearer"),
    "c_sy": ("N s/m", "secondary suspension lateral damping per side bearer"),
    "c_sz": ("N s/m", "secondary suspension vertical damping per side bearer"),
    "k_hang": ("N/m", "motor's axle bearing stiffness"),
    "k_nose": ("N/m", "motor nose spring stiffness"), "c_nose": ("N s/m", "motor nose damping"),
    "k_mesh": ("N m/rad", "rotor-gear mesh torsional stiffness"),
    "k_quill": ("N m/rad", "gear-wheelset quill torsional stiffness"),
    "c_torsion": ("N m s/rad", "transmission torsional damping (mesh and quill)"),
    "k_seat": ("N/m", "seat cushion stiffness"), "c_seat": ("N s/m", "seat cushion damping"),
    "k_pole": ("N/m", "trolley-pole spring stiffness"),
    "k_wire": ("N/m", "contact wire stiffness"), "c_pole": ("N s/m", "trolley-pole damping"),
    "k_draw": ("N/m", "draw gear stiffness"), "c_draw": ("N s/m", "draw gear damping"),
    "T_m": ("N m", "each motor's drive torque"),
    "bogie_x": ("m", "frame centre to each bogie centre"),
    "axle_x": ("m", "bogie centre to each axle"),
    "b_p": ("m", "half the lateral spacing of the primary suspension (axle boxes)"),
    "b_s": ("m", "half the lateral spacing of the secondary suspension (side bearers)"),
    "h_frame": ("m", "frame centre-of-mass height"),
    "h_bogie": ("m", "bogie centre-of-mass height"),
    "nose_x": ("m", "axle to the motor's nose spring"),
}  # fmt: skip
assert set(PARAMETER_INFO) == set(PARAMETERS)

SLOT_NAMES = {"x": "x", "y": "y", "z": "z", "roll": "roll", "pitch": "pitch", "yaw": "yaw"}
WHEEL_LOAD = ("(m_frame + 2 * m_bogie + 4 * (m_ws + m_motor) + m_seat + m_pole) * "
              f"{GRAVITY} / 8")  # fmt: skip


def _coordinates(prefix, slots, rename=None):
    rename = rename or {}
    return {s: rename.get(s, f"{prefix}_{s}") for s in slots}


def _coupling(name, a, b, point, direction, k, c=0.0):
    return {"name": name, "bodies": [a, b], "point": point, "direction": direction,
            "stiffness": k, "damping": c}  # fmt: skip


def mine_locomotive_description() -> dict:
    """The 69-coordinate locomotive as a description dict (the format of `parse_description`)."""
    bodies = [{"name": "frame", "mass": "m_frame",
               "inertia": ["I_frame_x", "I_frame_y", "I_frame_z"],
               "position": [0.0, 0.0, "h_frame"],
               "coordinates": _coordinates("frame", SLOT_NAMES)}]  # fmt: skip
    couplings, torsions, wheelsets, drives = [], [], [], []
    for i, bx in enumerate(("bogie_x", "-bogie_x"), start=1):
        bogie = f"bogie{i}"
        bodies.append({"name": bogie, "mass": "m_bogie",
                       "inertia": ["I_bogie_x", "I_bogie_y", "I_bogie_z"],
                       "position": [bx, 0.0, "h_bogie"],
                       "coordinates": _coordinates(bogie, SLOT_NAMES)})  # fmt: skip
        for side, y in (("L", "b_s"), ("R", "-b_s")):
            point = [bx, y, "h_bogie"]
            couplings += [
                _coupling(f"{bogie} secondary z {side}", bogie, "frame", point, "z", "k_sz", "c_sz"),
                _coupling(f"{bogie} secondary y {side}", bogie, "frame", point, "y", "k_sy", "c_sy"),
                _coupling(f"{bogie} secondary x {side}", bogie, "frame", point, "x", "k_sx"),
            ]  # fmt: skip
        for j, ax in enumerate(("axle_x", "-axle_x"), start=1):
            n = 2 * (i - 1) + j
            ws, motor, rotor, gear = f"ws{n}", f"motor{n}", f"rotor{n}", f"gear{n}"
            x = f"{bx} + {ax}" if j == 1 else f"{bx} - axle_x"
            bodies.append({"name": ws, "mass": "m_ws", "inertia": ["I_ws_x", "I_ws_spin", "I_ws_z"],
                           "position": [x, 0.0, 0.0],
                           "coordinates": _coordinates(ws, ("x", "y", "z", "roll", "pitch", "yaw"),
                                                       {"pitch": f"{ws}_spin"})})  # fmt: skip
            for side, y in (("L", "b_p"), ("R", "-b_p")):
                point = [x, y, 0.0]
                couplings += [
                    _coupling(f"{ws} primary z {side}", ws, bogie, point, "z", "k_pz", "c_pz"),
                    _coupling(f"{ws} primary y {side}", ws, bogie, point, "y", "k_py"),
                    _coupling(f"{ws} primary x {side}", ws, bogie, point, "x", "k_px"),
                ]  # fmt: skip
            # axle-hung motor: on the axle (stiff bearings, y and z) and a nose spring to the bogie
            sign = "-" if j == 1 else "+"
            bodies.append({"name": motor, "mass": "m_motor",
                           "inertia": [0.0, "I_motor_y", "I_motor_z"],
                           "position": [f"{x} {sign} nose_x / 2", 0.0, 0.0],
                           "origin": [x, 0.0, 0.0],
                           "coordinates": _coordinates(motor, ("y", "z", "pitch", "yaw"))})
            couplings += [
                _coupling(f"{motor} bearing z", motor, ws, [x, 0.0, 0.0], "z", "k_hang"),
                _coupling(f"{motor} bearing y", motor, ws, [x, 0.0, 0.0], "y", "k_hang"),
                _coupling(f"{motor} bearing yaw", motor, ws, [x, "b_p", 0.0], "x", "k_hang"),
                _coupling(f"{motor} nose", motor, bogie, [f"{x} {sign} nose_x", 0.0, 0.0], "z",
                          "k_nose", "c_nose"),
            ]  # fmt: skip
            for part, inertia in ((rotor, "I_rotor"), (gear, "I_gear")):
                bodies.append({"name": part, "mass": 0.0, "inertia": [0.0, inertia, 0.0],
                               "position": [x, 0.0, 0.0],
                               "coordinates": {"pitch": f"{part}_spin"}})  # fmt: skip
            torsions += [
                {"name": f"{rotor} mesh", "coordinates": [f"{rotor}_spin", f"{gear}_spin"],
                 "ratio": "ratio", "stiffness": "k_mesh", "damping": "c_torsion"},
                {"name": f"{gear} quill", "coordinates": [f"{gear}_spin", f"{ws}_spin"],
                 "stiffness": "k_quill", "damping": "c_torsion"},
            ]  # fmt: skip
            wheelsets.append({"name": ws, "body": ws, "r0": "r0", "l0": "l0", "gamma": "gamma",
                              "f11": "f11", "f22": "f22", "mu": "mu",
                              "saturation": "shen-hedrick-elkins",
                              "vertical_stiffness": "k_v", "vertical_damping": "c_v",
                              "flange_clearance": "flange_gap", "flange_stiffness": "k_flange",
                              "flange_damping": "c_flange",
                              "position": x, "static_load": WHEEL_LOAD})  # fmt: skip
            # the motor drives its rotor backwards in `pitch` (nose-up sign): forward traction
            drives.append({"coordinate": f"{rotor}_spin", "torque": "-T_m"})
    bodies += [
        {"name": "seat", "mass": "m_seat", "position": ["bogie_x + 1.5", 0.4, "h_frame + 0.3"],
         "coordinates": {"z": "seat_z"}},
        {"name": "pole", "mass": "m_pole", "position": [0.0, 0.0, "h_frame + 1.2"],
         "coordinates": {"z": "pole_z"}},
        {"name": "rake", "mass": "m_rake", "position": ["-bogie_x - 4.0", 0.0, "h_frame"],
         "coordinates": {"x": "rake_x"}},
    ]  # fmt: skip
    couplings += [
        _coupling("seat cushion", "seat", "frame", ["bogie_x + 1.5", 0.4, "h_frame + 0.3"], "z",
                  "k_seat", "c_seat"),
        _coupling("pole spring", "pole", "frame", [0.0, 0.0, "h_frame + 1.2"], "z", "k_pole",
                  "c_pole"),
        _coupling("contact wire", "pole", "ground", [0.0, 0.0, "h_frame + 1.2"], "z", "k_wire"),
        _coupling("draw gear", "rake", "frame", ["-bogie_x - 2.0", 0.0, "h_frame"], "x",
                  "k_draw", "c_draw"),
    ]  # fmt: skip
    return {"name": "mine locomotive", "parameters": dict(PARAMETERS), "bodies": bodies,
            "couplings": couplings, "torsions": torsions, "wheelsets": wheelsets,
            "drives": drives}  # fmt: skip


def _toml_value(value) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float | int):
        return repr(float(value))
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} as TOML")


def description_toml(raw: dict, header: str = "") -> str:
    """A description dict as TOML text (scalars, [parameters], arrays of tables)."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    tables = {k: v for k, v in raw.items() if isinstance(v, dict | list)
              and (isinstance(v, dict) or (v and isinstance(v[0], dict)))}  # fmt: skip
    lines += [f"{k} = {_toml_value(v)}" for k, v in raw.items() if k not in tables]
    for key, value in tables.items():
        if isinstance(value, dict):
            lines += ["", f"[{key}]"] + [f"{k} = {_toml_value(v)}" for k, v in value.items()]
        else:
            for entry in value:
                lines += ["", f"[[{key}]]"] + [f"{k} = {_toml_value(v)}" for k, v in entry.items()]
    return "\n".join(lines) + "\n"


@functools.cache
def mine_locomotive_class() -> type:
    """The locomotive's class (`MineLocomotive`), built once from the shipped description with
    its parameters' units and meanings (`PARAMETER_INFO`)."""
    from .rail_vehicle import described_rail_vehicle

    return described_rail_vehicle(DESCRIPTION_FILE, class_name="MineLocomotive",
                                  parameter_info=PARAMETER_INFO)  # fmt: skip
