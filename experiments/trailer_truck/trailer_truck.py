"""A tractor with a semi-trailer in the pitch plane: a user's own vehicle (docs/your_own_vehicle.md).

Six coordinates, up from the spring-free configuration, small angles: tractor body heave `z` and
pitch `theta` (nose up), trailer pitch `theta_t` about the fifth wheel, and the three axles'
heaves `z_1`, `z_2` (tractor front, rear) and `z_3` (trailer). The fifth wheel sits `e` behind
the tractor's centre of mass and moves with the tractor; the trailer hangs on it, so its centre
of mass (`a` behind the hitch) and its axle (`b` behind) follow from z, theta and theta_t:

    z_hitch = z − e θ,   z_trailer = z_hitch − a θ_t,   axle attachments z + L1 θ, z − L2 θ,
    z_hitch − b θ_t.

Defaults: a 4x2 tractor (7.5 t sprung) with a loaded three-axle semi-trailer lumped on one axle
(25 t sprung), leaf-spring and air-spring rates giving body modes near 1.5-2 Hz.
"""

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

import jaxhaul as jh


def _f(x):
    return jnp.asarray(x, dtype=float)


def _param(default):
    return eqx.field(converter=_f, default=default)


class TrailerTruck(jh.AbstractRideVehicle):
    m: Float[Array, ""] = _param(7500.0)  # tractor sprung mass [kg]
    J: Float[Array, ""] = _param(2.0e4)  # tractor pitch inertia [kg m²]
    m_t: Float[Array, ""] = _param(25000.0)  # trailer sprung mass [kg]
    J_t: Float[Array, ""] = _param(3.0e5)  # trailer pitch inertia about its CoG [kg m²]
    L1: Float[Array, ""] = _param(1.3)  # tractor CoG to front axle [m]
    L2: Float[Array, ""] = _param(2.3)  # tractor CoG to rear axle [m]
    e: Float[Array, ""] = _param(1.8)  # tractor CoG to fifth wheel, backwards [m]
    a: Float[Array, ""] = _param(6.0)  # fifth wheel to trailer CoG [m]
    b: Float[Array, ""] = _param(8.5)  # fifth wheel to trailer axle [m]
    m_u1: Float[Array, ""] = _param(700.0)  # unsprung masses [kg]
    m_u2: Float[Array, ""] = _param(1100.0)
    m_u3: Float[Array, ""] = _param(2400.0)
    k_s1: Float[Array, ""] = _param(6.0e5)  # suspension rates [N/m]
    k_s2: Float[Array, ""] = _param(9.0e5)
    k_s3: Float[Array, ""] = _param(1.6e6)
    c_s1: Float[Array, ""] = _param(2.0e4)  # suspension damping [N s/m]
    c_s2: Float[Array, ""] = _param(4.0e4)
    c_s3: Float[Array, ""] = _param(6.0e4)
    k_t1: Float[Array, ""] = _param(1.6e6)  # tire rates [N/m], per axle
    k_t2: Float[Array, ""] = _param(3.2e6)
    k_t3: Float[Array, ""] = _param(4.8e6)
    tire_contact: str = eqx.field(static=True, default="unilateral")
    kinematics: str = eqx.field(static=True, default="small-angle")

    coordinate_names: ClassVar = ("z", "theta", "theta_t", "z_1", "z_2", "z_3")
    coordinate_units: ClassVar = ("m", "rad", "rad", "m", "m", "m")
    tire_names: ClassVar = ("front", "rear", "trailer")
    suspension_names: ClassVar = ("front", "rear", "trailer")
    tire_sides: ClassVar = (0, 0, 0)
    body_heave: ClassVar = "z"
    longitudinal: ClassVar = None

    def _trailer_heave(self, q):
        return q[0] - self.e * q[1] - self.a * q[2]

    def kinetic_energy(self, q, qd):
        trailer = qd[0] - self.e * qd[1] - self.a * qd[2]
        return 0.5 * (self.m * qd[0] ** 2 + self.J * qd[1] ** 2 + self.m_t * trailer**2
                      + self.J_t * qd[2] ** 2 + self.m_u1 * qd[3] ** 2 + self.m_u2 * qd[4] ** 2
                      + self.m_u3 * qd[5] ** 2)  # fmt: skip

    def has_constant_mass_matrix(self):
        return True

    def gravity_potential(self, q, angle):
        heights = self.m * q[0] + self.m_t * self._trailer_heave(q)
        heights = heights + self.m_u1 * q[3] + self.m_u2 * q[4] + self.m_u3 * q[5]
        return jh.GRAVITY * jnp.cos(angle) * heights

    def suspension_compression(self, q):
        hitch = q[0] - self.e * q[1]
        attach = jnp.stack([q[0] + self.L1 * q[1], q[0] - self.L2 * q[1], hitch - self.b * q[2]])
        return q[3:6] - attach

    def wheel_heights(self, q):
        return q[3:6]

    def contact_offsets(self):
        return jnp.stack([self.L1, -self.L2, -(self.e + self.b)])

    def suspension_rates(self):
        return jnp.stack([self.k_s1, self.k_s2, self.k_s3])

    def suspension_damping(self):
        return jnp.stack([self.c_s1, self.c_s2, self.c_s3])

    def tire_rates(self):
        return jnp.stack([self.k_t1, self.k_t2, self.k_t3])

    def tire_damping(self):
        return jnp.zeros(3)

    def positive_parameters(self):
        names = ("m", "J", "m_t", "J_t", "L1", "L2", "e", "a", "b", "m_u1", "m_u2", "m_u3",
                 "k_t1", "k_t2", "k_t3")  # fmt: skip
        return {n: getattr(self, n) for n in names}


