"""ISO 8608 random road profiles as seeded sums of cosines."""

import jax.numpy as jnp
import jax.random as jr
from jaxtyping import Array, Float, PRNGKeyArray

from .._custom_types import Scalar, ScalarLike
from .base import AbstractProfile

# ISO 8608:2016 Table 1, displacement PSD Gd(n0) at n0 = 0.1 cycles/m [m^3], the geometric mean of
# each class (not its upper limit): A 16, B 64, ... H 262144, in units of 1e-6 m^3; waviness w = 2.
ISO8608_GD_N0 = {c: 16e-6 * 4.0**i for i, c in enumerate("ABCDEFGH")}
ISO8608_N0 = 0.1  # reference spatial frequency [cycles/m]
ISO8608_WAVINESS = 2.0


def iso8608_psd(n: Float[Array, "..."], road_class: str) -> Float[Array, "..."]:
    """Gd(n) = Gd(n0) (n/n0)^-2 [m^3] for an ISO 8608 class ("A" to "H"), n in cycles/m."""
    return ISO8608_GD_N0[_check_class(road_class)] * (n / ISO8608_N0) ** (-ISO8608_WAVINESS)


def _check_class(road_class: str) -> str:
    if road_class not in ISO8608_GD_N0:
        raise ValueError(f"ISO 8608 class must be one of A-H; got {road_class!r}")
    return road_class


class ISO8608Profile(AbstractProfile):
    """h(x) = Σ A_i cos(2π n_i x + φ_i), A_i = sqrt(2 Gd(n_i) Δn_i), random phases φ_i.

    The variance equals ∫ Gd(n) dn over the band (midpoint rule on log-spaced bins).

    **Attributes:**

    - `frequencies`: spatial frequencies n_i [cycles/m].
    - `amplitudes`: A_i [m].
    - `phases`: φ_i [rad].
    """

    frequencies: Float[Array, " n"]
    amplitudes: Float[Array, " n"]
    phases: Float[Array, " n"]

    def height(self, x: ScalarLike) -> Scalar:
        arg = 2 * jnp.pi * self.frequencies * jnp.asarray(x, dtype=float) + self.phases
        return jnp.sum(self.amplitudes * jnp.cos(arg))


def iso8608_profile(
    road_class: str,
    *,
    key: PRNGKeyArray,
    n_min: float = 0.011,
    n_max: float = 2.83,
    n_components: int = 256,
    scale: float = 1.0,
) -> ISO8608Profile:
    """Draw an ISO 8608 profile of `road_class` over [n_min, n_max] cycles/m (the standard's band).

    `scale` multiplies the heights (for "small irregularities" below a class).
    """
    gd = ISO8608_GD_N0[_check_class(road_class)]
    edges = jnp.geomspace(n_min, n_max, n_components + 1)
    n = jnp.sqrt(edges[:-1] * edges[1:])
    dn = jnp.diff(edges)
    psd = gd * (n / ISO8608_N0) ** (-ISO8608_WAVINESS)
    phases = jr.uniform(key, (n_components,), minval=0.0, maxval=2 * jnp.pi)
    return ISO8608Profile(n, scale * jnp.sqrt(2 * psd * dn), phases)


def iso8608_variance(road_class: str, n_min: float = 0.011, n_max: float = 2.83) -> float:
    """Exact ∫ Gd(n) dn over [n_min, n_max] [m^2] (reference for tests)."""
    gd = ISO8608_GD_N0[_check_class(road_class)]
    return gd * ISO8608_N0**2 * (1 / n_min - 1 / n_max)


