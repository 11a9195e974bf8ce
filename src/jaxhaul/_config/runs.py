"""The fleet analyses as the CLI runs them, for scripts: a config (TOML path or dict) in, the
command's report (JSON-ready dict of per-member lists) out."""

from pathlib import Path

from .ride import read_toml
from .ramp import parse_ramp_config, run_ramp_config
from .stop import parse_stop_config, run_stop_config
from .turn import parse_turn_config, run_turn_config


def _raw(config: str | Path | dict) -> dict:
    return config if isinstance(config, dict) else read_toml(config)


def run_stop(config: str | Path | dict) -> dict:
    """`jaxhaul stop`'s report of a stop config (models-underground.md, interface)."""
    return run_stop_config(parse_stop_config(_raw(config)))


def run_turn(config: str | Path | dict) -> dict:
    """`jaxhaul turn`'s report of a turn config."""
    return run_turn_config(parse_turn_config(_raw(config)))


def run_ramp(config: str | Path | dict) -> dict:
    """`jaxhaul ramp`'s report of a ramp config."""
    return run_ramp_config(parse_ramp_config(_raw(config)))
