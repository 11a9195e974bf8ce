"""Linearization about a static equilibrium, by autodiff of the Euler-Lagrange force balance.

For small deviations q from the equilibrium q_eq and a small extra road height u under each tire,

    M q̈ + C q̇ + K q = K_u u + C_u u̇,

with M = ∂²T/∂q̇², K = −∂f/∂q, C = −∂f/∂q̇, K_u = ∂f/∂u, C_u = ∂f/∂u̇, where f is the
right-hand side of M q̈ = f (`jaxhaul.mechanics.generalized_force_balance`) and u, u̇ enter
through `RideSystem`'s `contact_input` and `contact_input_rate`. Nobody writes M, C or K by hand.

A constrained system (A(q) q̇ = b, `AbstractConstrainedSystem`) is linearized on its
constraints. Its `dependent_coordinates` d (one per constraint) are eliminated: the constraints
linearized at the equilibrium give q_d = −A_d⁻¹ A_i q_i, so q = N q_i with the basis N, and

    M_r = Nᵀ M N,  C_r = Nᵀ C N,  K_r = Nᵀ (K + K_λ) N,  K_u,r = Nᵀ K_u,  C_u,r = Nᵀ C_u,

where K_λ = −∂(A(q)ᵀ λ*)/∂q holds the equilibrium's constraint forces λ* (the geometric
stiffness of a constraint that is not linear in q). Motions that start at the equilibrium stay in
the range of N to first order, for holonomic and velocity-only constraints alike.
"""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float, Inexact

from .._compile import filter_jit
from .._custom_types import Coordinates, ScalarLike
from .._mechanics.constraints import AbstractConstrainedSystem, constrained_accelerations
from .._mechanics.euler_lagrange import generalized_force_balance, mass_matrix
from .._mechanics.suspend import SuspendedSystem, suspended_system
from .._mechanics.system import AbstractLagrangianSystem
from .._road.base import Road
from .._simulate.equilibrium import static_equilibrium
from .._simulate.ride import ride_system
from .._simulate.settings import Scenario
from .._vehicle.base import AbstractRideVehicle
from .._vehicle.ride_system import make_ride_system, ride_core, with_contact_inputs


class Linearization(eqx.Module):
    """M q̈ + C q̇ + K q = K_u u + C_u u̇ about the equilibrium `q_eq` (deviations q, inputs u).

    **Attributes:**

    - `M` [kg, kg m, kg m²], `C` [N s/m, ...], `K` [N/m, ...]: (n_dof, n_dof).
    - `K_u` [N/m], `C_u` [N s/m]: (n_dof, n_input) road-input matrices, one column per tire
      (n_input = 0 for a system without road contacts).
    - `q_eq`: the equilibrium coordinates linearized about [m, rad].
    - `coordinate_names`, `input_names`: labels of the rows and of the input columns.
    - `basis` (n_full, n_dof): for a constrained system, the deviations of all its coordinates
      `full_coordinate_names` from those of the independent ones, q_full = basis q (module
      docstring); None when nothing was eliminated.
    """

    M: Float[Array, "n_dof n_dof"]
    C: Float[Array, "n_dof n_dof"]
    K: Float[Array, "n_dof n_dof"]
    K_u: Float[Array, "n_dof n_input"]
    C_u: Float[Array, "n_dof n_input"]
    q_eq: Float[Array, " n_dof"]
    coordinate_names: tuple[str, ...] = eqx.field(static=True)
    input_names: tuple[str, ...] = eqx.field(static=True)
    basis: Float[Array, "n_full n_dof"] | None = None
    full_coordinate_names: tuple[str, ...] = eqx.field(static=True, default=())

    def full_deviations(self, q: Inexact[Array, "... n_dof"]) -> Inexact[Array, "... n_full"]:
        """Deviations of every coordinate of the system (`full_coordinate_names`, or
        `coordinate_names` when nothing was eliminated) from those of the linearized ones."""
        return q if self.basis is None else q @ self.basis.T

    @property
    def all_coordinate_names(self) -> tuple[str, ...]:
        """The names of `full_deviations`' columns."""
        return self.coordinate_names if self.basis is None else self.full_coordinate_names

    def __check_init__(self):
        n = len(self.coordinate_names)
        m = len(self.input_names)
        for name, shape in (("M", (n, n)), ("C", (n, n)), ("K", (n, n)), ("K_u", (n, m)),
                            ("C_u", (n, m)), ("q_eq", (n,))):  # fmt: skip
            if jnp.shape(getattr(self, name)) != shape:
                raise ValueError(
                    f"Linearization.{name} must have shape {shape} for coordinates "
                    f"{self.coordinate_names} and inputs {self.input_names}; "
                    f"got {jnp.shape(getattr(self, name))}"
                )


