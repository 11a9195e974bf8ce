"""The seed-002 car: front-wheel drive, drivetrain, no-slip contacts, adaptive suspension.

Planar model after Dubrovskiy et al. (Machines 2021, eq. 1-4; models-adaptive-car.md). Twelve
coordinates, the ten of the paper and two redundant ones, with two velocity-level constraints
solved by Lagrange multipliers (`jaxhaul.AbstractConstrainedSystem`) and friction-limited
contact at the tires:

    q = (X, Z, theta, eta1, eta2, phi_dv, phi_sts, phi_kp, phi_g, phi_k1, phi_N1, phi_N2)

- X along the road (uphill positive on a grade), Z and the unsprung eta1, eta2 normal to it, up;
  theta body pitch (nose down positive, small-angle kinematics as the seed writes them).
- The drivetrain: phi_dv engine flywheel (J_dv), phi_sts clutch disc and gearbox input (J_sts),
  phi_kp gearbox driven parts (J_kp), phi_g from the synchroniser to the driven wheels (J_g),
  phi_k1 driven (front) wheel rims (J_k1).
- Redundant: phi_N1 the front tire's tread and contact patch (J_N1), joined to the rim by the
  tire's angular stiffness C_phi1; phi_N2 the rear (rolling) wheels (J_k2).

Constraints (rows of A q' = 0; multipliers in N m):
    clutch locked: phi_sts' − phi_dv' = 0
    gearbox:       phi_kp' − i_k phi_g' = 0   (i_k: overall ratio, engine side over wheel side)

Contact along the road (`tire_longitudinal_forces`): a regularised slip law, not the seed's
no-slip constraint (which held a wheel in the air to the road). With the slip velocity
v_s = r phi_N' − X' of each tire's contact patch and the slip ratio κ = v_s / sqrt(X'² + v₀²),
the road pushes each tire forward with F_x = mu_road N tanh(slip_stiffness κ / mu_road): a
linear brush at small slip (F_x ≈ slip_stiffness N κ), sliding at |F_x| → mu_road N, and
F_x = 0 exactly when N = 0 (a wheel in the air). Smooth in the state, so gradients are finite;
its power −F_x v_s ≤ 0 is the slip dissipation. Why not a switched stick/slip constraint: the
slip law needs no events beyond the tires' contact ones, and a tire does creep (1-2 % at
cruise traction) rather than stick.

Elements: torsional sections TP1 (phi_sts to phi_kp, C_TP1, K_TP1) and TP2 (phi_g to phi_k1,
C_TP2, K_TP2); progressive suspension springs with stops and adaptive dampers per axle; dry
friction in the suspension; unilateral tires (normal stiffness and damping per axle); engine
torque M_dv = throttle x curve(engine speed); transmission friction torques M_tr1 (engine side),
M_tr2 (wheel side); rolling resistance f N r at each wheel; air drag; grade. Sign functions of
friction and rolling resistance are tanh(v / width), with their widths stated.
"""

import dataclasses
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float

from .._force.suspension import (
    adaptive_damper_force, check_damper_law, damper_control, dry_friction_force,
    progressive_spring_energy, torsional_energy,
)  # fmt: skip
from .._force.tire import (
    check_contact, contact_guard, tire_damper_force, tire_elastic_energy, tire_force,
)  # fmt: skip
from .._mechanics.constraints import AbstractConstrainedSystem
from .._mechanics.virtual_work import deflection_jacobians, deflection_rate, virtual_work
from .._road.base import Road
from .base import AIR_DENSITY, GRAVITY

SIGN_WIDTH = 0.01  # [m/s or rad/s]: regularisation of the friction and rolling-resistance signs

# 2.0 TSI-class torque curve [rpm, N m] (VW Passat CC 2.0 TSI: 280 N m from 1700 to 5000 rpm)
ENGINE_RPM = (0.0, 800.0, 1500.0, 1700.0, 5000.0, 6000.0, 6500.0, 7000.0)
ENGINE_TORQUE = (0.0, 150.0, 250.0, 280.0, 280.0, 240.0, 200.0, 0.0)


def _f(x):
    return jnp.asarray(x, dtype=float)


