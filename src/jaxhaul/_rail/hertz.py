"""Hertz contact of a wheel on a rail: the contact ellipse, its pressure and the approach.

Two bodies touch at a point where their principal relative curvatures are aligned with the
rolling direction `x` and the lateral direction `y` (the wheel's and the rail's principal axes
coincide, as for a wheel on a straight rail). With the wheel's rolling radius `r_w`, the wheel's
transverse profile radius `R_wy` and the rail head's transverse radius `R_ry` (the rail's
longitudinal radius is infinite):

    A = 1 / (2 r_w)                         (curvature sum in the rolling direction) [1/m]
    B = (1 / R_wy + 1 / R_ry) / 2           (curvature sum in the lateral direction) [1/m]
    cos(theta) = |B - A| / (A + B)          (Hertz's auxiliary angle theta)

A radius is positive when the surface is convex; a concave (hollow-worn) wheel profile has a
negative `R_wy`, and a conical tread is flat across (`R_wy = inf`). The contact is elliptic with
major semi-axis `alpha` along the direction of the smaller curvature sum and minor semi-axis
`beta = k alpha` (`k = beta / alpha = sqrt(1 - e^2)`, `e` the eccentricity). Hertz's equations
(Johnson, Contact Mechanics, 1985, sec. 4.2) with `E* = 1 / ((1 - nu_1^2) / E_1 +
(1 - nu_2^2) / E_2)`, the complete elliptic integrals `K(e)`, `E(e)` and `p0 = 3 N / (2 pi a b)`:

    A_minor = p0 beta (K - E) / (E* alpha^2 e^2)
    A_major = p0 beta (E / k^2 - K) / (E* alpha^2 e^2)
    ratio   = A_major / A_minor = (1 + cos theta) / (1 - cos theta) = (K - D) / (k^2 D)
    alpha^3 = 3 N E(e) / (2 pi k^2 E* (A + B))
    delta   = p0 beta K(e) / E*                (approach of distant points) [m]

with `D = (K - E) / e^2`, computed without cancellation by the arithmetic-geometric mean below,
so that the equations stay regular at the sphere (`k = 1`, `cos theta = 0`). The axis ratio
`k` is found by Newton's method in `log k` from Hertz's own approximation `k = ratio^(-2/3)`;
the last step is taken from a stopped-gradient iterate, so derivatives are those of the implicit
function (exact to the converged tolerance), not of the unrolled iteration.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._compile import filter_jit
from .._custom_types import Scalar, ScalarLike

STEEL_YOUNGS_MODULUS = 2.1e11  # [Pa], wheel and rail steel (EN 13262, EN 13674-1 typical)
STEEL_POISSON_RATIO = 0.28  # [-], as in Kalker's and Polach's worked examples

_AGM_STEPS = 10  # quadratic convergence: 10 steps reach 1e-16 for k down to 1e-30
_NEWTON_STEPS = 8  # from k = ratio^(-2/3) (within 10 %), 8 steps reach machine precision


def _agm_kd(k):
    """`(K, D)` with `K = K(e)` and `D = (K - E) / e^2` from the complementary modulus
    `k = sqrt(1 - e^2)` in (0, 1] by the arithmetic-geometric mean (Abramowitz and Stegun,
    17.6.1-17.6.4): `a_0 = 1, b_0 = k`, `K = pi / (2 a_inf)`,
    `K - E = K sum_n 2^(n-1) c_n^2` with `c_0^2 = e^2` and `c_(n+1) = c_n^2 / (4 a_(n+1))`.
    Dividing by `e^2` term by term (`s_n = c_n^2 / e^2`, `s_0 = 1`) removes the cancellation."""
    m = (1.0 - k) * (1.0 + k)

    def step(_, carry):
        a, b, s, total, power = carry
        a, b = 0.5 * (a + b), jnp.sqrt(a * b)
        s = m * s**2 / (16.0 * a**2)
        return a, b, s, total + 2.0 * power * s, 2.0 * power

    one = jnp.ones_like(k)
    # A rolled loop (scan) keeps the compiled graph small under nested grad and vmap.
    a, _, _, total, _ = jax.lax.fori_loop(0, _AGM_STEPS, step, (one, k, one, 0.5 * one, 0.5 * one))
    K = jnp.pi / (2.0 * a)
    return K, K * total


def ellipk(m: ScalarLike) -> Scalar:
    """Complete elliptic integral of the first kind `K(m) = int_0^(pi/2) dphi /
    sqrt(1 - m sin^2 phi)` for the parameter `m = k^2` in [0, 1) (scipy's convention), by the
    arithmetic-geometric mean (10 steps, float64-exact)."""
    m = jnp.asarray(m, dtype=float)
    return _agm_kd(jnp.sqrt(1.0 - m))[0]


def ellipe(m: ScalarLike) -> Scalar:
    """Complete elliptic integral of the second kind `E(m) = int_0^(pi/2)
    sqrt(1 - m sin^2 phi) dphi` for the parameter `m = k^2` in [0, 1] (scipy's convention), by
    the arithmetic-geometric mean."""
    m = jnp.asarray(m, dtype=float)
    K, D = _agm_kd(jnp.sqrt(1.0 - m))
    return K - m * D


def _log_ratio(t):
    """log of the curvature ratio `A_major / A_minor` for the axis ratio `k = exp(t)`."""
    k = jnp.exp(t)
    K, D = _agm_kd(k)
    return jnp.log((K - D) / D) - 2.0 * t


def hertz_axis_ratio(curvature_ratio: ScalarLike) -> Scalar:
    """Axis ratio `k = minor / major` (in (0, 1]) of the Hertz ellipse for the curvature-sum
    ratio `A_major / A_minor = larger / smaller >= 1`: the root of `(K - D) / (k^2 D) = ratio`
    (see the module docstring), solved by Newton's method in `log k`."""
    return _axis_ratio(jnp.asarray(curvature_ratio, dtype=float))


@filter_jit  # called with arrays only, so one compilation per shape
def _axis_ratio(curvature_ratio):
    target = jnp.log(curvature_ratio)
    target = eqx.error_if(target, target < 0, "hertz_axis_ratio: curvature_ratio must be >= 1")
    fixed = jax.lax.stop_gradient(target)

    def newton(_, t):
        f, df = jax.value_and_grad(_log_ratio)(t)
        return jnp.clip(t - (f - fixed) / df, -60.0, 0.0)

    t0 = jax.lax.fori_loop(0, _NEWTON_STEPS, newton, -2.0 / 3.0 * fixed)
    # One more step from the stopped iterate: its derivative is 1 / (d log ratio / dt), the
    # implicit function's.
    f, df = jax.value_and_grad(_log_ratio)(t0)
    return jnp.exp(t0 - (f - target) / jax.lax.stop_gradient(df))


def effective_modulus(youngs_modulus: ScalarLike, poisson_ratio: ScalarLike,
                      other_youngs_modulus: ScalarLike | None = None,
                      other_poisson_ratio: ScalarLike | None = None) -> Scalar:
    """Contact modulus `E* = 1 / ((1 - nu_1^2) / E_1 + (1 - nu_2^2) / E_2)` [Pa]; the second
    body defaults to the first (same material: `E* = E / (2 (1 - nu^2))`)."""
    E1, nu1 = jnp.asarray(youngs_modulus, dtype=float), jnp.asarray(poisson_ratio, dtype=float)
    E2 = E1 if other_youngs_modulus is None else jnp.asarray(other_youngs_modulus, dtype=float)
    nu2 = nu1 if other_poisson_ratio is None else jnp.asarray(other_poisson_ratio, dtype=float)
    return 1.0 / ((1.0 - nu1**2) / E1 + (1.0 - nu2**2) / E2)


class HertzContact(eqx.Module):
    """The Hertz solution for one wheel-rail contact (all fields scalars).

    **Attributes:**

    - `a` [m]: semi-axis in the rolling direction `x`; `b` [m]: lateral semi-axis (`y`).
    - `max_pressure` [Pa]: `p0 = 3 N / (2 pi a b)`, the pressure at the centre.
    - `approach` [m]: mutual approach of distant points of the two bodies.
    - `A`, `B` [1/m]: curvature sums in `x` and `y`; `theta` [rad]: Hertz's auxiliary angle
      `arccos(|B - A| / (A + B))`.
    - `eccentricity` [-]: `sqrt(1 - (minor / major)^2)`.
    """

    a: Float[Array, ""]
    b: Float[Array, ""]
    max_pressure: Float[Array, ""]
    approach: Float[Array, ""]
    A: Float[Array, ""]
    B: Float[Array, ""]
    theta: Float[Array, ""]
    eccentricity: Float[Array, ""]


def hertz_ellipse(normal_load: ScalarLike, A: ScalarLike, B: ScalarLike,
                  contact_modulus: ScalarLike) -> HertzContact:
    """Hertz ellipse for curvature sums `A` (rolling direction) and `B` (lateral) [1/m], both
    > 0, under `normal_load` [N] (> 0) with the contact modulus `E*` [Pa]
    (`effective_modulus`)."""
    return _ellipse(*(jnp.asarray(v, dtype=float) for v in (normal_load, A, B, contact_modulus)))


@filter_jit
def _ellipse(N, A, B, Es):
    A = eqx.error_if(A, (A <= 0) | (B <= 0), "hertz: curvature sums A and B must both be > 0")
    N = eqx.error_if(N, N <= 0, "hertz: normal_load must be > 0")
    k = _axis_ratio(jnp.maximum(A, B) / jnp.minimum(A, B))
    K, D = _agm_kd(k)
    m = (1.0 - k) * (1.0 + k)
    major = (3.0 * N * (K - m * D) / (2.0 * jnp.pi * k**2 * Es * (A + B))) ** (1.0 / 3.0)
    minor = k * major
    # The major axis lies along the direction of the smaller curvature sum.
    a, b = jnp.where(A <= B, major, minor), jnp.where(A <= B, minor, major)
    p0 = 3.0 * N / (2.0 * jnp.pi * a * b)
    theta = jnp.arccos(jnp.abs(B - A) / (A + B))
    return HertzContact(a=a, b=b, max_pressure=p0, approach=p0 * minor * K / Es, A=A, B=B,
                        theta=theta, eccentricity=jnp.sqrt(m))


def hertz_contact(normal_load: ScalarLike, wheel_radius: ScalarLike,
                  wheel_transverse_radius: ScalarLike, rail_transverse_radius: ScalarLike, *,
                  youngs_modulus: ScalarLike = STEEL_YOUNGS_MODULUS,
                  poisson_ratio: ScalarLike = STEEL_POISSON_RATIO,
                  rail_youngs_modulus: ScalarLike | None = None,
                  rail_poisson_ratio: ScalarLike | None = None) -> HertzContact:
    """Hertz contact ellipse of a wheel on a rail.

    **Arguments:**

    - `normal_load` [N]: wheel load normal to the contact (> 0).
    - `wheel_radius` [m]: rolling radius `r_w` (curvature `1 / r_w` in the rolling direction).
    - `wheel_transverse_radius` [m]: the wheel profile's radius across the tread at the contact
      (`jnp.inf` for a cone, negative for a concave profile).
    - `rail_transverse_radius` [m]: the rail head's radius across the rail (e.g. 0.3 m for
      UIC 60); the rail's longitudinal radius is infinite.
    - `youngs_modulus` [Pa], `poisson_ratio` [-]: the wheel's material (steel by default).
    - `rail_youngs_modulus` [Pa], `rail_poisson_ratio` [-]: the rail's, if different.

    **Returns:** a `HertzContact` (`a` along the rolling direction, `b` lateral).
    """
    A = 0.5 / jnp.asarray(wheel_radius, dtype=float)
    B = 0.5 * (1.0 / jnp.asarray(wheel_transverse_radius, dtype=float)
               + 1.0 / jnp.asarray(rail_transverse_radius, dtype=float))
    Es = effective_modulus(youngs_modulus, poisson_ratio, rail_youngs_modulus, rail_poisson_ratio)
    return hertz_ellipse(normal_load, A, B, Es)
