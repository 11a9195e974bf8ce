"""Ride runs: a vehicle on a road under a scenario, from static equilibrium, with outputs."""

from collections.abc import Callable
from typing import Any

import diffrax as dfx

import equinox as eqx
import optimistix as optx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float, Int

from .._compile import filter_jit
from .._mechanics.constraints import (
    ConstrainedNormalForm, constrained_normal_form, project_velocities,
)  # fmt: skip
from .._mechanics.euler_lagrange import NormalForm, mass_cholesky, normal_form
from .._mechanics.suspend import suspended_system
from .._mechanics.system import AbstractLagrangianSystem
from .._road.base import Road
from .._vehicle.base import AbstractRideVehicle
from .._vehicle.ride_system import RideSystem, make_ride_system, on_road_input, road_input_at
from .equilibrium import contact_static_equilibrium, static_equilibrium
from .integrate import integrate, integrate_shared, smoothing_step_cap
from .settings import Scenario, SolverSettings
from .status import MASS_NOT_SPD, NO_EQUILIBRIUM, NON_FINITE, OK


def ride_system(
    vehicle: AbstractRideVehicle, road: Road, scenario: Scenario
) -> AbstractLagrangianSystem:
    """The system to integrate: X suspended at constant speed for drive "speed"."""
    name = vehicle.longitudinal
    if name is None:
        return make_ride_system(vehicle, road, x0=scenario.x0, speed=scenario.speed)
    if scenario.drive == "speed":
        full = make_ride_system(vehicle, road, x0=scenario.x0, speed=scenario.speed,
                                longitudinal_free=False)  # fmt: skip
        return suspended_system(full, (name,), scenario.x0[None], scenario.speed[None])
    return make_ride_system(vehicle, road, drive_torque=scenario.drive_torque)


def _held_longitudinal(vehicle, road, scenario):
    full = make_ride_system(vehicle, road, x0=scenario.x0, longitudinal_free=False)
    return suspended_system(full, (vehicle.longitudinal,), scenario.x0[None], jnp.zeros(1))


def initial_state(vehicle: AbstractRideVehicle, road: Road, scenario: Scenario, *, throw=True):
    """(x0, ok): static equilibrium at t = 0 as a state (q, q̇) of `ride_system`'s system.

    Solved with every unilateral tire in contact first (linear in q for small angles), then
    with the contacts that solution has (`contact_static_equilibrium`). A free X is held at x0 for the solve and released at `speed`.
    A constrained vehicle's rates are then made consistent with its constraints, X at its speed
    (`project_velocities`: a wheel spin tied to X starts at its rolling speed).
    """
    free_x = vehicle.longitudinal is not None and scenario.drive == "torque"

    def equilibrium_system(v):
        return _held_longitudinal(v, road, scenario) if free_x else ride_system(v, road, scenario)

    held = equilibrium_system(vehicle)
    zero = jnp.zeros(held.n_dof)
    if held.contact_guards(0.0, zero, zero) is None:  # nothing switches: one Newton solve
        eq = static_equilibrium(held, throw=throw)
    else:
        eq, _ = contact_static_equilibrium(held, throw=throw)
    ok = eq.result == optx.RESULTS.successful
    q = eq.q
    qd = jnp.zeros_like(q)
    # the rates the constraints need, with X at its speed (a driven X's is the system's own)
    moving = ride_system(vehicle, road, scenario)
    if free_x:
        full = make_ride_system(vehicle, road, x0=scenario.x0, longitudinal_free=False)
        moving = suspended_system(full, (vehicle.longitudinal,), scenario.x0[None],
                                  scenario.speed[None])  # fmt: skip
    if moving.constrained:
        qd = project_velocities(moving, 0.0, q, qd)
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
    - `multipliers` (n_time, n_constraint): the constraint forces λ of a constrained vehicle
      along the rows of its `constraint_matrix` [N, N m]; None without constraints.
    - `tire_longitudinal_force` (n_time, n_tire) [N]: the road's force on each tire along it
      (+ forward), for the vehicles that model it (the seed-002 car); None for the others.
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
    multipliers: Float[Array, "n_time n_constraint"] | None = None
    tire_longitudinal_force: Float[Array, "n_time n_tire"] | None = None


def ride_field(system: AbstractLagrangianSystem, vehicle, *, check: bool = True):
    """The vector field of a ride system: `normal_form`, or `constrained_normal_form` with the
    vehicle's `baumgarte` rates for a constrained one."""
    if system.constrained:
        return constrained_normal_form(system, 0.0, baumgarte=vehicle.baumgarte)
    return normal_form(system, 0.0, check=check)


def _field_constant(field):
    """The per-design constant of a field (M⁻¹, or (M, M⁻¹) of a constrained one), or None."""
    if isinstance(field, ConstrainedNormalForm):
        return field.mass, field.inverse_mass
    return field.inverse_mass


def _with_constant(field, system, constant):
    """`field` for `system` (same kind and rates) with its constant replaced by `constant`."""
    if isinstance(field, ConstrainedNormalForm):
        return ConstrainedNormalForm(system, field.alpha, field.beta, *constant)
    return NormalForm(system, constant)


def _outputs(system, field, full: RideSystem, t, x):
    n = system.n_dof
    q, qd = x[:n], x[n:]
    if isinstance(field, ConstrainedNormalForm):
        qdd, lam = field.accelerations(t, x)
    else:
        qdd, lam = field(t, x)[n:], None
    q, qd = system.full_state(t, q, qd)
    qdd = system.full_accelerations(qdd)
    delta = full.tire_compression(t, q)
    heights = delta + full.vehicle.wheel_heights(q)
    p_s, p_t = full.damper_powers(t, q, qd)
    s = full.vehicle.suspension_compression(q)
    return q, qd, qdd, full.tire_forces(t, q, qd), delta, heights, s, p_s, p_t, lam


