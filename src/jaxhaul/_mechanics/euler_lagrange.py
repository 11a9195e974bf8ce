"""Euler-Lagrange equations by autodiff, written once for every system.

    M(t, q) q̈ = ∂T/∂q − (∂p/∂q) q̇ − ∂p/∂t − ∂Π/∂q − ∂D/∂q̇ + Q,    p = ∂T/∂q̇,  M = ∂p/∂q̇.

Derivatives of the scalar energies use forward mode for small systems (n ≤ 16), where it is about
4x cheaper than reverse mode on these problems (spec/benchmarks.md), and reverse mode above.
"""

from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl

from .._compile import filter_jit
from .._custom_types import Coordinates, MassMatrix, Scalar, ScalarLike, State, Velocities
from .system import AbstractLagrangianSystem

_FORWARD_MODE_MAX_DOF = 16


def _gradient(fn: Callable, x: jax.Array) -> jax.Array:
    if x.shape[0] <= _FORWARD_MODE_MAX_DOF:
        return jax.jacfwd(fn)(x)
    return jax.grad(fn)(x)


def _momentum(system: AbstractLagrangianSystem, t, q, qd) -> Coordinates:
    return _gradient(lambda v: system.kinetic_energy(t, q, v), qd)


def check_coordinates(system: AbstractLagrangianSystem, q, qd=None) -> None:
    """Raise a ValueError at trace time when `q` (or `qd`) does not match the system's coordinates."""
    n = system.n_dof
    for name, x in (("q", q), ("qd", qd)):
        if x is not None and jnp.shape(x) != (n,):
            raise ValueError(
                f"{name} must have shape ({n},) for coordinates {system.coordinate_names}; "
                f"got shape {jnp.shape(x)}"
            )


def mass_matrix(system: AbstractLagrangianSystem, t: ScalarLike, q: Coordinates) -> MassMatrix:
    """M(t, q) = ∂²T/∂q̇² [kg, kg m, kg m²], exact because T is quadratic in q̇."""
    check_coordinates(system, q)
    zero = jnp.zeros_like(q)
    return jax.jacfwd(lambda v: _momentum(system, t, q, v))(zero)


def mass_cholesky(
    system: AbstractLagrangianSystem, t: ScalarLike, q: Coordinates, *, check: bool = True
) -> MassMatrix:
    """Lower Cholesky factor of M, with an error (surviving jit and vmap) when M is not SPD.

    With `check=False` a non-SPD M gives NaN instead (no host callback, so the compiled
    program can go into JAX's persistent cache); callers then report it as data.
    """
    M = mass_matrix(system, t, q)
    if not check:
        return jnp.linalg.cholesky(M)
    asymmetry = jnp.max(jnp.abs(M - M.T)) > 1e-9 * jnp.max(jnp.abs(M))
    M = eqx.error_if(
        M, asymmetry, "mass matrix d2T/dqd2 is not symmetric: check kinetic_energy"
    )
    L = jnp.linalg.cholesky(M)
    return eqx.error_if(
        L,
        ~jnp.all(jnp.isfinite(L)),
        "mass matrix d2T/dqd2 is not positive definite: every coordinate needs positive inertia "
        "in kinetic_energy (check masses and inertias > 0)",
    )


def generalized_force_balance(
    system: AbstractLagrangianSystem, t: ScalarLike, q: Coordinates, qd: Velocities
) -> Coordinates:
    """Right-hand side of M q̈ = f(t, q, q̇): every term of the Euler-Lagrange equations but M q̈."""
    check_coordinates(system, q, qd)
    f = -_gradient(lambda x: system.potential_energy(t, x), q)
    f = f - _gradient(lambda v: system.dissipation(t, q, v), qd)
    f = f + system.generalized_forces(t, q, qd)
    if not system.has_constant_mass_matrix():
        f = f + _gradient(lambda x: system.kinetic_energy(t, x, qd), q)
        # (∂p/∂q) q̇ + ∂p/∂t in one forward-mode pass.
        _, dp = jax.jvp(
            lambda tau, x: _momentum(system, tau, x, qd),
            (t, q),
            (jnp.ones_like(t), qd),
        )
        f = f - dp
    return f