@filter_jit
def linearize(
    system: AbstractLagrangianSystem, q_eq: Coordinates, t: ScalarLike = 0.0
) -> Linearization:
    """Linearize `system` about the static equilibrium `q_eq` at time `t` [s], by autodiff.

    For a ride system (a `RideSystem`, or one reduced by `SuspendedSystem`) the input columns
    are the tires: u is an extra road height under each tire; otherwise there are none. With
    `contact_input_rate` u̇ the extra height at time t is u + u̇ t, so C_u = ∂f/∂u̇ − t K_u.
    jit-, vmap- and grad-safe.

    **Arguments:**

    - `system`: a Lagrangian system (coordinates already reduced: suspended coordinates are
      not linearized; a free coordinate with no stiffness gives a rigid, zero-frequency mode).
    - `q_eq`: the equilibrium (q̈ = 0 at q̇ = 0), e.g. from `jaxhaul.static_equilibrium`.
    - `t` [s]: the time of the linearization.

    A constrained system is reduced to its independent coordinates (module docstring; its
    `dependent_coordinates` must be named).
    """
    t = jnp.asarray(t, dtype=float)
    q_eq = jnp.asarray(q_eq, dtype=float)
    n = system.n_dof
    core = ride_core(system)
    names = () if core is None else core.vehicle.tire_names
    zero_q, zero_u = jnp.zeros(n), jnp.zeros(len(names))
    constrained = system.constrained
    if constrained:
        basis, independent = _elimination_basis(system, t, q_eq)
        lam = constrained_accelerations(system, t, q_eq, zero_q)[1]

    def force(q, qd, u, ud):
        s = system if core is None else with_contact_inputs(system, u, ud)
        f = generalized_force_balance(s, t, q, qd)
        return f + system.constraint_matrix(t, q).T @ lam if constrained else f

    dq, dqd, du, dud = jax.jacfwd(force, argnums=(0, 1, 2, 3))(q_eq, zero_q, zero_u, zero_u)
    M, C, K, K_u, C_u = mass_matrix(system, t, q_eq), -dqd, -dq, du, dud - t * du
    all_names = tuple(system.coordinate_names)
    if not constrained:
        return Linearization(M, C, K, K_u, C_u, q_eq, all_names, tuple(names))
    N = basis
    return Linearization(N.T @ M @ N, N.T @ C @ N, N.T @ K @ N, N.T @ K_u, N.T @ C_u,
                         q_eq[jnp.array(independent)], tuple(all_names[i] for i in independent),
                         tuple(names), basis, all_names)  # fmt: skip


def _elimination_basis(system: AbstractConstrainedSystem, t, q_eq):
    """(N, independent indices): q = N q_i with q_d = −A_d⁻¹ A_i q_i at `q_eq`."""
    names = tuple(system.coordinate_names)
    dependent = tuple(system.dependent_coordinates)
    m = system.n_constraints
    unknown = [d for d in dependent if d not in names]
    if len(set(dependent)) != m or unknown:
        raise ValueError(
            f"{type(system).__name__}: linear analysis of a constrained system eliminates one "
            f"coordinate per constraint {system.constraint_names}: set dependent_coordinates to "
            f"{m} distinct names among {names}"
            + (f" ({unknown} are not coordinates)" if unknown else f"; got {dependent}")
        )
    d = [names.index(x) for x in dependent]
    independent = [i for i in range(len(names)) if i not in d]
    A = system.constraint_matrix(t, q_eq)
    N_d = -jnp.linalg.solve(A[:, jnp.array(d)], A[:, jnp.array(independent)])
    r = len(independent)
    N = jnp.zeros((len(names), r), A.dtype).at[jnp.array(independent), jnp.arange(r)].set(1.0)
    N = N.at[jnp.array(d)].set(N_d)
    N = eqx.error_if(
        N, ~jnp.all(jnp.isfinite(N)),
        f"linearize: the constraints' columns for dependent_coordinates {dependent} are singular "
        f"at the equilibrium; name coordinates the constraints determine",
    )  # fmt: skip
    return N, independent


def linear_ride_system(
    vehicle: AbstractRideVehicle, road: Road, scenario: Scenario
) -> AbstractLagrangianSystem:
    """The bilateral-tire system with rigid modes removed, for linear ride analysis.

    The tires are made bilateral: a unilateral tire is linear while in contact, and the
    linearization is about an equilibrium with every tire in contact. X leaves the coordinates:
    driven at the scenario speed for drive "speed" (as `jaxhaul.ride_system`), held at x0 for
    drive "torque" (as the simulation's start; its rigid mode is left out either way).
    """
    vehicle = dataclasses.replace(vehicle, tire_contact="bilateral")
    name = vehicle.longitudinal
    if name is None or scenario.drive == "speed":
        return ride_system(vehicle, road, scenario)
    full = make_ride_system(vehicle, road, drive_torque=scenario.drive_torque)
    return suspended_system(full, (name,), scenario.x0[None], jnp.zeros(1))


@filter_jit
def linearize_ride(
    vehicle: AbstractRideVehicle, road: Road, scenario: Scenario = Scenario()
) -> Linearization:
    """Linearize `vehicle` on `road` about its static equilibrium at t = 0 (bilateral tires).

    The equilibrium is the simulation's start (on the road as given, at x0); the coordinates
    are the ride coordinates without X (see `linear_ride_system`). jit-, vmap- and grad-safe
    (a failed equilibrium solve raises through `equinox.error_if`). For the checks and the
    loads of the equilibrium, see `ride_equilibrium`.
    """
    system = linear_ride_system(vehicle, road, scenario)
    q_eq = static_equilibrium(system).q
    return linearize(system, q_eq)
