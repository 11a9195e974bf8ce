"""jaxtyping aliases used across jaxhaul."""

from jaxtyping import Array, ArrayLike, Float

Scalar = Float[Array, ""]
ScalarLike = float | Float[ArrayLike, ""]
Coordinates = Float[Array, "n_dof"]
Velocities = Float[Array, "n_dof"]
State = Float[Array, " n_state"]
MassMatrix = Float[Array, "n_dof n_dof"]
TireVector = Float[Array, "n_tire"]
