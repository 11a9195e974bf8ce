"""Traction of a mine locomotive (seed 001, "engineering results"; models-rail.md): the adhesion
and power limits of the tractive force, the critical speed where they are equal, the largest
torque per axle without loss of grip, and the DC series motor voltage needed against speed.

With adhesive mass `m` (the weight on the driven axles; all axles of a mine locomotive are
driven), `n` axles of wheel radius `r`, power `P` at the wheels and an adhesion law `mu(v)`:

    adhesion limit    F_a(v) = mu(v) m g
    power limit       F_p(v) = P / v
    available force   F(v)   = min(F_a, F_p)
    critical speed    v*:  F_a(v*) = F_p(v*)   (for constant mu: v* = P / (mu m g))
    torque per axle   T(v)   = mu(v) m g r / n

`P = m g v mu(v)` has exactly one root in v > 0 for a constant law and for Curtius-Kniffler
(`v mu(v)` is strictly increasing from 0 to infinity), found by Newton's method on `log v`
(optimistix, implicit differentiation: `jax.grad` of `critical_speed` is exact). Below `v*` the
locomotive is adhesion limited and above it power limited. `max_torque_per_axle` is reported at
`v*`: for a constant law it is the same at every speed; for a law falling with speed it is the
smallest adhesion torque over the adhesion-limited range `0 < v <= v*`, the one torque setting
that never slips there.

The motor (`DCSeriesMotor`, one per axle by default) drives its axle through a gear `i`
(motor speed / axle speed) of efficiency `eta`. An unsaturated series motor has flux
proportional to its current: torque `T_m = k I^2`, back-emf `E = k I omega_m` (k [N m/A^2] =
[V s/(rad A)]), and with armature plus field resistance `R` the terminal voltage to deliver the
force `F(v)` is

    T_m = F r / (n_m i eta),   I = sqrt(T_m / k),   omega_m = i v / r,   U = k I omega_m + R I.

Checks: `U I = F v / (n_m eta) + R I^2` (electrical power = shaft power + copper loss).
"""

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
import optimistix as optx
from jaxtyping import Array, ArrayLike, Float

from .._compile import filter_jit
from .._fleet.derived import G
from .adhesion import AbstractAdhesion, ConstantAdhesion, CurtiusKniffler, KMH, falling_adhesion

Scalar = Float[Array, ""]
_RTOL, _ATOL = 1e-13, 1e-13  # Newton on log v: converges in a few steps to rounding


def _f(x):
    return jnp.asarray(x, dtype=float)


def _f_or_none(x):
    return None if x is None else jnp.asarray(x, dtype=float)


class DCSeriesMotor(eqx.Module):
    """A DC series traction motor (unsaturated field) and its gear to the axle.

    **Attributes:**

    - `flux_constant` `k` [N m/A^2 = V s/(rad A)]: torque `k I^2`, back-emf `k I omega`.
    - `resistance` `R` [ohm]: armature plus series field (and brush) resistance.
    - `gear_ratio` `i` [-]: motor speed over axle speed.
    - `gear_efficiency` `eta` [-]: of the gear, motor shaft to wheel.
    - `n_motors` [-]: motors sharing the tractive force (None: one per axle).
    - `line_voltage` [V]: the supply (trolley wire or battery), for the voltage check (None:
      no check).
    """

    flux_constant: Float[Array, ""] = eqx.field(converter=_f)
    resistance: Float[Array, ""] = eqx.field(converter=_f)
    gear_ratio: Float[Array, ""] = eqx.field(converter=_f)
    gear_efficiency: Float[Array, ""] = eqx.field(converter=_f, default=1.0)
    n_motors: Float[Array, ""] | None = eqx.field(converter=_f_or_none, default=None)
    line_voltage: Float[Array, ""] | None = eqx.field(converter=_f_or_none, default=None)


