"""Vehicle descriptions (seed 001): bodies, their coordinates, couplings, transmission members,
road wheels and rail wheelsets, read from TOML or a dict and checked entry by entry.

Format (docs/general_vehicle.md; every value a number or an expression of `[parameters]`):

```toml
name = "spatial dump truck"
longitudinal = "X"              # the travel coordinate (road vehicles), optional
[parameters]                    # the design parameters: the vehicle class's fields
m_B = 8.0e4
[[bodies]]
name = "body"
mass = "m_B"
inertia = ["J_XB", "J_YB", 0.0]          # about x (roll), y (pitch), z (yaw) [kg m^2]
position = [0.0, 0.0, "h_cg"]            # centre of mass, vehicle frame [m] (x fwd, y left, z up)
origin = [0.0, 0.0, 0.0]                 # the point the coordinates move (default: position)
coordinates = { x = "X", z = "Z", pitch = "phi", roll = "psi" }   # the others are held at 0
[[couplings]]                            # linear spring-damper along `direction` at `point`
bodies = ["front_axle", "body"]          # compression = (u_a - u_b) . direction; "ground"
point = [2.0, 2.1, 0.0]
stiffness = "c_s1"
[[torsions]]                             # transmission member: twist q_a - ratio q_b [rad]
coordinates = ["rotor_1", "gear_1"]
[[wheels]]                               # a road wheel rolling without slip on its contact
body = "front_axle"
point = [2.0, 2.1, 0.0]                  # contact point
[[wheelsets]]                            # a rail wheelset (docs/general_vehicle.md)
body = "wheelset_1"
```
"""

import dataclasses
import tomllib
from pathlib import Path

from .._files import read_text
from .expressions import DescriptionError, parse_value

SLOTS = ("x", "y", "z", "roll", "pitch", "yaw")
SLOT_UNITS = ("m", "m", "m", "rad", "rad", "rad")
GROUND = "ground"
SATURATION_LAWS = ("linear", "shen-hedrick-elkins", "polach")
_DIRECTIONS = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


@dataclasses.dataclass(frozen=True)
class Body:
    name: str
    mass: object
    inertia: tuple
    position: tuple
    origin: tuple
    coordinates: tuple  # per slot: a coordinate name or None


@dataclasses.dataclass(frozen=True)
class Coupling:
    name: str
    bodies: tuple[int, int]  # -1: ground
    point: tuple
    direction: tuple
    stiffness: object
    damping: object


@dataclasses.dataclass(frozen=True)
class Torsion:
    name: str
    coordinates: tuple[str, str]
    ratio: object
    stiffness: object
    damping: object


@dataclasses.dataclass(frozen=True)
class Wheel:
    name: str
    body: int
    point: tuple
    radius: object
    spin_inertia: object
    stiffness: object
    damping: object
    rolling_resistance: object


@dataclasses.dataclass(frozen=True)
class Wheelset:
    name: str
    body: int
    r0: object
    l0: object
    gamma: object
    f11: object
    f22: object
    mu: object
    vertical_stiffness: object
    vertical_damping: object
    flange_clearance: object
    flange_stiffness: object
    flange_damping: object
    position: object  # along the track from the vehicle origin [m]
    static_load: object  # per wheel on the perfect track [N]
    polach_ratio: object  # Polach's A = mu_inf / mu_0
    polach_decay: object  # Polach's B [s/m]
    k_a: object  # Polach's reduction factors (adhesion and slip areas)
    k_s: object
    saturation: str


@dataclasses.dataclass(frozen=True)
class Drive:
    coordinate: str
    torque: object


@dataclasses.dataclass(frozen=True)
class Description:
    """A checked description: structure plus the values (numbers or expression trees)."""

    name: str
    parameters: dict
    bodies: tuple[Body, ...]
    couplings: tuple[Coupling, ...]
    torsions: tuple[Torsion, ...]
    wheels: tuple[Wheel, ...]
    wheelsets: tuple[Wheelset, ...]
    drives: tuple[Drive, ...]
    coordinate_names: tuple[str, ...]
    coordinate_units: tuple[str, ...]
    longitudinal: str | None
    body_heave: str
    drag_area: object

    def coordinates_of(self, kind: str) -> tuple[str, ...]:
        """Coordinates that are a body's `kind` slot ("x", ..., "yaw")."""
        k = SLOTS.index(kind)
        return tuple(dict.fromkeys(b.coordinates[k] for b in self.bodies if b.coordinates[k]))


def _keys(table, allowed, required, where):
    if not isinstance(table, dict):
        raise DescriptionError(f"{where} must be a table; got {table!r}")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise DescriptionError(f"{where}: unknown key(s) {unknown}; allowed: {list(allowed)}")
    missing = [k for k in required if k not in table]
    if missing:
        raise DescriptionError(f"{where}: missing {missing}")


