"""`rigid-vehicle`: a planar two-axle vehicle with slip tires and load transfer (seed 003;
models-underground.md).

Coordinates `q = (x, y, psi, phi_f, phi_r)`: the CoG's position in the road plane [m] (x along
the grade's fall line), the yaw angle [rad] (counter-clockwise from x) and the front and rear
axles' wheel spin angles [rad]. The seed's one-body planar dynamics in global coordinates, with
its body-frame velocity `V = (x' cos psi + y' sin psi) i + (-x' sin psi + y' cos psi) j`, plus
the wheels:

    T  = 1/2 m (x'^2 + y'^2) + 1/2 I_z psi'^2 + 1/2 I_w_f phi_f'^2 + 1/2 I_w_r phi_r'^2
    Pi = m g sin(theta) x                         (theta = atan(grade), uphill along +x)
    D  = 0
    Q  = tire forces at the contacts by virtual power, plus the drive torques on the wheels.

Each axle is a bicycle-model tire pair at the axle centre, steered by `delta_f` (front) and
`delta_r` (rear: `-delta_f` for all-wheel steering, 0 otherwise). Its contact-patch velocity is
the axle centre's velocity minus the rim speed along the wheel's heading, `v_c = v_P - R_w phi' e`,
so one virtual power `F . v_c(q, q')` gives both the force on the body and the reaction torque
`-F_x R_w` on the wheel: `Q = d(F . v_c) / dq'` with F held fixed (one `jax.vjp`). The forces
come from the slips (`jaxhaul._force.slip_tire`: linear up to mu N, or the brush/Fiala model;
combined slip), with each axle's two wheels at the axle-centre slip and their normal loads split
by the lateral load transfer.

Normal loads: static by the lever rule on the grade, `N_f = m g cos(theta) (L - a) / L`, then
the quasi-static load transfer by the moment balances about the contact lines, from the tire
forces of a first pass at the static loads (one fixed-point step):

    N_f = m g cos(theta) (L - a) / L - h_cg F_x / L,    N_r = m g cos(theta) - N_f
    Delta N_axle = share_axle h_cg F_y / track          (outer wheel +, inner wheel -)

with `F_x`, `F_y` the total tire force along and across the body (the seed's moment balance with
its 1/L restored; `share_axle`: the axle's static load share, i.e. roll stiffness in proportion to
load). Rolling resistance is a moment `-f_r N R_w` on each axle's wheels against their spin
(smoothed below `V_MIN` rim speed), so a free-rolling wheel is held back by a slip force `f_r N`.

Inputs: the steer angle ramps smoothly from 0 to `steer` [rad] over `steer_time` [s]
(`planar.smooth_ramp`), and a drive torque `drive_torque` [N m], split `drive_split_front` to
the front axle.
"""

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._force.slip_tire import V_MIN, check_tire_model, slip_forces, slips
from .._mechanics.system import AbstractLagrangianSystem
from .derived import G
from .planar import left_normal, smooth_ramp

RIGID_STEERING = ("ackerman", "all-wheel")


def _f(x):
    return jnp.asarray(x, dtype=float)


def _check_steering(kind: str) -> str:
    """`kind`, with "ackermann" (the geometry's name, after Rudolph Ackermann) taken as the
    contract's spelling "ackerman"."""
    kind = "ackerman" if kind == "ackermann" else kind
    if kind not in RIGID_STEERING:
        raise ValueError(f"steering must be one of {RIGID_STEERING} for a rigid vehicle (use "
                         f"articulated-vehicle for articulated steering); got {kind!r}")  # fmt: skip
    return kind


def rotation(angle):
    """2x2 rotation by `angle` [rad] (body or wheel frame -> road frame)."""
    c, s = jnp.cos(angle), jnp.sin(angle)
    return jnp.stack([jnp.stack([c, -s]), jnp.stack([s, c])])


