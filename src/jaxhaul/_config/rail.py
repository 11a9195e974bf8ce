"""`jaxhaul simulate CONFIG.toml --out RESULT.nc [--plot DIR]` for a rail model: a time run over
the track's irregularities with the wheel-rail quantities (docs/general_vehicle.md).

```toml
[vehicle]
model = "mine-locomotive"       # or "wheelset"... any rail model, or a description file
submodel = "full"               # "vertical", "lateral" (described vehicles)
[vehicle.params]
k_pz = 1.2e6
[track]
file = "track.csv"              # s, z_left, z_right, y [m]; no [track]: the perfect track
[scenario]
speed = 5.0                     # m/s
duration = 4.0                  # s
samples = 401
initial = { ws1_y = 0.002 }     # initial coordinates [m, rad]; the others 0
[solver]                        # as for ride runs
rtol = 1e-6
[sweep.params]                  # optional: a grid of designs, run as one vmapped batch
k_pz = { range = [0.8e6, 1.6e6], points = 3 }
```
"""

import itertools
from pathlib import Path

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from . import (
    ConfigError, check_keys, table_integer, table_number, table_text, build_solver, read_toml,
)  # fmt: skip
from .family import sweep_values
from .._simulate.settings import SolverSettings
from .._models import model_names
from .._rail.rail_models import build_rail_vehicle, model_parameters, rail_model_class
from .._rail.simulate import rail_dataset, rail_vehicle_of, simulate_rail
from .._rail.track import PerfectTrack, read_track_csv


def is_rail_config(raw: dict) -> bool:
    """True when a config's [vehicle] model is a rail model (or a [track] table is given)."""
    model = raw.get("vehicle", {}).get("model") if isinstance(raw.get("vehicle"), dict) else None
    return (isinstance(model, str) and model in model_names(kind="rail")) or "track" in raw


def _track(raw: dict, base_dir: Path):
    table = raw.get("track", {})
    check_keys(table, ("file",), "track")
    if "file" not in table:
        return PerfectTrack()
    path = Path(table_text(table, "file", "track", "a CSV path"))
    try:
        return read_track_csv(path if path.is_absolute() else base_dir / path)
    except ValueError as e:
        raise ConfigError(f"[track] file: {e}") from e


def _designs(raw: dict, vehicle: dict, base_dir: Path):
    sweep = raw.get("sweep", {})
    check_keys(sweep, ("params",), "sweep")
    params = sweep.get("params", {})
    if not params:
        return None
    check_keys(params, model_parameters(rail_model_class(vehicle["model"], base_dir,
                                                          described=True)), "sweep.params")
    grids = {k: sweep_values(v, k) for k, v in params.items()}
    rows = list(itertools.product(*grids.values()))
    return {k: np.array([r[i] for r in rows]) for i, k in enumerate(grids)}


def parse_rail_run(raw: dict, base_dir: Path = Path(".")):
    """(system, duration, samples, initial, settings, design_params or None)."""
    check_keys(raw, ("vehicle", "track", "scenario", "solver", "sweep", "output"), "top level")
    scenario = raw.get("scenario", {})
    check_keys(scenario, ("speed", "duration", "samples", "initial"), "scenario")
    speed = table_number(scenario, "speed", "scenario", 5.0, positive=True)
    duration = table_number(scenario, "duration", "scenario", 2.0, positive=True)
    samples = table_integer(scenario, "samples", "scenario", 201, 2)
    initial = scenario.get("initial", {})
    if not isinstance(initial, dict):
        raise ConfigError("[scenario] initial must be a table { coordinate = value }")
    initial = {k: table_number(initial, k, "scenario.initial") for k in initial}
    track = _track(raw, base_dir)
    vehicle = raw.get("vehicle")
    system, _ = build_rail_vehicle(vehicle, base_dir, speed=speed, track=track)  # checks model
    designs = _designs(raw, vehicle, base_dir)
    unknown = sorted(set(initial) - set(system.coordinate_names))
    if unknown:
        raise ConfigError(f"[scenario] initial: {unknown} are not coordinates of the model; "
                          f"they are {', '.join(system.coordinate_names)}")  # fmt: skip
    defaults = SolverSettings(rtol=1e-6, atol=1e-9)
    solver = dict({"rtol": defaults.rtol, "atol": defaults.atol}, **raw.get("solver", {}))
    return system, duration, samples, initial, build_solver(solver), designs


def _batch(system, designs: dict):
    """`system` with a leading design axis: the swept parameters take their values per design,
    the others are broadcast."""
    names = list(designs)

    def one(values):
        return eqx.tree_at(lambda s: [getattr(rail_vehicle_of(s), k) for k in names], system,
                           list(values))  # fmt: skip

    return eqx.filter_vmap(one)([jnp.asarray(designs[k], dtype=float) for k in names])


def run_rail_simulation(config):
    """The Dataset of a rail `simulate` config (TOML path or dict)."""
    raw = config if isinstance(config, dict) else read_toml(config)
    base_dir = Path(".") if isinstance(config, dict) else Path(config).resolve().parent
    system, duration, samples, initial, settings, designs = parse_rail_run(raw, base_dir)
    if designs is None:
        traj, outputs = simulate_rail(system, duration, samples, initial=initial,
                                      settings=settings)  # fmt: skip
    else:
        traj, outputs = simulate_rail(_batch(system, designs), duration, samples,
                                      initial=initial, settings=settings, batched=True)
    return rail_dataset(system, traj, outputs, design_params=designs,
                        attrs={"model": raw["vehicle"]["model"],
                               "submodel": raw["vehicle"].get("submodel", "full")})
