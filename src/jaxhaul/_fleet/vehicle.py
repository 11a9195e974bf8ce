"""Seed 003's fleet presets by name: the table row, the assumptions and the derived values."""

import copy
import math
from collections.abc import Mapping

from .derived import STEERING_KINDS, WEIGHT_BASES, derive, derived_keys
from .tables import fleet_rows, load_assumptions

MODEL_OF_STEERING = {"articulated": "articulated-vehicle"}  # every other kind: "rigid-vehicle"
STRING_ASSUMPTIONS = {"steering": STEERING_KINDS, "weight_basis": WEIGHT_BASES}
_MUST_BE_POSITIVE = ("m_loaded", "m_empty", "L", "h_cg", "track", "max_speed")

DERIVED_FLAGS = {
    "turning_radii_inconsistent": "the printed turning radii do not fit the wheelbase rule "
    "(no room for the outer corner, or overhangs longer than the vehicle); the derived wheelbase "
    "and overhangs are doubtful",
}


def fleet_names() -> list[str]:
    """Names of the seed-003 fleet presets: `<category>/mean` (Table 1) and
    `<category>/<model>` (Tables 2-7), in table order."""
    return list(fleet_rows())


def expand_preset_names(names: list[str]) -> list[str]:
    """Preset names with patterns expanded, in table order: `"*"` (every preset) and
    `"<category>/*"` (a category's mean and representatives). ValueError names an unknown
    name or pattern and lists the known ones."""
    known = fleet_names()
    out: list[str] = []
    for name in names:
        if not isinstance(name, str):
            raise ValueError(f"a preset name must be text; got {name!r}")
        if name == "*":
            matched = known
        elif name.endswith("/*"):
            matched = [k for k in known if k.startswith(name[:-1])]
        else:
            matched = [name] if name in known else []
        if not matched:
            raise ValueError(f"unknown underground fleet preset {name!r}; known: "
                             f"{', '.join(known)} (or \"*\", \"<category>/*\")")  # fmt: skip
        out += [m for m in matched if m not in out]
    return out


def category_assumptions(category: str) -> tuple[dict, dict]:
    """(assumptions, their reasons) of a category: the global rule constants and the category's,
    from `presets/underground/assumptions.toml`."""
    data = load_assumptions()
    if category not in data["categories"]:
        raise ValueError(f"unknown fleet category {category!r}; known: "
                         f"{', '.join(data['categories'])}")  # fmt: skip
    merged = {**data["global"], **data["categories"][category]}
    merged.pop("printed")
    values = {k: v for k, v in merged.items() if not k.endswith("_reason")}
    reasons = {k[: -len("_reason")]: v for k, v in merged.items() if k.endswith("_reason")}
    return values, reasons


def _check_number(name: str, key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"fleet preset {name!r}: override {key!r} must be a finite number; "
                         f"got {value!r}")  # fmt: skip
    return float(value)


def _apply_overrides(name: str, row: dict, assumptions: dict, overrides: Mapping) -> dict:
    """The assumptions with their overrides applied; the derived-value overrides, checked."""
    if not isinstance(overrides, Mapping):
        raise TypeError(f"fleet preset {name!r}: overrides must be a mapping (a TOML table); "
                        f"got {type(overrides).__name__}")  # fmt: skip
    for key, allowed in STRING_ASSUMPTIONS.items():
        if key in overrides and overrides[key] not in allowed:
            raise ValueError(f"fleet preset {name!r}: override {key!r} must be one of "
                             f"{allowed}; got {overrides[key]!r}")  # fmt: skip
    assumptions = {**assumptions, **{k: overrides[k] for k in STRING_ASSUMPTIONS if k in overrides}}
    known_derived = derived_keys(assumptions["steering"])
    for key, value in overrides.items():
        if key in STRING_ASSUMPTIONS:
            continue
        if key in row["si"]:
            raise ValueError(f"fleet preset {name!r}: {key!r} is a printed table value and is "
                             f"not overridden; override a derived value (e.g. 'm_loaded', 'L') "
                             f"instead")  # fmt: skip
        if key not in assumptions and key not in known_derived:
            raise ValueError(
                f"fleet preset {name!r}: unknown override {key!r}; assumptions: "
                f"{', '.join(assumptions)}; derived values: {', '.join(known_derived)}")
        value = _check_number(name, key, value)
        if key in assumptions:
            assumptions[key] = value
    if not 0.0 <= assumptions["payload_fraction"] < 1.0:
        raise ValueError(f"fleet preset {name!r}: payload_fraction must be in [0, 1); got "
                         f"{assumptions['payload_fraction']!r}")  # fmt: skip
    return assumptions