class RigidVehicle(AbstractLagrangianSystem):
    """Planar two-axle vehicle: yaw, sideslip, wheel spin; tire forces from slip.

    Defaults: a 20 t rigid-frame underground truck (front steer) on a level hard road; it
    understeers (2.0 deg/g).

    **Attributes:**

    - `m` [kg], `I_z` [kg m^2]: mass and yaw inertia about the CoG.
    - `L` [m]: wheelbase; `a` [m]: CoG to front axle; `h_cg` [m]: CoG height; `track` [m].
    - `C_alpha_f`, `C_alpha_r` [N/rad]: cornering stiffness of each axle (both wheels).
    - `C_l_f`, `C_l_r` [N per unit slip]: longitudinal slip stiffness of each axle.
    - `mu` [-]: tire-road friction; `rolling_resistance` [-]: `R_x = f_r N`.
    - `R_w` [m]: rolling radius; `I_w_f`, `I_w_r` [kg m^2]: spin inertia of each axle's wheels
      (with the driveline's inertia referred to the wheels on driven axles).
    - `grade` [-]: rise over run along +x.
    - `steer` [rad]: front steer angle held after `steer_time` [s] (positive: turn left).
    - `drive_torque` [N m]: total wheel torque; `drive_split_front` [-]: its front share.
    - `steering`: "ackerman" (front axle steers; "ackermann" accepted) or "all-wheel" (rear
      steers by `-steer`).
    - `tire_model`: "linear" (to the friction limit) or "fiala" (brush).
    """

    # design parameter -> (unit, description): `jaxhaul list --json`, result files' units
    parameter_info: ClassVar[dict[str, tuple[str, str]]] = {
        "m": ("kg", "mass"), "I_z": ("kg m^2", "yaw inertia about the centre of mass"),
        "L": ("m", "wheelbase"), "a": ("m", "centre of mass to front axle"),
        "h_cg": ("m", "centre-of-mass height"), "track": ("m", "track width"),
        "C_alpha_f": ("N/rad", "front axle cornering stiffness (both wheels)"),
        "C_alpha_r": ("N/rad", "rear axle cornering stiffness (both wheels)"),
        "C_l_f": ("N", "front axle longitudinal slip stiffness (per unit slip)"),
        "C_l_r": ("N", "rear axle longitudinal slip stiffness (per unit slip)"),
        "mu": ("1", "tire-road friction coefficient"),
        "rolling_resistance": ("1", "rolling-resistance coefficient"),
        "R_w": ("m", "wheel rolling radius"),
        "I_w_f": ("kg m^2", "front axle wheels' spin inertia"),
        "I_w_r": ("kg m^2", "rear axle wheels' spin inertia"),
        "grade": ("1", "grade, rise over run along +x"),
        "steer": ("rad", "front steer angle held after steer_time (positive: turn left)"),
        "steer_time": ("s", "time to reach the steer angle"),
        "drive_torque": ("N m", "total wheel torque"),
        "drive_split_front": ("1", "front share of the drive torque"),
    }  # fmt: skip

    m: Float[Array, ""] = eqx.field(converter=_f, default=20000.0)
    I_z: Float[Array, ""] = eqx.field(converter=_f, default=1.0e5)
    L: Float[Array, ""] = eqx.field(converter=_f, default=3.5)
    a: Float[Array, ""] = eqx.field(converter=_f, default=1.5)
    h_cg: Float[Array, ""] = eqx.field(converter=_f, default=1.0)
    track: Float[Array, ""] = eqx.field(converter=_f, default=2.0)
    C_alpha_f: Float[Array, ""] = eqx.field(converter=_f, default=6.4e5)
    C_alpha_r: Float[Array, ""] = eqx.field(converter=_f, default=6.0e5)
    C_l_f: Float[Array, ""] = eqx.field(converter=_f, default=1.1e6)
    C_l_r: Float[Array, ""] = eqx.field(converter=_f, default=0.85e6)
    mu: Float[Array, ""] = eqx.field(converter=_f, default=0.6)
    rolling_resistance: Float[Array, ""] = eqx.field(converter=_f, default=0.03)
    R_w: Float[Array, ""] = eqx.field(converter=_f, default=0.7)
    I_w_f: Float[Array, ""] = eqx.field(converter=_f, default=200.0)
    I_w_r: Float[Array, ""] = eqx.field(converter=_f, default=300.0)
    grade: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    steer: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    steer_time: Float[Array, ""] = eqx.field(converter=_f, default=1.0)
    drive_torque: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    drive_split_front: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    steering: str = eqx.field(static=True, default="ackerman", converter=_check_steering)
    tire_model: str = eqx.field(static=True, default="fiala", converter=check_tire_model)

    coordinate_names: ClassVar[tuple[str, ...]] = ("x", "y", "psi", "phi_f", "phi_r")
    coordinate_units: ClassVar[tuple[str, ...]] = ("m", "m", "rad", "rad", "rad")

    @property
    def b(self):
        """CoG to rear axle [m]."""
        return self.L - self.a

    @property
    def theta(self):
        return jnp.arctan(self.grade)

    def kinetic_energy(self, t, q, qd):
        return 0.5 * (self.m * (qd[0] ** 2 + qd[1] ** 2) + self.I_z * qd[2] ** 2
                      + self.I_w_f * qd[3] ** 2 + self.I_w_r * qd[4] ** 2)  # fmt: skip

    def potential_energy(self, t, q):
        return self.m * G * jnp.sin(self.theta) * q[0]

    def dissipation(self, t, q, qd):
        return jnp.zeros((), dtype=qd.dtype)

    def has_constant_mass_matrix(self) -> bool:
        return True

    def steer_angles(self, t):
        """(delta_f, delta_r) [rad] at time t."""
        delta = self.steer * smooth_ramp(t, self.steer_time)
        return delta, (-delta if self.steering == "all-wheel" else jnp.zeros_like(delta))

    def static_axle_loads(self):
        """(N_f, N_r) [N] at rest on the grade (lever rule)."""
        weight = self.m * G * jnp.cos(self.theta)
        return weight * self.b / self.L, weight * self.a / self.L

    def _contact_velocities(self, t, q, qd):
        """Contact-patch slip velocities in the road frame, shape (2, 2) (front, rear), and the
        wheel headings (2,)."""
        psi = q[2]
        delta_f, delta_r = self.steer_angles(t)
        headings = jnp.stack([psi + delta_f, psi + delta_r])
        arms = jnp.stack([self.a, -self.b])  # axle centres along the body x axis
        left = left_normal(psi)
        centre = qd[:2][None, :] + (qd[2] * arms)[:, None] * left[None, :]
        wheel_x = jnp.stack([jnp.cos(headings), jnp.sin(headings)], axis=-1)  # (2, 2)
        rim = self.R_w * qd[3:5]
        return centre - rim[:, None] * wheel_x, centre, headings

    def tire_forces(self, t, q, qd):
        """Tire forces in the road frame, shape (2, 2) (front, rear axle), the normal loads
        (2,) and the slips (s_x, s_y) per axle, after the load-transfer pass."""
        _, centre, headings = self._contact_velocities(t, q, qd)
        # wheel-frame velocities of the axle centres and the rim speeds
        rot = jax.vmap(rotation)(headings)  # (2, 2, 2): wheel -> road
        v_wheel = jnp.einsum("kji,kj->ki", rot, centre)  # road -> wheel frame
        s_x, s_y = slips(v_wheel[:, 0], v_wheel[:, 1], self.R_w * qd[3:5])
        n_f0, n_r0 = self.static_axle_loads()
        static = jnp.stack([n_f0, n_r0])
        share = static / (n_f0 + n_r0)
        c_x = jnp.stack([self.C_l_f, self.C_l_r])
        c_y = jnp.stack([self.C_alpha_f, self.C_alpha_r])

        def axle_forces(normal, lateral_transfer):
            """Wheel-frame forces (2 axles, 2 components) at axle loads `normal` with
            `lateral_transfer` [N] moved to the outer wheel of each axle."""
            total = []
            for side in (-1.0, 1.0):
                n_wheel = 0.5 * normal + side * lateral_transfer
                fx, fy = slip_forces(s_x, s_y, n_wheel, 0.5 * c_x, 0.5 * c_y, self.mu,
                                     self.tire_model)  # fmt: skip
                total.append(jnp.stack([fx, fy], axis=-1))
            return total[0] + total[1]

        def body_totals(force_wheel):
            road = jnp.einsum("kij,kj->ki", rot, force_wheel)
            body = rotation(q[2]).T @ road.sum(axis=0)
            return road, body

        _, first = body_totals(axle_forces(static, jnp.zeros(2)))
        n_f = n_f0 - self.h_cg * first[0] / self.L
        normal = jnp.stack([n_f, n_f0 + n_r0 - n_f])
        transfer = share * self.h_cg * first[1] / self.track
        road, _ = body_totals(axle_forces(normal, transfer))
        return road, normal, (s_x, s_y)

    def generalized_forces(self, t, q, qd):
        force, normal, _ = self.tire_forces(t, q, qd)

        def contact_velocity(rates):
            return self._contact_velocities(t, q, rates)[0]

        _, pullback = jax.vjp(contact_velocity, qd)
        (q_tires,) = pullback(force)
        torque = self.drive_torque * jnp.stack([self.drive_split_front,
                                                1.0 - self.drive_split_front])  # fmt: skip
        rim = self.R_w * qd[3:5]
        rolling = -self.rolling_resistance * normal * self.R_w * rim / jnp.sqrt(rim**2 + V_MIN**2)
        return q_tires + jnp.concatenate([jnp.zeros(3, dtype=qd.dtype), torque + rolling])

    def positive_parameters(self):
        return {"m": self.m, "I_z": self.I_z, "L": self.L, "h_cg": self.h_cg,
                "track": self.track, "C_alpha_f": self.C_alpha_f, "C_alpha_r": self.C_alpha_r,
                "C_l_f": self.C_l_f, "C_l_r": self.C_l_r, "mu": self.mu, "R_w": self.R_w,
                "I_w_f": self.I_w_f, "I_w_r": self.I_w_r}  # fmt: skip
