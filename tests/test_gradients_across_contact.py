"""jax.grad through contact switches for each model kind beside the quarter car
(tests/test_contact_events.py) and the seed-002 car (tests/test_adaptive_car.py): both dump
trucks and a user's own vehicle over bumps that lift wheels off, and a wheelset against its
flanges, with the default settings
(contact events on wherever a tire can switch), against central differences at two step sizes.
The allowances are derived from the differences and the solver's tolerances
(`two_step_allowance`, `ride_output_noise`), and must be tight enough to see the bias that
stepping over the switches leaves (0.7-21 % for the quarter car, issue 18)."""

import dataclasses
import importlib.util
import tomllib
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._general.rail_vehicle import described_rail_vehicle
from jaxhaul._rail.simulate import simulate_rail

from .helpers_solver_bounds import (central_difference_check, local_error, ride_output_noise,
                                    ride_outputs)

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


# -- a rail run with flange contact: the restrained wheelset released 6 mm off centre, against
# flanges at 3 mm with stiffness and damping (the damping force jumps where a flange engages)
def _flanged_wheelset():
    source = Path(jh.__file__).parent / "presets" / "descriptions" / "restrained_wheelset.toml"
    description = tomllib.loads(source.read_text())
    description["parameters"].update(k_f=2.0e6, c_f=2.0e3)  # [N/m], [N s/m]
    description["wheelsets"][0].update(flange_clearance=0.003, flange_stiffness="k_f",
                                       flange_damping="c_f")  # fmt: skip
    return described_rail_vehicle(description, speed=20.0)


FLANGED = _flanged_wheelset()
RAIL_SAMPLES, RAIL_DURATION = 101, 0.5
RAIL_DT = RAIL_DURATION / (RAIL_SAMPLES - 1)
# the outputs' sensitivity to c_f is small beside their size (|dy/dc_f| h ~ 2e-9 m at h = 20 N s/m
# against |y| ~ 6 mm), so tighter tolerances keep one step's local error over h below 1e-4
RAIL_SETTINGS = jh.SolverSettings(rtol=1e-12, atol=1e-14, adjoint="forward")


@eqx.filter_jit
def _rail_outputs_jacobian(c_f):
    """d/dc_f of (y, psi) at the end and ∫ y² dt (rectangle rule) [m, rad, m² s], with (outputs,
    (trajectory, contact outputs)). By forward mode: what is the rail's own here (the flanges'
    guards and held states) enters both modes alike, reverse mode through contact events is
    checked on the road vehicles above, and this program compiles in about half the time
    (17.4 s against 35.7 s by reverse mode, measured)."""

    def outputs_and_aux(c):
        trajectory, contact = simulate_rail(FLANGED(c_f=c), RAIL_DURATION, RAIL_SAMPLES,
                                            initial={"y": 0.006}, settings=RAIL_SETTINGS)  # fmt: skip
        y = trajectory.q[:, 0]
        outputs = jnp.stack([trajectory.q[-1, 0], trajectory.q[-1, 1], jnp.sum(y**2) * RAIL_DT])
        return outputs, (outputs, (trajectory, contact))

    return jax.jacfwd(outputs_and_aux, has_aux=True)(c_f)


def _rail_noise(run):
    """One step's local error in each output: y and psi directly; ∫ y² dt through 2 |y| |δy|,
    at most 2 e(y) ∫ |y| dt (a damped system does not amplify it)."""
    trajectory, _ = run
    q, qd = np.asarray(trajectory.q), np.asarray(trajectory.qd)
    e = local_error(RAIL_SETTINGS.rtol, RAIL_SETTINGS.atol, np.concatenate([q, qd], axis=1))
    return [e[0], e[1], 2 * e[0] * float(np.sum(np.abs(q[:, 0])) * RAIL_DT)]


def test_gradients_across_a_flange_contact_match_central_differences():
    c_f = 2.0e3
    errors, allowed, (trajectory, contact) = central_difference_check(
        lambda c: _rail_outputs_jacobian(jnp.asarray(c)), c_f, 1e-2 * c_f, _rail_noise)
    assert int(trajectory.result._value) == 0
    flange = np.abs(np.asarray(contact["flange_force_n"]))
    assert flange.max() > 0.0 and flange[-1].max() == 0.0  # engages, and lets go again
    # with contact_events = false (forward mode, this h and tolerances) the outputs are off by
    # 1.5e-2, 3.5e-3 and 1.1e-3: each above its allowance here
    assert max(allowed) < 1e-3, allowed
    for name, error, limit in zip(("y", "psi", "integral of y squared"), errors, allowed):
        assert error < limit, (name, error, limit)