def _start(vehicle, road, scenario, throw):
    """The system to integrate, its vector field, the start state and whether it was found."""
    system = ride_system(vehicle, road, scenario)
    x0, eq_ok = initial_state(vehicle, road, scenario, throw=throw)
    return system, ride_field(system, vehicle, check=throw), x0, eq_ok


def _solution(system, field, ts, xs, result, num_steps, eq_ok) -> RideSolution:
    """The outputs at the save times of one design's states `xs` (n_time, n_state)."""
    full = system.innermost
    outs = jax.vmap(lambda t, x: _outputs(system, field, full, t, x))(ts, xs)
    finite = jnp.all(jnp.isfinite(outs[0])) & jnp.all(jnp.isfinite(outs[3]))
    spd = jnp.all(jnp.isfinite(mass_cholesky(system, ts[0], xs[0, : system.n_dof], check=False)))
    status = jnp.where(
        eq_ok,
        jnp.where(result == dfx.RESULTS.successful,
                  jnp.where(finite, OK, NON_FINITE), result._value),
        NO_EQUILIBRIUM,
    )  # fmt: skip
    status = jnp.where(spd, status, MASS_NOT_SPD)
    return RideSolution(ts, *outs[:-1], status=status, num_steps=num_steps, multipliers=outs[-1])


@filter_jit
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
    system, field, x0, eq_ok = _start(vehicle, road, scenario, throw)
    ts = scenario.save_times()
    traj = integrate(system, ts, x0, settings, throw=throw, baumgarte=vehicle.baumgarte)
    xs = jnp.concatenate([traj.q, traj.qd], axis=1)
    return _solution(system, field, ts, xs, traj.result, traj.num_steps, eq_ok)


def simulate_ride_shared(
    make_vehicle: Callable[[Any], AbstractRideVehicle],
    params,
    road: Road,
    scenario: Scenario = Scenario(),
    settings: SolverSettings = SolverSettings(),
) -> RideSolution:
    """Simulate a batch of designs integrated as one system with shared steps (`integrate_shared`).

    **Arguments:**

    - `make_vehicle`: builds one design from its slice of `params`.
    - `params`: a PyTree of arrays with a leading design axis: only what varies between designs
      (whatever `make_vehicle` closes over is shared, and evaluated once for the batch).

    The road under tires that travel with a prescribed X is evaluated once per stage for the
    whole batch (`on_road_input`). Every design meets the tolerances; its rounding depends on the
    other designs in the batch. A design that turns non-finite is left out of the step-size
    control and flagged; one that exhausts `max_steps` fails the whole batch (`status`), and the
    caller falls back to `simulate_ride_batch`'s independent steps. jit-, vmap- and grad-safe.
    """

    def system_of(p):
        return ride_system(make_vehicle(p), road, scenario)

    def field_of(p, constant):
        system = system_of(p)
        return _with_constant(ride_field(system, make_vehicle(p), check=False), system, constant)

    def start(p):
        _, field, x0, eq_ok = _start(make_vehicle(p), road, scenario, False)
        return x0, eq_ok, _field_constant(field)

    x0s, eq_oks, constants = jax.vmap(start)(params)

    def batch_field(t, xs):
        inputs = jax.vmap(lambda p: road_input_at(system_of(p), t))(params)

        def one(p, constant, x, road_input):
            field = field_of(p, constant)
            return _with_constant(field, on_road_input(field.system, road_input), constant)(t, x)

        return jax.vmap(one)(params, constants, xs, inputs)

    ts = scenario.save_times()

    def design_cap(p, t, x):  # a design's step cap at its regularised switches, None if none
        return smoothing_step_cap(system_of(p), t, x, settings.method)

    def batch_cap(t, xs):  # the batch's: the smallest of its designs'
        return jnp.min(jax.vmap(lambda p, x: design_cap(p, t, x)(t, x))(params, xs))

    capped = design_cap(jax.tree.map(lambda a: a[0], params), ts[0], x0s[0]) is not None
    traj = integrate_shared(batch_field, ts, x0s, settings, step_cap=batch_cap if capped else None)
    xs = jnp.concatenate([traj.q, traj.qd], axis=-1)

    def solution(p, constant, xs_, eq_ok):
        field = field_of(p, constant)
        return _solution(field.system, field, ts, xs_, traj.result, traj.num_steps, eq_ok)

    return jax.vmap(solution)(params, constants, xs, eq_oks)


@filter_jit
def simulate_ride_batch(
    vehicles: AbstractRideVehicle,
    road: Road,
    scenario: Scenario = Scenario(),
    settings: SolverSettings = SolverSettings(),
) -> RideSolution:
    """Simulate a batch of designs (every array field with a leading batch axis) in one call.

    `settings.batch_steps`: "independent" (default) gives each design its own steps, so its
    result does not depend on the rest of the batch; "shared" integrates the batch as one system
    (`simulate_ride_shared`). Failures are flagged in `status`.
    """
    if settings.batch_steps == "shared":
        params, static = eqx.partition(vehicles, eqx.is_array)
        return simulate_ride_shared(lambda p: eqx.combine(p, static), params, road, scenario,
                                    settings)  # fmt: skip
    run = eqx.filter_vmap(
        lambda v: simulate_ride(v, road, scenario, settings, throw=False),
    )
    return run(vehicles)
