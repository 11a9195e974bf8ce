"""Horizontal tire forces from slip (seed 003, models-underground.md): linear up to the friction
limit, or the brush (Fiala) model, with combined longitudinal and lateral slip.

Sign convention (fixed once here), in the wheel frame (x along the wheel's heading, y to its
left), with `v_x, v_y` [m/s] the velocity of the contact centre over the road and `R omega` [m/s]
the wheel's rim speed:

    s_x = (R omega - v_x) / max(|v_x|, v_min)      longitudinal slip (> 0 driving, < 0 braking)
    s_y = v_y / max(|v_x|, v_min)                  lateral slip, tan(alpha) (alpha: slip angle)

The tire pushes the wheel forward when driving and against the lateral slip:

    phi = sqrt((C_x s_x)^2 + (C_y s_y)^2)          the linear force the slip asks for [N]
    F = saturation(phi; mu N)                      its magnitude, at most mu N
    F_x = F C_x s_x / phi,   F_y = -F C_y s_y / phi

`C_x` [N per unit slip] and `C_y` [N/rad] are the longitudinal and cornering stiffnesses (each
tire's, or an axle's with N the axle load). Saturations, with `lambda = phi / (3 mu N)`:

- `"linear"`: F = min(phi, mu N) (the seed's piecewise-linear F = C s up to the limit).
- `"fiala"`: F = mu N (3 lambda - 3 lambda^2 + lambda^3) for lambda < 1, else mu N: the brush
  model with a parabolic pressure distribution (Fiala 1954; Pacejka, Tire and Vehicle Dynamics,
  ch. 3), whose small-slip slope is C and which reaches mu N smoothly (zero slope) at lambda = 1.

`v_min` keeps the slips finite at standstill; below it the slips are velocity differences over
`v_min` (a linear viscous tire), so the forces stay Lipschitz.
"""

import jax.numpy as jnp

TIRE_MODELS = ("linear", "fiala")
V_MIN = 0.1  # m/s: slips below this speed are relative to it (standstill regularization)
_PHI_FLOOR = 1e-9  # N: keeps d(phi)/d(slip) finite at zero slip


def check_tire_model(model: str) -> str:
    if model not in TIRE_MODELS:
        raise ValueError(f"tire_model must be one of {TIRE_MODELS}; got {model!r}")
    return model


def slips(v_x, v_y, rim_speed, v_min=V_MIN):
    """(s_x, s_y): longitudinal slip and lateral slip tan(alpha) (see the module docstring)."""
    speed = jnp.sqrt(v_x**2 + v_min**2)  # a smooth max(|v_x|, v_min)
    return (rim_speed - v_x) / speed, v_y / speed


def adhesion_margin(phi, capacity):
    """1 − phi / (mu N) [-], > 0 where a `"linear"` tire is in its linear range: the switching
    function of its friction limit (contact events end steps where it crosses zero). The brush
    law reaches mu N with zero slope and zero curvature: nothing there needs an event."""
    return 1.0 - phi / jnp.maximum(capacity, 1e-12)


def saturation_ratio(phi, capacity, model: str, mode=None):
    """F / phi: the saturated force over the linear one, for `phi` >= 0 and capacity `mu N` [N]
    (1 in the linear range). `mode` (`"linear"` only; True in the linear range): the range held
    fixed, as over a step between contact events: 1, or mu N / phi (the force at its limit).
    """
    capacity = jnp.maximum(capacity, 1e-12)  # a wheel that carries no load transmits nothing
    if mode is not None:
        if model != "linear":
            raise ValueError("a held friction range is for the \"linear\" tire model only")
        return jnp.where(mode, 1.0, capacity / phi)
    lam = phi / (3.0 * capacity)
    saturated = 1.0 / (3.0 * jnp.maximum(lam, 1.0 / 3.0 if model == "linear" else 1.0))
    if model == "linear":
        return jnp.where(lam < 1.0 / 3.0, 1.0, saturated)
    lam_in = jnp.minimum(lam, 1.0)
    return jnp.where(lam < 1.0, 1.0 - lam_in + lam_in**2 / 3.0, saturated)


def linear_demand(s_x, s_y, c_x, c_y):
    """phi [N]: the linear force the slips ask for (floored, so its derivative stays finite at
    zero slip)."""
    return jnp.sqrt((c_x * s_x) ** 2 + (c_y * s_y) ** 2 + _PHI_FLOOR**2)


def slip_forces(s_x, s_y, normal_load, c_x, c_y, mu, model: str, mode=None):
    """(F_x, F_y) [N] in the wheel frame from the slips, the normal load N [N] (>= 0), the
    stiffnesses and the friction coefficient; |(F_x, F_y)| <= mu N (`mode`:
    `saturation_ratio`'s held range)."""
    fx_lin, fy_lin = c_x * s_x, -c_y * s_y
    phi = linear_demand(s_x, s_y, c_x, c_y)
    ratio = saturation_ratio(phi, mu * jnp.maximum(normal_load, 0.0), model, mode)
    return ratio * fx_lin, ratio * fy_lin


def lateral_force(s_y, normal_load, c_y, mu, model: str, mode=None):
    """F_y [N] of a free-rolling tire (no longitudinal slip) at lateral slip `s_y`."""
    return slip_forces(jnp.zeros_like(s_y), s_y, normal_load, 0.0, c_y, mu, model, mode)[1]
