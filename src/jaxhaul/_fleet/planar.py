"""Planar kinematics shared by the rigid and articulated vehicles: headings and the smooth
steering ramp."""

import jax.numpy as jnp


def heading(psi):
    """Unit vector `e(psi) = (cos psi, sin psi)` along a heading [rad]."""
    return jnp.stack([jnp.cos(psi), jnp.sin(psi)])


def left_normal(psi):
    """Unit vector `n(psi) = (-sin psi, cos psi)`, `e(psi)` turned 90 degrees to the left."""
    return jnp.stack([-jnp.sin(psi), jnp.cos(psi)])


def smooth_ramp(t, duration):
    """0 -> 1 over `duration` [s], `u^3 (10 - 15 u + 6 u^2)` with `u = clip(t / duration, 0, 1)`:
    zero first and second derivatives at both ends (the rheonomic terms stay continuous)."""
    u = jnp.clip(t / duration, 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)
