"""Articulated-steer vehicle: LHDs and articulated haul trucks (seed 003; models-underground.md;
docs/articulated_vehicle.md).

Two rigid bodies, front and rear, joined at a vertical articulation hinge; the steering input is
the articulation angle `gamma(t)` (front heading minus rear heading, positive = turn left),
prescribed as a function of time. Generalized coordinates `q = (x, y, psi_f)`: the joint's
position in the road plane [m] and the front body's heading [rad]; the rear heading is
`psi_r = psi_f - gamma(t)` (a rheonomic coordinate). With `e(psi) = (cos psi, sin psi)` and
`n(psi) = (-sin psi, cos psi)`, the points of the model are

    front axle centre  P_F = J + L_f e(psi_f),   front CoG  J + d_f e(psi_f)
    rear axle centre   P_R = J - L_r e(psi_r),   rear CoG   J - d_r e(psi_r)

`L_f`, `L_r` [m] are the axle-to-joint distances, `d_f`, `d_r` the joint-to-CoG distances. Every
velocity is the time derivative of a position (one `jax.jvp` in the direction (1, q')), so

    T = sum over the bodies of 1/2 m |v_cog|^2 + 1/2 I psi'^2,    Pi = 0,    D = 0,

and `jaxhaul` forms `M(t, q)` and all Coriolis and rheonomic (gamma') terms by autodiff. Forces
at a point P enter by virtual power: `Q = (d v_P / d q')^T F`, with F held fixed.

Two treatments of the wheels share the geometry, energy and drive (`AbstractArticulated`):

- `ArticulatedVehicle`: stiff tires. Each axle's lateral force is `slip_tire.lateral_force` of
  the slip of the axle centre (velocity resolved in its body's frame; free rolling, rim speed
  = v_x), with the static axle loads of `static_axle_loads`.
- `ArticulatedNoSlip`: the wheels roll without side slip, two nonholonomic constraints (the
  lateral velocity of each axle centre in its body's frame is zero), rows of
  `A(t, q) q' = b(t, q)`, integrated by `constrained_normal_form`.

Drive: at each axle a force along its body's heading, `F = F_0 + k_v (v_target - v_x)` (`F_0`:
constant part, `k_v`: speed-hold gain [N s/m], `v_x`: the axle centre's forward speed). No
rolling resistance, grade or aerodynamic drag.
"""

import abc
import dataclasses
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array

from .._compile import filter_jit
from .._custom_types import Scalar
from .._force.slip_tire import (adhesion_margin, check_tire_model, lateral_force, linear_demand,
                                slips)
from .._mechanics.constraints import AbstractConstrainedSystem, constrained_normal_form
from .._mechanics.euler_lagrange import normal_form
from .._mechanics.system import AbstractLagrangianSystem
from .._simulate.contact_events import has_contact_events
from .._simulate.integrate import solve_field, solver_of
from .._simulate.settings import ADJOINTS, SolverSettings
from .derived import G
from .planar import heading, left_normal, smooth_ramp
from .turning import rectangle_radii

UNCAPPED = 1e9  # [s]: a dtmax no run reaches (the steps are the error control's alone)


def _f(x):
    return jnp.asarray(x, dtype=float)


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


