"""Linear stability of a vehicle's steady motion over speed, and its critical speed (the
lowest speed where an eigenvalue crosses into the right half plane: a Hopf point).

Any Lagrangian system with a `speed` field [m/s] whose steady motion is `q = 0` (the wheelset;
a rail vehicle in a frame moving with the track) is linearized by autodiff
(`jaxhaul._analysis.linearize`: `M q'' + C q' + K q = 0`), its first-order state matrix
`[[0, 1], [-M^-1 K, -M^-1 C]]` solved for its eigenvalues at every speed of a grid in one vmapped
call, and the first sign change of the largest real part refined by Brent's method
(`scipy.optimize.brentq`, to 1e-10 m/s) on the same eigenvalue function.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._compile import jit
from .._analysis.linearize import linearize
from .._mechanics.system import AbstractLagrangianSystem


def state_matrix(system: AbstractLagrangianSystem):
    """The first-order state matrix (2n, 2n) of `system` linearized about q = 0."""
    n = system.n_dof
    lin = linearize(system, jnp.zeros(n))
    m_inv = jnp.linalg.inv(lin.M)
    return jnp.block([[jnp.zeros((n, n)), jnp.eye(n)], [-m_inv @ lin.K, -m_inv @ lin.C]])


def _speed_holder(system):
    """The module with the `speed` field: the system, or the one a `SuspendedSystem` holds."""
    return system if hasattr(system, "speed") else _speed_holder(system.system)


def _at_speed(system, speed):
    return eqx.tree_at(lambda s: _speed_holder(s).speed, system, jnp.asarray(speed, dtype=float))


@jit
def eigenvalues_over_speeds(system: AbstractLagrangianSystem, speeds):
    """Eigenvalues (n_speed, 2n) [1/s] of the linearized system at each speed [m/s]."""
    return jax.vmap(lambda v: jnp.linalg.eigvals(state_matrix(_at_speed(system, v))))(speeds)


def stability_over_speeds(system: AbstractLagrangianSystem, speeds) -> dict:
    """Eigen-analysis over a speed grid and the critical speed.

    **Returns:** `speeds_m_s`, `max_real_part` [1/s] per speed, `critical_speed_m_s` (the first
    crossing from stable to unstable, refined; None if none in the grid; the lowest grid speed
    itself if the system is already unstable there, flagged by `unstable_at_lowest_speed`),
    `frequency_hz` (of the crossing eigenvalue there), and `eigenvalues` (real and imaginary
    parts per speed).
    """
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(speeds <= 0) or np.any(np.diff(speeds) <= 0):
        raise ValueError("speeds must be an increasing list of at least 2 positive values [m/s]")
    eig = np.asarray(eigenvalues_over_speeds(system, jnp.asarray(speeds)))
    growth = eig.real.max(axis=1)

    def largest(v):
        return float(np.asarray(eigenvalues_over_speeds(system, jnp.asarray([v]))).real.max())

    critical, frequency = None, None
    unstable_low = bool(growth[0] > 0)
    crossings = np.nonzero((growth[:-1] <= 0) & (growth[1:] > 0))[0]
    if unstable_low:
        critical = float(speeds[0])
    elif crossings.size:
        k = int(crossings[0])
        from scipy.optimize import brentq  # here: scipy.optimize costs 0.4 s at import

        critical = float(brentq(largest, speeds[k], speeds[k + 1], xtol=1e-10, rtol=1e-14))
    if critical is not None:
        lam = np.asarray(eigenvalues_over_speeds(system, jnp.asarray([critical])))[0]
        frequency = float(abs(lam[np.argmax(lam.real)].imag) / (2 * np.pi))
    return {
        "speeds_m_s": speeds.tolist(),
        "max_real_part": growth.tolist(),
        "critical_speed_m_s": critical,
        "frequency_hz": frequency,
        "unstable_at_lowest_speed": unstable_low,
        "eigenvalues": {"real": eig.real.tolist(), "imag": eig.imag.tolist()},
    }
