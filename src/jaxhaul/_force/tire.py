"""Point-contact vertical tire: a linear spring and damper between wheel and road.

Sign convention (fixed once here):

        wheel  ─┬─  z_wheel
                │   δ = h − z_wheel > 0 when compressed
        road   ─┴─  h
                    F > 0 pushes the wheel up (and the road down)
"""

import jax.numpy as jnp

TIRE_CONTACTS = ("unilateral", "bilateral")


def check_contact(contact: str) -> str:
    if contact not in TIRE_CONTACTS:
        raise ValueError(f"tire_contact must be 'unilateral' or 'bilateral'; got {contact!r}")
    return contact


def tire_force(delta, delta_rate, stiffness, damping, contact: str, mode=None):
    """Normal tire force [N] from compression `delta` [m] and its rate [m/s].

    Bilateral: F = c δ + μ δ' (may pull). Unilateral: F = c δ + μ δ' while in contact and pushing,
    0 when the wheel is off the ground (δ ≤ 0) or the damper would pull (a tire cannot pull).
    `mode` (unilateral only; bool per tire, True in contact): the contact state held fixed, as
    over a step between contact events (`jaxhaul.FusedERK` steps ended at `contact_guard`'s
    zeros): F = c δ + μ δ' in contact, 0 off, with no switch inside.
    """
    linear = stiffness * delta + damping * delta_rate
    if contact == "bilateral":
        return linear
    if mode is not None:
        return jnp.where(mode, linear, 0.0)
    return jnp.where(delta > 0, jnp.maximum(linear, 0.0), 0.0)


def contact_guard(delta, delta_rate, stiffness, damping):
    """Switching function of a unilateral tire [m]: min(δ, δ + (μ/c) δ'), > 0 exactly when the
    tire is in contact and pushing (`tire_force` > 0). Its zeros are the contact events: lift-off
    where the linear force reaches 0 (the force is continuous there), landing where δ reaches 0
    (the force jumps by μ δ' when the tire has damping)."""
    return jnp.minimum(delta, delta + damping / stiffness * delta_rate)


def tire_damper_force(delta, delta_rate, stiffness, damping, contact: str, mode=None):
    """The non-elastic part of `tire_force` [N]: F − c δ (F − c max(δ, 0) when unilateral;
    F − c δ in contact and 0 off with a `mode`).

    Written as max(μ δ', −c δ) in contact rather than as a difference, so it is exactly 0 for a
    tire without damping (no rounding residue in dissipated power).
    """
    if contact == "bilateral":
        return damping * delta_rate
    if mode is not None:
        return jnp.where(mode, damping * delta_rate, 0.0)
    return jnp.where(delta > 0, jnp.maximum(damping * delta_rate, -stiffness * delta), 0.0)


def tire_elastic_energy(delta, stiffness, contact: str, mode=None):
    """Potential of the tire spring [J]: ½ c δ², or ½ c max(δ, 0)² for a unilateral tire
    (½ c δ² in contact and 0 off with a `mode`)."""
    if contact == "unilateral":
        if mode is not None:
            return jnp.where(mode, 0.5 * stiffness * delta**2, 0.0)
        delta = jnp.maximum(delta, 0.0)
    return 0.5 * stiffness * delta**2