class AbstractArticulated(AbstractLagrangianSystem):
    """Geometry, kinetic energy, articulation input and drive of the two-body articulated
    vehicle (module docstring); the wheels' treatment is left to the subclasses.

    **Attributes** (defaults: a mid-size loaded LHD, CoG over each axle):

    - `m_f`, `m_r` [kg]: front and rear body masses.
    - `I_f`, `I_r` [kg m^2]: yaw inertias of the bodies about their CoGs.
    - `L_f`, `L_r` [m]: joint-to-front-axle and joint-to-rear-axle distances.
    - `d_f`, `d_r` [m]: joint-to-front-CoG (ahead of the joint) and joint-to-rear-CoG (behind).
    - `gamma_final` [rad]: articulation angle after the ramp (positive: turn left).
    - `ramp_time` [s]: duration of the smooth ramp `gamma(t) = gamma_final smooth_ramp(t)`.
    - `drive_f`, `drive_r` [N]: constant drive force at the front / rear axle.
    - `speed_gain` [N s/m]: speed-hold gain `k_v` at each axle (0: constant drive only).
    - `target_speed` [m/s]: the speed hold's target.
    """

    # design parameter -> (unit, description): `jaxhaul list --json`, result files' units
    parameter_info: ClassVar[dict[str, tuple[str, str]]] = {
        "m_f": ("kg", "front body mass"), "m_r": ("kg", "rear body mass"),
        "I_f": ("kg m^2", "front body yaw inertia about its centre of mass"),
        "I_r": ("kg m^2", "rear body yaw inertia about its centre of mass"),
        "L_f": ("m", "joint to front axle"), "L_r": ("m", "joint to rear axle"),
        "d_f": ("m", "joint to front centre of mass (ahead of the joint)"),
        "d_r": ("m", "joint to rear centre of mass (behind the joint)"),
        "gamma_final": ("rad", "articulation angle after the ramp (positive: turn left)"),
        "ramp_time": ("s", "duration of the articulation ramp"),
        "drive_f": ("N", "drive force at the front axle"),
        "drive_r": ("N", "drive force at the rear axle"),
        "speed_gain": ("N s/m", "speed-hold gain at each axle (0: constant drive only)"),
        "target_speed": ("m/s", "the speed hold's target"),
    }  # fmt: skip

    m_f: Scalar = eqx.field(converter=_f, default=12_000.0)
    m_r: Scalar = eqx.field(converter=_f, default=16_000.0)
    I_f: Scalar = eqx.field(converter=_f, default=20_000.0)
    I_r: Scalar = eqx.field(converter=_f, default=26_000.0)
    L_f: Scalar = eqx.field(converter=_f, default=1.6)
    L_r: Scalar = eqx.field(converter=_f, default=1.6)
    d_f: Scalar = eqx.field(converter=_f, default=1.6)
    d_r: Scalar = eqx.field(converter=_f, default=1.6)
    gamma_final: Scalar = eqx.field(converter=_f, default=0.0)
    ramp_time: Scalar = eqx.field(converter=_f, default=1.0)
    drive_f: Scalar = eqx.field(converter=_f, default=0.0)
    drive_r: Scalar = eqx.field(converter=_f, default=0.0)
    speed_gain: Scalar = eqx.field(converter=_f, default=0.0)
    target_speed: Scalar = eqx.field(converter=_f, default=0.0)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return ("x", "y", "psi_f")

    # --- input and geometry --------------------------------------------------------------

    def gamma(self, t):
        """Articulation angle gamma(t) [rad] = psi_f - psi_r."""
        return self.gamma_final * smooth_ramp(t, self.ramp_time)

    def psi_r(self, t, q):
        """Rear body heading [rad]: psi_f - gamma(t)."""
        return q[2] - self.gamma(t)

    def points(self, t, q) -> dict:
        """Road-plane positions [m] of the joint, axle centres and CoGs at (t, q)."""
        joint = q[:2]
        e_f, e_r = heading(q[2]), heading(self.psi_r(t, q))
        return {
            "joint": joint,
            "front_axle": joint + self.L_f * e_f,
            "rear_axle": joint - self.L_r * e_r,
            "front_cog": joint + self.d_f * e_f,
            "rear_cog": joint - self.d_r * e_r,
        }

    def point_velocity(self, name: str, t, q, qd):
        """Velocity [m/s] of point `name` of `points`: d/dt of its position along (1, q')."""
        t = jnp.asarray(t, dtype=q.dtype)
        return jax.jvp(lambda tau, x: self.points(tau, x)[name], (t, q), (jnp.ones_like(t), qd))[1]

    def _axles(self, t, q):
        """(front axle, rear axle) positions stacked, shape (4,) [m] (as in `points`)."""
        joint = q[:2]
        return jnp.concatenate(
            [joint + self.L_f * heading(q[2]), joint - self.L_r * heading(self.psi_r(t, q))]
        )

    def _axle_velocities(self, t, q, qd):
        t = jnp.asarray(t, dtype=q.dtype)
        return jax.jvp(lambda tau, x: self._axles(tau, x), (t, q), (jnp.ones_like(t), qd))[1]

    def yaw_rates(self, t, q, qd):
        """(psi_f', psi_r') [rad/s]."""
        t = jnp.asarray(t, dtype=q.dtype)
        rate_r = jax.jvp(lambda tau, x: self.psi_r(tau, x), (t, q), (jnp.ones_like(t), qd))[1]
        return qd[2], rate_r

    def axle_velocities_body(self, t, q, qd):
        """((v_x, v_y) front, (v_x, v_y) rear) [m/s]: each axle centre's velocity resolved in
        its own body's frame (x forward, y to the left)."""
        v = self._axle_velocities(t, q, qd)
        out = []
        for v_p, psi in ((v[:2], q[2]), (v[2:], self.psi_r(t, q))):
            out.append((jnp.dot(v_p, heading(psi)), jnp.dot(v_p, left_normal(psi))))
        return tuple(out)

    def axle_forces_q(self, t, q, longitudinal, lateral):
        """Generalized force [N, N, N m] of body-frame forces (longitudinal, lateral) [N] at the
        front and rear axle centres, by virtual power: `Q = d(F . v_P)/dq'` with F held fixed,
        `= (d v_P / d q')^T F = (d P / d q)^T F` (one `jax.vjp` of the axle positions)."""
        psi = (q[2], self.psi_r(t, q))
        force = jnp.concatenate(
            [fx * heading(p) + fy * left_normal(p) for p, fx, fy in zip(psi, longitudinal, lateral)]
        )
        t = jnp.asarray(t, dtype=q.dtype)
        _, pullback = jax.vjp(lambda x: self._axles(t, x), q)
        return pullback(force)[0]

    # --- energies -------------------------------------------------------------------------

    def _inertial(self, t, q):
        """(front CoG, rear CoG, psi_f, psi_r), shape (6,): what T is made of."""
        joint, psi_r = q[:2], self.psi_r(t, q)
        return jnp.concatenate(
            [joint + self.d_f * heading(q[2]), joint - self.d_r * heading(psi_r),
             jnp.stack([q[2], psi_r])]
        )  # fmt: skip

    def kinetic_energy(self, t, q, qd):
        t = jnp.asarray(t, dtype=q.dtype)
        rates = jax.jvp(lambda tau, x: self._inertial(tau, x), (t, q), (jnp.ones_like(t), qd))[1]
        weights = jnp.stack([self.m_f, self.m_f, self.m_r, self.m_r, self.I_f, self.I_r])
        return 0.5 * jnp.sum(weights * rates**2)

    def potential_energy(self, t, q):
        return jnp.zeros((), dtype=q.dtype)

    def dissipation(self, t, q, qd):
        return jnp.zeros((), dtype=qd.dtype)

    def has_constant_mass_matrix(self) -> bool:
        return False  # M depends on psi_f and on psi_r = psi_f - gamma(t)

    # --- drive ------------------------------------------------------------------------------

    def drive_forces(self, t, q, qd):
        """(F_front, F_rear) [N] along each body's heading: `F_0 + k_v (v_target - v_x)`."""
        (vx_f, _), (vx_r, _) = self.axle_velocities_body(t, q, qd)
        hold = self.speed_gain * (self.target_speed - jnp.stack([vx_f, vx_r]))
        return self.drive_f + hold[0], self.drive_r + hold[1]

    @abc.abstractmethod
    def generalized_forces(self, t, q, qd):
        """Drive (and, for stiff tires, tire) forces by virtual power."""


