"""Run a parsed config: one design or a batch, to a labelled Dataset."""

import json

import xarray as xr

from ._config import RunConfig
from ._simulate.dataset import to_dataset
from ._simulate.ride import simulate_ride, simulate_ride_batch


def run_config(config: RunConfig, *, throw: bool = False) -> xr.Dataset:
    """Simulate the config's design(s); failures are flagged in `status`/`reason`."""
    if config.n_designs is None:
        solution = simulate_ride(
            config.vehicle, config.road, config.scenario, config.settings, throw=throw
        )
    else:
        solution = simulate_ride_batch(config.vehicle, config.road, config.scenario,
                                       config.settings)  # fmt: skip
    attrs = {"config": json.dumps(config.raw), "model_name": config.model,
             "grade": float(config.road.grade), "speed": float(config.scenario.speed),
             "drive": config.scenario.drive}  # fmt: skip
    return to_dataset(solution, config.vehicle, design_params=config.design_params, attrs=attrs)
