"""Run a parsed config: one design or a batch, to a labelled Dataset."""

import json

import xarray as xr

import equinox as eqx
import jax
import numpy as np

from .._compile import filter_jit
from .._analysis.metrics import (dissipated_energy, metric_attributes, ride_metrics,
                                separation_intervals)
from .ride import RunConfig
from .._simulate.car import car_ride_solution, simulate_car
from .._simulate.dataset import LABELS, to_dataset
from .._vehicle.adaptive_car import AdaptiveCar
from .._simulate.ride import simulate_ride, simulate_ride_batch


def run_config(config: RunConfig, *, throw: bool = False) -> xr.Dataset:
    """Simulate the config's design(s); failures are flagged in `status`/`reason`."""
    if isinstance(config.vehicle, AdaptiveCar):
        return _run_car(config)
    if config.n_designs is None:
        solution = simulate_ride(
            config.vehicle, config.road, config.scenario, config.settings, throw=throw
        )
    else:
        solution = simulate_ride_batch(config.vehicle, config.road, config.scenario,
                                       config.settings)  # fmt: skip
    attrs = {"config": json.dumps(config.raw), "model_name": config.model,
             "grade": float(config.road.grade), "speed": float(config.scenario.speed),
             "drive": config.scenario.drive,
             "attribute_units": json.dumps({"grade": "1", "speed": "m s-1"})}  # fmt: skip
    ds = to_dataset(solution, config.vehicle, design_params=config.design_params, attrs=attrs)
    return add_metrics(ds, solution, config.vehicle, batched=config.n_designs is not None)


def _run_car(config: RunConfig) -> xr.Dataset:
    """The adaptive car's run(s): the ride variables, and its constraint multipliers and speed."""
    car, road, scenario, settings = config.vehicle, config.road, config.scenario, config.settings

    batched = config.n_designs is not None
    ride, sol = _car_runs(car, road, scenario, settings, batched)
    attrs = {"config": json.dumps(config.raw), "model_name": config.model,
             "grade": float(road.grade), "speed": float(scenario.speed),
             "throttle": float(scenario.throttle), "drive": "throttle",
             "attribute_units": json.dumps({"grade": "1", "speed": "m s-1",
                                            "throttle": "1"})}  # fmt: skip
    ds = to_dataset(ride, car, design_params=config.design_params, attrs=attrs)
    lead = ("design",) if batched else ()
    ds["multipliers"].attrs.update({
        "units": "N m", "long_name": "constraint torques of the locked clutch and the gearbox"})
    ds["forward_speed"] = xr.Variable(lead + ("time",), np.asarray(sol.speed),
                                      {"units": "m/s", "long_name": "forward speed X'"})
    return add_metrics(ds, ride, car, batched=batched)


def add_metrics(ds: xr.Dataset, solution, vehicle, *, batched: bool) -> xr.Dataset:
    """The per-run ride metrics (`ride_metrics`) and per-damper energies as Dataset variables;
    for a single run also its separation intervals (`separation_intervals`, dim `separation`)."""
    if not batched:
        intervals = separation_intervals(solution.ts, solution.tire_force)
        tires = [vehicle.tire_names[i] for i, _, _ in intervals]
        ds = ds.assign_coords(separation=("separation", np.arange(len(intervals)),
                                          LABELS["separation"]))  # fmt: skip
        ds["separation_tire"] = xr.Variable(("separation",), np.array(tires, dtype=str),
                                            {"units": "1", "long_name": "tire off the ground"})
        for j, name in ((1, "separation_start"), (2, "separation_end")):
            ds[name] = xr.Variable(("separation",), np.array([iv[j] for iv in intervals]),
                                   {"units": "s", "long_name": "interval with the tire off the "
                                    "ground (resolution: save_every)"})  # fmt: skip

    metrics, (e_susp, e_tire) = jax.tree_util.tree_map(np.asarray,
                                                        _metrics(solution, vehicle, batched))
    lead = ("design",) if batched else ()
    for name, value in metrics.items():
        ds[name] = xr.Variable(lead, value, metric_attributes(name))
    ds["suspension_energy"] = xr.Variable(lead + ("suspension",), e_susp,
                                          {"units": "J", "long_name": "energy dissipated per damper"})
    ds["tire_damper_energy"] = xr.Variable(lead + ("tire",), e_tire,
                                           {"units": "J", "long_name": "energy dissipated per "
                                            "tire damper"})  # fmt: skip
    return ds


# Module-level programs (jit caches by function and argument structure): a config run again, or
# another with the same structure, reuses them instead of compiling a fresh closure per call.
@filter_jit
def _car_runs(car, road, scenario, settings, batched: bool):
    """The adaptive car's ride solution and its own, for one design or a batch (vmap)."""

    def one(c):
        sol = simulate_car(c, road, scenario.speed, scenario.throttle, scenario.duration,
                           scenario.save_every, settings)  # fmt: skip
        return car_ride_solution(c, road, scenario, sol), sol

    return (eqx.filter_vmap(one) if batched else one)(car)


@filter_jit
def _metrics(solution, vehicle, batched: bool):
    """`ride_metrics` and the energy dissipated per damper [J] of one run or a batch (vmap)."""

    def per_run(sol):
        dt = sol.ts[1] - sol.ts[0]
        energies = (dissipated_energy(sol.suspension_power, dt),
                    dissipated_energy(sol.tire_damper_power, dt))  # fmt: skip
        return ride_metrics(sol, vehicle), energies

    return (jax.vmap(per_run) if batched else per_run)(solution)