class LocomotiveTraction(eqx.Module):
    """The traction design of a mine locomotive (`mine-locomotive`, models-rail.md).

    **Attributes:**

    - `adhesive_mass` [kg]: mass on the driven axles (mine locomotives: 10-28 t).
    - `n_axles` [-]: driven axles.
    - `wheel_radius` [m]: rolling radius of the driven wheels.
    - `wheel_power` [W]: power at the wheel rims (motor output less gear losses).
    - `adhesion`: the adhesion law (`ConstantAdhesion`, `CurtiusKniffler`).
    - `motor`: the traction motors, or None (no voltage results).
    """

    # design parameter -> (unit, description): `jaxhaul list --json` (no defaults: a config gives
    # each, with the adhesion law and the motors as tables of their own)
    parameter_info: ClassVar[dict[str, tuple[str, str]]] = {
        "adhesive_mass": ("kg", "mass on the driven axles"),
        "n_axles": ("1", "driven axles"),
        "wheel_radius": ("m", "rolling radius of the driven wheels"),
        "wheel_power": ("W", "power at the wheel rims (motor output less gear losses)"),
    }

    adhesive_mass: Float[Array, ""] = eqx.field(converter=_f)
    n_axles: Float[Array, ""] = eqx.field(converter=_f)
    wheel_radius: Float[Array, ""] = eqx.field(converter=_f)
    wheel_power: Float[Array, ""] = eqx.field(converter=_f)
    adhesion: AbstractAdhesion
    motor: DCSeriesMotor | None = None


def adhesion_limit(loco: LocomotiveTraction, speed: Float[ArrayLike, "*s"]) -> Float[Array, "*s"]:
    """`F_a = mu(v) m g` [N] at speed `speed` [m/s]."""
    return loco.adhesion.coefficient(speed) * loco.adhesive_mass * G


def power_limit(loco: LocomotiveTraction, speed: Float[ArrayLike, "*s"]) -> Float[Array, "*s"]:
    """`F_p = P / v` [N] at speed `speed` [m/s] (> 0)."""
    return loco.wheel_power / _f(speed)


def tractive_force(loco: LocomotiveTraction, speed: Float[ArrayLike, "*s"]) -> Float[Array, "*s"]:
    """The available tractive force `min(F_a, F_p)` [N] at speed `speed` [m/s]."""
    return jnp.minimum(adhesion_limit(loco, speed), power_limit(loco, speed))


def critical_speed(loco: LocomotiveTraction) -> Scalar:
    """The speed `v*` [m/s] where `F_a(v*) = F_p(v*)`: Newton's method on `x = log v`,
    residual `log P - log(mu(e^x) m g) - x`, from the guess `P / (mu(0) m g)` (exact in one
    step for a constant law). NaN if the solve does not converge."""

    def residual(x, _):
        return jnp.log(loco.wheel_power) - jnp.log(adhesion_limit(loco, jnp.exp(x))) - x

    guess = jnp.log(loco.wheel_power / adhesion_limit(loco, 0.0))
    sol = optx.root_find(residual, optx.Newton(rtol=_RTOL, atol=_ATOL), guess, max_steps=64,
                         throw=False)  # fmt: skip
    v = jnp.exp(sol.value)
    return jnp.where(sol.result == optx.RESULTS.successful, v, jnp.nan)


def critical_speed_closed_form(loco: LocomotiveTraction) -> Scalar:
    """`v*` [m/s] in closed form, an independent check of `critical_speed`.

    Constant law: `P / (mu m g)`. Curtius-Kniffler, with `u = 3.6 v` [km/h] and
    `K = 3.6 P / (m g)`: `P = m g v (a + b / (u + c))` is the quadratic
    `a u^2 + (a c + b - K) u - K c = 0`, whose positive root is taken in the cancellation-free
    form. Other laws: TypeError."""
    law, p, w = loco.adhesion, loco.wheel_power, loco.adhesive_mass * G
    if isinstance(law, ConstantAdhesion):
        return p / (law.value * w)
    if isinstance(law, CurtiusKniffler):
        k = KMH * p / w
        b = law.a * law.c + law.b - k
        disc = jnp.sqrt(b * b + 4.0 * law.a * k * law.c)
        u = jnp.where(b >= 0.0, 2.0 * k * law.c / (b + disc), (disc - b) / (2.0 * law.a))
        return u / KMH
    raise TypeError(f"no closed form for the adhesion law {type(law).__name__}")


