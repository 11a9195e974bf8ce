"""`wheelset`: a single conical wheelset held by lateral and yaw springs, on linear creep
(models-rail.md; Wickens, Fundamentals of Rail Vehicle Dynamics, 2003, ch. 2).

Coordinates `q = (y, psi)`: lateral displacement [m] (to the left) and yaw [rad] of the wheelset
running at the constant speed `V` along the track. The Lagrangian parts:

    T  = 1/2 m y'^2 + 1/2 I psi'^2
    Pi = 1/2 k_y y^2 + 1/2 k_psi psi^2
    D  = 0
    Q  = the creep forces at the two contacts, by virtual work.

Creepages (slip velocity over V) at the left (+l0) and right (-l0) contact, with the conical
tread's rolling radii `r0 +- gamma y` and the wheelset's spin `V / r0`:

    longitudinal: xi_x = -+(l0 psi' / V + gamma y / r0)       lateral: xi_y = y' / V - psi

Kalker's linear theory gives the creep forces `F_x = -f11 xi_x`, `F_y = -f22 xi_y` on each wheel
(spin creep and gravitational stiffness left out). The contact points' virtual displacements
`(dx, dy) = (-+l0 dpsi, dy)` map them to `Q = (F_yL + F_yR, -l0 F_xL + l0 F_xR)`, which gives the
equations of the spec with no term written by hand:

    m y'' + (2 f22 / V) y' - 2 f22 psi + k_y y = 0
    I psi'' + (2 f11 l0^2 / V) psi' + (2 f11 l0 gamma / r0) y + k_psi psi = 0
"""

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._mechanics.system import AbstractLagrangianSystem


def _f(x):
    return jnp.asarray(x, dtype=float)


class Wheelset(AbstractLagrangianSystem):
    """A conical wheelset on linear creep, held by a lateral and a yaw spring.

    Defaults: a mine-locomotive wheelset on 900 mm gauge (680 mm wheels, 1:20 cones).

    **Attributes:**

    - `m` [kg], `I` [kg m^2]: mass and yaw inertia.
    - `r0` [m]: centred rolling radius; `l0` [m]: half the contact-point distance (about half
      the gauge); `gamma` [-]: equivalent conicity.
    - `k_y` [N/m], `k_psi` [N m/rad]: lateral and yaw stiffness of the guidance.
    - `f11`, `f22` [N]: Kalker's longitudinal and lateral creep coefficients per wheel.
    - `speed` [m/s]: forward speed V (> 0).
    """

    # design parameter -> (unit, description): `jaxhaul list --json`, result files' units
    parameter_info: ClassVar[dict[str, tuple[str, str]]] = {
        "m": ("kg", "wheelset mass"), "I": ("kg m^2", "wheelset yaw inertia"),
        "r0": ("m", "centred rolling radius"),
        "l0": ("m", "half the contact-point distance (about half the gauge)"),
        "gamma": ("1", "equivalent conicity"),
        "k_y": ("N/m", "lateral stiffness of the guidance"),
        "k_psi": ("N m/rad", "yaw stiffness of the guidance"),
        "f11": ("N", "Kalker longitudinal creep coefficient per wheel"),
        "f22": ("N", "Kalker lateral creep coefficient per wheel"),
    }  # fmt: skip

    m: Float[Array, ""] = eqx.field(converter=_f, default=1250.0)
    I: Float[Array, ""] = eqx.field(converter=_f, default=700.0)  # noqa: E741
    r0: Float[Array, ""] = eqx.field(converter=_f, default=0.34)
    l0: Float[Array, ""] = eqx.field(converter=_f, default=0.45)
    gamma: Float[Array, ""] = eqx.field(converter=_f, default=0.05)
    k_y: Float[Array, ""] = eqx.field(converter=_f, default=5.0e5)
    k_psi: Float[Array, ""] = eqx.field(converter=_f, default=1.0e6)
    f11: Float[Array, ""] = eqx.field(converter=_f, default=6.0e6)
    f22: Float[Array, ""] = eqx.field(converter=_f, default=6.0e6)
    speed: Float[Array, ""] = eqx.field(converter=_f, default=10.0)

    coordinate_names: ClassVar[tuple[str, ...]] = ("y", "psi")
    coordinate_units: ClassVar[tuple[str, ...]] = ("m", "rad")

    def kinetic_energy(self, t, q, qd):
        return 0.5 * (self.m * qd[0] ** 2 + self.I * qd[1] ** 2)

    def potential_energy(self, t, q):
        return 0.5 * (self.k_y * q[0] ** 2 + self.k_psi * q[1] ** 2)

    def dissipation(self, t, q, qd):
        return jnp.zeros((), dtype=qd.dtype)

    def has_constant_mass_matrix(self) -> bool:
        return True

    def creepages(self, q, qd):
        """(xi_x, xi_y), each (2,) for the (left, right) contact."""
        rolling = self.l0 * qd[1] / self.speed + self.gamma * q[0] / self.r0
        lateral = qd[0] / self.speed - q[1]
        return jnp.stack([-rolling, rolling]), jnp.stack([lateral, lateral])

    def creep_forces(self, q, qd):
        """Creep forces on the wheels [N], shape (2, 2): rows (left, right), columns (x, y)."""
        xi_x, xi_y = self.creepages(q, qd)
        return jnp.stack([-self.f11 * xi_x, -self.f22 * xi_y], axis=-1)

    def contact_displacements(self, q):
        """Contact-point displacements (x, y) [m] of (left, right) for small yaw: the
        Jacobian of these w.r.t. q maps the creep forces to Q."""
        return jnp.stack([jnp.stack([-self.l0 * q[1], q[0]]), jnp.stack([self.l0 * q[1], q[0]])])

    def generalized_forces(self, t, q, qd):
        jacobian = jax.jacfwd(self.contact_displacements)(q)  # (2, 2, n_dof)
        return jnp.einsum("kin,ki->n", jacobian, self.creep_forces(q, qd))


