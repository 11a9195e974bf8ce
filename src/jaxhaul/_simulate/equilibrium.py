"""Static equilibrium by a Newton root solve (optimistix) of the Euler-Lagrange equations."""

import equinox as eqx
import jax.numpy as jnp
import optimistix as optx

from .._custom_types import Coordinates, ScalarLike
from .._mechanics.euler_lagrange import accelerations, inverse_mass_matrix
from .._mechanics.system import AbstractLagrangianSystem


class Equilibrium(eqx.Module):
    """A static equilibrium: `q` [coordinates] and the optimistix `result`."""

    q: Coordinates
    result: optx.RESULTS


def static_equilibrium(
    system: AbstractLagrangianSystem,
    t: ScalarLike = 0.0,
    q_guess: Coordinates | None = None,
    *,
    rtol: float = 1e-12,
    atol: float = 1e-10,
    max_steps: int = 64,
    throw: bool = True,
) -> Equilibrium:
    """The q at which q̈ = 0 with q̇ = 0 at time `t` (Newton's method, exact Jacobian by autodiff).

    Solving q̈(q) = 0 rather than the force balance keeps the residual in m/s² for every
    coordinate, so one absolute tolerance fits trucks and quarter cars alike. Convergence needs
    both a small step (rtol on q, atol [m]) and a small residual (atol [m/s²]): rounding leaves
    about 1e-14 m/s², so 1e-10 has margin, and a start already at the root stops at once.

    With unilateral contacts, start from a guess with every contact closed (for example the
    solution with bilateral tires, as `initial_state` does): at an open contact the Jacobian
    has no tire stiffness and Newton's step is singular.
    """
    t = jnp.asarray(t, dtype=float)
    q0 = jnp.zeros(system.n_dof) if q_guess is None else jnp.asarray(q_guess, dtype=float)
    zero = jnp.zeros(system.n_dof)
    constant = system.has_constant_mass_matrix()
    inverse_mass = inverse_mass_matrix(system, t, q0, check=throw) if constant else None

    def residual(q, _):
        return accelerations(system, t, q, zero, inverse_mass)

    solver = optx.Newton(rtol=rtol, atol=atol, cauchy_termination=True)
    solution = optx.root_find(residual, solver, q0, max_steps=max_steps, throw=throw)
    return Equilibrium(solution.value, solution.result)