class HitchedTrailerTruck(TrailerTruck):
    """The same tractor and semi-trailer with the trailer as a free body held at the fifth
    wheel by a constraint, as one writes a vehicle whose parts are joined (a hitch, a link).

    Seven coordinates: the trailer gets its own heave `z_t` (its centre of mass) beside its pitch
    `theta_t`; the hitch is the holonomic constraint that the trailer's front end (`a` ahead of
    its centre of mass) and the fifth wheel (`e` behind the tractor's) stay together:

        g(q) = (z − e θ) − (z_t + a θ_t) = 0,   A = ∂g/∂q,   λ: the hitch's vertical force [N].

    jaxhaul solves it by a multiplier; linear analyses eliminate `z_t`. On the constraint the
    equations are those of `TrailerTruck` (tests/test_constrained_ride.py checks runs, modes and
    the hitch force against it).
    """

    coordinate_names: ClassVar = ("z", "theta", "z_t", "theta_t", "z_1", "z_2", "z_3")
    coordinate_units: ClassVar = ("m", "rad", "m", "rad", "m", "m", "m")
    constraint_names: ClassVar = ("hitch",)
    dependent_coordinates: ClassVar = ("z_t",)  # what the hitch determines (linear analyses)

    def kinetic_energy(self, q, qd):
        return 0.5 * (self.m * qd[0] ** 2 + self.J * qd[1] ** 2 + self.m_t * qd[2] ** 2
                      + self.J_t * qd[3] ** 2 + self.m_u1 * qd[4] ** 2 + self.m_u2 * qd[5] ** 2
                      + self.m_u3 * qd[6] ** 2)  # fmt: skip

    def gravity_potential(self, q, angle):
        heights = self.m * q[0] + self.m_t * q[2] + self.m_u1 * q[4] + self.m_u2 * q[5]
        return jh.GRAVITY * jnp.cos(angle) * (heights + self.m_u3 * q[6])

    def suspension_compression(self, q):
        trailer_axle = q[2] - (self.b - self.a) * q[3]  # b − a behind the trailer's CoG
        attach = jnp.stack([q[0] + self.L1 * q[1], q[0] - self.L2 * q[1], trailer_axle])
        return q[4:7] - attach

    def wheel_heights(self, q):
        return q[4:7]

    def constraint_position(self, q):  # g(q) [m]: fifth wheel minus the trailer's front end
        return jnp.stack([q[0] - self.e * q[1] - (q[2] + self.a * q[3])])

    def constraint_matrix(self, q):  # A = ∂g/∂q, rows of A q' = 0
        return jax.jacfwd(self.constraint_position)(q)
