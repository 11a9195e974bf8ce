"""Spatial dump truck, 8 coordinates (seed 000 eq. 3-5, 7; seed 001 eq. 1-3; models-ride.md)."""

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._force.tire import check_contact
from .base import GRAVITY, SEED000_TRUCK_ALIASES, check_kinematics, AbstractTruck
from .planar_truck import pitch_rate_of_body_x, truck_longitudinal_mass


def _f(x):
    return jnp.asarray(x, dtype=float)


_SIDE = np.array([1.0, -1.0, 1.0, -1.0])  # FL, FR, RL, RR: +1 left, -1 right


class SpatialDumpTruck(AbstractTruck):
    """Body (heave, pitch, roll) on front and rear axles (heave, roll), moving along X.

    Coordinates `(X, Z, phi, psi, Z1, Z2, phi1, phi2)` [m, m, rad, rad, m, m, rad, rad]; pitch
    nose-up, roll left side up. Corners FL, FR, RL, RR; suspension and tire parameters are per
    corner (`c_s1` is each front corner's spring). Kinematics "small-angle": body corner height
    Z + l phi + e (d/2) psi, axle corner Z_i + e (d/2) phi_i (as the seeds write them); "exact":
    the body rolled by psi then pitched by phi about fixed axes,
    Z + l sin(phi) + e (d/2) cos(phi) sin(psi), and axle corner Z_i + e (d/2) sin(phi_i).
    Defaults: the planar truck's, with per-corner values half the per-axle ones, track 4.2 m.

    **Attributes:**

    - those of `PlanarDumpTruck`, with suspension and tire values per corner;
    - `J_XB` [kg m^2]: body roll inertia; `J_X1`, `J_X2` [kg m^2]: axle roll inertias;
    - `d` [m]: track width;
    - `h_cg` [m]: body centre-of-mass height over the road-level point X, as in
      `PlanarDumpTruck` (pitch load transfer; roll is not coupled to it).
    """

    # design parameter -> (unit, description): `jaxhaul list --json`, result files' units
    # descriptive names a config may use instead (docs/models.md)
    parameter_aliases: ClassVar[dict[str, str]] = SEED000_TRUCK_ALIASES
    parameter_info: ClassVar[dict[str, tuple[str, str]]] = {
        "m_B": ("kg", "body (sprung) mass"),
        "J_YB": ("kg m^2", "body pitch inertia"),
        "J_XB": ("kg m^2", "body roll inertia"),
        "J_X1": ("kg m^2", "front axle roll inertia"),
        "J_X2": ("kg m^2", "rear axle roll inertia"),
        "d": ("m", "track width"),
        "m1": ("kg", "front axle (unsprung) mass"),
        "m2": ("kg", "rear axle (unsprung) mass"),
        "a": ("m", "body centre of mass to front axle"),
        "b": ("m", "body centre of mass to rear axle"),
        "c_s1": ("N/m", "front suspension stiffness (per corner)"),
        "c_s2": ("N/m", "rear suspension stiffness (per corner)"),
        "mu_s1": ("N s/m", "front suspension damping (per corner)"),
        "mu_s2": ("N s/m", "rear suspension damping (per corner)"),
        "c_w1": ("N/m", "front tire stiffness (per corner)"),
        "c_w2": ("N/m", "rear tire stiffness (per corner)"),
        "mu_w1": ("N s/m", "front tire damping (per corner)"),
        "mu_w2": ("N s/m", "rear tire damping (per corner)"),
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
    J_XB: Float[Array, ""] = eqx.field(converter=_f, default=1.5e5)
    m1: Float[Array, ""] = eqx.field(converter=_f, default=4.0e3)
    m2: Float[Array, ""] = eqx.field(converter=_f, default=8.0e3)
    J_X1: Float[Array, ""] = eqx.field(converter=_f, default=6.0e3)
    J_X2: Float[Array, ""] = eqx.field(converter=_f, default=1.2e4)
    a: Float[Array, ""] = eqx.field(converter=_f, default=2.0)
    b: Float[Array, ""] = eqx.field(converter=_f, default=2.5)
    d: Float[Array, ""] = eqx.field(converter=_f, default=4.2)
    c_s1: Float[Array, ""] = eqx.field(converter=_f, default=6.0e5)
    c_s2: Float[Array, ""] = eqx.field(converter=_f, default=1.2e6)
    mu_s1: Float[Array, ""] = eqx.field(converter=_f, default=3.0e4)
    mu_s2: Float[Array, ""] = eqx.field(converter=_f, default=6.0e4)
    c_w1: Float[Array, ""] = eqx.field(converter=_f, default=2.0e6)
    c_w2: Float[Array, ""] = eqx.field(converter=_f, default=4.0e6)
    mu_w1: Float[Array, ""] = eqx.field(converter=_f, default=5.0e3)
    mu_w2: Float[Array, ""] = eqx.field(converter=_f, default=1.0e4)
    r: Float[Array, ""] = eqx.field(converter=_f, default=1.35)
    J1: Float[Array, ""] = eqx.field(converter=_f, default=4.0e3)
    J2: Float[Array, ""] = eqx.field(converter=_f, default=8.0e3)
    f_k1: Float[Array, ""] = eqx.field(converter=_f, default=0.02)
    f_k2: Float[Array, ""] = eqx.field(converter=_f, default=0.02)
    drag_area: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    h_cg: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    tire_contact: str = eqx.field(static=True, default="unilateral", converter=check_contact)
    kinematics: str = eqx.field(static=True, default="small-angle", converter=check_kinematics)

    coordinate_names: ClassVar[tuple[str, ...]] = (
        "X", "Z", "phi", "psi", "Z1", "Z2", "phi1", "phi2",
    )  # fmt: skip
    coordinate_units: ClassVar[tuple[str, ...]] = ("m", "m", "rad", "rad", "m", "m", "rad", "rad")
    tire_names: ClassVar[tuple[str, ...]] = ("FL", "FR", "RL", "RR")
    suspension_names: ClassVar[tuple[str, ...]] = ("FL", "FR", "RL", "RR")
    tire_sides: ClassVar[tuple[int, ...]] = (1, -1, 1, -1)
    body_heave: ClassVar[str] = "Z"
    longitudinal: ClassVar[str | None] = "X"

    def longitudinal_mass(self):
        """M_X [kg] (`truck_longitudinal_mass`)."""
        return truck_longitudinal_mass(self)

    def has_constant_mass_matrix(self):
        return self.kinematics == "small-angle"

    def kinetic_energy(self, q, qd):
        body_xd = qd[0] + pitch_rate_of_body_x(self, q[2], qd[2])
        rolling = self.m1 + self.m2 + (self.J1 + self.J2) / self.r**2
        inertia = jnp.stack([
            self.m_B, self.J_YB, self.J_XB, self.m1, self.m2, self.J_X1, self.J_X2,
        ])  # fmt: skip
        return 0.5 * (self.m_B * body_xd**2 + rolling * qd[0] ** 2 + jnp.sum(inertia * qd[1:] ** 2))

    def gravity_potential(self, q, angle):
        vertical = self.m_B * q[1] + self.m1 * q[4] + self.m2 * q[5]
        lever = q[2] if self.kinematics == "small-angle" else jnp.sin(q[2])
        along = (self.m_B + self.m1 + self.m2) * q[0] - self.m_B * self.h_cg * lever
        return GRAVITY * (jnp.cos(angle) * vertical + jnp.sin(angle) * along)

    def _body_corners(self, q):
        _, Z, phi, psi = q[:4]
        lever = jnp.stack([self.a, self.a, -self.b, -self.b])
        half = 0.5 * self.d * _SIDE
        if self.kinematics == "small-angle":
            return Z + lever * phi + half * psi
        return Z + lever * jnp.sin(phi) + half * jnp.cos(phi) * jnp.sin(psi)

    def wheel_heights(self, q):
        Z1, Z2, phi1, phi2 = q[4:]
        heave = jnp.stack([Z1, Z1, Z2, Z2])
        roll = jnp.stack([phi1, phi1, phi2, phi2])
        if self.kinematics == "exact":
            roll = jnp.sin(roll)
        return heave + 0.5 * self.d * _SIDE * roll

    def suspension_compression(self, q):
        return self.wheel_heights(q) - self._body_corners(q)

    def contact_offsets(self):
        return jnp.stack([self.a, self.a, -self.b, -self.b])

    def suspension_rates(self):
        return jnp.stack([self.c_s1, self.c_s1, self.c_s2, self.c_s2])

    def suspension_damping(self):
        return jnp.stack([self.mu_s1, self.mu_s1, self.mu_s2, self.mu_s2])

    def tire_rates(self):
        return jnp.stack([self.c_w1, self.c_w1, self.c_w2, self.c_w2])

    def tire_damping(self):
        return jnp.stack([self.mu_w1, self.mu_w1, self.mu_w2, self.mu_w2])

    def wheel_radius(self):
        return self.r

    def rolling_resistance(self):
        return jnp.stack([self.f_k1, self.f_k1, self.f_k2, self.f_k2])

    def drag(self):
        return self.drag_area

    def positive_parameters(self):
        names = ("m_B", "J_YB", "J_XB", "m1", "m2", "J_X1", "J_X2", "a", "b", "d", "c_w1",
                 "c_w2", "r")  # fmt: skip
        return {n: getattr(self, n) for n in names}
