"""A quarter car with a suspended seat: a vehicle none of the built-ins covers."""
from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

import jaxhaul as jh


class SeatedQuarterCar(jh.AbstractRideVehicle):
    m_p: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=80.0)   # seat + driver [kg]
    m_s: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=300.0)  # body share [kg]
    m_u: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=40.0)   # wheel [kg]
    k_p: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=8.0e3)  # seat [N/m]
    c_p: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=4.0e2)  # [N s/m]
    k_s: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=2.0e4)
    c_s: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=1.5e3)
    k_t: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=2.0e5)
    c_t: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0)
    tire_contact: str = eqx.field(static=True, default="unilateral")
    kinematics: str = eqx.field(static=True, default="small-angle")

    coordinate_names: ClassVar = ("z_p", "z_s", "z_u")
    coordinate_units: ClassVar = ("m", "m", "m")
    tire_names: ClassVar = ("tire",)
    suspension_names: ClassVar = ("seat", "suspension")
    tire_sides: ClassVar = (0,)
    body_heave: ClassVar = "z_s"
    longitudinal: ClassVar = None
    force_elements: ClassVar = {"seat spring": ("k_p",), "seat damper": ("c_p",),
                                "suspension spring": ("k_s",), "suspension damper": ("c_s",),
                                "tire spring": ("k_t",), "tire damper": ("c_t",)}

    def kinetic_energy(self, q, qd):
        return 0.5 * (self.m_p * qd[0] ** 2 + self.m_s * qd[1] ** 2 + self.m_u * qd[2] ** 2)

    def has_constant_mass_matrix(self):
        return True

    def gravity_potential(self, q, angle):
        return jh.GRAVITY * jnp.cos(angle) * (self.m_p * q[0] + self.m_s * q[1] + self.m_u * q[2])

    def suspension_compression(self, q):
        return jnp.stack([q[1] - q[0], q[2] - q[1]])

    def wheel_heights(self, q):
        return q[2:3]

    def contact_offsets(self):
        return jnp.zeros(1)

    def suspension_rates(self):
        return jnp.stack([self.k_p, self.k_s])

    def suspension_damping(self):
        return jnp.stack([self.c_p, self.c_s])

    def tire_rates(self):
        return jnp.stack([self.k_t])

    def tire_damping(self):
        return jnp.stack([self.c_t])

    def positive_parameters(self):
        return {"m_p": self.m_p, "m_s": self.m_s, "m_u": self.m_u, "k_t": self.k_t}
