"""Generalized forces of elements that have no potential or Rayleigh function (B8)."""

from collections.abc import Callable

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._custom_types import Coordinates, Scalar, ScalarLike, Velocities

Deflection = Callable[[Scalar, Coordinates], Float[Array, " n_element"]]


def deflection_jacobians(
    deflection: Deflection, t: ScalarLike, q: Coordinates
) -> tuple[Float[Array, " n_element"], Float[Array, " n_element"], Float[Array, "n_element n_dof"]]:
    """s(t, q), ∂s/∂t and ∂s/∂q of an element deflection, in one forward-mode pass."""
    s = deflection(t, q)
    ds_dt, ds_dq = jax.jacfwd(deflection, argnums=(0, 1))(t, q)
    return s, ds_dt, ds_dq


def deflection_rate(deflection: Deflection, t: ScalarLike, q: Coordinates, qd: Velocities):
    """(s, ṡ) with ṡ = ∂s/∂t + (∂s/∂q) q̇."""
    return jax.jvp(deflection, (t, q), (jnp.ones_like(t), qd))


def virtual_work(
    jacobian: Float[Array, "n_element n_dof"], force: Float[Array, " n_element"]
) -> Coordinates:
    """Q = −(∂s/∂q)ᵀ F: generalized forces of elements with compression s and force F.

    Sign convention of every jaxhaul element (spring, damper, tire): s > 0 in compression, F > 0
    pushes the element's ends apart, and the element takes power F ṡ from the system. A
    potential V(s) is the special case F = V'(s), for which Q = −∂V/∂q.
    """
    return -(jacobian.T @ force)