def max_torque_per_axle(loco: LocomotiveTraction,
                        speed: Float[ArrayLike, "*s"]) -> Float[Array, "*s"]:
    """`T = mu(v) m g r / n` [N m]: the largest wheel torque per axle without loss of grip at
    speed `speed` [m/s] (the adhesion limit shared by the axles)."""
    return adhesion_limit(loco, speed) * loco.wheel_radius / loco.n_axles


def max_torque_per_axle_at_slip(loco: LocomotiveTraction, speed, slip_velocity, ratio=0.4,
                                decay=0.6):  # fmt: skip
    """The torque per axle [N m] at which grip is held at a given relative (creep, slip)
    velocity `w` [m/s] (the seed's "maximum permissible torque ... after substitution of the
    relative velocity"): the adhesion law's `mu(v)` taken as the vanishing-slip value and
    reduced by Polach's falling law (`adhesion.falling_adhesion`, `ratio` A, `decay` B [s/m]),
    `T = mu(v) [(1 - A) exp(-B w) + A] m g r / n`. Equal to `max_torque_per_axle` at w = 0."""
    mu = falling_adhesion(loco.adhesion.coefficient(speed), slip_velocity, ratio, decay)
    return mu * loco.adhesive_mass * G * loco.wheel_radius / loco.n_axles


def motor_operating_point(loco: LocomotiveTraction, speed: Float[ArrayLike, "*s"],
                          force: Float[ArrayLike, "*s"] | None = None) -> dict:  # fmt: skip
    """Each motor's torque [N m], current [A], speed [rad/s] and terminal voltage [V] to give
    the tractive force `force` [N] (default: the available `tractive_force`) at `speed` [m/s],
    from the module docstring's series-motor relations. Needs `loco.motor`."""
    motor = loco.motor
    if motor is None:
        raise ValueError("motor_operating_point needs a locomotive with a motor (motor=None)")
    speed = _f(speed)
    force = tractive_force(loco, speed) if force is None else _f(force)
    n_m = loco.n_axles if motor.n_motors is None else motor.n_motors
    torque = force * loco.wheel_radius / (n_m * motor.gear_ratio * motor.gear_efficiency)
    current = jnp.sqrt(torque / motor.flux_constant)
    omega = motor.gear_ratio * speed / loco.wheel_radius
    voltage = motor.flux_constant * current * omega + motor.resistance * current
    return {"torque_nm": torque, "current_a": current, "speed_rad_s": omega,
            "voltage_v": voltage}  # fmt: skip


@filter_jit
def traction_curves(loco: LocomotiveTraction, speeds: Float[Array, " n"]) -> dict:
    """Everything `jaxhaul traction` reports, in one compiled call: the limits and the available
    force over `speeds` [m/s], the critical speed and its torque per axle, and the motor's
    operating points (only with a motor)."""
    v_star = critical_speed(loco)
    out = {
        "critical_speed_m_s": v_star,
        "critical_speed_closed_form_m_s": _closed_form_or_nan(loco),
        "max_torque_per_axle_nm": max_torque_per_axle(loco, v_star),
        "adhesion_limit_n": adhesion_limit(loco, speeds),
        "power_limit_n": power_limit(loco, speeds),
        "tractive_force_n": tractive_force(loco, speeds),
        "adhesion_coefficient": loco.adhesion.coefficient(speeds),
        "torque_per_axle_limit_nm": max_torque_per_axle(loco, speeds),
    }
    if loco.motor is not None:
        out["motor"] = motor_operating_point(loco, speeds)
    return out


def _closed_form_or_nan(loco):
    try:
        return critical_speed_closed_form(loco)
    except TypeError:
        return jnp.full((), jnp.nan)


def voltage_at(loco: LocomotiveTraction, speed) -> Scalar:
    """The motor terminal voltage [V] at one speed (a scalar function for root finding)."""
    return motor_operating_point(loco, speed)["voltage_v"]


voltage_at_jit = filter_jit(voltage_at)
