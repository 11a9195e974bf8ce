"""Seed 003's Tables 1-7 as shipped data: printed values, their units, and SI by exact factors.

The tables live in `jaxhaul/presets/underground/table*.toml`, one file per table, transcribed as
printed (the printed value "-" is kept as the string "-"). This module reads them and converts
each value with the exact factor of its unit; nothing else is changed.
"""

import functools
import re
import tomllib
from fractions import Fraction
from importlib import resources

UNIT_FACTORS: dict[str, Fraction] = {
    "lb": Fraction("0.45359237"),  # kg; international avoirdupois pound (1959), exact
    "in": Fraction("0.0254"),  # m; international inch (1959), exact
    "ft": Fraction("0.3048"),  # m; international foot (1959), exact
    # W; mechanical (imperial) horsepower = 550 ft lbf/s = 550 * 0.3048 * 0.45359237 * 9.80665,
    # exact. Not metric hp (735.49875 W): the TH551's 515 kW prints as 691 hp (mechanical: 690.6).
    "hp": Fraction("745.69987158227022"),
    "mph": Fraction("0.44704"),  # m/s; 1 mi = 1609.344 m exactly, over 3600 s
    "short_ton": Fraction("907.18474"),  # kg; 2000 lb, exact
    "km/h": Fraction(1000, 3600),  # m/s, exact
}
SI_UNITS: dict[str, str] = {
    "lb": "kg", "in": "m", "ft": "m", "hp": "W", "mph": "m/s", "short_ton": "kg", "km/h": "m/s",
}  # fmt: skip

TABLE_FILES: tuple[str, ...] = (
    "table1_category_means.toml",
    "table2_lhd.toml",
    "table3_roof_bolter.toml",
    "table4_shuttle_car.toml",
    "table5_haul_truck.toml",
    "table6_face_driller.toml",
    "table7_production_driller.toml",
)

ROW_FLAGS: dict[str, str] = {
    "copied_lhd_name": "copy error in the seed: the printed name is an LHD of Table 2, repeated in "
    "this table; the real model is not given (row kept as printed)",
    "inner_radius_equals_power": "suspect: the printed inner turning radius equals the printed "
    "gross power in both rows of Table 3 (possibly copied from the power column); kept as printed",
    "no_turning_radii": "the seed prints no turning radii for shuttle cars; the wheelbase comes "
    "from the length rule",
}
MISSING = "-"


def to_si(value: float | int, unit: str) -> float:
    """`value` [unit] in SI, as the float nearest the exact product with the unit's factor."""
    if unit not in UNIT_FACTORS:
        raise ValueError(f"unit {unit!r} has no SI factor; known units: {', '.join(UNIT_FACTORS)}")
    return float(Fraction(value) * UNIT_FACTORS[unit])


def slug(name: str) -> str:
    """A printed name as a preset name part: 'Atlas Copco MT42' -> 'atlas-copco-mt42'."""
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")


def _data_dir():
    return resources.files("jaxhaul.presets").joinpath("underground")


@functools.cache
def load_tables() -> tuple[dict, ...]:
    """The seven tables as read from their TOML files (printed values), in table order."""
    return tuple(tomllib.loads(_data_dir().joinpath(f).read_text()) for f in TABLE_FILES)


@functools.cache
def load_assumptions() -> dict:
    """The derivation rules' constants (`presets/underground/assumptions.toml`)."""
    return tomllib.loads(_data_dir().joinpath("assumptions.toml").read_text())


def _row(table: dict, raw: dict) -> dict:
    category = raw.get("category", table.get("category"))
    kind = table["kind"]
    name = f"{category}/mean" if kind == "category mean" else f"{category}/{slug(raw['name'])}"
    printed, si = {}, {}
    for column in table["columns"]:
        value = raw[column]
        printed[column] = value
        si[column] = None if value == MISSING else to_si(value, table["units"][column])
    unknown = [f for f in raw.get("flags", []) if f not in ROW_FLAGS]
    if unknown:
        raise ValueError(f"table {table['table']} row {raw['name']!r}: unknown flags {unknown}")
    return {
        "name": name,
        "category": category,
        "printed_name": raw["name"],
        "table": table["table"],
        "kind": kind,
        "source": table["source"],
        "caption": table["caption"],
        "printed": printed,
        "printed_units": dict(table["units"]),
        "si": si,
        "si_units": {c: SI_UNITS[u] for c, u in table["units"].items()},
        "flags": {f: ROW_FLAGS[f] for f in raw.get("flags", [])},
    }


@functools.cache
def fleet_rows() -> dict[str, dict]:
    """Preset name -> its table row (printed values, SI values, units, source, flags).

    Names are `<category>/mean` for Table 1 and `<category>/<printed name as slug>` for
    Tables 2-7 (the copied LHD names of Tables 3 and 4 kept, flagged `copied_lhd_name`).
    """
    rows: dict[str, dict] = {}
    for table in load_tables():
        for raw in table["rows"]:
            row = _row(table, raw)
            if row["name"] in rows:
                raise ValueError(f"duplicate fleet preset name {row['name']!r}")
            rows[row["name"]] = row
    return rows