class ArticulatedVehicle(AbstractArticulated):
    """The articulated vehicle on stiff tires (lateral slip), an unconstrained 3-DOF system.

    Each axle's lateral force is `slip_tire.lateral_force(s_y, N, C, mu, tire_model)` at the
    lateral slip `s_y = v_y / sqrt(v_x^2 + v_min^2)` of the axle centre (`slip_tire.slips` with
    rim speed `v_x`: free rolling, no longitudinal slip), with the static axle loads
    `static_axle_loads`. Attributes of `AbstractArticulated`, and:

    - `C_f`, `C_r` [N/rad]: cornering stiffness of the front / rear axle (both tires).
    - `mu` [-]: tire-road friction coefficient.
    - `tire_model`: "linear" (F = C s up to mu N) or "fiala" (brush model).
    - `contact_mode`: None, or each axle's range held (True: linear, False: at the friction
      limit), as over a step between contact events (`with_contact_modes`).

    With the `"linear"` model each axle's friction limit is a contact event (`contact_guards`):
    steps end where an axle reaches or leaves it, so gradients through saturation are right.
    """

    parameter_info: ClassVar[dict[str, tuple[str, str]]] = {
        **AbstractArticulated.parameter_info,
        "C_f": ("N/rad", "front axle cornering stiffness (both tires)"),
        "C_r": ("N/rad", "rear axle cornering stiffness (both tires)"),
        "mu": ("1", "tire-road friction coefficient"),
    }  # fmt: skip

    C_f: Scalar = eqx.field(converter=_f, default=7.0e5)
    C_r: Scalar = eqx.field(converter=_f, default=9.4e5)
    mu: Scalar = eqx.field(converter=_f, default=0.6)
    tire_model: str = eqx.field(static=True, default="linear")
    contact_mode: Array | None = None

    def __check_init__(self):
        check_tire_model(self.tire_model)

    def positive_parameters(self) -> dict:
        """Parameters that must be > 0, by name: masses, inertias, axle distances, the ramp
        time, the cornering stiffnesses and the friction coefficient (mu = 0 leaves the
        vehicle no lateral force, and its steady turn no meaning)."""
        return {"m_f": self.m_f, "m_r": self.m_r, "I_f": self.I_f, "I_r": self.I_r,
                "L_f": self.L_f, "L_r": self.L_r, "ramp_time": self.ramp_time,
                "C_f": self.C_f, "C_r": self.C_r, "mu": self.mu}  # fmt: skip

    def static_axle_loads(self):
        """(N_f, N_r) [N]: static axle loads, the vehicle taken as rigid in pitch (the hinge is
        vertical and carries pitch moments) and straight: moments about the rear axle,
        `N_f (L_f + L_r) = g [m_f (L_r + d_f) + m_r (L_r - d_r)]`, `N_r = (m_f + m_r) g - N_f`
        (with the CoGs over the axles, `N_f = m_f g`, `N_r = m_r g`). Independent of gamma."""
        wheelbase = self.L_f + self.L_r
        n_f = G * (self.m_f * (self.L_r + self.d_f) + self.m_r * (self.L_r - self.d_r)) / wheelbase
        return n_f, (self.m_f + self.m_r) * G - n_f

    def _lateral_slips(self, t, q, qd):
        """(s_y front, s_y rear): each axle centre's lateral slip (free rolling)."""
        return tuple(slips(v_x, v_y, v_x)[1] for v_x, v_y in self.axle_velocities_body(t, q, qd))

    def lateral_tire_forces(self, t, q, qd):
        """(F_y front, F_y rear) [N], in each body's frame (positive to the left)."""
        modes = (None, None) if self.contact_mode is None else tuple(self.contact_mode)
        return tuple(lateral_force(s_y, load, c, self.mu, self.tire_model, mode)
                     for s_y, load, c, mode in zip(self._lateral_slips(t, q, qd),
                                                   self.static_axle_loads(),
                                                   (self.C_f, self.C_r), modes))  # fmt: skip

    def contact_guards(self, t, q, qd):
        """Each axle's adhesion margin 1 − |C s_y| / (mu N) [-] (`slip_tire.adhesion_margin`,
        > 0 in the linear range) with the `"linear"` model; None with the brush model, which
        reaches its limit smoothly."""
        if self.tire_model != "linear":
            return None
        return jnp.stack([adhesion_margin(linear_demand(0.0, s_y, 0.0, c), self.mu * load)
                          for s_y, load, c in zip(self._lateral_slips(t, q, qd),
                                                  self.static_axle_loads(), (self.C_f, self.C_r))])

    def with_contact_modes(self, mode) -> "ArticulatedVehicle":
        return dataclasses.replace(self, contact_mode=mode)

    def generalized_forces(self, t, q, qd):
        return self.axle_forces_q(
            t, q, self.drive_forces(t, q, qd), self.lateral_tire_forces(t, q, qd)
        )


