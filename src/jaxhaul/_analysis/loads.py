"""Static equilibrium of a ride vehicle with its loads: tire forces, axle loads, suspension forces.

The equilibrium is the one the simulation starts from (`jaxhaul.initial_state`): q̈ = 0 with the
vehicle at t = 0 on the road as given, X at x0. How X is treated:

- no X (quarter car): the contact is at x0;
- drive "speed": X is driven at the scenario speed; `longitudinal_force` is the force the drive
  must supply along +x to keep it (grade, rolling resistance at that speed, drag);
- drive "torque": X is free, and a free X on a grade (or under an unbalanced drive torque) has no
  static equilibrium. By default X is then **held** at x0, as a truck standing on its brakes and
  as the simulation's start: the result says so (`longitudinal_held`, a note) and gives the
  holding force. With `hold_longitudinal=False` an `EquilibriumError` explains what is missing.
"""

import dataclasses

import jax.numpy as jnp
import numpy as np
import optimistix as optx

from .._compile import filter_jit
from .._mechanics.constraints import constrained_accelerations
from .._mechanics.euler_lagrange import generalized_force_balance
from .._mechanics.suspend import suspended_system
from .._road.base import Road
from .._simulate.equilibrium import static_equilibrium
from .._simulate.ride import ride_system
from .._simulate.settings import Scenario
from .._vehicle.base import AbstractRideVehicle
from .._vehicle.ride_system import make_ride_system


class EquilibriumError(ValueError):
    """No static equilibrium exists or was found, or it does not suit the analysis asked for."""


@dataclasses.dataclass(frozen=True)
class RideEquilibrium:
    """A static equilibrium and its loads, as plain Python values (for reports).

    **Attributes:**

    - `coordinates`: every coordinate of the model (X included) -> value [m, rad].
    - `tire_forces`: tire name -> static normal force [N] (> 0 pushing the wheel up).
    - `axle_loads`: "front", "rear" (or "axle" for a single one) -> sum of its tire forces [N].
    - `suspension_forces`: suspension name -> spring force [N] (> 0 in compression).
    - `in_contact`: tire name -> whether it carries load (force > 0).
    - `longitudinal_held`: True when a free X (drive "torque") is held at x0.
    - `longitudinal_force`: force along +x that holds or drives X [N] (None without X).
    - `notes`: sentences for the reader (X held, drive force, tires off the ground).
    - `constraint_forces`: constraint name -> multiplier λ [N, N m] of a constrained vehicle
      (the force along its row of `constraint_matrix`); empty without constraints.
    """

    coordinates: dict[str, float]
    tire_forces: dict[str, float]
    axle_loads: dict[str, float]
    suspension_forces: dict[str, float]
    in_contact: dict[str, bool]
    longitudinal_held: bool
    longitudinal_force: float | None
    notes: tuple[str, ...]
    constraint_forces: dict[str, float] = dataclasses.field(default_factory=dict)


def equilibrium_system(vehicle: AbstractRideVehicle, road: Road, scenario: Scenario):
    """The system whose q̈ = 0 is solved: `ride_system`, with a free X held at x0 (at rest)."""
    if vehicle.longitudinal is None or scenario.drive == "speed":
        return ride_system(vehicle, road, scenario)
    full = make_ride_system(vehicle, road, drive_torque=scenario.drive_torque)
    return suspended_system(full, (vehicle.longitudinal,), scenario.x0[None], jnp.zeros(1))


@filter_jit
def _solve(vehicle, road, scenario):
    """Equilibrium (bilateral guess, polished with the vehicle's own contact) and its forces."""
    bilateral = dataclasses.replace(vehicle, tire_contact="bilateral")
    guess = static_equilibrium(equilibrium_system(bilateral, road, scenario), throw=False)
    system = equilibrium_system(vehicle, road, scenario)
    eq = static_equilibrium(system, q_guess=guess.q, throw=False)
    guess_ok = guess.result == optx.RESULTS.successful
    ok = guess_ok & (eq.result == optx.RESULTS.successful)
    q, qd, q_guess = eq.q, jnp.zeros_like(eq.q), guess.q
    q_guess = system.full_state(0.0, q_guess, qd)[0]
    q, qd = system.full_state(0.0, q, qd)
    ok = ok & jnp.all(jnp.isfinite(q))
    # every force formed, X's too (drive, rolling resistance, drag), whatever `system` omits
    full = make_ride_system(vehicle, road, x0=scenario.x0, speed=scenario.speed,
                      drive_torque=scenario.drive_torque)  # fmt: skip
    tires = full.tire_forces(0.0, q, qd)
    bilateral_full = dataclasses.replace(full, vehicle=bilateral)
    guess_tires = jnp.where(guess_ok, bilateral_full.tire_forces(0.0, q_guess, qd), jnp.nan)
    springs = vehicle.suspension_rates() * vehicle.suspension_compression(q)
    balance = generalized_force_balance(full, 0.0, q, qd)
    lam = jnp.zeros(0)
    if system.constrained:  # the constraint forces balance too
        lam = constrained_accelerations(system, 0.0, eq.q, jnp.zeros_like(eq.q))[1]
        balance = balance + full.constraint_matrix(0.0, q).T @ lam
    return q, tires, springs, balance, ok, guess_tires, lam