def critical_speed_closed_form(m, I, r0, l0, gamma, k_y, k_psi, f11, f22):  # noqa: E741
    """Critical speed [m/s] of the restrained wheelset from the Routh-Hurwitz condition (NaN
    where it is stable at every speed). The characteristic polynomial of the two equations is
    `(m s^2 + c_y s + k_y)(I s^2 + c_psi s + k_psi) + 4 f11 f22 l0 gamma / r0` with
    `c_y = 2 f22 / V`, `c_psi = 2 f11 l0^2 / V`; with `u = 1 / V`, `alpha = 2 f22`,
    `beta = 2 f11 l0^2` its coefficients are `a4 = m I`, `a3 = u A`, `a2 = B + u^2 alpha beta`,
    `a1 = u C`, `a0 = D` (`A = m beta + I alpha`, `B = m k_psi + I k_y`,
    `C = alpha k_psi + beta k_y`, `D = k_y k_psi + 4 f11 f22 l0 gamma / r0`). All are positive,
    so the quartic is Hurwitz iff `H3 = a3 a2 a1 - a1^2 a4 - a3^2 a0 > 0`, i.e.
    `u^2 [A C (B + u^2 alpha beta) - C^2 m I - A^2 D] > 0`, which fails for
    `u^2 < (C^2 m I + A^2 D - A B C) / (A C alpha beta)`: `V_crit = sqrt(A C alpha beta /
    (C^2 m I + A^2 D - A B C))` when the denominator is positive."""
    alpha, beta = 2.0 * f22, 2.0 * f11 * l0**2
    A, B = m * beta + I * alpha, m * k_psi + I * k_y
    C, D = alpha * k_psi + beta * k_y, k_y * k_psi + 4.0 * f11 * f22 * l0 * gamma / r0
    den = C**2 * m * I + A**2 * D - A * B * C
    return jnp.where(den > 0, jnp.sqrt(A * C * alpha * beta / jnp.where(den > 0, den, 1.0)),
                     jnp.nan)  # fmt: skip


def klingel_wavelength(r0, l0, gamma):
    """Kinematic hunting wavelength of a free conical wheelset [m]: `2 pi sqrt(r0 l0 / gamma)`
    (Klingel 1883)."""
    return 2.0 * jnp.pi * jnp.sqrt(r0 * l0 / gamma)
