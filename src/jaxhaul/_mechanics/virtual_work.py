"""Generalized forces of elements that have no potential or Rayleigh function (B8)."""

from collections.abc import Callable

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._custom_types import Coordinates, Scalar, Velocities

Deflection = Callable[[Scalar, Coordinates], Float[Array, " n_element"]]


def deflection_jacobians(
    deflection: Deflection, t: Scalar, q: Coordinates
) -> tuple[Float[Array, " n_element"], Float[Array, " n_element"], Float[Array, "n_element n_dof"]]:
    """s(t, q), ∂s/∂t and ∂s/∂q of an element deflection, in one forward-mode pass."""
    s = deflection(t, q)
    ds_dt, ds_dq = jax.jacfwd(deflection, argnums=(0, 1))(t, q)
    return s, ds_dt, ds_dq


def deflection_rate(deflection: Deflection, t: Scalar, q: Coordinates, qd: Velocities):
    """(s, ṡ) with ṡ = ∂s/∂t + (∂s/∂q) q̇."""
    return jax.jvp(deflection, (t, q), (jnp.ones_like(t), qd))


def virtual_work(
    jacobian: Float[Array, "n_element n_dof"], force: Float[Array, " n_element"]
) -> Coordinates:
    """Q = (∂s/∂q)ᵀ F: generalized forces of element forces F along their deflections s."""
    return jacobian.T @ force
