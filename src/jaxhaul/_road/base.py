"""Road profiles and the two-track road with a grade."""

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._custom_types import Scalar, ScalarLike


class AbstractProfile(eqx.Module):
    """An irregularity height h(x) [m] along one wheel track, measured normal to the road plane.

    x [m] is the distance along the road (uphill positive on a grade).
    """

    @abc.abstractmethod
    def height(self, x: ScalarLike) -> Scalar:
        """h(x) [m]."""


class FlatProfile(AbstractProfile):
    """h(x) = 0."""

    def height(self, x: ScalarLike) -> Scalar:
        return jnp.zeros_like(jnp.asarray(x, dtype=float))


def slope(profile: AbstractProfile, x: ScalarLike) -> Scalar:
    """dh/dx [m/m] by forward-mode autodiff."""
    x = jnp.asarray(x, dtype=float)
    return jax.jvp(profile.height, (x,), (jnp.ones_like(x),))[1]


class Road(eqx.Module):
    """A straight road: a longitudinal grade and an irregularity profile on each wheel track.

    **Attributes:**

    - `left`, `right`: profiles of the left and right wheel tracks.
    - `grade`: rise over run [-] (0.07 for 7 %), positive uphill in +x.

    A single-track vehicle (quarter car, planar truck) sees the mean of the two tracks: the
    bounce input of a symmetric vehicle.
    """

    left: AbstractProfile
    right: AbstractProfile
    grade: Float[Array, ""] = eqx.field(converter=lambda g: jnp.asarray(g, dtype=float))

    @property
    def angle(self) -> Scalar:
        """Grade angle alpha = atan(grade) [rad]."""
        return jnp.arctan(self.grade)

    def height(self, x: ScalarLike, side: int = 0) -> Scalar:
        """Irregularity height [m] under a contact at `x` on `side` (+1 left, -1 right, 0 centre)."""
        if side > 0:
            return self.left.height(x)
        if side < 0:
            return self.right.height(x)
        return 0.5 * (self.left.height(x) + self.right.height(x))


def make_road(
    profile: AbstractProfile, *, grade: ScalarLike = 0.0, track: str = "both"
) -> Road:
    """A road with `profile` on `track` ("both", "left" or "right") and a flat other track."""
    if track == "both":
        return Road(profile, profile, grade)
    if track == "left":
        return Road(profile, FlatProfile(), grade)
    if track == "right":
        return Road(FlatProfile(), profile, grade)
    raise ValueError(f"road track must be 'both', 'left' or 'right'; got {track!r}")