class ArticulatedNoSlip(AbstractArticulated, AbstractConstrainedSystem):
    """The articulated vehicle with wheels that roll without side slip: two nonholonomic
    constraints, the lateral velocity of each axle centre in its body's frame is zero,

        front:  -sin(psi_f) x' + cos(psi_f) y' + L_f psi_f' = 0
        rear:   -sin(psi_r) x' + cos(psi_r) y' - L_r psi_f' = -L_r gamma'(t)

    (rows of `A(t, q) q' = b(t, q)`, written out: the lateral components `n(psi) . v` of the axle
    velocities; the tests check them against the autodiff point velocities). One degree of
    freedom is left, the forward motion, driven by the drive forces (by virtual power; the
    constraint forces are the multipliers, the axles' lateral forces [N])."""

    @property
    def constraint_names(self) -> tuple[str, ...]:
        return ("front_axle_lateral", "rear_axle_lateral")

    def gamma_rate(self, t):
        """gamma'(t) [rad/s], by forward-mode autodiff of `gamma`."""
        t = jnp.asarray(t, dtype=float)
        return jax.jvp(self.gamma, (t,), (jnp.ones_like(t),))[1]

    def constraint_matrix(self, t, q):
        s_f, c_f = jnp.sin(q[2]), jnp.cos(q[2])
        psi_r = self.psi_r(t, q)
        s_r, c_r = jnp.sin(psi_r), jnp.cos(psi_r)
        return jnp.stack(
            [jnp.stack([-s_f, c_f, self.L_f]), jnp.stack([-s_r, c_r, -self.L_r])]
        )

    def constraint_rhs(self, t, q):
        return jnp.stack([jnp.zeros((), dtype=q.dtype), -self.L_r * self.gamma_rate(t)])

    def generalized_forces(self, t, q, qd):
        zero = jnp.zeros((), dtype=q.dtype)
        return self.axle_forces_q(t, q, self.drive_forces(t, q, qd), (zero, zero))


