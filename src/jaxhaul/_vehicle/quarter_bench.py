"""The seed-002 bench stand: a quarter car standing on a support that moves up and down."""

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._road.base import make_road, Road
from .._road.profiles import Harmonic
from .._force.suspension import (
    adaptive_damper_force, check_control_switch, check_damper_law, damper_control,
    damper_switching_function, dry_friction_force, progressive_spring_energy,
)  # fmt: skip
from .quarter_car import QuarterCar


NO_STOP = 10.0  # [m]: a clearance beyond any suspension travel (parameters must be finite)
SUPPORT_WAVELENGTH = 1.0  # [m]: the bench support as a road passed at f·λ m/s


def bench_support(amplitude) -> Road:
    """The bench's support h(t) = A sin(2π f t) [m] as a road: a harmonic of wavelength
    `SUPPORT_WAVELENGTH`, passed at speed f·λ (`bench_speed`)."""
    return make_road(Harmonic(amplitude, SUPPORT_WAVELENGTH))


def bench_speed(frequency):
    """The travel speed [m/s] at which `bench_support` moves at `frequency` [Hz]."""
    return frequency * SUPPORT_WAVELENGTH


def _f(x):
    return jnp.asarray(x, dtype=float)


class QuarterBench(QuarterCar):
    """A quarter car on the bench of seed 002 (its Figure 2): the support under the tire moves
    h(t) = A sin(2π f t), amplitude A and frequency f set by the bench (`jaxhaul bench`).

    The quarter car's parameters and defaults (a passenger-car corner), and the seed-002
    suspension elements, all off by default (`jaxhaul._force.suspension`):

    - `k_s3` [N/m³]: progression of the spring, F = k_s s + k_s3 s³.
    - `bump_clearance`, `rebound_clearance` [m], compression and extension from the spring-free
      length at which the stops engage (default 10 m: none), and `bump_rate`, `rebound_rate`
      [N/m]: the stops.
    - `damper_law`: "passive" (the linear damper c_s), or "factory", "skyhook", "groundhook": an
      adaptive damper with c(u) = c_s + (c_max − c_s) u, u ∈ [0, 1] from the law, switched over
      `control_width` [m/s]; `c_max` [N s/m] (no effect below c_s). `control_switch`
      "smooth" (the default: the logistic over the width) or "on-off" (Karnopp's hard switch,
      u ∈ {0, 1}, with its sliding motion resolved at the rate `control_rate` [1/s]:
      `RideSystem.switch_controls`).
    - `friction` [N], `friction_width` [m/s]: dry friction P tanh(ṡ / v_f) in the suspension.

    The tire is unilateral by default: it cannot pull the wheel down, so the wheel separates from
    the support when the contact force would go negative (the seed's R > R0).
    """

    parameter_info: ClassVar[dict[str, tuple[str, str]]] = {
        **QuarterCar.parameter_info,
        "k_s3": ("N/m^3", "spring progression, F = k_s s + k_s3 s^3"),
        "bump_clearance": ("m", "compression from the spring-free length where the bump stop "
                                "engages (10: none)"),
        "bump_rate": ("N/m", "bump stop stiffness"),
        "rebound_clearance": ("m", "extension from the spring-free length where the rebound stop "
                                   "engages (10: none)"),
        "rebound_rate": ("N/m", "rebound stop stiffness"),
        "c_max": ("N s/m", "adaptive damper's hard end (the soft end is c_s)"),
        "control_width": ("m/s", "velocity over which the adaptive damper switches"),
        "control_rate": ("1/s", "rate at which an on-off damper holds its sliding motion on "
                                "the switch (its valve's bandwidth)"),
        "friction": ("N", "suspension dry friction force P"),
        "friction_width": ("m/s", "dry friction's regularisation velocity v_f"),
    }  # fmt: skip

    k_s3: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    bump_clearance: Float[Array, ""] = eqx.field(converter=_f, default=NO_STOP)
    bump_rate: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    rebound_clearance: Float[Array, ""] = eqx.field(converter=_f, default=NO_STOP)
    rebound_rate: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    c_max: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    control_width: Float[Array, ""] = eqx.field(converter=_f, default=0.05)
    control_rate: Float[Array, ""] = eqx.field(converter=_f, default=1000.0)
    friction: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    friction_width: Float[Array, ""] = eqx.field(converter=_f, default=0.01)
    damper_law: str = eqx.field(static=True, default="passive", converter=check_damper_law)
    control_switch: str = eqx.field(static=True, default="smooth", converter=check_control_switch)

    def positive_parameters(self):
        return {**super().positive_parameters(), "control_width": self.control_width,
                "control_rate": self.control_rate,
                "friction_width": self.friction_width}  # fmt: skip

    def smoothing_rate(self, q, qd):
        """|(∂F/∂q̇) M⁻¹ (∂s/∂q)ᵀ| [1/s] of the suspension's switched force F (adaptive damper
        and dry friction, `suspension_forces`) at (q, q̇): the one eigenvalue of its rank-one
        share of ∂q̈/∂q̇, which sets the explicit step's factor on that mode exactly. Where the
        friction sticks, (P / v_f)(1/m_s + 1/m_u) sech²(ṡ / v_f)."""
        J_s = jax.jacfwd(self.suspension_compression)(q)[0]
        dF = jax.jacfwd(lambda v: self.suspension_forces(q, v, J_s[None] @ v)[0])(qd)
        return jnp.abs(dF @ (J_s / jnp.stack([self.m_s, self.m_u])))

    def suspension_energy(self, s):
        return jnp.sum(progressive_spring_energy(
            s, self.k_s, self.k_s3, self.bump_clearance, self.bump_rate,
            self.rebound_clearance, self.rebound_rate,
        ))  # fmt: skip

    def has_suspension_forces(self):
        return True

    def switch_guards(self, q, qd):
        """The on-off damper's switching function (`damper_switching_function`), or None."""
        if self.damper_law == "passive" or self.control_switch != "on-off":
            return None
        _, s_rate = jax.jvp(self.suspension_compression, (q,), (qd,))
        return damper_switching_function(self.damper_law, s_rate, qd[0], qd[1])

    def switch_rate(self):
        return self.control_rate

    def suspension_forces(self, q, qd, s_rate, switch_mode=None):
        extra = jnp.zeros_like(s_rate)
        if self.damper_law != "passive":
            u = damper_control(self.damper_law, s_rate, qd[0], qd[1], self.control_width,
                               switch=self.control_switch, mode=switch_mode)  # fmt: skip
            extra = adaptive_damper_force(s_rate, 0.0, jnp.maximum(self.c_max - self.c_s, 0.0), u)
        return extra + dry_friction_force(s_rate, self.friction, self.friction_width)