class AdaptiveCar(eqx.Module):
    """Design parameters of the seed-002 car (SI). Defaults: a VW Passat CC-class front-wheel-drive
    saloon, whole car in the pitch plane (each axle's two wheels lumped); sources and reasoning
    in docs/adaptive_car.md.

    Masses and geometry: `M_p` sprung mass, `J_theta` its pitch inertia, `M1`, `M2` unsprung
    masses front and rear, `L1`, `L2` CoG to front and rear axle, `r` rolling radius.
    Suspension per axle i = 1, 2: `k_si` spring rate, `k_s3i` progression [N/m³],
    `bump_clearance`, `bump_rate` (stops, from the spring-free length), `c_si` damping (the soft
    end of an adaptive damper), `c_maxi` its hard end, `friction_i` dry friction [N].
    Tires: `k_ti`, `c_ti` normal stiffness and damping, `C_phi1` front angular stiffness [N m/rad],
    `f_roll` rolling-resistance coefficient. Drivetrain: `J_dv`, `J_sts`, `J_kp`, `J_g`, `J_k1`,
    `J_N1`, `J_k2` [kg m²], `i_k` overall gear ratio, `C_TP1`, `K_TP1`, `C_TP2`, `K_TP2`
    [N m/rad, N m s/rad], `M_tr1`, `M_tr2` friction torques [N m]. `drag_area` C_d A [m²].
    Contact along the road: `mu_road` friction coefficient, `slip_stiffness` (F_x / N per unit
    slip ratio; 15: a passenger-car tire's C_x of about 15 F_z), `slip_speed_floor` [m/s].
    """

    # design parameter -> (unit, description): `jaxhaul list --json`, result files' units
    # descriptive names a config may use instead (the same words in every ride model)
    parameter_aliases: ClassVar[dict[str, str]] = {
        "suspension_stiffness_front": "k_s1", "suspension_stiffness_rear": "k_s2",
        "suspension_damping_front": "c_s1", "suspension_damping_rear": "c_s2",
        "tire_stiffness_front": "k_t1", "tire_stiffness_rear": "k_t2",
        "tire_damping_front": "c_t1", "tire_damping_rear": "c_t2",
    }  # fmt: skip
    parameter_info: ClassVar[dict[str, tuple[str, str]]] = {
        "M_p": ("kg", "sprung mass"), "J_theta": ("kg m^2", "sprung mass pitch inertia"),
        "M1": ("kg", "front unsprung mass"), "M2": ("kg", "rear unsprung mass"),
        "L1": ("m", "centre of mass to front axle"), "L2": ("m", "centre of mass to rear axle"),
        "r": ("m", "wheel rolling radius"),
        "k_s1": ("N/m", "front suspension spring rate (per axle)"),
        "k_s2": ("N/m", "rear suspension spring rate (per axle)"),
        "k_s31": ("N/m^3", "front spring progression (per axle)"),
        "k_s32": ("N/m^3", "rear spring progression (per axle)"),
        "bump_clearance": ("m", "compression from the spring-free length where the bump stops "
                                "engage (10: none)"),
        "bump_rate": ("N/m", "bump stop stiffness"),
        "c_s1": ("N s/m", "front damping, the soft end of an adaptive damper (per axle)"),
        "c_s2": ("N s/m", "rear damping, the soft end of an adaptive damper (per axle)"),
        "c_max1": ("N s/m", "front adaptive damper's hard end (per axle)"),
        "c_max2": ("N s/m", "rear adaptive damper's hard end (per axle)"),
        "control_width": ("m/s", "velocity over which the adaptive dampers switch"),
        "friction_1": ("N", "front suspension dry friction (per axle)"),
        "friction_2": ("N", "rear suspension dry friction (per axle)"),
        "k_t1": ("N/m", "front tire normal stiffness (per axle)"),
        "k_t2": ("N/m", "rear tire normal stiffness (per axle)"),
        "c_t1": ("N s/m", "front tire normal damping (per axle)"),
        "c_t2": ("N s/m", "rear tire normal damping (per axle)"),
        "C_phi1": ("N m/rad", "front tire angular stiffness (tread to rim)"),
        "f_roll": ("1", "rolling-resistance coefficient"),
        "J_dv": ("kg m^2", "engine flywheel inertia"),
        "J_sts": ("kg m^2", "clutch disc and gearbox input inertia"),
        "J_kp": ("kg m^2", "gearbox driven parts inertia"),
        "J_g": ("kg m^2", "synchroniser-to-driven-wheels inertia"),
        "J_k1": ("kg m^2", "driven (front) wheel rims inertia"),
        "J_N1": ("kg m^2", "front tire tread and contact patch inertia"),
        "J_k2": ("kg m^2", "rear (rolling) wheels inertia"),
        "i_k": ("1", "overall gear ratio, engine side over wheel side"),
        "C_TP1": ("N m/rad", "torsional stiffness, gearbox input to driven parts"),
        "K_TP1": ("N m s/rad", "torsional damping, gearbox input to driven parts"),
        "C_TP2": ("N m/rad", "torsional stiffness, synchroniser to front rims"),
        "K_TP2": ("N m s/rad", "torsional damping, synchroniser to front rims"),
        "M_tr1": ("N m", "transmission friction torque, engine side"),
        "M_tr2": ("N m", "transmission friction torque, wheel side"),
        "drag_area": ("m^2", "aerodynamic drag area C_d A"),
        "mu_road": ("1", "tire-road friction coefficient (both axles)"),
        "slip_stiffness": ("1", "longitudinal slip stiffness: F_x / N per unit slip ratio at "
                                "small slip"),
        "slip_speed_floor": ("m/s", "v₀ of the slip ratio v_s / sqrt(X'² + v₀²), near rest"),
    }  # fmt: skip

    M_p: Float[Array, ""] = eqx.field(converter=_f, default=1350.0)
    J_theta: Float[Array, ""] = eqx.field(converter=_f, default=2400.0)
    M1: Float[Array, ""] = eqx.field(converter=_f, default=90.0)
    M2: Float[Array, ""] = eqx.field(converter=_f, default=80.0)
    L1: Float[Array, ""] = eqx.field(converter=_f, default=1.05)
    L2: Float[Array, ""] = eqx.field(converter=_f, default=1.66)
    r: Float[Array, ""] = eqx.field(converter=_f, default=0.31)
    k_s1: Float[Array, ""] = eqx.field(converter=_f, default=5.0e4)
    k_s2: Float[Array, ""] = eqx.field(converter=_f, default=4.4e4)
    k_s31: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    k_s32: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    bump_clearance: Float[Array, ""] = eqx.field(converter=_f, default=10.0)
    bump_rate: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    c_s1: Float[Array, ""] = eqx.field(converter=_f, default=4.0e3)
    c_s2: Float[Array, ""] = eqx.field(converter=_f, default=3.6e3)
    c_max1: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    c_max2: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    control_width: Float[Array, ""] = eqx.field(converter=_f, default=0.05)
    friction_1: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    friction_2: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    k_t1: Float[Array, ""] = eqx.field(converter=_f, default=4.6e5)
    k_t2: Float[Array, ""] = eqx.field(converter=_f, default=4.6e5)
    c_t1: Float[Array, ""] = eqx.field(converter=_f, default=200.0)
    c_t2: Float[Array, ""] = eqx.field(converter=_f, default=200.0)
    C_phi1: Float[Array, ""] = eqx.field(converter=_f, default=1.2e5)
    f_roll: Float[Array, ""] = eqx.field(converter=_f, default=0.012)
    J_dv: Float[Array, ""] = eqx.field(converter=_f, default=0.15)
    J_sts: Float[Array, ""] = eqx.field(converter=_f, default=0.02)
    J_kp: Float[Array, ""] = eqx.field(converter=_f, default=0.01)
    J_g: Float[Array, ""] = eqx.field(converter=_f, default=0.1)
    J_k1: Float[Array, ""] = eqx.field(converter=_f, default=1.6)
    J_N1: Float[Array, ""] = eqx.field(converter=_f, default=0.4)
    J_k2: Float[Array, ""] = eqx.field(converter=_f, default=2.0)
    i_k: Float[Array, ""] = eqx.field(converter=_f, default=5.0)
    C_TP1: Float[Array, ""] = eqx.field(converter=_f, default=1.5e3)
    K_TP1: Float[Array, ""] = eqx.field(converter=_f, default=3.0)
    C_TP2: Float[Array, ""] = eqx.field(converter=_f, default=2.0e4)
    K_TP2: Float[Array, ""] = eqx.field(converter=_f, default=40.0)
    M_tr1: Float[Array, ""] = eqx.field(converter=_f, default=5.0)
    M_tr2: Float[Array, ""] = eqx.field(converter=_f, default=10.0)
    drag_area: Float[Array, ""] = eqx.field(converter=_f, default=0.64)
    mu_road: Float[Array, ""] = eqx.field(converter=_f, default=0.8)
    slip_stiffness: Float[Array, ""] = eqx.field(converter=_f, default=15.0)
    slip_speed_floor: Float[Array, ""] = eqx.field(converter=_f, default=0.5)
    damper_law: str = eqx.field(static=True, default="passive", converter=check_damper_law)
    tire_contact: str = eqx.field(static=True, default="unilateral", converter=check_contact)

    coordinate_names: ClassVar[tuple[str, ...]] = (
        "X", "Z", "theta", "eta1", "eta2", "phi_dv", "phi_sts", "phi_kp", "phi_g", "phi_k1",
        "phi_N1", "phi_N2",
    )  # fmt: skip
    constraint_names: ClassVar[tuple[str, ...]] = ("clutch", "gearbox")
    tire_names: ClassVar[tuple[str, ...]] = ("front", "rear")
    suspension_names: ClassVar[tuple[str, ...]] = ("front", "rear")
    coordinate_units: ClassVar[tuple[str, ...]] = ("m", "m", "rad", "m", "m") + ("rad",) * 7
    body_heave: ClassVar[str] = "Z"
    sign_width: ClassVar[float] = SIGN_WIDTH  # [m/s or rad/s]: its friction and rolling signs
    kinematics: ClassVar[str] = "small-angle"  # the seed's pitch-plane model, as it writes it

    def positive_parameters(self):
        """Parameters that must be > 0 (masses, inertias, lengths, tire stiffness, gear ratio)."""
        names = ("M_p", "J_theta", "M1", "M2", "L1", "L2", "r", "k_t1", "k_t2", "J_dv", "J_sts",
                 "J_kp", "J_g", "J_k1", "J_N1", "J_k2", "i_k", "control_width", "mu_road",
                 "slip_stiffness", "slip_speed_floor")  # fmt: skip
        return {n: getattr(self, n) for n in names}

    def engine_torque(self, speed, throttle):
        """Engine torque [N m] at crankshaft speed `speed` [rad/s] and `throttle` in [0, 1]."""
        rpm = speed * 60.0 / (2.0 * jnp.pi)
        return throttle * jnp.interp(rpm, jnp.asarray(ENGINE_RPM), jnp.asarray(ENGINE_TORQUE))

    def suspension_compression(self, q):
        """s_i [m], > 0 in compression: the seed's f_P1 = Z + L1 tan(theta) − eta1 with sign
        reversed (pitch nose down positive lowers the front)."""
        Z, theta, eta1, eta2 = q[1], q[2], q[3], q[4]
        return jnp.stack([eta1 - (Z - self.L1 * theta), eta2 - (Z + self.L2 * theta)])