# --- kinematic closed forms --------------------------------------------------------------


def front_axle_radius(L_f, L_r, gamma):
    """Front axle centre's path radius [m] in a steady kinematic (no-slip) turn at articulation
    `gamma` [rad]: `(L_r + L_f cos gamma) / sin gamma` (the seed's `r = V (D2 + D1 cos gamma) /
    (V sin gamma + D2 gamma')` at gamma' = 0, with D1 = L_f and D2 = L_r the axle-to-joint
    distances; derivation in docs/articulated_vehicle.md). Signed: positive for a left turn."""
    return (L_r + L_f * jnp.cos(gamma)) / jnp.sin(gamma)


def rear_axle_radius(L_f, L_r, gamma):
    """Rear axle centre's path radius [m], steady kinematic turn: `(L_f + L_r cos gamma) /
    sin gamma`."""
    return (L_f + L_r * jnp.cos(gamma)) / jnp.sin(gamma)


def offtracking(L_f, L_r, gamma):
    """Steady kinematic off-tracking [m], front minus rear axle radius:
    `(L_r - L_f)(1 - cos gamma) / sin gamma` (zero for a centre-hinged vehicle, L_f = L_r)."""
    return front_axle_radius(L_f, L_r, gamma) - rear_axle_radius(L_f, L_r, gamma)


def front_axle_radius_transient(L_f, L_r, gamma, gamma_rate, speed):
    """The seed's front-axle path radius with the articulation rate [m]: `V (L_r + L_f cos gamma)
    / (V sin gamma + L_r gamma')`, V [m/s] the front axle's speed (kinematic, no slip)."""
    return speed * (L_r + L_f * jnp.cos(gamma)) / (speed * jnp.sin(gamma) + L_r * gamma_rate)


# --- simulation and measurements ------------------------------------------------------------


def articulated_field(vehicle: AbstractArticulated, baumgarte=(2.0, 0.0)):
    """x' = F(t, x), x = (q, q'): `constrained_normal_form` (with Baumgarte rates `baumgarte`
    [1/s]) for the no-slip model, `normal_form` for the stiff-tire one."""
    if vehicle.constrained:
        return constrained_normal_form(vehicle, baumgarte=baumgarte)
    return normal_form(vehicle)


