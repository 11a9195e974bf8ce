"""What every config module needs: the error a user sees, the TOML reader, and the checks
of one table's keys and values (each names the table and the field, and the fix)."""

import difflib
import tomllib
from pathlib import Path

import numpy as np

from .._files import read_text


class ConfigError(ValueError):
    """A config value is missing, unknown or invalid; the message names the field and the fix."""


def check_keys(table: dict, allowed, where: str) -> None:
    """Every key of `table` ([`where`]) is in `allowed`, else a ConfigError with the closest."""
    if not isinstance(table, dict):
        raise ConfigError(f"[{where}] must be a table (key = value lines); got {table!r}")
    for key in table:
        if key not in allowed:
            hint = difflib.get_close_matches(key, list(allowed), n=1)
            fix = f" (did you mean {hint[0]!r}?)" if hint else f"; allowed: {', '.join(allowed)}"
            raise ConfigError(f"[{where}] unknown key {key!r}{fix}")


def contract_names(table: dict, aliases: dict[str, str], where: str) -> dict:
    """`table` ([`where`]: parameter -> value) with the descriptive aliases (alias -> contract
    name, `jaxhaul._models.parameter_aliases`) renamed to the contract names, in order; a
    ConfigError if a parameter is given under both names."""
    if not isinstance(table, dict):
        return table
    out = {}
    for key, value in table.items():
        name = aliases.get(key, key)
        if name in out:
            raise ConfigError(f"[{where}] {name} is given twice ({key} is its alias): keep one")
        out[name] = value
    return out


def table_number(table, key, where, default=None, *, positive=False, nonnegative=False):
    """table[key] (or `default`; None: required) as a finite float, `positive` or
    `nonnegative` if asked, else a ConfigError naming the field."""
    if key not in table:
        if default is None:
            raise ConfigError(f"[{where}] {key} is required")
        return default
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"[{where}] {key} must be a number; got {value!r}")
    try:
        number = float(value)  # an integer written out past float's range overflows here
    except OverflowError as e:
        raise ConfigError(f"[{where}] {key} is beyond the range of a float (1.8e308); got an "
                          f"integer of {len(str(value))} digits") from e  # fmt: skip
    if not np.isfinite(number):
        raise ConfigError(f"[{where}] {key} must be finite; got {value!r}")
    if positive and number <= 0:
        raise ConfigError(f"[{where}] {key} must be > 0; got {value!r}")
    if nonnegative and number < 0:
        raise ConfigError(f"[{where}] {key} must be >= 0; got {value!r}")
    return number


def table_text(table, key, where, what="a name"):
    """table[key] as text (`what` it names), or a ConfigError naming the field."""
    value = table[key]
    if not isinstance(value, str):
        raise ConfigError(f"[{where}] {key} must be text ({what}); got {value!r}")
    return value


def table_choice(table, key, where, choices, default):
    """table[key] (or `default`), one of `choices`, else a ConfigError naming them."""
    value = table.get(key, default)
    if value not in choices:
        raise ConfigError(f"[{where}] {key} must be one of {list(choices)}; got {value!r}")
    return value


def table_integer(table, key, where, default, minimum):
    """table[key] (or `default`) as an integer >= `minimum`, or a ConfigError naming the field."""
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"[{where}] {key} must be an integer >= {minimum}; got {value!r}")
    return value


def read_toml(path: str | Path) -> dict:
    """The TOML file's tables, or a ConfigError naming the file and what is wrong."""
    path = Path(path)
    try:
        text = read_text(path, "config file")
    except ValueError as e:
        raise ConfigError(str(e)) from e
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML: {e}") from e
    check_toml_integers(raw)
    return raw


def check_toml_integers(tree, where: str = "top level") -> None:
    """A ConfigError for any integer outside TOML's 64-bit range (which a TOML reader must
    refuse, and Python's reads anyway): every command reads its config through `read_toml`,
    so no number past a float's or a seed's range gets further."""
    items = tree.items() if isinstance(tree, dict) else enumerate(tree)
    for key, value in items:
        if isinstance(value, dict | list):
            inner = where if isinstance(tree, list) else (
                key if where == "top level" else f"{where}.{key}")  # fmt: skip
            check_toml_integers(value, inner)
        elif isinstance(value, int) and not isinstance(value, bool) and \
                not -(2**63) <= value < 2**63:  # fmt: skip
            name = f"item {key}" if isinstance(tree, list) else key
            raise ConfigError(f"[{where}] {name}: an integer of {len(str(abs(value)))} digits, "
                              f"beyond TOML's 64-bit range; write it as a float (e.g. 1e30)")
