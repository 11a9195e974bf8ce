"""Steady turning of the rigid vehicle: radii, off-tracking, understeer gradient, swept path
(seed 003; models-underground.md).

A steady turn is a relative equilibrium of the planar model: the body-frame velocities
`(u, v, r)` and the wheel spin rates are constant, so the road-frame accelerations of the CoG are
the velocity turned by the yaw rate, `(x'', y'') = r (-y', x')`, and `psi'' = phi_f'' = phi_r'' =
0`. At a given forward speed `u` and steer angle these five conditions fix the sideslip velocity
`v`, the yaw rate `r`, the two spin rates and the drive torque that holds the speed; they are
solved by Newton's method (optimistix) on the accelerations the Euler-Lagrange equations give
(`jaxhaul.accelerations`), so the turn is the model's own, with no separate turning equations.

From the solution: each axle centre's path radius `|v_P| / |r|`, the off-tracking (front minus
rear axle radius), the slip angles, the lateral acceleration `a_y = u r`, and the understeer
gradient measured from the model as the change of the curvature with the lateral acceleration
at a fixed steer (`steady_turn`), which for linear tires and small angles is Gillespie's `K = W_f / C_alpha_f - W_r / C_alpha_r` (rad per g;
Fundamentals of Vehicle Dynamics, 1992, eq. 6-15 with `delta = 57.3 L / R + K a_y`).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx

from .._compile import jit
from .._mechanics.euler_lagrange import accelerations, inverse_mass_matrix
from .derived import G
from .rigid import RigidVehicle

TURN_OK = 0
TURN_NO_SOLUTION = 1  # no steady turn at this speed and steer (tires saturated, or spun out)
TURN_REASONS = {
    TURN_OK: "",
    TURN_NO_SOLUTION: "no steady turn: the tires saturate at this speed and steering input, or "
    "the vehicle spins out (Newton's method did not converge, or the articulated run did not "
    "settle)",
}
_SETTLED = 1.0e3  # s after the steer ramp at which the inputs are evaluated (steer held)


def kinematic_radii(L, steer_f, steer_r=0.0):
    """Low-speed (no slip) path radii of the front and rear axle centres [m] at steer angles
    `steer_f`, `steer_r` [rad]: the turn centre lies on both axles' normals, at distances
    `R_f = L cos(delta_r) / sin(delta_f - delta_r)` and `R_r = L cos(delta_f) / sin(delta_f -
    delta_r)` (front steer: `L / sin(delta)` and `L / tan(delta)`)."""
    gap = jnp.sin(steer_f - steer_r)
    return L * jnp.cos(steer_r) / gap, L * jnp.cos(steer_f) / gap


def offtracking_exact(front_radius, L):
    """Steady low-speed off-tracking of a front-steered two-axle vehicle [m]:
    `R - sqrt(R^2 - L^2)`, R the front axle's path radius (models-underground.md; the seed's
    `R (1 - cos(L / R))` is an approximation of it)."""
    return front_radius - jnp.sqrt(front_radius**2 - L**2)


def radii_report(out: dict, front_kinematic: float, rear_kinematic: float) -> dict:
    """The contract's radii of a steady turn (`front_axle_radius_m`, `rear_axle_radius_m`,
    `offtracking_m`, floats) with the no-slip closed forms beside them (`*_kinematic_m`)."""
    return {
        "front_axle_radius_m": float(out["front_axle_radius_m"]),
        "rear_axle_radius_m": float(out["rear_axle_radius_m"]),
        "offtracking_m": float(out["offtracking_m"]),
        "front_axle_radius_kinematic_m": front_kinematic,
        "rear_axle_radius_kinematic_m": rear_kinematic,
        "offtracking_kinematic_m": front_kinematic - rear_kinematic,
    }


def understeer_gradient_formula(vehicle: RigidVehicle):
    """Gillespie's understeer gradient `W_f / C_alpha_f - W_r / C_alpha_r` [rad per g] from the
    static axle loads (N) and cornering stiffnesses (N/rad)."""
    n_f, n_r = vehicle.static_axle_loads()
    return n_f / vehicle.C_alpha_f - n_r / vehicle.C_alpha_r


def characteristic_speeds(L, gradient_rad_per_g):
    """(characteristic speed, critical speed) [m/s]: `sqrt(L g / K)` for an understeering vehicle
    (K > 0; the speed at which the steer angle is twice the Ackermann angle) and `sqrt(-L g / K)`
    for an oversteering one (K < 0; the speed at which it turns unstable); NaN where undefined."""
    k = gradient_rad_per_g
    safe = jnp.where(k == 0.0, 1.0, jnp.abs(k))
    speed = jnp.sqrt(L * G / safe)
    return jnp.where(k > 0.0, speed, jnp.nan), jnp.where(k < 0.0, speed, jnp.nan)


def _state(speed, z):
    v, r, w_f, w_r = z[0], z[1], z[2], z[3]
    return jnp.zeros(5), jnp.stack([speed, v, r, w_f, w_r])


def _residual(z, args):
    vehicle, speed, t, inverse_mass = args
    driven = eqx.tree_at(lambda veh: veh.drive_torque, vehicle, z[4])
    q, qd = _state(speed, z)
    qdd = accelerations(driven, t, q, qd, inverse_mass)
    return jnp.stack([qdd[0] + qd[2] * qd[1], qdd[1] - qd[2] * qd[0], qdd[2], qdd[3], qdd[4]])


def _solve_turn(vehicle: RigidVehicle, speed) -> tuple[dict, jax.Array]:
    """The steady turn of `vehicle` at forward speed `speed` [m/s] (body x axis) with its steer
    angle held (`vehicle.steer`, rad) on a level road. Differentiable (implicit function
    theorem through the Newton solve); jit- and vmap-able.

    **Returns:** a dict of scalars: `front_axle_radius_m`, `rear_axle_radius_m`, `cog_radius_m`,
    `offtracking_m` (front minus rear), `yaw_rate` [rad/s], `sideslip_velocity` [m/s],
    `lateral_acceleration` [m/s^2], `slip_angle_front`, `slip_angle_rear` [rad] (wheel heading to
    axle velocity), `drive_torque` [N m] that holds the speed, `understeer_gradient` [rad/g]
    measured from the model, `normal_load_front`, `normal_load_rear` [N], `status`
    (`TURN_REASONS`).
    """
    speed = jnp.asarray(speed, dtype=float)
    t = vehicle.steer_time + _SETTLED
    delta_f, delta_r = vehicle.steer_angles(t)
    yaw = speed * (jnp.tan(delta_f) - jnp.tan(delta_r)) / vehicle.L
    side = vehicle.b * yaw + speed * jnp.tan(delta_r)
    # kinematic start: no slip, each wheel rolling at its axle centre's speed along its heading
    # (a guess off by the steer's 1/cos would start Newton in the tires' flat saturated range)
    rolling = jnp.stack([speed * jnp.cos(delta_f) + (side + vehicle.a * yaw) * jnp.sin(delta_f),
                         speed * jnp.cos(delta_r) + (side - vehicle.b * yaw) * jnp.sin(delta_r)])
    z0 = jnp.concatenate([jnp.stack([side, yaw]), rolling / vehicle.R_w, jnp.stack(
        [vehicle.rolling_resistance * vehicle.m * G * vehicle.R_w])])  # fmt: skip
    inverse_mass = inverse_mass_matrix(vehicle, 0.0, jnp.zeros(5), check=False)
    solver = optx.Newton(rtol=1e-11, atol=1e-11)
    args = (vehicle, speed, t, inverse_mass)
    sol = optx.root_find(_residual, solver, jax.lax.stop_gradient(z0),
                         args=jax.lax.stop_gradient(args), max_steps=64, throw=False)  # fmt: skip
    # Derivatives by the implicit function theorem: one Newton step from the (gradient-free)
    # root leaves its value unchanged (the residual is zero there) and carries
    # dz = -J^-1 d(residual), with a dense solve that lets a failed member's NaN pass silently
    # (flagged by `ok`) where lineax's would raise.
    root = jax.lax.stop_gradient(sol.value)
    jacobian = jax.jacfwd(_residual)(root, jax.lax.stop_gradient(args))
    z = root - jnp.linalg.solve(jacobian, _residual(root, args))
    residual = _residual(root, jax.lax.stop_gradient(args))
    ok = (sol.result == optx.RESULTS.successful) & jnp.all(jnp.abs(residual) < 1e-6)
    v, r = z[0], z[1]
    front = jnp.sqrt(speed**2 + (v + vehicle.a * r) ** 2) / jnp.abs(r)
    rear = jnp.sqrt(speed**2 + (v - vehicle.b * r) ** 2) / jnp.abs(r)
    driven = eqx.tree_at(lambda veh: veh.drive_torque, vehicle, z[4])
    q, qd = _state(speed, z)
    _, normal, _ = driven.tire_forces(t, q, qd)
    a_y = speed * r
    out = {
        "front_axle_radius_m": front,
        "rear_axle_radius_m": rear,
        "cog_radius_m": jnp.sqrt(speed**2 + v**2) / jnp.abs(r),
        "offtracking_m": front - rear,
        "yaw_rate": r,
        "sideslip_velocity": v,
        "lateral_acceleration": a_y,
        "slip_angle_front": jnp.arctan2(v + vehicle.a * r, speed) - delta_f,
        "slip_angle_rear": jnp.arctan2(v - vehicle.b * r, speed) - delta_r,
        "drive_torque": z[4],
        "normal_load_front": normal[0],
        "normal_load_rear": normal[1],
    }
    return out, ok


def steady_turn(vehicle: RigidVehicle, speed) -> dict:
    """The steady turn of `vehicle` at forward speed `speed` [m/s] (body x axis) with its steer
    angle held (`vehicle.steer`, rad) on a level road. Differentiable (implicit function
    theorem through the Newton solve); jit- and vmap-able.

    The understeer gradient is the model's local one at this operating point: at a fixed steer,
    `delta_f - delta_r = L kappa + K a_y / g + (terms that do not change with speed)`, so
    `K = -L g (d kappa / du) / (d a_y / du)` with the curvature `kappa = r / u`, both
    derivatives by forward-mode autodiff through the solve. (A constant offset, such as the
    rolling resistance of a steered wheel, cancels.) For linear tires and small angles it is
    Gillespie's `W_f / C_alpha_f - W_r / C_alpha_r` at every speed; with brush tires it grows as
    the tires approach saturation.

    **Returns:** a dict of scalars: `front_axle_radius_m`, `rear_axle_radius_m`, `cog_radius_m`,
    `offtracking_m` (front minus rear), `yaw_rate` [rad/s], `sideslip_velocity` [m/s],
    `lateral_acceleration` [m/s^2], `slip_angle_front`, `slip_angle_rear` [rad] (wheel heading to
    axle velocity), `drive_torque` [N m] that holds the speed, `normal_load_front`,
    `normal_load_rear` [N] (with the load transfer), `understeer_gradient` [rad/g], `status`
    (`TURN_REASONS`; NaN values where it is not 0).
    """
    speed = jnp.asarray(speed, dtype=float)

    def curvature_and_acceleration(u):
        out, ok = _solve_turn(vehicle, u)
        return (out["yaw_rate"] / u, out["lateral_acceleration"]), (out, ok)

    _, (d_kappa, d_ay), (out, ok) = jax.jvp(
        curvature_and_acceleration, (speed,), (jnp.ones_like(speed),), has_aux=True)
    out = {**out, "understeer_gradient": -vehicle.L * G * d_kappa / d_ay}
    out = {k: jnp.where(ok, x, jnp.nan) for k, x in out.items()}
    out["status"] = jnp.where(ok, TURN_OK, TURN_NO_SOLUTION).astype(jnp.int32)
    return out


@jit
def steady_turn_batch(vehicles: RigidVehicle, speeds) -> dict:
    """`steady_turn` over a batch of vehicles (every leaf with a leading member axis, e.g. from
    `jax.vmap` over the constructor) and speeds, in one compiled call."""
    return jax.vmap(steady_turn)(vehicles, speeds)


# --- swept path -----------------------------------------------------------------------------


def rectangle_radii(centre, half_length_front, half_length_rear, half_width):
    """(outermost corner radius, innermost point radius) [m] of a body rectangle from the turn
    centre `centre` (2,) given in the body's own frame (x forward from a reference point, y to
    the left), the rectangle spanning `-half_length_rear..half_length_front` along x and
    `+-half_width` across. The innermost point is the rectangle's nearest point to the centre
    (the centre lies outside the body in any turn the body can make)."""
    cx, cy = centre[0], centre[1]
    xs = jnp.stack([half_length_front, half_length_front, -half_length_rear, -half_length_rear])
    ys = jnp.stack([half_width, -half_width, half_width, -half_width])
    outer = jnp.max(jnp.hypot(xs - cx, ys - cy))
    nearest_x = jnp.clip(cx, -half_length_rear, half_length_front)
    nearest_y = jnp.clip(cy, -half_width, half_width)
    return outer, jnp.hypot(nearest_x - cx, nearest_y - cy)


def rigid_swept_path(vehicle: RigidVehicle, speed, turn: dict, front_overhang, rear_overhang,
                     width):  # fmt: skip
    """Swept path of a rigid vehicle in its steady turn [m]: (outer radius, inner radius, swept
    width = outer - inner) at forward speed `speed` [m/s]. The body spans `front_overhang` ahead of the front axle and
    `rear_overhang` behind the rear axle, `width` across; the turn centre in the body frame
    (CoG origin) is where the body's velocity vanishes, `(-v / r, u / r)`."""
    r = turn["yaw_rate"]
    centre = jnp.stack([-turn["sideslip_velocity"] / r, speed / r])
    outer, inner = rectangle_radii(centre, vehicle.a + front_overhang, vehicle.b + rear_overhang,
                                   0.5 * width)  # fmt: skip
    return outer, inner, outer - inner
