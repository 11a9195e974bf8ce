"""Suspension and drivetrain force elements of the seed-002 car (models-adaptive-car.md).

Sign convention: a suspension element acts along its deflection `s` [m], positive in
compression; its force `F` [N] is positive when it pushes the two bodies apart (as a spring in
compression does), so it enters a Lagrangian system as Q = −(∂s/∂q)ᵀ F (`jaxhaul.virtual_work`),
or through its energy E(s) in Π, F = dE/ds.

- `progressive_spring_energy`: a nonlinear elastic element, k s + k3 s³ with bump and rebound
  stops past their clearances (piecewise: force continuous, stiffness steps at the stops).
- `adaptive_damper_force`: a damper whose coefficient c(u) = c_min + (c_max − c_min) u is set by a
  control action u ∈ [0, 1] from a control law: passive, "factory tuning" (asymmetric bump and
  rebound), skyhook or groundhook (semi-active, smoothed with an explicit width, or on-off with
  its sliding motion resolved).
- `dry_friction_force`: P tanh(ṡ / v_f), a regularised P sign(ṡ); its Lipschitz constant in ṡ
  is P / v_f, which grows without bound as the width v_f → 0 (the exact sign is not Lipschitz).
- `torsional_energy`: a torsional spring, such as the tire between rim and contact patch.
"""

import jax
import jax.numpy as jnp

DAMPER_LAWS = ("passive", "factory", "skyhook", "groundhook")


def check_damper_law(law: str) -> str:
    """`law` if it is one of `DAMPER_LAWS`, else a ValueError naming them."""
    if law not in DAMPER_LAWS:
        raise ValueError(f"damper_law must be one of {DAMPER_LAWS}; got {law!r}")
    return law


CONTROL_SWITCHES = ("smooth", "on-off")


def check_control_switch(switch: str) -> str:
    """`switch` if it is one of `CONTROL_SWITCHES`, else a ValueError naming them."""
    if switch not in CONTROL_SWITCHES:
        raise ValueError(f"control_switch must be one of {CONTROL_SWITCHES}; got {switch!r}")
    return switch


def progressive_spring_energy(s, k, k3=0.0, bump_clearance=jnp.inf, bump_rate=0.0,
                              rebound_clearance=jnp.inf, rebound_rate=0.0):  # fmt: skip
    """Elastic energy [J] of a progressive spring with stops at deflection `s` [m].

        E = ½ k s² + ¼ k3 s⁴ + ½ k_b max(s − s_b, 0)² + ½ k_r max(−s − s_r, 0)²

    `k` [N/m], `k3` [N/m³] (progression), `bump_clearance` s_b and `rebound_clearance` s_r [m]
    (travel before each stop engages; inf: no stop), `bump_rate` k_b, `rebound_rate` k_r [N/m].
    """
    bump = jnp.maximum(s - bump_clearance, 0.0)
    rebound = jnp.maximum(-s - rebound_clearance, 0.0)
    return (0.5 * k * s**2 + 0.25 * k3 * s**4
            + 0.5 * bump_rate * bump**2 + 0.5 * rebound_rate * rebound**2)  # fmt: skip


def progressive_spring_force(s, *args, **kwargs):
    """F = dE/ds [N] of `progressive_spring_energy` (same arguments), by autodiff."""
    return jax.grad(lambda x: progressive_spring_energy(x, *args, **kwargs))(jnp.asarray(s, float))


def damper_switching_function(law: str, s_rate, body_velocity, wheel_velocity):
    """g of an adaptive damper `law`, which asks for the hard end (u → 1) where g > 0:
    "factory" ṡ [m/s]; "skyhook" −ż_body ṡ and "groundhook" ż_wheel ṡ [m²/s²] (`damper_control`)."""
    if law == "factory":
        return s_rate
    if law == "skyhook":
        return -body_velocity * s_rate
    if law == "groundhook":
        return wheel_velocity * s_rate
    raise ValueError(f"damper law must be one of {DAMPER_LAWS}; got {law!r}")


def damper_control(law: str, s_rate, body_velocity, wheel_velocity, width, *,
                   switch: str = "smooth", mode=None):  # fmt: skip
    """Control action u ∈ [0, 1] of a semi-active damper.

    - "passive": u = 1 (the damper at c_max; use c_min = c_max for a plain linear damper).
    - "factory": u = 1 in compression (bump), 0 in extension (rebound), switched smoothly over
      `width` [m/s] of deflection rate: an asymmetric passive damper.
    - "skyhook": u → 1 when the damper force opposes the body's absolute velocity
      (ż_body ṡ_ext > 0, with ṡ_ext = −ṡ the extension rate), else 0 (Karnopp's on-off law).
    - "groundhook": the same with the wheel's velocity.

    `switch` "smooth": a logistic function of the switching function g
    (`damper_switching_function`) over `width` (width² for the products), so u is smooth and its
    derivatives are bounded by about 1 / (4 width²) (its Lipschitz constant). "on-off": u = 1
    where g > 0, else 0 (`width` unused), or `mode` (u per switch, from the system that knows
    the accelerations: `RideSystem.switch_controls`, which resolves the sliding motion on g = 0).
    """
    if law == "passive":
        return jnp.ones_like(s_rate)
    check_control_switch(switch)
    g = damper_switching_function(law, s_rate, body_velocity, wheel_velocity)
    if switch == "on-off":
        return jnp.where(g > 0, 1.0, 0.0) if mode is None else mode
    return jax.nn.sigmoid(g / (width if law == "factory" else width**2))


def adaptive_damper_force(s_rate, c_min, c_max, u):
    """F = (c_min + (c_max − c_min) u) ṡ [N], pushing apart when ṡ > 0 (compression), so it
    always dissipates: F ṡ ≥ 0 for u ∈ [0, 1] and 0 ≤ c_min ≤ c_max [N s/m]."""
    return (c_min + (c_max - c_min) * u) * s_rate


def dry_friction_force(s_rate, friction, width):
    """F = P tanh(ṡ / v_f) [N]: dry friction P [N] regularised over `width` v_f [m/s]."""
    return friction * jnp.tanh(s_rate / width)


def dry_friction_lipschitz(friction, width):
    """Lipschitz constant of `dry_friction_force` in ṡ [N s/m]: P / v_f (at ṡ = 0)."""
    return friction / width


def torsional_energy(angle, stiffness):
    """½ k_θ θ² [J] of a torsional spring twisted by `angle` [rad], `stiffness` [N m/rad]."""
    return 0.5 * stiffness * angle**2
