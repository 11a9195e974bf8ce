"""Two-mass quarter car (models-ride.md; also the seed 002 bench stand)."""

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._force.tire import check_contact
from .base import GRAVITY, check_kinematics, AbstractRideVehicle


def _f(x):
    return jnp.asarray(x, dtype=float)


class QuarterCar(AbstractRideVehicle):
    """Body on a suspension, wheel on a point-contact tire.

    Coordinates `q = (z_s, z_u)` [m], up from the spring-free configuration; gravity included.
    Defaults: a passenger-car corner (300 kg body share, 40 kg wheel, 1.3 Hz body, 11 Hz wheel hop).

    **Attributes:**

    - `m_s`: sprung (body) mass carried by the corner [kg].
    - `m_u`: unsprung mass (wheel, hub, brake, half the links) [kg].
    - `k_s`, `c_s`: suspension stiffness [N/m] and damping [N s/m].
    - `k_t`, `c_t`: tire stiffness [N/m] and damping [N s/m].
    """

    m_s: Float[Array, ""] = eqx.field(converter=_f, default=300.0)
    m_u: Float[Array, ""] = eqx.field(converter=_f, default=40.0)
    k_s: Float[Array, ""] = eqx.field(converter=_f, default=2.0e4)
    k_t: Float[Array, ""] = eqx.field(converter=_f, default=2.0e5)
    c_s: Float[Array, ""] = eqx.field(converter=_f, default=1.5e3)
    c_t: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    tire_contact: str = eqx.field(static=True, default="unilateral", converter=check_contact)
    kinematics: str = eqx.field(static=True, default="small-angle", converter=check_kinematics)

    # design parameter -> (unit, description): `jaxhaul list --json`, result files' units
    # descriptive names a config may use instead (the same words in every ride model)
    parameter_aliases: ClassVar[dict[str, str]] = {
        "sprung_mass": "m_s", "unsprung_mass": "m_u", "suspension_stiffness": "k_s",
        "suspension_damping": "c_s", "tire_stiffness": "k_t", "tire_damping": "c_t",
    }  # fmt: skip
    parameter_info: ClassVar[dict[str, tuple[str, str]]] = {
        "m_s": ("kg", "sprung (body) mass carried by the corner"),
        "m_u": ("kg", "unsprung mass (wheel, hub, brake, half the links)"),
        "k_s": ("N/m", "suspension spring stiffness"),
        "c_s": ("N s/m", "suspension damping"),
        "k_t": ("N/m", "tire vertical stiffness"),
        "c_t": ("N s/m", "tire vertical damping"),
    }
    coordinate_names: ClassVar[tuple[str, ...]] = ("z_s", "z_u")
    coordinate_units: ClassVar[tuple[str, ...]] = ("m", "m")
    tire_names: ClassVar[tuple[str, ...]] = ("tire",)
    suspension_names: ClassVar[tuple[str, ...]] = ("suspension",)
    tire_sides: ClassVar[tuple[int, ...]] = (0,)
    body_heave: ClassVar[str] = "z_s"
    longitudinal: ClassVar[str | None] = None

    def kinetic_energy(self, q, qd):
        return 0.5 * (self.m_s * qd[0] ** 2 + self.m_u * qd[1] ** 2)

    def has_constant_mass_matrix(self):
        return True

    def gravity_potential(self, q, angle):
        return GRAVITY * jnp.cos(angle) * (self.m_s * q[0] + self.m_u * q[1])

    def suspension_compression(self, q):
        return jnp.stack([q[1] - q[0]])

    def wheel_heights(self, q):
        return jnp.stack([q[1]])

    def contact_offsets(self):
        return jnp.zeros(1)

    def suspension_rates(self):
        return jnp.stack([self.k_s])

    def suspension_damping(self):
        return jnp.stack([self.c_s])

    def tire_rates(self):
        return jnp.stack([self.k_t])

    def tire_damping(self):
        return jnp.stack([self.c_t])

    def positive_parameters(self):
        return {"m_s": self.m_s, "m_u": self.m_u, "k_t": self.k_t}
