"""jax.grad through contact switches for each ride model kind beside the quarter car
(tests/test_contact_events.py) and the seed-002 car (tests/test_adaptive_car.py): both dump
trucks and a user's own vehicle over bumps that lift wheels off, with the default settings
(contact events on wherever a tire can switch), against central differences at two step sizes.
The allowances are derived from the differences and the solver's tolerances
(`two_step_allowance`, `ride_output_noise`), and must be tight enough to see the bias that
stepping over the switches leaves (0.7-21 % for the quarter car, issue 18)."""

import dataclasses
import importlib.util
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import pytest

import jaxhaul as jh

from .helpers_solver_bounds import central_difference_check, ride_output_noise, ride_outputs

# rtol 1e-10 / atol 1e-12: one step's local error over h (the value noise of the differences)
# stays far below the 1e-5 the allowances must meet; the allowance is computed from them
SETTINGS = jh.SolverSettings(rtol=1e-10, atol=1e-12)
SCENARIO = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)
BOTH_TRACKS = jh.make_road(jh.CosineBump(0.25, 1.0, 2.0))  # lifts both axles off
LEFT_TRACK = jh.make_road(jh.CosineBump(0.25, 1.0, 2.0), track="left")  # the left wheels


def _seated_quarter_car():
    path = Path(__file__).parent / "data" / "seat_car_vehicle.py"
    spec = importlib.util.spec_from_file_location("seat_car_vehicle", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.SeatedQuarterCar


SEATED = _seated_quarter_car()


def _front_damping(truck):
    return lambda mu: dataclasses.replace(truck, mu_s1=mu)


# (vehicle of the parameter, parameter, road, coordinates whose end values are outputs)
CASES = {
    "planar truck": (_front_damping(jh.PlanarDumpTruck()), 6.0e4, BOTH_TRACKS, ("Z1", "phi")),
    "spatial truck": (_front_damping(jh.SpatialDumpTruck()), 3.0e4, LEFT_TRACK, ("Z1", "phi1")),
    "user's vehicle": (lambda c: SEATED(c_s=c, c_t=200.0), 1.5e3,
                       jh.make_road(jh.CosineBump(0.12, 1.0, 2.0)), ("z_u", "z_p")),
}  # fmt: skip


@eqx.filter_jit
def _outputs_jacobian(p, make, road, names):
    """(d outputs / dp, (outputs, run)) by reverse mode (`jax.jacrev`), one program per case,
    which the differences evaluate too."""

    def outputs_and_aux(x):
        vehicle = make(x)
        coordinates = [vehicle.coordinate_names.index(n) for n in names]
        outputs, run = ride_outputs(vehicle, road, SCENARIO, SETTINGS, coordinates)
        return outputs, (outputs, run)

    return jax.jacrev(outputs_and_aux, has_aux=True)(p)


@pytest.mark.parametrize("case", CASES)
def test_gradients_across_wheels_leaving_the_road_match_central_differences(case):
    make, p, road, names = CASES[case]
    vehicle = make(p)
    coordinates = [vehicle.coordinate_names.index(n) for n in names]
    # truncation ~ (h/p)² / 6 ~ 2e-7 relative; the value noise over h (one step's local error
    # flipping, `ride_output_noise`) falls as 1/h and is the larger part of the allowance
    h = 1e-3 * p

    def noise(run):
        return ride_output_noise(vehicle, run, SETTINGS, coordinates, SCENARIO.save_every)

    errors, allowed, run = central_difference_check(
        lambda x: _outputs_jacobian(jnp.asarray(x), make, road, names), p, h, noise)
    assert int(run.status) == 0
    assert float(jnp.min(run.tire_force)) == 0.0  # a wheel leaves the road
    assert float(jnp.max(run.tire_force[-1])) > 0.0
    # tight enough to see the bias that stepping over the switches leaves: with
    # contact_events = false, measured at this h (forward mode), the planar truck's outputs are
    # off by 2.7e-2, 7.9e-3 and 1.09, the spatial truck's phi1 and energy by 5.2e-4 and 1.6e-2,
    # the user's vehicle's by 7.0e-3, 7.0e-3 and 0.31: each case fails its allowances then
    assert max(allowed) < 1e-3, allowed
    for name, error, limit in zip((*names, "suspension energy"), errors, allowed):
        assert error < limit, (case, name, error, limit)
