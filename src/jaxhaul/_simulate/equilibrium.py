"""Static equilibrium by a Newton root solve (optimistix) of the Euler-Lagrange equations."""

import equinox as eqx
import jax.numpy as jnp
import lineax as lx
import optimistix as optx

from .._custom_types import Coordinates, ScalarLike
from .._mechanics.constraints import AbstractConstrainedSystem, constrained_accelerations
from .._mechanics.euler_lagrange import accelerations, inverse_mass_matrix, mass_matrix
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

    A constrained system (`AbstractConstrainedSystem`) is solved on its constraints: q̈ from the
    multiplier equations, with the holonomic residual g(q) driven to zero (Baumgarte β = 1/s, so
    the residual q̈ also carries −g [m/s² per m]). Velocity-only constraints leave some
    directions without stiffness (a wheel spin tied to X): Newton's steps there are the
    least-squares ones (SVD), which keep those coordinates at their guess.
    """
    t = jnp.asarray(t, dtype=float)
    q0 = jnp.zeros(system.n_dof) if q_guess is None else jnp.asarray(q_guess, dtype=float)
    zero = jnp.zeros(system.n_dof)
    constant = system.has_constant_mass_matrix()
    options = {}
    if isinstance(system, AbstractConstrainedSystem):
        mass = mass_matrix(system, t, q0) if constant else None

        def residual(q, _):
            return constrained_accelerations(system, t, q, zero, baumgarte=(0.0, 1.0),
                                             mass=mass)[0]  # fmt: skip

        options = dict(adjoint=optx.ImplicitAdjoint(lx.SVD()))
        solver = optx.Newton(rtol=rtol, atol=atol, linear_solver=lx.SVD(),
                             cauchy_termination=True)  # fmt: skip
    else:
        inverse_mass = inverse_mass_matrix(system, t, q0, check=throw) if constant else None

        def residual(q, _):
            return accelerations(system, t, q, zero, inverse_mass)

        solver = optx.Newton(rtol=rtol, atol=atol, cauchy_termination=True)
    solution = optx.root_find(residual, solver, q0, max_steps=max_steps, throw=throw, **options)
    return Equilibrium(solution.value, solution.result)