def _axle_names(offsets: np.ndarray) -> tuple[list[str], np.ndarray]:
    """Axle names, front to rear, and each tire's axle index (tires grouped by contact offset)."""
    positions = sorted(set(np.round(offsets, 9).tolist()), reverse=True)
    index = np.array([positions.index(p) for p in np.round(offsets, 9).tolist()])
    if len(positions) == 1:
        return ["axle"], index
    if len(positions) == 2:
        return ["front", "rear"], index
    return [f"axle {i + 1}" for i in range(len(positions))], index


def _longitudinal(vehicle, road, scenario, balance, load, hold, notes):
    """(held, force along +x) for a vehicle with X; raises for an unbalanced free X."""
    i = vehicle.coordinate_names.index(vehicle.longitudinal)
    force = -float(balance[i])  # what must act on X so that Ẍ = 0
    grade = float(road.grade)
    if scenario.drive == "speed":
        notes.append(
            f"X is driven at {float(scenario.speed):g} m/s; the drive supplies {force:.6g} N "
            f"along +x (grade {100 * grade:g} %, rolling resistance, drag)"
        )
        return False, force
    if abs(force) <= 1e-9 * load:  # rounding of forces of the size of the weight
        return False, 0.0
    needed = float(scenario.drive_torque) + force * float(vehicle.wheel_radius())
    cause = (
        f"a free X (drive \"torque\", drive_torque = {float(scenario.drive_torque):g} N m) on a "
        f"{100 * grade:g} % grade has no static equilibrium: the net force along x is "
        f"{-force:.6g} N; a drive_torque of {needed:.6g} N m would balance it"
    )
    if not hold:
        raise EquilibriumError(cause + "; or hold X (hold_longitudinal=True)")
    notes.append(
        f"X is held at x0 = {float(scenario.x0):g} m by a force of {force:.6g} N along +x "
        f"(brakes), as at the simulation's start: {cause}"
    )
    return True, force


def ride_equilibrium(
    vehicle: AbstractRideVehicle,
    road: Road,
    scenario: Scenario = Scenario(),
    *,
    hold_longitudinal: bool = True,
    require_contact: bool = False,
) -> RideEquilibrium:
    """Static equilibrium of `vehicle` on `road` at the scenario's start, with its loads.

    Solved by Newton's method (bilateral tires first, then the vehicle's own contact), as the
    simulation's start. Not jittable (it returns Python values and raises); for a jittable
    equilibrium use `jaxhaul.static_equilibrium` on `equilibrium_system(...)`.

    **Arguments:**

    - `hold_longitudinal`: for drive "torque" on a grade, hold X at x0 and report the holding
      force (True, default), or raise `EquilibriumError` (False).
    - `require_contact`: raise `EquilibriumError` when a tire carries no load (for linear
      analyses, which need every tire in contact).

    **Raises:** `EquilibriumError` (a `ValueError`) when the root solve fails (no restoring
    stiffness, or no equilibrium at all), for an unbalanced free X without hold, and for a tire
    off the ground with `require_contact`.
    """
    q, tires, springs, balance, ok, guess_tires, lam = _solve(vehicle, road, scenario)
    if not bool(ok):
        pulling = [f"{n} ({f:.4g} N)" for n, f in zip(vehicle.tire_names, np.asarray(guess_tires))
                   if f <= 0.0]  # fmt: skip
        cause = (
            f"with linear (bilateral) tires, tire(s) {', '.join(pulling)} would have to pull: "
            "the vehicle cannot rest on its tires (it tips)"
            if pulling else
            "every coordinate needs a restoring stiffness (tire and suspension rates > 0) and the "
            "vehicle must be able to rest on its tires"
        )  # fmt: skip
        raise EquilibriumError(
            f"no static equilibrium found for {type(vehicle).__name__} at x0 = "
            f"{float(scenario.x0):g} m: Newton's method did not converge; {cause}"
        )
    notes: list[str] = []
    held, force = False, None
    tire_names = vehicle.tire_names
    tires = np.asarray(tires, dtype=float)
    if vehicle.longitudinal is not None:
        held, force = _longitudinal(
            vehicle, road, scenario, balance, abs(tires.sum()), hold_longitudinal, notes
        )
    in_contact = {n: bool(f > 0.0) for n, f in zip(tire_names, tires)}
    lifted = [n for n, c in in_contact.items() if not c]
    if lifted:
        text = (
            f"tire(s) {', '.join(lifted)} not in contact at the static equilibrium (static "
            f"force {', '.join(f'{tires[tire_names.index(n)]:.4g}' for n in lifted)} N): the "
            "vehicle does not rest on all its tires"
        )
        if require_contact:
            raise EquilibriumError(text + "; a linear analysis about it is not valid")
        notes.append(text)
    axles, index = _axle_names(np.asarray(vehicle.contact_offsets(), dtype=float))
    return RideEquilibrium(
        coordinates={n: float(x) for n, x in zip(vehicle.coordinate_names, np.asarray(q))},
        tire_forces={n: float(f) for n, f in zip(tire_names, tires)},
        axle_loads={a: float(tires[index == i].sum()) for i, a in enumerate(axles)},
        suspension_forces={
            n: float(f) for n, f in zip(vehicle.suspension_names, np.asarray(springs))
        },
        in_contact=in_contact,
        longitudinal_held=held,
        longitudinal_force=force,
        notes=tuple(notes),
        constraint_forces={n: float(x) for n, x in zip(vehicle.constraint_names, np.asarray(lam))},
    )
