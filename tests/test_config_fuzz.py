"""Bad input is refused, never a crash (issue 20, item 7): every shipped example config, each of
its values mutated in turn (a negative number, an integer past TOML's 64-bit range, text, an
empty list, the key removed), goes through what the command does with a file, `read_toml`'s
checks and the command's own parser. Each mutation must parse or raise a `ValueError` (the
ConfigError and DescriptionError that name the field); any other exception (TypeError,
IndexError, OverflowError, ...) is an internal error, which the CLI would report as exit 1.
The configs themselves must parse, so no file is checked only by its errors."""

import copy
import tomllib
from pathlib import Path

import pytest

from jaxhaul._config.bench import parse_bench_config
from jaxhaul._config.tune import parse_tune_config
from jaxhaul._config import check_toml_integers, parse_config
from jaxhaul._config.ramp import parse_ramp_config
from jaxhaul._config.stop import parse_stop_config
from jaxhaul._config.turn import parse_turn_config
from jaxhaul._config.rail import parse_rail_run
from jaxhaul._config.stability import parse_stability_config
from jaxhaul._config.traction import parse_traction_config
from jaxhaul._sweep.config import parse_sweep_config

CONFIGS = Path(__file__).parents[1] / "experiments" / "configs"
RIDE = lambda raw: parse_config(raw, CONFIGS)  # noqa: E731
SWEEP = lambda raw: parse_sweep_config(raw, CONFIGS)  # noqa: E731
RAIL_RUN = lambda raw: parse_rail_run(raw, CONFIGS)  # noqa: E731: `jaxhaul simulate` of rail
PARSERS = {
    "adaptive_car_bump.toml": RIDE,
    "fleet_ramp_all.toml": parse_ramp_config,
    "fleet_stop.toml": parse_stop_config,
    "fleet_stop_all.toml": parse_stop_config,
    "fleet_turn_articulated.toml": parse_turn_config,
    "fleet_turn_articulated_tires.toml": parse_turn_config,
    "fleet_turn_shuttle.toml": parse_turn_config,
    "loco_kpz_sweep.toml": RAIL_RUN,
    "loco_stability_lateral.toml": lambda raw: parse_stability_config(raw, CONFIGS),
    "loco_track_full.toml": RAIL_RUN,
    "loco_track_lateral.toml": RAIL_RUN,
    "loco_track_vertical.toml": RAIL_RUN,
    "loco_traction_curtius_kniffler.toml": parse_traction_config,
    "planar_truck_grade.toml": RIDE,
    "quarter_bench.toml": parse_bench_config,
    "quarter_car_bump.toml": RIDE,
    "quarter_car_road_sweep.toml": SWEEP,
    "quarter_car_sweep.toml": SWEEP,
    "spatial_truck_grade.toml": RIDE,
    "spatial_truck_tune.toml": lambda raw: parse_tune_config(raw, CONFIGS),
    "traction_mine_locomotive.toml": parse_traction_config,
}
# needs its measured record beside it (tests/test_calibrate.py checks its errors)
SKIPPED = {"quarter_car_calibrate.toml"}
MUTATIONS = (-1.0, 10**400, "x", [])
REMOVED = object()


def _leaves(tree, path=()):
    """Key paths of every value in a TOML tree: each scalar, each list (and its first item)."""
    if isinstance(tree, dict):
        for key, value in tree.items():
            yield from _leaves(value, path + (key,))
    elif isinstance(tree, list) and tree and all(isinstance(x, dict | list) for x in tree):
        for i, value in enumerate(tree):
            yield from _leaves(value, path + (i,))
    else:
        yield path
        if isinstance(tree, list) and tree:
            yield path + (0,)


def _mutated(raw, path, value):
    out = copy.deepcopy(raw)
    parent = out
    for key in path[:-1]:
        parent = parent[key]
    if value is REMOVED:
        if isinstance(parent, list):
            return None
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    return out


def test_every_example_config_is_fuzzed():
    assert {p.name for p in CONFIGS.glob("*.toml")} == set(PARSERS) | SKIPPED


@pytest.mark.parametrize("name", sorted(PARSERS))
def test_mutated_configs_are_refused_with_a_named_error_or_parse(name):
    raw = tomllib.loads((CONFIGS / name).read_text())
    parse = PARSERS[name]
    parse(copy.deepcopy(raw))  # the file as shipped parses
    internal = []
    for path in _leaves(raw):
        for value in (*MUTATIONS, REMOVED):
            mutated = _mutated(raw, path, value)
            if mutated is None:
                continue
            try:
                check_toml_integers(mutated)
                parse(mutated)
            except ValueError:
                pass  # refused, naming the field
            except Exception as e:  # an internal error: the CLI's exit 1
                internal.append(f"{'.'.join(map(str, path))} = {value!r:.20}: "
                                f"{type(e).__name__}: {e}")  # fmt: skip
    assert not internal, "\n".join(internal)
