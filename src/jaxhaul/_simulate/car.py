"""Runs of the seed-002 car: consistent start at speed, constrained integration, outputs."""

import dataclasses

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx
from jaxtyping import Array, Float, Int

from .._compile import filter_jit
from .._mechanics.constraints import constrained_accelerations, constrained_normal_form
from .._road.base import Road
from .._vehicle.adaptive_car import AdaptiveCar, AdaptiveCarSystem
from .contact_events import has_contact_events
from .integrate import solve_field, solver_of
from .ride import RideSolution, simulate_ride
from .settings import Scenario, SolverSettings
from .status import NO_EQUILIBRIUM, NON_FINITE, OK

VERTICAL = slice(1, 5)  # Z, theta, eta1, eta2
BAUMGARTE = (20.0, 20.0)  # [1/s]: drift control of the clutch and gearbox angles


class CarSolution(eqx.Module):
    """A car run at the save times: `q`, `qd`, `qdd` (n_time, 12) in `coordinate_names` order,
    `multipliers` (n_time, 2) [N m] for (clutch, gearbox), `normal_force` (n_time, 2) [N] front
    and rear (0 when a wheel has left the road), `longitudinal_force` (n_time, 2) [N] of the
    road on the tires along it (+ forward; 0 when a wheel has left the road),
    `suspension_compression` (n_time, 2) [m], `speed` [m/s], `status`, `num_steps`."""

    ts: Float[Array, " n_time"]
    q: Float[Array, "n_time 12"]
    qd: Float[Array, "n_time 12"]
    qdd: Float[Array, "n_time 12"]
    multipliers: Float[Array, "n_time 2"]
    normal_force: Float[Array, "n_time 2"]
    longitudinal_force: Float[Array, "n_time 2"]
    suspension_compression: Float[Array, "n_time 2"]
    speed: Float[Array, " n_time"]
    status: Int[Array, ""]
    num_steps: Int[Array, ""]


def car_initial_state(car: AdaptiveCar, road: Road, speed, *, throw: bool = True):
    """(x0, ok): rolling at `speed` [m/s] with every rotation consistent with it (no slip yet,
    clutch locked, gear engaged), the driveline untwisted, and the body in static equilibrium
    on the road at X = 0 (bilateral tires first, then the car's own contact)."""
    v = jnp.asarray(speed, dtype=float)
    wheel = v / car.r
    qd = jnp.zeros(12).at[0].set(v)
    qd = qd.at[jnp.array([8, 9, 10, 11])].set(wheel)
    qd = qd.at[jnp.array([5, 6, 7])].set(car.i_k * wheel)

    def vertical_solve(c, guess):
        system = AdaptiveCarSystem(c, road)

        def residual(z, _):
            q = jnp.zeros(12).at[VERTICAL].set(z)
            qdd, _ = constrained_accelerations(system, 0.0, q, jnp.zeros(12))
            return qdd[VERTICAL]

        solver = optx.Newton(rtol=1e-12, atol=1e-10, cauchy_termination=True)
        return optx.root_find(residual, solver, guess, max_steps=64, throw=throw)

    bilateral = vertical_solve(dataclasses.replace(car, tire_contact="bilateral"), jnp.zeros(4))
    polished = vertical_solve(car, bilateral.value)
    ok = (bilateral.result == optx.RESULTS.successful) & (polished.result == optx.RESULTS.successful)
    q = jnp.zeros(12).at[VERTICAL].set(polished.value)
    return jnp.concatenate([q, qd]), ok


def simulate_car(
    car: AdaptiveCar,
    road: Road,
    speed,
    throttle,
    duration: float = 5.0,
    save_every: float = 0.01,
    settings: SolverSettings = SolverSettings(),
) -> CarSolution:
    """The car from `speed` [m/s] at constant `throttle` on `road` for `duration` [s].

    The constraints (clutch, gearbox) are solved with the equations at every stage;
    the clutch and gearbox angles get Baumgarte drift control (`BAUMGARTE`). jit-, vmap- and
    grad-safe; failures in `status`. `speed` and `throttle` are traced (runs that differ in them
    share one compiled program); `duration` and `save_every` set the save grid (static)."""
    return _simulate_car(car, road, jnp.asarray(speed, dtype=float),
                         jnp.asarray(throttle, dtype=float), duration, save_every, settings)  # fmt: skip


