"""Run a parsed config: one design or a batch, to a labelled Dataset."""

import json

import xarray as xr

import equinox as eqx
import jax
import numpy as np

from ._analysis.metrics import dissipated_energy, METRIC_UNITS, ride_metrics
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
    ds = to_dataset(solution, config.vehicle, design_params=config.design_params, attrs=attrs)
    return add_metrics(ds, solution, config.vehicle, batched=config.n_designs is not None)


def add_metrics(ds: xr.Dataset, solution, vehicle, *, batched: bool) -> xr.Dataset:
    """The per-run ride metrics (`ride_metrics`) and per-damper energies as Dataset variables."""

    def per_run(sol):
        dt = sol.ts[1] - sol.ts[0]
        energies = (dissipated_energy(sol.suspension_power, dt),
                    dissipated_energy(sol.tire_damper_power, dt))  # fmt: skip
        return ride_metrics(sol, vehicle), energies

    fn = eqx.filter_jit(jax.vmap(per_run) if batched else per_run)
    metrics, (e_susp, e_tire) = jax.tree_util.tree_map(np.asarray, fn(solution))
    lead = ("design",) if batched else ()
    for name, value in metrics.items():
        ds[name] = xr.Variable(lead, value, {"units": METRIC_UNITS[name]})
    ds["suspension_energy"] = xr.Variable(lead + ("suspension",), e_susp,
                                          {"units": "J", "long_name": "energy dissipated per damper"})
    ds["tire_damper_energy"] = xr.Variable(lead + ("tire",), e_tire, {"units": "J"})
    return ds
