"""Planar dump truck, 5 coordinates (seed 000 eq. 1, 2, 6; models-ride.md)."""

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._force.tire import check_contact
from .base import GRAVITY, SEED000_TRUCK_ALIASES, check_kinematics, AbstractTruck


def _f(x):
    return jnp.asarray(x, dtype=float)


def truck_longitudinal_mass(truck):
    """M_X = m_B + m1 + m2 + (J1 + J2)/r^2 [kg]: whole-axle masses, per-axle wheel spin inertia
    (wheels roll without slip); M[X, X] of both trucks."""
    return truck.m_B + truck.m1 + truck.m2 + (truck.J1 + truck.J2) / truck.r**2


def pitch_rate_of_body_x(truck, phi, phid):
    """d/dt of the body centre of mass's x offset −h_cg sin(phi) (or −h_cg phi) [m/s]."""
    slope = 1.0 if truck.kinematics == "small-angle" else jnp.cos(phi)
    return -truck.h_cg * slope * phid


class PlanarDumpTruck(AbstractTruck):
    """Body (heave, pitch) on front and rear axles (heave), moving along X.

    Coordinates `(X, Z, phi, Z1, Z2)` [m, m, rad, m, m] from the spring-free configuration, pitch
    positive nose-up. Per-axle parameters. Kinematics "small-angle": body corner heights
    Z + a phi, Z − b phi (as the seed writes them); "exact": Z + a sin(phi), Z − b sin(phi).
    Defaults: an 80 t (sprung) rigid-frame haul truck, the spec's benchmark B1 values; r, J1, J2,
    f_k1, f_k2 for 27.00R49 tires on a haul road (docs/models.md).

    **Attributes:**

    - `m_B` [kg], `J_YB` [kg m^2]: body mass and pitch inertia.
    - `m1`, `m2` [kg]: front and rear axle (unsprung) masses.
    - `a`, `b` [m]: body centre of mass to front and rear axle.
    - `c_s1`, `c_s2` [N/m], `mu_s1`, `mu_s2` [N s/m]: suspension stiffness and damping per axle.
    - `c_w1`, `c_w2` [N/m], `mu_w1`, `mu_w2` [N s/m]: tire stiffness and damping per axle.
    - `r` [m]: wheel rolling radius; `J1`, `J2` [kg m^2]: wheel spin inertia per axle.
    - `f_k1`, `f_k2` [-]: rolling-resistance coefficients; `drag_area` [m^2]: C_d A (0: seed).
    - `h_cg` [m]: body centre-of-mass height over the road-level point X (0: seed). The body
      centre of mass is at x = X − h_cg sin(phi) (small-angle: X − h_cg phi), so grade, drive and
      inertia forces, applied at road level through X, pitch the body: load transfer comes out of
      the Lagrangian. With exact kinematics M then depends on phi.
    """

    # design parameter -> (unit, description): `jaxhaul list --json`, result files' units
    # descriptive names a config may use instead (docs/models.md)
    parameter_aliases: ClassVar[dict[str, str]] = SEED000_TRUCK_ALIASES
    parameter_info: ClassVar[dict[str, tuple[str, str]]] = {
        "m_B": ("kg", "body (sprung) mass"),
        "J_YB": ("kg m^2", "body pitch inertia"),
        "m1": ("kg", "front axle (unsprung) mass"),
        "m2": ("kg", "rear axle (unsprung) mass"),
        "a": ("m", "body centre of mass to front axle"),
        "b": ("m", "body centre of mass to rear axle"),
        "c_s1": ("N/m", "front suspension stiffness (per axle)"),
        "c_s2": ("N/m", "rear suspension stiffness (per axle)"),
        "mu_s1": ("N s/m", "front suspension damping (per axle)"),
        "mu_s2": ("N s/m", "rear suspension damping (per axle)"),
        "c_w1": ("N/m", "front tire stiffness (per axle)"),
        "c_w2": ("N/m", "rear tire stiffness (per axle)"),
        "mu_w1": ("N s/m", "front tire damping (per axle)"),
        "mu_w2": ("N s/m", "rear tire damping (per axle)"),
        "r": ("m", "wheel rolling radius"),
        "J1": ("kg m^2", "front wheel spin inertia (per axle)"),
        "J2": ("kg m^2", "rear wheel spin inertia (per axle)"),
        "f_k1": ("1", "front rolling-resistance coefficient"),
        "f_k2": ("1", "rear rolling-resistance coefficient"),
        "drag_area": ("m^2", "aerodynamic drag area C_d A"),
        "h_cg": ("m", "body centre-of-mass height over the road-level point X"),
    }

    m_B: Float[Array, ""] = eqx.field(converter=_f, default=8.0e4)
    J_YB: Float[Array, ""] = eqx.field(converter=_f, default=4.0e5)
    m1: Float[Array, ""] = eqx.field(converter=_f, default=4.0e3)
    m2: Float[Array, ""] = eqx.field(converter=_f, default=8.0e3)
    a: Float[Array, ""] = eqx.field(converter=_f, default=2.0)
    b: Float[Array, ""] = eqx.field(converter=_f, default=2.5)
    c_s1: Float[Array, ""] = eqx.field(converter=_f, default=1.2e6)
    c_s2: Float[Array, ""] = eqx.field(converter=_f, default=2.4e6)
    mu_s1: Float[Array, ""] = eqx.field(converter=_f, default=6.0e4)
    mu_s2: Float[Array, ""] = eqx.field(converter=_f, default=1.2e5)
    c_w1: Float[Array, ""] = eqx.field(converter=_f, default=4.0e6)
    c_w2: Float[Array, ""] = eqx.field(converter=_f, default=8.0e6)
    mu_w1: Float[Array, ""] = eqx.field(converter=_f, default=1.0e4)
    mu_w2: Float[Array, ""] = eqx.field(converter=_f, default=2.0e4)
    r: Float[Array, ""] = eqx.field(converter=_f, default=1.35)
    J1: Float[Array, ""] = eqx.field(converter=_f, default=4.0e3)
    J2: Float[Array, ""] = eqx.field(converter=_f, default=8.0e3)
    f_k1: Float[Array, ""] = eqx.field(converter=_f, default=0.02)
    f_k2: Float[Array, ""] = eqx.field(converter=_f, default=0.02)
    drag_area: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    h_cg: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    tire_contact: str = eqx.field(static=True, default="unilateral", converter=check_contact)
    kinematics: str = eqx.field(static=True, default="small-angle", converter=check_kinematics)

    coordinate_names: ClassVar[tuple[str, ...]] = ("X", "Z", "phi", "Z1", "Z2")
    coordinate_units: ClassVar[tuple[str, ...]] = ("m", "m", "rad", "m", "m")
    tire_names: ClassVar[tuple[str, ...]] = ("front", "rear")
    suspension_names: ClassVar[tuple[str, ...]] = ("front", "rear")
    tire_sides: ClassVar[tuple[int, ...]] = (0, 0)
    body_heave: ClassVar[str] = "Z"
    longitudinal: ClassVar[str | None] = "X"

    def longitudinal_mass(self):
        """M_X [kg] (`truck_longitudinal_mass`)."""
        return truck_longitudinal_mass(self)

    def has_constant_mass_matrix(self):
        return self.kinematics == "small-angle"

    def _pitch_lever(self, phi):
        return phi if self.kinematics == "small-angle" else jnp.sin(phi)

    def kinetic_energy(self, q, qd):
        Xd, Zd, phid, Z1d, Z2d = qd
        body_xd = Xd + pitch_rate_of_body_x(self, q[2], phid)
        rolling = self.m1 + self.m2 + (self.J1 + self.J2) / self.r**2
        return 0.5 * (
            self.m_B * (body_xd**2 + Zd**2)
            + rolling * Xd**2
            + self.J_YB * phid**2
            + self.m1 * Z1d**2
            + self.m2 * Z2d**2
        )

    def gravity_potential(self, q, angle):
        X, Z, phi, Z1, Z2 = q
        vertical = self.m_B * Z + self.m1 * Z1 + self.m2 * Z2
        along = (self.m_B + self.m1 + self.m2) * X - self.m_B * self.h_cg * self._pitch_lever(phi)
        return GRAVITY * (jnp.cos(angle) * vertical + jnp.sin(angle) * along)

    def suspension_compression(self, q):
        _, Z, phi, Z1, Z2 = q
        p = self._pitch_lever(phi)
        return jnp.stack([Z1 - (Z + self.a * p), Z2 - (Z - self.b * p)])

    def wheel_heights(self, q):
        return jnp.stack([q[3], q[4]])

    def contact_offsets(self):
        return jnp.stack([self.a, -self.b])

    def suspension_rates(self):
        return jnp.stack([self.c_s1, self.c_s2])

    def suspension_damping(self):
        return jnp.stack([self.mu_s1, self.mu_s2])

    def tire_rates(self):
        return jnp.stack([self.c_w1, self.c_w2])

    def tire_damping(self):
        return jnp.stack([self.mu_w1, self.mu_w2])

    def wheel_radius(self):
        return self.r

    def rolling_resistance(self):
        return jnp.stack([self.f_k1, self.f_k2])

    def drag(self):
        return self.drag_area

    def positive_parameters(self):
        names = ("m_B", "J_YB", "m1", "m2", "a", "b", "c_w1", "c_w2", "r")
        return {n: getattr(self, n) for n in names}