def initial_state(vehicle: AbstractArticulated, speed):
    """Straight running along +x at `speed` [m/s], joint at the origin (consistent with the
    no-slip constraints while gamma'(0) = 0, as the ramp gives)."""
    speed = _f(speed)
    zero = jnp.zeros((), dtype=speed.dtype)
    return jnp.stack([zero, zero, zero, speed, zero, zero])


def _solve(vehicle, speed, duration, n_saves, rtol, atol, baumgarte, max_steps,
           adjoint="reverse"):  # fmt: skip
    """The run through the one solve (`solve_field`), with the stiff tires' friction limits as
    contact events; steps set by the error control alone (not capped at the save interval)."""
    field = articulated_field(vehicle, baumgarte)
    ts = jnp.linspace(0.0, 1.0, n_saves) * duration
    y0 = initial_state(vehicle, speed)
    settings = SolverSettings(rtol=rtol, atol=atol, max_steps=max_steps, adjoint=adjoint,
                              dtmax=UNCAPPED)  # fmt: skip
    constrained = vehicle.constrained
    sol = solve_field(field, ts, y0, settings, throw=True,
                      events=has_contact_events(field, 0.0, y0),
                      solver=solver_of(settings, constrained=constrained))  # fmt: skip
    return field, ts, sol.ys


@filter_jit
def simulate_articulated(vehicle: AbstractArticulated, speed, duration, *, n_saves: int = 41,
                         rtol: float = 1e-9, atol: float = 1e-9,
                         baumgarte: tuple = (2.0, 0.0), max_steps: int = 4096):
    """Run from straight running at `speed` [m/s] for `duration` [s] (Tsit5, PID control with
    `rtol`, `atol`; Baumgarte rates for the no-slip model); states saved at `n_saves` equally
    spaced times. Returns (ts, q, qd). Raises on solver failure."""
    _, ts, ys = _solve(vehicle, _f(speed), _f(duration), n_saves, rtol, atol, baumgarte,
                       max_steps)  # fmt: skip
    n = vehicle.n_dof
    return ts, ys[:, :n], ys[:, n:]


def path_radius(vehicle: AbstractArticulated, name: str, t, x, x_rate):
    """Path radius [m] of point `name` at state x: `|v|^3 / |v x a|` (signed: positive when the
    path turns left), v and a its velocity and acceleration, a from the state rate `x_rate`
    by one jvp (exact curvature of the path, whatever the speed does)."""
    n = vehicle.n_dof

    def velocity(tau, y):
        return vehicle.point_velocity(name, tau, y[:n], y[n:])

    t = jnp.asarray(t, dtype=x.dtype)
    v, a = jax.jvp(velocity, (t, x), (jnp.ones_like(t), x_rate))
    speed = jnp.sqrt(jnp.dot(v, v))
    return speed**3 / _cross(v, a)


def slip_angles(vehicle: AbstractArticulated, t, q, qd):
    """(alpha_f, alpha_r) [rad]: `atan2(v_y, v_x)` of each axle centre in its body's frame
    (positive: the axle moves to the left of its heading)."""
    (vx_f, vy_f), (vx_r, vy_r) = vehicle.axle_velocities_body(t, q, qd)
    return jnp.arctan2(vy_f, vx_f), jnp.arctan2(vy_r, vx_r)


def instantaneous_centre(vehicle: AbstractArticulated, t, q, qd):
    """Road-plane point [m] about which the front body turns at (t, q, q'):
    `P - (v_y, -v_x) / omega` for any point P of the body (here the joint). In a steady turn
    (gamma' = 0) it is the centre of every point's circle, both bodies'."""
    v = vehicle.point_velocity("joint", t, q, qd)
    omega = qd[2]
    return q[:2] - jnp.stack([v[1], -v[0]]) / omega


