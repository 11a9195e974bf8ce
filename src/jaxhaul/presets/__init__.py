"""Preset vehicles: TOML data files beside this module (seed values in SI)."""

import tomllib
from importlib import resources


def preset_names() -> list[str]:
    """Names of the bundled presets."""
    files = resources.files(__name__).iterdir()
    return sorted(f.name[: -len(".toml")] for f in files if f.name.endswith(".toml"))


def load_preset(name: str) -> dict:
    """The preset's table: `model`, `description`, `params`."""
    if name not in preset_names():
        raise ValueError(f"unknown preset {name!r}; known presets: {', '.join(preset_names())}")
    return tomllib.loads(resources.files(__name__).joinpath(f"{name}.toml").read_text())
