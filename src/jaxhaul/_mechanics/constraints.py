"""Velocity-level constraints A(t, q) q̇ = b(t, q) by Lagrange multipliers.

Nonholonomic constraints (rolling without slip), or holonomic ones g(t, q) = 0 given at velocity
level (A = ∂g/∂q, b = −∂g/∂t), are added to the Euler-Lagrange equations as

    M q̈ = f + Aᵀ λ,    A q̈ = c,

solved as one saddle-point system

    [M  Aᵀ] [ q̈] = [f]
    [A  0 ] [−λ]   [c],    c = −(∂r/∂t + (∂r/∂q) q̇) − 2α r − β² g,    r = A q̇ − b.

Sign convention: λ are the constraint forces along the rows of A, so that Aᵀ λ is the generalized
force [N or N m per coordinate] the constraints apply to the system. The drift terms
∂r/∂t + (∂r/∂q) q̇ come from one forward-mode pass (`jax.jvp`), never written by hand. The
Baumgarte terms make the residual obey ṙ + 2α r + β² g = 0 (α, β ≥ 0 [1/s]; β acts only where
`constraint_position` gives g, which must then satisfy ġ = r): with α = β, the residual g
decays critically damped at rate α, and r alone (no g) decays as exp(−2α t). α = β = 0 is the
unstabilised index-1 form. docs/constraints.md has the derivation and the measured figures.
"""

import abc
from collections.abc import Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl
from jaxtyping import Array, Float

from .._compile import filter_jit
from .._custom_types import Coordinates, MassMatrix, ScalarLike, State, Velocities
from .euler_lagrange import (
    check_coordinates, generalized_force_balance, inverse_mass_matrix, mass_cholesky, mass_matrix,
)  # fmt: skip
from .system import AbstractLagrangianSystem

ConstraintMatrix = Float[Array, "n_constraint n_dof"]
ConstraintVector = Float[Array, " n_constraint"]
Baumgarte = tuple[ScalarLike, ...]  # (alpha, beta) [1/s]


class AbstractConstrainedSystem(AbstractLagrangianSystem):
    """A Lagrangian system under m velocity-level constraints A(t, q) q̇ = b(t, q).

    Subclasses add `constraint_matrix` (and `constraint_rhs`, `constraint_position`,
    `constraint_names` where the defaults do not fit) to the energies of
    `AbstractLagrangianSystem`. The constraints must be independent (A of full row rank m ≤
    n_dof) for the saddle-point system to be solvable; otherwise the solve gives inf or NaN.
    """

    @abc.abstractmethod
    def constraint_matrix(self, t: ScalarLike, q: Coordinates) -> ConstraintMatrix:
        """A(t, q), shape (m, n_dof): row i holds the coefficients of q̇ in constraint i."""

    def constraint_rhs(self, t: ScalarLike, q: Coordinates) -> ConstraintVector:
        """b(t, q), shape (m,) [units of the rows of A q̇]; zeros (scleronomic) by default."""
        return jnp.zeros(jnp.shape(self.constraint_matrix(t, q))[0], dtype=jnp.result_type(q))

    def constraint_position(self, t: ScalarLike, q: Coordinates) -> ConstraintVector | None:
        """Holonomic position residual g(t, q), shape (m,), with ġ = A q̇ − b; None by default.

        Only used for Baumgarte drift control (the β term). For a holonomic constraint, give g
        so that its rate is exactly the velocity residual: A = ∂g/∂q and b = −∂g/∂t (for
        x² + y² = L², g = ½ (x² + y² − L²) with A = [x, y]).
        """
        return None

    @property
    def constrained(self) -> bool:
        return True

    @property
    def n_constraints(self) -> int:
        """m, from the shape of `constraint_matrix` (found by shape evaluation, no FLOPs)."""
        return constraint_shape(self)[0]

    @property
    def constraint_names(self) -> tuple[str, ...]:
        """Names of the m constraints, in the order of the rows of A (default "c0", "c1", ...)."""
        return tuple(f"c{i}" for i in range(self.n_constraints))

    @property
    def dependent_coordinates(self) -> tuple[str, ...]:
        """The m coordinates the constraints determine (their columns of A must form an
        invertible matrix): eliminated by `jaxhaul.linearize`. Default () (none named)."""
        return ()


def _check_matrix(system, shape: tuple[int, ...]) -> int:
    n = system.n_dof
    if len(shape) != 2 or shape[1] != n or not 1 <= shape[0] <= n:
        raise ValueError(
            f"{type(system).__name__}.constraint_matrix must return A of shape (m, {n}): one row "
            f"per constraint (1 <= m <= {n}), one column per coordinate "
            f"{system.coordinate_names}; got shape {shape}"
        )
    return shape[0]


def constraint_shape(system: AbstractConstrainedSystem) -> tuple[int, int]:
    """(m, n_dof) of `system.constraint_matrix`, with a ValueError when it is not a matrix with
    one column per coordinate (from shapes only: nothing is computed)."""
    q = jax.ShapeDtypeStruct((system.n_dof,), jnp.result_type(float))
    t = jax.ShapeDtypeStruct((), jnp.result_type(float))
    m = _check_matrix(system, jax.eval_shape(system.constraint_matrix, t, q).shape)
    return m, system.n_dof


