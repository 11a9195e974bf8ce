"""Deterministic profiles (the flat one is in `base`): cosine bump, harmonic, tabulated, sums."""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._custom_types import Scalar, ScalarLike
from .base import AbstractProfile


def _scalar(x):
    return jnp.asarray(x, dtype=float)


class CosineBump(AbstractProfile):
    """One cosine bump: h = height/2 (1 − cos(2π (x − position)/length)) on [position, position + length].

    **Attributes:**

    - `bump_height`: peak height [m] (negative for a pothole).
    - `length`: base length [m].
    - `position`: start of the bump [m].
    """

    bump_height: Float[Array, ""] = eqx.field(converter=_scalar)
    length: Float[Array, ""] = eqx.field(converter=_scalar)
    position: Float[Array, ""] = eqx.field(converter=_scalar)

    def height(self, x: ScalarLike) -> Scalar:
        u = (x - self.position) / self.length
        inside = (u >= 0) & (u <= 1)
        return jnp.where(inside, 0.5 * self.bump_height * (1 - jnp.cos(2 * jnp.pi * u)), 0.0)


class Harmonic(AbstractProfile):
    """h(x) = amplitude sin(2π x / wavelength + phase).

    **Attributes:**

    - `amplitude` [m], `wavelength` [m], `phase` [rad].
    """

    amplitude: Float[Array, ""] = eqx.field(converter=_scalar)
    wavelength: Float[Array, ""] = eqx.field(converter=_scalar)
    phase: Float[Array, ""] = eqx.field(converter=_scalar, default=0.0)

    def height(self, x: ScalarLike) -> Scalar:
        return self.amplitude * jnp.sin(2 * jnp.pi * x / self.wavelength + self.phase)


class TableProfile(AbstractProfile):
    """A measured profile: linear interpolation of (x, h) samples, constant beyond the ends.

    **Attributes:**

    - `x`: increasing stations [m].
    - `h`: heights [m].
    """

    x: Float[Array, " n"] = eqx.field(converter=_scalar)
    h: Float[Array, " n"] = eqx.field(converter=_scalar)

    def __check_init__(self):
        if self.x.ndim != 1 or self.x.shape != self.h.shape or self.x.shape[0] < 2:
            raise ValueError(
                "table road needs two equal-length columns x, h with at least 2 rows; "
                f"got x {self.x.shape}, h {self.h.shape}"
            )

    def height(self, x: ScalarLike) -> Scalar:
        return jnp.interp(x, self.x, self.h)


class SumProfile(AbstractProfile):
    """The sum of several profiles (for example a random road plus an obstacle)."""

    parts: tuple[AbstractProfile, ...]

    def height(self, x: ScalarLike) -> Scalar:
        return sum((p.height(x) for p in self.parts), start=jnp.zeros_like(_scalar(x)))