def fleet_vehicle(name: str, overrides: Mapping | None = None) -> dict:
    """A seed-003 fleet preset: printed values, SI values, assumptions, derived values, flags.

    **Arguments:**

    - `name`: a name of `fleet_names()`, e.g. `"lhd/cat-cl215"`, `"haul-truck/mean"`.
    - `overrides`: assumption or derived-value name -> value (SI, or the unit in its name, as
      `max_speed_kmh`), e.g. a config's TOML table; a derived override replaces its rule's
      value and the later rules use it. Also `steering` and `weight_basis` (text).

    **Returns:** a dict with `name`, `category`, `printed_name`, `table`, `kind`, `source`,
    `steering`, `model`, `weight_basis`, `printed` and `printed_units` (as in the seed), `si`
    and `si_units` (the same values by exact factors), `assumptions` and `reasons`, `derived`,
    `derived_units` and `provenance` (the rule or `"override"` behind each derived value), and
    `flags` (code -> text: the seed's copy errors, suspect values, failed checks).
    """
    rows = fleet_rows()
    if name not in rows:
        raise ValueError(f"unknown underground fleet preset {name!r}; known: "
                         f"{', '.join(rows)}")  # fmt: skip
    row = copy.deepcopy(rows[name])
    base, reasons = category_assumptions(row["category"])
    assumptions = _apply_overrides(name, row, base, overrides or {})
    steering = assumptions["steering"]
    if steering == "articulated" and row["si"].get("inner_turning_radius") is None:
        raise ValueError(f"fleet preset {name!r}: steering 'articulated' needs the turning "
                         f"radii, which the seed does not print for it")  # fmt: skip
    derived, provenance = derive(row["si"], assumptions, overrides or {})
    for key in _MUST_BE_POSITIVE:
        if not derived[key] > 0.0:
            raise ValueError(f"fleet preset {name!r}: derived {key!r} = {derived[key]!r} must be "
                             f"> 0; check the overrides")  # fmt: skip
    flags = row["flags"]
    if steering == "articulated" and not (
        derived["overhang_outer"] >= 0.0 and derived["overhang_other"] >= 0.0
    ):
        flags["turning_radii_inconsistent"] = DERIVED_FLAGS["turning_radii_inconsistent"]
    return {
        **{k: row[k] for k in ("name", "category", "printed_name", "table", "kind", "source")},
        "steering": steering,
        "model": MODEL_OF_STEERING.get(steering, "rigid-vehicle"),
        "weight_basis": assumptions["weight_basis"],
        **{k: row[k] for k in ("printed", "printed_units", "si", "si_units")},
        "assumptions": assumptions,
        "reasons": reasons,
        "derived": derived,
        "derived_units": derived_keys(steering),
        "provenance": provenance,
        "flags": flags,
    }


def fleet_listing() -> list[str]:
    """Lines for `jaxhaul list`: each preset's name, table, model, mass and power (SI, with the
    printed values), the weight basis assumed, and its flags."""
    lines = []
    for name in fleet_names():
        v = fleet_vehicle(name)
        p, si = v["printed"], v["si"]
        mass = f"{si['operating_weight']:7.0f} kg ({p['operating_weight']:>7,} lb)"
        power = f"{si['gross_power'] / 1e3:5.1f} kW ({p['gross_power']:>3} hp)"
        flags = f"  flags: {', '.join(v['flags'])}" if v["flags"] else ""
        lines.append(f"  {name:41s} T{v['table']} {v['model']:19s} {mass}  {power}  "
                     f"{v['weight_basis']:10s}{flags}".rstrip())  # fmt: skip
    return lines