def _check_vector(system, method: str, value, m: int) -> None:
    if jnp.shape(value) != (m,):
        raise ValueError(
            f"{type(system).__name__}.{method} must return shape ({m},), one value per row of "
            f"constraint_matrix; got shape {jnp.shape(value)}"
        )


def _check_names(system: AbstractConstrainedSystem, m: int) -> None:
    names = system.constraint_names
    if len(names) != m:
        raise ValueError(
            f"{type(system).__name__}.constraint_names must name the {m} rows of "
            f"constraint_matrix; got {len(names)} names {names}"
        )


def _baumgarte_pair(baumgarte: Sequence) -> tuple[jax.Array, jax.Array]:
    if len(baumgarte) != 2:
        raise ValueError(f"baumgarte must be a pair (alpha, beta) [1/s]; got {baumgarte!r}")
    for name, value in zip(("alpha", "beta"), baumgarte):
        if isinstance(value, (int, float)) and value < 0:
            raise ValueError(
                f"baumgarte {name} must be >= 0 [1/s] (a negative rate makes the constraint "
                f"residual grow); got {value}"
            )
    return jnp.asarray(baumgarte[0], dtype=float), jnp.asarray(baumgarte[1], dtype=float)


def _velocity_residual_and_rate(system: AbstractConstrainedSystem, t, q, qd):
    """r = A q̇ − b and its drift ∂r/∂t + (∂r/∂q) q̇ (q̇ held fixed), in one jvp."""

    def residual(tau, x):
        return system.constraint_matrix(tau, x) @ qd - system.constraint_rhs(tau, x)

    r, drift = jax.jvp(residual, (t, q), (jnp.ones_like(t), qd))
    return r, drift


def _constraint_terms(system: AbstractConstrainedSystem, t, q, qd):
    """A, r, the drift of r, and g (or None), with every shape checked at trace time."""
    check_coordinates(system, q, qd)
    A = system.constraint_matrix(t, q)
    m = _check_matrix(system, jnp.shape(A))
    _check_names(system, m)
    _check_vector(system, "constraint_rhs", system.constraint_rhs(t, q), m)
    g = system.constraint_position(t, q)
    if g is not None:
        _check_vector(system, "constraint_position", g, m)
    r, drift = _velocity_residual_and_rate(system, t, q, qd)
    return A, r, drift, g


def constrained_accelerations(
    system: AbstractConstrainedSystem,
    t: ScalarLike,
    q: Coordinates,
    qd: Velocities,
    *,
    baumgarte: Baumgarte = (0.0, 0.0),
    mass: MassMatrix | None = None,
    inverse_mass: MassMatrix | None = None,
) -> tuple[Coordinates, ConstraintVector]:
    """(q̈, λ) from the saddle-point system [[M, Aᵀ], [A, 0]] [q̈; −λ] = [f; c].

    M q̈ = f + Aᵀ λ: λ [N, N m, or per unit of the rows of A] are the constraint forces along
    the rows of A. `f` is `generalized_force_balance`; `c` makes A q̇ − b = r obey
    ṙ + 2α r + β² g = 0 (module docstring). Solved densely (`jnp.linalg.solve`, size n + m).

    **Arguments:**

    - `baumgarte`: (α, β) [1/s], both ≥ 0; (0, 0) is no stabilisation.
    - `mass`: M formed once, for a system whose mass matrix is constant (otherwise M(t, q) is
      formed at every call).
    - `inverse_mass`: M⁻¹ formed once (constant M): then the Schur complement replaces the dense
      solve, λ = (A M⁻¹ Aᵀ)⁻¹ (c − A M⁻¹ f), q̈ = M⁻¹ (f + Aᵀ λ): matrix products and an m × m
      solve (a division for one constraint), which vectorise over a batch of designs.
    """
    t = jnp.asarray(t, dtype=q.dtype)
    alpha, beta = _baumgarte_pair(baumgarte)
    A, r, drift, g = _constraint_terms(system, t, q, qd)
    c = -drift - 2.0 * alpha * r
    if g is not None:
        c = c - beta**2 * g
    f = generalized_force_balance(system, t, q, qd)
    m = A.shape[0]
    if inverse_mass is not None:
        inv_m_at = inverse_mass @ A.T  # M⁻¹ Aᵀ, (n, m)
        free = inverse_mass @ f  # the unconstrained q̈
        schur, rhs = A @ inv_m_at, c - A @ free
        lam = rhs / schur[0, 0] if m == 1 else jnp.linalg.solve(schur, rhs)
        return free + inv_m_at @ lam, lam
    M = mass_matrix(system, t, q) if mass is None else mass
    K = jnp.concatenate(
        [
            jnp.concatenate([M, A.T], axis=1),
            jnp.concatenate([A, jnp.zeros((m, m), A.dtype)], axis=1),
        ]
    )
    solution = jnp.linalg.solve(K, jnp.concatenate([f, c]))
    n = q.shape[0]
    return solution[:n], -solution[n:]


