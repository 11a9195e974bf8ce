"""A family command's report (`stop`, `turn`, `ramp`, `traction`, `stability`) as a labelled
xarray Dataset: what `--out RESULT.nc` writes.

The family is one dim: `member` (the rows of `members`, which become its coordinates) or, for
the rail commands that run one vehicle over a list of speeds, `speed` (`speeds_m_s`). Every
list along it is a variable on that dim; a list of lists gets a second dim named after its
table (`eigenvalues_index` for `eigenvalues__real` and `__imag`);
nested tables become variables `<table>__<key>`; text and the tables that are not per member
(a ramp's `powertrain`) are global attributes (JSON). Every variable and coordinate carries
`units` ("1" if dimensionless), from the report's own `units` table or else from its name's
unit suffix (`_m`, `_m_s`, `_N`, ...; results only, not the members' inputs), and a
`long_name`; a name whose unit cannot be told raises, so no value is written without one.
Booleans are int8 (1 true, 0 false, -1 not applicable), missing numbers NaN. Global `Conventions` is "CF-1.10".
"""

import json

import numpy as np
import xarray as xr

# unit suffixes of report keys, longest first (a key ending in one carries that unit)
_SUFFIX_UNITS = (
    ("_deg_per_g", "degree/(9.80665 m s-2)"), ("_m_s2", "m s-2"), ("_rad_s", "rad s-1"),
    ("_m_s", "m s-1"), ("_s_m", "s m-1"), ("_N_m", "N m"), ("_nm", "N m"), ("_rpm", "rpm"),
    ("_hz", "Hz"), ("_deg", "degree"), ("_kg", "kg"), ("_W", "W"), ("_N", "N"), ("_m", "m"),
    ("_s", "s"),
)  # fmt: skip
# the reports' own unit words, as UDUNITS strings
_UNIT_WORDS = {"-": "1", "rise over run": "1", "1 = first gear": "1", "deg": "degree",
               "deg/g": "degree/(9.80665 m s-2)", "m/s": "m s-1", "m/s^2": "m s-2",
               "kg m^2": "kg m2", "1/s": "s-1", "rad/s": "rad s-1",
               "g": "9.80665 m s-2"}  # fmt: skip
# keys without a unit suffix: dimensionless ratios, counts, flags and the members' inputs
_PLAIN_UNITS = {
    "status": "1", "gear": "1", "adhesion_coefficient": "1", "ratio": "1", "grade": "1",
    "rolling_resistance": "1", "mu": "1", "split_front": "1", "m_r": "kg", "m": "kg",
    "speed": "m s-1", "delay": "s", "mean_deceleration_overall": "m s-2",
    "max_real_part": "s-1",
}  # fmt: skip


def udunits(word: str) -> str:
    """A report's unit word as a UDUNITS string ("m/s" -> "m s-1"); others as they are."""
    return _UNIT_WORDS.get(word, word)


def _unit(key: str, units: dict, *, suffixes: bool = True) -> str:
    """`key`'s unit: from `units` (the key, its last or first part), the plain names, or
    (`suffixes`: a result, not a member's input such as a design parameter `c_s`) its name's
    unit suffix."""
    leaf, top = key.rsplit("__", 1)[-1], key.split("__", 1)[0]
    for name in (key, leaf, top):
        if name in units:
            return udunits(units[name])
    for name in (key, leaf):
        if name in _PLAIN_UNITS:
            return _PLAIN_UNITS[name]
    for suffix, unit in _SUFFIX_UNITS if suffixes else ():
        if leaf.endswith(suffix):
            return unit
    raise ValueError(f"report key {key!r}: no unit (add it to the report's units table)")


def _long_name(key: str) -> str:
    text = key.replace("__", ": ")
    for suffix, _ in _SUFFIX_UNITS:
        if text.endswith(suffix):
            text = text[: -len(suffix)]
            break
    return text.replace("_", " ")


def report_array(values: list):
    """A report list as an array: numbers (None: NaN), booleans (int8; None: -1), text, or
    NaN where no entry has a value ("missing")."""
    flat = np.asarray(values, dtype=object).reshape(-1)
    kinds = {type(v) for v in flat if v is not None}
    if not kinds:  # no member has a value: NaN, labelled with the key's unit where it has one
        return np.full(np.shape(values), np.nan), "missing"
    if kinds <= {bool}:
        data = [-1 if v is None else int(v) for v in flat]
        return np.asarray(data, dtype=np.int8).reshape(np.shape(values)), "flag"
    if kinds <= {int, float}:
        dtype = np.int64 if kinds == {int} and None not in flat else float
        data = [np.nan if v is None else v for v in flat]
        return np.asarray(data, dtype=dtype).reshape(np.shape(values)), "number"
    return np.asarray(["" if v is None else str(v) for v in flat]).reshape(np.shape(values)), "text"


def family_dataset(report: dict) -> xr.Dataset:
    """The Dataset of a family command's JSON report (module docstring)."""
    units = report.get("units", {})
    if "members" in report:
        dim, axis = "member", report["members"]
        n = len(next(iter(axis.values())))
    elif "speeds_m_s" in report:
        dim, axis = "speed", {}
        n = len(report["speeds_m_s"])
    else:
        raise ValueError("a family report has `members` or `speeds_m_s`")
    coords, data, attrs = {}, {}, {"Conventions": "CF-1.10", "producer": "jaxhaul"}

    def variable(key, values, dims, member=False):
        array, kind = report_array(values)
        if kind == "number":
            unit = _unit(key, units, suffixes=not member)
        elif kind == "missing":  # no value to mislabel: the key's unit if it can be told
            try:
                unit = _unit(key, units, suffixes=not member)
            except ValueError:
                unit = "1"
        else:
            unit = "1"
        meta = {"long_name": _long_name(key), "units": unit}
        if kind == "missing":
            meta["comment"] = "no value for any member"
        if kind == "flag":
            meta.update(flag_values=np.array([-1, 0, 1], dtype=np.int8),
                        flag_meanings="not_applicable false true")  # fmt: skip
        if key == "status":
            meta["long_name"] = "0 = ok, else see reason"
        return xr.Variable(dims, array, meta)

    for key, values in axis.items():
        coords[key] = variable(key, values, (dim,), member=True)

    def add(key, value):
        if key in ("members", "units") or (dim == "speed" and key == "speeds_m_s"):
            return
        if isinstance(value, dict):
            if all(isinstance(v, list) and len(v) == n for v in value.values()) or not any(
                    isinstance(v, dict) for v in value.values()):  # fmt: skip
                for k, v in value.items():
                    add(f"{key}__{k}", v)
            else:  # a table not per member (a ramp's powertrain per preset)
                attrs[key] = json.dumps(value)
        elif isinstance(value, list) and len(value) == n:
            inner = np.shape(np.asarray(value, dtype=object))
            dims = (dim,) + tuple(f"{key.split('__')[0]}_index" for _ in inner[1:])
            data[key] = variable(key, value, dims[: len(inner)])
        elif isinstance(value, list):
            data[key] = variable(key, value, (f"{key}_index",))
        elif isinstance(value, str):
            attrs[key] = value
        else:  # a number, flag or None for the whole family
            data[key] = variable(key, [value], ("scalar",)).squeeze("scalar")
    for key, value in report.items():
        add(key, value)
    if dim == "speed":
        coords["speed"] = variable("speeds_m_s", report["speeds_m_s"], ("speed",))
    return xr.Dataset(data, coords=coords, attrs=attrs)