@filter_jit
def _simulate_car(car, road, speed, throttle, duration, save_every, settings) -> CarSolution:
    system = AdaptiveCarSystem(car, road, throttle)
    x0, ok = car_initial_state(car, road, speed, throw=False)
    field = constrained_normal_form(system, baumgarte=BAUMGARTE)
    n_save = int(round(duration / save_every)) + 1
    ts = jnp.linspace(0.0, duration, n_save)
    # steps end where a wheel leaves or lands on the road (contact events) unless turned off
    events = settings.contact_events is not False and has_contact_events(field, 0.0, x0)
    sol = solve_field(field, ts, x0, settings, throw=False, events=events,
                      solver=solver_of(settings, constrained=True))  # fmt: skip
    xs = sol.ys
    q, qd = xs[:, :12], xs[:, 12:]
    qdd, lam = jax.vmap(field.accelerations)(ts, xs)
    normal = jax.vmap(system.normal_forces)(ts, q, qd)
    longitudinal = jax.vmap(system.tire_longitudinal_forces)(ts, q, qd)
    s = jax.vmap(car.suspension_compression)(q)
    finite = jnp.all(jnp.isfinite(xs))
    status = jnp.where(ok, jnp.where(sol.result == dfx.RESULTS.successful,
                                     jnp.where(finite, OK, NON_FINITE), sol.result._value),
                       NO_EQUILIBRIUM)  # fmt: skip
    return CarSolution(ts, q, qd, qdd, lam, normal, longitudinal, s, qd[:, 0], status,
                       sol.stats["num_accepted_steps"])  # fmt: skip


def car_ride_solution(car: AdaptiveCar, road: Road, scenario: Scenario, sol: CarSolution) -> RideSolution:
    """The car run as a `RideSolution` (tire forces, compressions, road under the wheels,
    suspension travel, damper powers): what the ride metrics, sweeps and result files read."""
    system = AdaptiveCarSystem(car, road, scenario.throttle)
    delta = jax.vmap(system.tire_compression)(sol.ts, sol.q)
    road_height = delta + sol.q[:, 3:5]  # δ = h − eta
    suspension_power, tire_power = jax.vmap(system.damper_powers)(sol.ts, sol.q, sol.qd)
    return RideSolution(sol.ts, sol.q, sol.qd, sol.qdd, sol.normal_force, delta, road_height,
                        sol.suspension_compression, suspension_power, tire_power, sol.status,
                        sol.num_steps, sol.multipliers, sol.longitudinal_force)  # fmt: skip


def simulate_car_ride(
    car: AdaptiveCar,
    road: Road,
    scenario: Scenario,
    settings: SolverSettings = SolverSettings(),
    *,
    throw: bool = False,
) -> RideSolution:
    """`simulate_car` from `scenario.speed` at `scenario.throttle` for `scenario.duration`, as a
    `RideSolution` (`car_ride_solution`). Failures are in `status` (`throw` is accepted for the
    ride runs' signature; the car never raises)."""
    sol = simulate_car(car, road, scenario.speed, scenario.throttle, scenario.duration,
                       scenario.save_every, settings)  # fmt: skip
    return car_ride_solution(car, road, scenario, sol)


def simulate_vehicle(vehicle, road: Road, scenario: Scenario, settings: SolverSettings = SolverSettings(),
                     *, throw: bool = False) -> RideSolution:  # fmt: skip
    """One run of any registered model as a `RideSolution`: `simulate_car_ride` for the
    adaptive car, `simulate_ride` for the ride vehicles."""
    if isinstance(vehicle, AdaptiveCar):
        return simulate_car_ride(vehicle, road, scenario, settings)
    return simulate_ride(vehicle, road, scenario, settings, throw=throw)