def constraint_forces(
    system: AbstractConstrainedSystem,
    t: ScalarLike,
    q: Coordinates,
    qd: Velocities,
    *,
    baumgarte: Baumgarte = (0.0, 0.0),
) -> ConstraintVector:
    """The multipliers λ of `constrained_accelerations`: M q̈ = f + Aᵀ λ."""
    return constrained_accelerations(system, t, q, qd, baumgarte=baumgarte)[1]


def constraint_residual(
    system: AbstractConstrainedSystem, t: ScalarLike, q: Coordinates, qd: Velocities
) -> ConstraintVector:
    """r = A(t, q) q̇ − b(t, q) [units of the rows of A q̇]: zero on the constraint."""
    t = jnp.asarray(t, dtype=q.dtype)
    return _constraint_terms(system, t, q, qd)[1]


def project_velocities(
    system: AbstractConstrainedSystem, t: ScalarLike, q: Coordinates, qd: Velocities
) -> Velocities:
    """The q̇ closest to `qd` in the kinetic-energy metric with A q̇ = b (consistent initial
    rates): q̇ − M⁻¹Aᵀ (A M⁻¹ Aᵀ)⁻¹ (A q̇ − b). M must be positive definite (checked, as in
    `mass_cholesky`)."""
    t = jnp.asarray(t, dtype=q.dtype)
    A, r, _, _ = _constraint_terms(system, t, q, qd)
    L = mass_cholesky(system, t, q)
    inv_m_at = jsl.cho_solve((L, True), A.T)  # M⁻¹ Aᵀ, (n, m)
    return qd - inv_m_at @ jnp.linalg.solve(A @ inv_m_at, r)


class ConstrainedNormalForm(eqx.Module):
    """x' = F(t, x), x = (q, q̇), of a constrained system: q̈ from `constrained_accelerations`.

    Built by `constrained_normal_form(system)`; a constant mass matrix is formed once here. Use
    it as a diffrax vector field (`diffrax.ODETerm(field)`), and `multipliers` for λ along the
    saved states.

    **Attributes:**

    - `system`: the constrained system.
    - `alpha`, `beta` [1/s]: Baumgarte rates (differentiable leaves).
    - `mass`: constant M, or None to form M(t, q) at every call.
    - `inverse_mass`: its inverse (constant M): the multipliers then come from the Schur
      complement (`constrained_accelerations`).
    """

    system: AbstractConstrainedSystem
    alpha: Float[Array, ""]
    beta: Float[Array, ""]
    mass: MassMatrix | None
    inverse_mass: MassMatrix | None = None

    def _split(self, x: State):
        n = self.system.n_dof
        if jnp.shape(x) != (2 * n,):
            raise ValueError(
                f"ConstrainedNormalForm state x must have shape ({2 * n},) = (q, qd); "
                f"got {jnp.shape(x)}"
            )
        return x[:n], x[n:]

    def accelerations(self, t: ScalarLike, x: State) -> tuple[Coordinates, ConstraintVector]:
        """(q̈, λ) at state x."""
        self._split(x)  # the shape check, with its error
        x = jnp.asarray(x)
        return _constrained_accelerations(self, jnp.asarray(t, dtype=x.dtype), x)

    def multipliers(self, t: ScalarLike, x: State) -> ConstraintVector:
        """λ at state x: the constraint forces along the rows of A."""
        return self.accelerations(t, x)[1]

    def __call__(self, t: ScalarLike, x: State, args=None) -> State:
        qdd, _ = self.accelerations(t, x)
        return jnp.concatenate([x[self.system.n_dof :], qdd])


@filter_jit
def _constrained_accelerations(field: ConstrainedNormalForm, t, x: State):
    """(q̈, λ), traced once per field structure (as `euler_lagrange._evaluate`)."""
    n = field.system.n_dof
    return constrained_accelerations(
        field.system, t, x[:n], x[n:], baumgarte=(field.alpha, field.beta), mass=field.mass,
        inverse_mass=field.inverse_mass,
    )


def constrained_normal_form(
    system: AbstractLagrangianSystem,
    t0: ScalarLike = 0.0,
    *,
    baumgarte: Baumgarte = (0.0, 0.0),
) -> ConstrainedNormalForm:
    """x' = F(t, x) for `system` with Baumgarte rates `baumgarte` = (α, β) [1/s], M formed once
    when it is constant."""
    if not isinstance(system, AbstractConstrainedSystem):
        raise ValueError(
            f"constrained_normal_form needs an AbstractConstrainedSystem; got "
            f"{type(system).__name__} (use normal_form for an unconstrained system)"
        )
    alpha, beta = _baumgarte_pair(baumgarte)
    system = system.prepared()
    mass = inverse = None
    if system.has_constant_mass_matrix():
        q0 = jnp.zeros(system.n_dof)
        t0 = jnp.asarray(t0, q0.dtype)
        mass = mass_matrix(system, t0, q0)
        inverse = inverse_mass_matrix(system, t0, q0, check=False)
    return ConstrainedNormalForm(system, alpha, beta, mass, inverse)