def circle_radius(p1, p2, p3):
    """Signed radius [m] of the circle through three road-plane points (positive when
    p1 -> p2 -> p3 turns left): `|a| |b| |c| / (2 cross(p2 - p1, p3 - p1))`."""
    a, b, c = p2 - p1, p3 - p2, p3 - p1
    lengths = jnp.sqrt(jnp.dot(a, a) * jnp.dot(b, b) * jnp.dot(c, c))
    return lengths / (2.0 * _cross(a, c))


RADIUS_METHODS = ("curvature", "circle")


@filter_jit
def _steady_run(vehicle, speed, duration, n_saves, rtol, atol, baumgarte, max_steps, method,
                adjoint):  # fmt: skip
    field, ts, ys = _solve(vehicle, speed, duration, n_saves, rtol, atol, baumgarte, max_steps,
                           adjoint)  # fmt: skip
    n = vehicle.n_dof
    t1, x1 = ts[-1], ys[-1]
    q1, qd1 = x1[:n], x1[n:]
    if method == "curvature":
        rate = field(t1, x1)
        r_f = path_radius(vehicle, "front_axle", t1, x1, rate)
        r_r = path_radius(vehicle, "rear_axle", t1, x1, rate)
    else:  # the last save, and 1/10 and 2/10 of the run before it
        k = max(1, (n_saves - 1) // 10)
        idx = (n_saves - 1 - 2 * k, n_saves - 1 - k, n_saves - 1)
        axles = [vehicle._axles(ts[i], ys[i, :n]) for i in idx]
        r_f = circle_radius(*(p[:2] for p in axles))
        r_r = circle_radius(*(p[2:] for p in axles))
    a_f, a_r = slip_angles(vehicle, t1, q1, qd1)
    v_f = vehicle.point_velocity("front_axle", t1, q1, qd1)
    return {
        "front_axle_radius_m": r_f,
        "rear_axle_radius_m": r_r,
        "offtracking_m": r_f - r_r,
        "front_slip_angle_rad": a_f,
        "rear_slip_angle_rad": a_r,
        "speed_m_s": jnp.sqrt(jnp.dot(v_f, v_f)),
        "ts": ts, "q": ys[:, :n], "qd": ys[:, n:], "t_end": t1, "x_end": x1,
    }  # fmt: skip


def turn_vehicle(vehicle: AbstractArticulated, speed, gamma, *, ramp_time=1.0,
                 speed_time_constant=0.5) -> AbstractArticulated:
    """`vehicle` set up for `steady_turn_articulated`: articulation ramped to `gamma` [rad] over
    `ramp_time` [s], speed hold at each axle to `speed` [m/s] with gain `k_v = (m_f + m_r) /
    (2 speed_time_constant)` (time constant `speed_time_constant` [s] of the straight run)."""
    gain = (vehicle.m_f + vehicle.m_r) / (2.0 * _f(speed_time_constant))
    return eqx.tree_at(
        lambda v: (v.gamma_final, v.ramp_time, v.speed_gain, v.target_speed),
        vehicle, (_f(gamma), _f(ramp_time), gain, _f(speed)),
    )  # fmt: skip


def steady_turn_articulated(vehicle: AbstractArticulated, speed, gamma, *, ramp_time=1.0,
                            hold_time=2.0, speed_time_constant=0.5, n_saves: int = 41,
                            rtol: float = 1e-9, atol: float = 1e-9,
                            baumgarte: tuple = (2.0, 0.0), max_steps: int = 4096,
                            radius: str = "curvature", adjoint: str = "reverse") -> dict:
    """Steady turn at articulation `gamma` [rad] and `speed` [m/s], measured from the model.

    The vehicle (stiff-tire or no-slip) starts straight at `speed`, the articulation ramps to
    `gamma` over `ramp_time` [s] and is held for `hold_time` [s], with a speed hold at each axle
    (`turn_vehicle`; the drive's constant parts are kept). At the end, each axle centre's path
    radius is `|v|^3 / |v x a|` (`path_radius`, signed: positive to the left). One compiled
    program per model class and tire model; differentiable in the vehicle's parameters, `speed`
    and `gamma` (`jax.grad` through the solve). Tsit5 with PID control (`rtol`, `atol`); the
    no-slip model with Baumgarte rates `baumgarte` = (alpha, beta) [1/s].

    **Returns:** a dict of `front_axle_radius_m`, `rear_axle_radius_m`, `offtracking_m` (front
    minus rear), `front_slip_angle_rad`, `rear_slip_angle_rad`, `speed_m_s` (front axle, at the
    end), the run `ts`, `q`, `qd` (saved at `n_saves` equally spaced times), `t_end`, `x_end`
    (the final state), and `vehicle` (the vehicle as run, for `swept_path`).
    """
    vehicle = turn_vehicle(vehicle, speed, gamma, ramp_time=ramp_time,
                           speed_time_constant=speed_time_constant)  # fmt: skip
    duration = _f(ramp_time) + _f(hold_time)
    if radius not in RADIUS_METHODS:
        raise ValueError(f"radius must be one of {RADIUS_METHODS}; got {radius!r}")
    if adjoint not in ADJOINTS:
        raise ValueError(f"adjoint must be one of {tuple(ADJOINTS)}; got {adjoint!r}")
    out = _steady_run(vehicle, _f(speed), duration, n_saves, rtol, atol, baumgarte, max_steps,
                      radius, adjoint)  # fmt: skip
    return {**out, "vehicle": vehicle}


# --- swept path ---------------------------------------------------------------------------


def swept_path(vehicle: AbstractArticulated, t, q, qd, *, width, front_overhang,
               rear_overhang) -> dict:
    """Steady-turn swept path of the two bodies, each a rectangle of `width` [m] from the joint
    to its end: the front body from the joint to `L_f + front_overhang` ahead of it, the rear
    body from the joint to `L_r + rear_overhang` behind it (overhangs: axle to body end [m];
    e.g. `(overall length - L_f - L_r)` split between them). Each body turns about the
    instantaneous centre O (`instantaneous_centre`, the same for both in a steady turn):
    the outer radius is the largest distance from O to a corner, the inner radius the smallest
    distance from O to either rectangle, and the swept width their difference.

    **Returns:** `outer_radius_m`, `inner_radius_m`, `swept_width_m`, `centre` (O [m])."""
    centre = instantaneous_centre(vehicle, t, q, qd)
    half = 0.5 * _f(width)
    zero = jnp.zeros((), dtype=q.dtype)
    radii = []
    for psi, x_min, x_max in (
        (q[2], zero, vehicle.L_f + _f(front_overhang)),
        (vehicle.psi_r(t, q), -(vehicle.L_r + _f(rear_overhang)), zero),
    ):
        rel = centre - q[:2]
        body = jnp.stack([jnp.dot(rel, heading(psi)), jnp.dot(rel, left_normal(psi))])
        radii.append(rectangle_radii(body, x_max, -x_min, half))
    outer = jnp.maximum(radii[0][0], radii[1][0])
    inner = jnp.minimum(radii[0][1], radii[1][1])
    return {"outer_radius_m": outer, "inner_radius_m": inner, "swept_width_m": outer - inner,
            "centre": centre}  # fmt: skip


def kinematic_swept_path(L_f, L_r, gamma, *, width, front_overhang, rear_overhang) -> dict:
    """`swept_path` of the kinematic (no-slip) steady turn at articulation `gamma` [rad], from
    the closed forms: O lies on both axles' lines at `front_axle_radius` to the left of the
    front axle."""
    vehicle = ArticulatedNoSlip(L_f=L_f, L_r=L_r, gamma_final=gamma, ramp_time=1.0)
    t, q = jnp.asarray(2.0), jnp.zeros(3)
    omega = 1.0 / front_axle_radius(vehicle.L_f, vehicle.L_r, vehicle.gamma_final)
    # joint velocity of the rigid rotation about O = (L_f, R_f) at unit front-axle speed
    centre = jnp.stack([vehicle.L_f, 1.0 / omega])
    v_joint = omega * jnp.stack([centre[1], -centre[0]])  # omega z x (J - O), J = 0
    qd = jnp.stack([v_joint[0], v_joint[1], omega])
    return swept_path(vehicle, t, q, qd, width=width, front_overhang=front_overhang,
                      rear_overhang=rear_overhang)  # fmt: skip