def inverse_mass_matrix(
    system: AbstractLagrangianSystem, t: ScalarLike, q: Coordinates, *, check: bool = True
) -> MassMatrix:
    """M⁻¹ by Cholesky solves against the identity, with the SPD check of M (`mass_cholesky`)."""
    L = mass_cholesky(system, t, q, check=check)
    return jsl.cho_solve((L, True), jnp.eye(L.shape[0], dtype=L.dtype))


def accelerations(
    system: AbstractLagrangianSystem,
    t: ScalarLike,
    q: Coordinates,
    qd: Velocities,
    inverse_mass: MassMatrix | None = None,
) -> Coordinates:
    """q̈ from the Euler-Lagrange equations M q̈ = f.

    **Arguments:**

    - `inverse_mass`: M⁻¹ formed once (`inverse_mass_matrix`) for a system whose mass matrix is
      constant: q̈ = M⁻¹ f is then one small matrix-vector product per evaluation, several times
      cheaper than batched triangular solves on CPU (benchmarks/README.md). Without it, M(t, q)
      is formed and solved by Cholesky at every call.
    """
    t = jnp.asarray(t, dtype=q.dtype)
    rhs = generalized_force_balance(system, t, q, qd)
    if inverse_mass is not None:
        return inverse_mass @ rhs
    return jsl.cho_solve((mass_cholesky(system, t, q), True), rhs)


class NormalForm(eqx.Module):
    """The first-order normal form x' = F(t, x), x = (q, q̇), of a Lagrangian system.

    Built by `normal_form(system)`; a constant mass matrix is inverted once here.
    """

    system: AbstractLagrangianSystem
    inverse_mass: MassMatrix | None

    def __call__(self, t: ScalarLike, x: State, args=None) -> State:
        x = jnp.asarray(x)
        return _evaluate(self, jnp.asarray(t, dtype=x.dtype), x)


@filter_jit
def _evaluate(field: NormalForm, t, x: State) -> State:
    """F(t, x), traced once per field structure: a solver evaluates the field many times in
    one program (stages, events, the adjoint's re-traces of a step), and each of those calls
    then reuses this trace and its derivatives instead of re-tracing the Lagrangian's autodiff
    (a third to a half of the tracing time of a gradient through a ride run). `t` is an array,
    never a Python float (a static argument: one trace per value)."""
    n = field.system.n_dof
    q, qd = x[:n], x[n:]
    qdd = accelerations(field.system, t, q, qd, field.inverse_mass)
    return jnp.concatenate([qd, qdd])


def normal_form(
    system: AbstractLagrangianSystem, t0: ScalarLike = 0.0, *, check: bool = True
) -> NormalForm:
    """x' = F(t, x) for `system`, with M inverted once when it is constant (`check`: see
    `mass_cholesky`); the system's constants are evaluated once (`prepared`). A constrained
    system raises: its field is `constrained_normal_form` (the constraints are never dropped)."""
    if system.constrained:
        raise TypeError(
            f"normal_form would drop the constraints {system.constraint_names} of "
            f"{type(system).__name__}; use jaxhaul.mechanics.constrained_normal_form (or "
            f"jaxhaul.integrate)"
        )
    system = system.prepared()
    if system.has_constant_mass_matrix():
        q0 = jnp.zeros(system.n_dof)
        t0 = jnp.asarray(t0, q0.dtype)
        return NormalForm(system, inverse_mass_matrix(system, t0, q0, check=check))
    return NormalForm(system, None)


def vector_field(t: ScalarLike, x: State, system: AbstractLagrangianSystem) -> State:
    """The normal form F(t, x) of `system` at one point: x' = (q̇, q̈)."""
    return normal_form(system)(t, x)


def total_energy(
    system: AbstractLagrangianSystem, t: ScalarLike, q: Coordinates, qd: Velocities
) -> Scalar:
    """T + Π [J]."""
    return system.kinetic_energy(t, q, qd) + system.potential_energy(t, q)
