"""Static equilibrium by a Newton root solve (optimistix) of the Euler-Lagrange equations."""

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import lineax as lx
import optimistix as optx

from jaxtyping import Array

from .._custom_types import Coordinates, ScalarLike
from .._mechanics.constraints import constrained_accelerations
from .._mechanics.euler_lagrange import accelerations, inverse_mass_matrix, mass_matrix
from .._mechanics.system import AbstractLagrangianSystem
from .contact_events import _zeros_for_none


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
    options = dict(rtol=rtol, atol=atol, max_steps=max_steps, throw=throw)
    q, code = _newton(*_without_tangents((system, t)), jax.lax.stop_gradient(q0), **options)
    return _equilibrium(system, t, q, code)


def contact_static_equilibrium(
    system: AbstractLagrangianSystem,
    t: ScalarLike = 0.0,
    *,
    max_passes: int = 4,
    rtol: float = 1e-12,
    atol: float = 1e-10,
    max_steps: int = 64,
    throw: bool = True,
) -> tuple[Equilibrium, Array]:
    """(equilibrium, contact modes) of a system with one-sided contacts (`contact_guards`).

    Newton's method (`static_equilibrium`) with each contact's state held: first every contact
    engaged (as bilateral tires: each has its stiffness, so the Jacobian is regular), then in
    the states the last solution has, until they agree (an active-set iteration of at most
    `max_passes` passes; where they never agree the result is a failure). One Newton loop in
    the program for all passes; the derivative is that of the last pass's held states, which
    the unilateral law has near the solution.
    """
    t = jnp.asarray(t, dtype=float)
    frozen, t_frozen = _without_tangents((system, t))
    zero = jnp.zeros(system.n_dof)
    options = dict(rtol=rtol, atol=atol, max_steps=max_steps, throw=throw)

    def modes_at(q):
        return frozen.contact_guards(t_frozen, q, zero) > 0

    def unsettled(carry):
        passes, q, mode, next_mode, code = carry
        return (passes == 0) | ((passes < max_passes) & jnp.any(mode != next_mode))

    def solve_pass(carry):
        passes, q, _, mode, _ = carry
        q, code = _newton(frozen.with_contact_modes(mode), t_frozen, q, **options)
        return passes + 1, q, mode, modes_at(q), code

    engaged = jnp.ones_like(modes_at(zero))
    start = (0, zero, engaged, engaged, jnp.asarray(optx.RESULTS.successful._value))
    _, q, mode, next_mode, code = jax.lax.while_loop(unsettled, solve_pass, start)
    settled = jnp.all(mode == next_mode)
    if throw:
        q = eqx.error_if(q, ~settled, "the contacts' states at the static equilibrium did not "
                         "settle (each pass's solution switches a contact again)")  # fmt: skip
    code = jnp.where(settled, code, optx.RESULTS.nonlinear_divergence._value)
    return _equilibrium(system.with_contact_modes(mode), t, q, code), mode


def _without_tangents(tree):
    """`tree` with its floating arrays under stop_gradient (the solve is not differentiated:
    `_equilibrium` attaches its derivative)."""
    arrays, rest = eqx.partition(tree, eqx.is_inexact_array)
    return eqx.combine(jax.lax.stop_gradient(arrays), rest)


def _equilibrium(system, t, q, code) -> Equilibrium:
    result = type(optx.RESULTS.successful)(code, optx.RESULTS)  # the code back as optx.RESULTS
    return Equilibrium(_at_root(system, t, q, code), result)


def _mass_constant(system: AbstractLagrangianSystem, t, q, *, check: bool):
    """What a constant mass matrix lets the residual form once: M (constrained) or M⁻¹; None when
    M varies with q."""
    if not system.has_constant_mass_matrix():
        return None
    if system.constrained:
        return mass_matrix(system, t, q)
    return inverse_mass_matrix(system, t, q, check=check)


def _residual(system: AbstractLagrangianSystem, t, q, constant) -> Coordinates:
    """q̈(q) at rest [m/s²] (`constant`: `_mass_constant`); a constrained system's with its
    holonomic residual driven by β = 1/s."""
    zero = jnp.zeros(system.n_dof)
    if system.constrained:
        return constrained_accelerations(system, t, q, zero, baumgarte=(0.0, 1.0),
                                         mass=constant)[0]  # fmt: skip
    return accelerations(system, t, q, zero, constant)


def _newton(system, t, q0, *, rtol, atol, max_steps, throw):
    constant = _mass_constant(system, t, q0, check=throw)
    if system.constrained:
        solver = optx.Newton(rtol=rtol, atol=atol, linear_solver=lx.SVD(),
                             cauchy_termination=True)  # fmt: skip
    else:
        solver = optx.Newton(rtol=rtol, atol=atol, cauchy_termination=True)
    solution = optx.root_find(lambda q, _: _residual(system, t, q, constant), solver, q0,
                              max_steps=max_steps, throw=throw)  # fmt: skip
    return solution.value, solution.result._value  # an integer array: JAX's own type


@eqx.filter_custom_jvp
def _at_root(system, t, q, code):
    """q, a root of `_residual` found by `_newton` (`code` its result), with the
    implicit-function derivative below: the solve itself is never differentiated."""
    return q


@_at_root.def_jvp
def _at_root_jvp(primals, tangents):
    """q̇* = −(∂r/∂q)⁺ (∂r/∂p ṗ + ∂r/∂t ṫ) at the root (the pseudo-inverse: a velocity-only
    constraint leaves directions without stiffness, kept at the guess as Newton's SVD steps do).
    Where no root was found the tangent is 0 and the run is flagged by its `result`: a failed
    design is data, never an error from a linear solve on a non-finite Jacobian. Linear in the
    tangents, so reverse mode transposes it."""
    system, t, q, code = primals
    system_dot, t_dot = tangents[0], tangents[1]
    ok = code == optx.RESULTS.successful._value
    constant = _mass_constant(system, t, q, check=False)
    J = jax.jacfwd(lambda x: _residual(system, t, x, constant))(q)
    ok = ok & jnp.all(jnp.isfinite(J))
    J = jnp.where(ok, J, jnp.eye(q.shape[0], dtype=q.dtype))
    system_dot = jtu.tree_map(_zeros_for_none, system, system_dot, is_leaf=lambda x: x is None)
    t_dot = jnp.zeros_like(t) if t_dot is None else t_dot
    # M depends on the design too: formed inside the differentiated residual
    _, r_dot = eqx.filter_jvp(
        lambda s, tt: _residual(s, tt, q, _mass_constant(s, tt, q, check=False)), (system, t),
        (system_dot, t_dot))  # fmt: skip
    if system.constrained:
        q_dot = -jnp.linalg.pinv(J) @ r_dot
    else:
        q_dot = -jnp.linalg.solve(J, r_dot)
    return q, jnp.where(ok, q_dot, 0.0)