def _vector(value, where, names, n=3):
    if not isinstance(value, list | tuple) or len(value) != n:
        raise DescriptionError(f"{where} must be a list of {n} values; got {value!r}")
    return tuple(parse_value(v, f"{where}[{i}]", names) for i, v in enumerate(value))


def _names(entries, kind):
    seen = []
    for i, entry in enumerate(entries):
        name = entry.get("name", f"{kind}_{i + 1}") if isinstance(entry, dict) else None
        if name in seen:
            raise DescriptionError(f"{kind}: the name {name!r} is used twice")
        seen.append(name)
    return seen


def _table_list(raw, key):
    entries = raw.get(key, [])
    if not isinstance(entries, list):
        raise DescriptionError(f"[[{key}]] must be an array of tables")
    return entries


def parse_description(raw: dict) -> Description:
    """Check a description dict and return its `Description`; errors name the entry."""
    _keys(raw, ("name", "longitudinal", "body_heave", "drag_area", "parameters", "bodies",
                "couplings", "torsions", "wheels", "wheelsets", "drives"), ("bodies",),
          "description")  # fmt: skip
    params = raw.get("parameters", {})
    if not isinstance(params, dict):
        raise DescriptionError("[parameters] must be a table of name = number")
    for key, value in params.items():
        if not key.isidentifier():
            raise DescriptionError(f"[parameters] {key!r} is not a valid name (letters, digits, _)")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise DescriptionError(f"[parameters] {key} must be a number; got {value!r}")
    names = set(params)
    value = lambda v, where: parse_value(v, where, names)  # noqa: E731

    bodies_raw = _table_list(raw, "bodies")
    if not bodies_raw:
        raise DescriptionError("[[bodies]]: a description needs at least one body")
    body_names = _names(bodies_raw, "bodies")
    bodies, coordinate_names, units = [], [], []
    for name, entry in zip(body_names, bodies_raw, strict=True):
        where = f"[[bodies]] {name}"
        _keys(entry, ("name", "mass", "inertia", "position", "origin", "coordinates"),
              ("mass", "coordinates"), where)  # fmt: skip
        coords = entry["coordinates"]
        _keys(coords, SLOTS, (), f"{where}.coordinates")
        slots = []
        for slot, unit in zip(SLOTS, SLOT_UNITS, strict=True):
            c = coords.get(slot)
            if c is not None and (not isinstance(c, str) or not c):
                raise DescriptionError(f"{where}.coordinates.{slot} must be a coordinate name")
            if c is not None:
                if c in coordinate_names and units[coordinate_names.index(c)] != unit:
                    raise DescriptionError(f"{where}.coordinates.{slot}: {c!r} is already a "
                                           f"coordinate in {units[coordinate_names.index(c)]}")
                if c not in coordinate_names:
                    coordinate_names.append(c)
                    units.append(unit)
            slots.append(c)
        position = _vector(entry.get("position", [0.0, 0.0, 0.0]), f"{where}.position", names)
        bodies.append(Body(
            name, value(entry["mass"], f"{where}.mass"),
            _vector(entry.get("inertia", [0.0, 0.0, 0.0]), f"{where}.inertia", names),
            position, _vector(entry["origin"], f"{where}.origin", names)
            if "origin" in entry else position, tuple(slots),
        ))  # fmt: skip
    if not coordinate_names:
        raise DescriptionError("[[bodies]]: no body has a coordinate")

    def body_index(name, where, ground=False):
        if ground and name == GROUND:
            return -1
        if name not in body_names:
            raise DescriptionError(f"{where}: {name!r} is not a body; bodies: {body_names}"
                                   + (" or 'ground'" if ground else ""))  # fmt: skip
        return body_names.index(name)

    couplings = []
    entries = _table_list(raw, "couplings")
    for name, entry in zip(_names(entries, "couplings"), entries, strict=True):
        where = f"[[couplings]] {name}"
        _keys(entry, ("name", "bodies", "point", "direction", "stiffness", "damping"),
              ("bodies", "point", "stiffness"), where)  # fmt: skip
        pair = entry["bodies"]
        if not isinstance(pair, list) or len(pair) != 2 or pair[0] == pair[1]:
            raise DescriptionError(f"{where}.bodies must be two different bodies [a, b]")
        direction = entry.get("direction", "z")
        direction = _DIRECTIONS.get(direction, direction) if isinstance(direction, str) \
            else direction  # fmt: skip
        if isinstance(direction, str):
            raise DescriptionError(f"{where}.direction must be 'x', 'y', 'z' or a vector")
        couplings.append(Coupling(
            name, (body_index(pair[0], where, True), body_index(pair[1], where, True)),
            _vector(entry["point"], f"{where}.point", names),
            _vector(direction, f"{where}.direction", names),
            value(entry["stiffness"], f"{where}.stiffness"),
            value(entry.get("damping", 0.0), f"{where}.damping"),
        ))  # fmt: skip

    rotations = [c for c, u in zip(coordinate_names, units, strict=True) if u == "rad"]
    torsions = []
    entries = _table_list(raw, "torsions")
    for name, entry in zip(_names(entries, "torsions"), entries, strict=True):
        where = f"[[torsions]] {name}"
        _keys(entry, ("name", "coordinates", "ratio", "stiffness", "damping"),
              ("coordinates", "stiffness"), where)  # fmt: skip
        pair = entry["coordinates"]
        if not isinstance(pair, list) or len(pair) != 2 or not all(c in rotations for c in pair):
            raise DescriptionError(f"{where}.coordinates must be two rotation coordinates of the "
                                   f"bodies; they are {rotations}")  # fmt: skip
        torsions.append(Torsion(name, tuple(pair), value(entry.get("ratio", 1.0), f"{where}.ratio"),
                                value(entry["stiffness"], f"{where}.stiffness"),
                                value(entry.get("damping", 0.0), f"{where}.damping")))  # fmt: skip

    wheels = []
    entries = _table_list(raw, "wheels")
    for name, entry in zip(_names(entries, "wheels"), entries, strict=True):
        where = f"[[wheels]] {name}"
        _keys(entry, ("name", "body", "point", "radius", "spin_inertia", "stiffness", "damping",
                      "rolling_resistance"), ("body", "point", "radius", "stiffness"), where)
        wheels.append(Wheel(
            name, body_index(entry["body"], where), _vector(entry["point"], f"{where}.point", names),
            *(value(entry.get(k, 0.0), f"{where}.{k}") for k in
              ("radius", "spin_inertia", "stiffness", "damping", "rolling_resistance")),
        ))  # fmt: skip

    wheelsets = []
    entries = _table_list(raw, "wheelsets")
    ws_keys = ("r0", "l0", "gamma", "f11", "f22", "mu", "vertical_stiffness", "vertical_damping",
               "flange_clearance", "flange_stiffness", "flange_damping", "position",
               "static_load", "polach_ratio", "polach_decay", "k_a", "k_s")  # fmt: skip
    ws_defaults = {"mu": 0.3, "vertical_damping": 0.0, "flange_clearance": 0.01,
                   "flange_stiffness": 0.0, "flange_damping": 0.0, "position": 0.0,
                   "polach_ratio": 1.0, "polach_decay": 0.0, "k_a": 1.0, "k_s": 1.0}  # fmt: skip
    for name, entry in zip(_names(entries, "wheelsets"), entries, strict=True):
        where = f"[[wheelsets]] {name}"
        required = ("body", "r0", "l0", "gamma", "f11", "f22", "vertical_stiffness",
                    "static_load")
        _keys(entry, ("name", "body", "saturation", *ws_keys), required, where)
        law = entry.get("saturation", "linear")
        if law not in SATURATION_LAWS:
            raise DescriptionError(f"{where}.saturation must be one of {SATURATION_LAWS}")
        index = body_index(entry["body"], where)
        wheelsets.append(Wheelset(
            name, index, *(value(entry.get(k, ws_defaults.get(k)), f"{where}.{k}")
                           for k in ws_keys), law))  # fmt: skip

    drives = []
    for i, entry in enumerate(_table_list(raw, "drives")):
        where = f"[[drives]] {i + 1}"
        _keys(entry, ("coordinate", "torque"), ("coordinate", "torque"), where)
        if entry["coordinate"] not in coordinate_names:
            raise DescriptionError(f"{where}.coordinate: {entry['coordinate']!r} is not a "
                                   f"coordinate")  # fmt: skip
        drives.append(Drive(entry["coordinate"], value(entry["torque"], f"{where}.torque")))

    longitudinal = raw.get("longitudinal")
    if longitudinal is not None and longitudinal not in coordinate_names:
        raise DescriptionError(f"longitudinal: {longitudinal!r} is not a coordinate; "
                               f"coordinates: {coordinate_names}")  # fmt: skip
    heaves = [b.coordinates[2] for b in bodies if b.coordinates[2]]
    body_heave = raw.get("body_heave", heaves[0] if heaves else coordinate_names[0])
    if body_heave not in coordinate_names:
        raise DescriptionError(f"body_heave: {body_heave!r} is not a coordinate")
    return Description(
        str(raw.get("name", "described vehicle")), dict(params), tuple(bodies), tuple(couplings),
        tuple(torsions), tuple(wheels), tuple(wheelsets), tuple(drives), tuple(coordinate_names),
        tuple(units), longitudinal, body_heave, value(raw.get("drag_area", 0.0), "drag_area"),
    )  # fmt: skip


def read_description(source) -> tuple[Description, dict]:
    """(Description, raw dict) from a TOML path or a dict."""
    if isinstance(source, dict):
        return parse_description(source), source
    path = Path(source)
    try:
        text = read_text(path, "vehicle description")
    except ValueError as e:
        raise DescriptionError(str(e)) from e
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise DescriptionError(f"{path}: not valid TOML ({e})") from e
    try:
        return parse_description(raw), raw
    except DescriptionError as e:
        raise DescriptionError(f"{path}: {e}") from e