class AdaptiveCarSystem(AbstractConstrainedSystem):
    """`car` on `road` with a constant `throttle` in [0, 1]: the constrained Lagrangian system.
    `contact_mode`: None (the unilateral tires switch by themselves), or a bool per tire (front,
    rear) held over a step between contact events (`contact_guards`, `with_contact_modes`)."""

    car: AdaptiveCar
    road: Road
    throttle: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    contact_mode: Bool[Array, " 2"] | None = None

    def contact_guards(self, t, q, qd):
        """Switching function of each unilateral tire [m] (`jaxhaul._force.tire.contact_guard`),
        front and rear; None for bilateral tires."""
        if self.car.tire_contact != "unilateral":
            return None
        delta, rate = deflection_rate(self.tire_compression, t, q, qd)
        k_t, c_t = self._rates()
        return contact_guard(delta, rate, k_t, c_t)

    def smoothing_rate(self, t, q, qd):
        """‖(∂F/∂q̇) M⁻¹ (∂s/∂q)ᵀ‖∞ [1/s] of the axles' switched suspension forces F (adaptive
        dampers and dry friction, `suspension_forces`) at (q, q̇): a bound on the eigenvalues of
        their rank-two share of ∂q̈/∂q̇ (M is diagonal). With front friction alone, sticking, it is
        (P_1 / w)(1/M_1 + 1/M_p + L_1² / J_theta) plus the rear axle's coupling through the
        body, (P_1 / w)|L_1 L_2 / J_theta − 1/M_p|; w = `SIGN_WIDTH`. The
        driveline's friction torques and the rolling resistance are left out: they switch only
        where the car stands still, which a ride at speed never reaches."""
        c = self.car
        J_s = jax.jacfwd(c.suspension_compression)(q)
        dF = jax.jacfwd(lambda v: self.suspension_forces(q, v, J_s @ v))(qd)
        share = dF @ (J_s / self._inertia()[None, :]).T
        return jnp.max(jnp.sum(jnp.abs(share), axis=1))

    def with_contact_modes(self, mode) -> "AdaptiveCarSystem":
        """This system with each tire's contact state held at `mode` (bool, front and rear)."""
        return dataclasses.replace(self, contact_mode=mode)

    @property
    def coordinate_names(self):
        return self.car.coordinate_names

    @property
    def constraint_names(self):
        return self.car.constraint_names

    def has_constant_mass_matrix(self):
        return True

    def _inertia(self):
        """The diagonal of M [kg, kg m²], in coordinate order."""
        c = self.car
        return jnp.stack([c.M_p + c.M1 + c.M2, c.M_p, c.J_theta, c.M1, c.M2, c.J_dv, c.J_sts,
                          c.J_kp, c.J_g, c.J_k1, c.J_N1, c.J_k2])  # fmt: skip

    def kinetic_energy(self, t, q, qd):
        return 0.5 * jnp.sum(self._inertia() * qd**2)

    def tire_compression(self, t, q):
        """δ_i = h(x_i) − eta_i [m] under the front (X + L1) and rear (X − L2) wheels."""
        x = q[0]
        h = jnp.stack([self.road.height(x + self.car.L1), self.road.height(x - self.car.L2)])
        return h - jnp.stack([q[3], q[4]])

    def _rates(self):
        c = self.car
        return jnp.stack([c.k_t1, c.k_t2]), jnp.stack([c.c_t1, c.c_t2])

    def potential_energy(self, t, q):
        c = self.car
        angle = self.road.angle
        masses = c.M_p + c.M1 + c.M2
        gravity = GRAVITY * (masses * q[0] * jnp.sin(angle)
                             + (c.M_p * q[1] + c.M1 * q[3] + c.M2 * q[4]) * jnp.cos(angle))  # fmt: skip
        s = c.suspension_compression(q)
        springs = (progressive_spring_energy(s[0], c.k_s1, c.k_s31, c.bump_clearance, c.bump_rate)
                   + progressive_spring_energy(s[1], c.k_s2, c.k_s32, c.bump_clearance,
                                               c.bump_rate))  # fmt: skip
        k_t, _ = self._rates()
        tires = jnp.sum(tire_elastic_energy(self.tire_compression(t, q), k_t, c.tire_contact,
                                            self.contact_mode))  # fmt: skip
        driveline = (torsional_energy(q[6] - q[7], c.C_TP1) + torsional_energy(q[8] - q[9], c.C_TP2)
                     + torsional_energy(q[9] - q[10], c.C_phi1))  # fmt: skip
        return gravity + springs + tires + driveline

    def dissipation(self, t, q, qd):
        c = self.car
        _, s_rate = jax.jvp(c.suspension_compression, (q,), (qd,))
        D = 0.5 * (c.c_s1 * s_rate[0] ** 2 + c.c_s2 * s_rate[1] ** 2)
        D = D + 0.5 * c.K_TP1 * (qd[6] - qd[7]) ** 2 + 0.5 * c.K_TP2 * (qd[8] - qd[9]) ** 2
        return D

    def normal_forces(self, t, q, qd):
        """Tire normal forces [N] (unilateral: ≥ 0), front and rear."""
        delta, ddt, J = deflection_jacobians(self.tire_compression, t, q)
        rate = ddt + J @ qd
        k_t, c_t = self._rates()
        return tire_force(delta, rate, k_t, c_t, self.car.tire_contact, self.contact_mode)

    def slip_velocities(self, q, qd):
        """v_s = r phi_N' − X' [m/s] of the front and rear contact patches (> 0: the tread
        moves backwards over the road, as a driven wheel creeps)."""
        return self.car.r * jnp.stack([qd[10], qd[11]]) - qd[0]

    def tire_longitudinal_forces(self, t, q, qd, normal=None):
        """F_x [N] of the road on the front and rear tires along the road (+ forward):
        mu_road N tanh(slip_stiffness κ / mu_road), κ = v_s / sqrt(X'² + v₀²) (module
        docstring); |F_x| < mu_road N, and 0 where N = 0. `normal`: the normal forces N
        [N] if already formed (`normal_forces`)."""
        c = self.car
        kappa = self.slip_velocities(q, qd) / jnp.sqrt(qd[0] ** 2 + c.slip_speed_floor**2)
        normal = self.normal_forces(t, q, qd) if normal is None else normal
        return c.mu_road * normal * jnp.tanh(c.slip_stiffness * kappa / c.mu_road)

    def slip_powers(self, t, q, qd):
        """Power dissipated by slip at the front and rear tires [W]: F_x v_s (≥ 0)."""
        return self.tire_longitudinal_forces(t, q, qd) * self.slip_velocities(q, qd)

    def suspension_forces(self, q, qd, s_rate):
        """Adaptive part of the dampers (above c_si) and dry friction, per axle [N] (> 0 resisting
        compression), at suspension rates `s_rate` [m/s]."""
        c = self.car
        extra = jnp.zeros(2)
        if c.damper_law != "passive":
            body = jnp.stack([qd[1] - c.L1 * qd[2], qd[1] + c.L2 * qd[2]])  # body at the axles
            u = damper_control(c.damper_law, s_rate, body, jnp.stack([qd[3], qd[4]]),
                               c.control_width)  # fmt: skip
            c_extra = jnp.maximum(jnp.stack([c.c_max1 - c.c_s1, c.c_max2 - c.c_s2]), 0.0)
            extra = adaptive_damper_force(s_rate, 0.0, c_extra, u)
        return extra + dry_friction_force(s_rate, jnp.stack([c.friction_1, c.friction_2]),
                                          SIGN_WIDTH)  # fmt: skip

    def damper_powers(self, t, q, qd):
        """Power dissipated in each axle's suspension (damper and friction) and each tire's
        damping [W] (≥ 0); the driveline's dampers are not included."""
        c = self.car
        s_rate = jax.jvp(c.suspension_compression, (q,), (qd,))[1]
        suspension = (jnp.stack([c.c_s1, c.c_s2]) * s_rate**2
                      + self.suspension_forces(q, qd, s_rate) * s_rate)  # fmt: skip
        delta, ddt, J_t = deflection_jacobians(self.tire_compression, t, q)
        rate = ddt + J_t @ qd
        k_t, c_t = self._rates()
        damper = tire_damper_force(delta, rate, k_t, c_t, c.tire_contact, self.contact_mode)
        return suspension, damper * rate

    def generalized_forces(self, t, q, qd):
        c = self.car
        Q = jnp.zeros_like(q)
        # tire damping by virtual work (a tire damper cannot pull)
        delta, ddt, J_t = deflection_jacobians(self.tire_compression, t, q)
        k_t, c_t = self._rates()
        damper = tire_damper_force(delta, ddt + J_t @ qd, k_t, c_t, c.tire_contact,
                                   self.contact_mode)  # fmt: skip
        Q = Q + virtual_work(J_t, damper)
        # adaptive part of the dampers and dry friction, along the suspension deflections
        J_s = jax.jacfwd(c.suspension_compression)(q)
        Q = Q + virtual_work(J_s, self.suspension_forces(q, qd, J_s @ qd))
        # engine, transmission friction, rolling resistance, drag
        sign = lambda v: jnp.tanh(v / SIGN_WIDTH)  # noqa: E731
        normal = self.normal_forces(t, q, qd)
        torques = jnp.zeros_like(q)
        torques = torques.at[5].set(c.engine_torque(qd[5], self.throttle) - c.M_tr1 * sign(qd[5]))
        torques = torques.at[8].set(-c.M_tr2 * sign(qd[8]))
        # the road's pull on each tire: forward on X, against the patch's rotation
        traction = self.tire_longitudinal_forces(t, q, qd, normal)
        torques = torques.at[10].set(-c.f_roll * normal[0] * c.r * sign(qd[10]) - c.r * traction[0])
        torques = torques.at[11].set(-c.f_roll * normal[1] * c.r * sign(qd[11]) - c.r * traction[1])
        drag = 0.5 * AIR_DENSITY * c.drag_area * qd[0] * jnp.abs(qd[0])
        return Q + torques.at[0].add(jnp.sum(traction) - drag)

    def constraint_matrix(self, t, q):
        c = self.car
        A = jnp.zeros((2, 12), dtype=q.dtype)
        A = A.at[0, 6].set(1.0).at[0, 5].set(-1.0)
        return A.at[1, 7].set(1.0).at[1, 8].set(-c.i_k)

    def constraint_position(self, t, q):
        # the clutch and gearbox constraints are holonomic (angles from 0 together)
        return jnp.stack([q[6] - q[5], q[7] - self.car.i_k * q[8]])
