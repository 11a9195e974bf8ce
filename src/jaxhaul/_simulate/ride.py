"""Ride runs: a vehicle on a road under a scenario, from static equilibrium, with outputs."""

import dataclasses

import diffrax as dfx

import equinox as eqx
import optimistix as optx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float, Int

from .._mechanics.euler_lagrange import mass_cholesky, normal_form
from .._mechanics.suspend import SuspendedSystem
from .._mechanics.system import AbstractLagrangianSystem
from .._road.base import Road
from .._vehicle.base import AbstractRideVehicle
from .._vehicle.ride_system import RideSystem
from .equilibrium import static_equilibrium
from .integrate import integrate
from .settings import Scenario, SolverSettings
from .status import MASS_NOT_SPD, NO_EQUILIBRIUM, NON_FINITE, OK


def ride_system(
    vehicle: AbstractRideVehicle, road: Road, scenario: Scenario
) -> AbstractLagrangianSystem:
    """The system to integrate: X suspended at constant speed for drive "speed"."""
    name = vehicle.longitudinal
    if name is None:
        return RideSystem(vehicle, road, x0=scenario.x0, speed=scenario.speed)
    if scenario.drive == "speed":
        full = RideSystem(vehicle, road, longitudinal_free=False)
        return SuspendedSystem(full, (name,), scenario.x0[None], scenario.speed[None])
    return RideSystem(vehicle, road, drive_torque=scenario.drive_torque)


def _held_longitudinal(vehicle, road, scenario):
    full = RideSystem(vehicle, road, longitudinal_free=False)
    return SuspendedSystem(full, (vehicle.longitudinal,), scenario.x0[None], jnp.zeros(1))


def initial_state(vehicle: AbstractRideVehicle, road: Road, scenario: Scenario, *, throw=True):
    """(x0, ok): static equilibrium at t = 0 as a state (q, q̇) of `ride_system`'s system.

    Solved first with bilateral tires (linear in q for small angles), then polished with the
    vehicle's own tire contact. A free X is held at x0 for the solve and released at `speed`.
    """
    free_x = vehicle.longitudinal is not None and scenario.drive == "torque"

    def equilibrium_system(v):
        return _held_longitudinal(v, road, scenario) if free_x else ride_system(v, road, scenario)

    bilateral = dataclasses.replace(vehicle, tire_contact="bilateral")
    guess = static_equilibrium(equilibrium_system(bilateral), throw=throw)
    eq = static_equilibrium(equilibrium_system(vehicle), q_guess=guess.q, throw=throw)
    ok = (guess.result == optx.RESULTS.successful) & (eq.result == optx.RESULTS.successful)
    q = eq.q
    qd = jnp.zeros_like(q)
    if free_x:
        i = vehicle.coordinate_names.index(vehicle.longitudinal)
        q = jnp.insert(q, i, scenario.x0)
        qd = jnp.insert(qd, i, scenario.speed)
    return jnp.concatenate([q, qd]), ok


class RideSolution(eqx.Module):
    """Outputs of a ride run at the save times (full coordinates, X included).

    **Attributes:**

    - `ts` [s]; `q`, `qd`, `qdd` (n_time, n_dof) [m, rad and rates].
    - `tire_force` (n_time, n_tire) [N]; `tire_compression` [m]; `road_height` [m] per tire.
    - `suspension_compression` (n_time, n_suspension) [m].
    - `suspension_power`, `tire_damper_power` [W]: power dissipated per element.
    - `status`: 0 ok, else a code (`jaxhaul.status_reason`); `num_steps`: accepted steps.
    """

    ts: Float[Array, " n_time"]
    q: Float[Array, "n_time n_dof"]
    qd: Float[Array, "n_time n_dof"]
    qdd: Float[Array, "n_time n_dof"]
    tire_force: Float[Array, "n_time n_tire"]
    tire_compression: Float[Array, "n_time n_tire"]
    road_height: Float[Array, "n_time n_tire"]
    suspension_compression: Float[Array, "n_time n_suspension"]
    suspension_power: Float[Array, "n_time n_suspension"]
    tire_damper_power: Float[Array, "n_time n_tire"]
    status: Int[Array, ""]
    num_steps: Int[Array, ""]


def _outputs(system, field, full: RideSystem, t, x):
    n = system.n_dof
    q, qd = x[:n], x[n:]
    qdd = field(t, x)[n:]
    if isinstance(system, SuspendedSystem):
        q, qd = system.full_coordinates(t, q), system.full_velocities(qd)
        qdd = system.full_accelerations(qdd)
    delta = full.tire_compression(t, q)
    heights = delta + full.vehicle.wheel_heights(q)
    p_s, p_t = full.damper_powers(t, q, qd)
    s = full.vehicle.suspension_compression(q)
    return q, qd, qdd, full.tire_forces(t, q, qd), delta, heights, s, p_s, p_t


@eqx.filter_jit
def simulate_ride(
    vehicle: AbstractRideVehicle,
    road: Road,
    scenario: Scenario = Scenario(),
    settings: SolverSettings = SolverSettings(),
    *,
    throw: bool = True,
) -> RideSolution:
    """Simulate one vehicle from static equilibrium; jit-, vmap- and grad-safe.

    With `throw=False` failures are reported in `status` instead of raised (sweeps).
    """
    system = ride_system(vehicle, road, scenario)
    full = system.system if isinstance(system, SuspendedSystem) else system
    x0, eq_ok = initial_state(vehicle, road, scenario, throw=throw)
    ts = scenario.save_times()
    traj = integrate(system, ts, x0, settings, throw=throw)
    xs = jnp.concatenate([traj.q, traj.qd], axis=1)
    field = normal_form(system, ts[0], check=throw)
    outs = jax.vmap(lambda t, x: _outputs(system, field, full, t, x))(ts, xs)
    finite = jnp.all(jnp.isfinite(outs[0])) & jnp.all(jnp.isfinite(outs[3]))
    spd = jnp.all(jnp.isfinite(mass_cholesky(system, ts[0], x0[: system.n_dof], check=False)))
    status = jnp.where(
        eq_ok,
        jnp.where(traj.result == dfx.RESULTS.successful,
                  jnp.where(finite, OK, NON_FINITE), traj.result._value),
        NO_EQUILIBRIUM,
    )  # fmt: skip
    status = jnp.where(spd, status, MASS_NOT_SPD)
    return RideSolution(ts, *outs, status=status, num_steps=traj.num_steps)


@eqx.filter_jit
def simulate_ride_batch(
    vehicles: AbstractRideVehicle,
    road: Road,
    scenario: Scenario = Scenario(),
    settings: SolverSettings = SolverSettings(),
) -> RideSolution:
    """Simulate a batch of designs (every array field with a leading batch axis) in one call.

    Designs integrate independently (their own steps), failures flagged in `status`.
    """
    run = eqx.filter_vmap(
        lambda v: simulate_ride(v, road, scenario, settings, throw=False),
    )
    return run(vehicles)
