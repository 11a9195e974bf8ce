"""Coordinate suspension (seed 001): hold coordinates fixed, or move them at constant speed."""

import dataclasses

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._custom_types import Coordinates, ScalarLike, Velocities
from .constraints import AbstractConstrainedSystem
from .system import AbstractLagrangianSystem


_CONCATENATE_MAX_DOF = 16  # above: one gather instead of a piece per coordinate (B2 sub-models)


class SuspendedSystem(AbstractLagrangianSystem):
    """A reduced system: the named coordinates of `system` follow q_p(t) = position + velocity t.

    `velocity = 0` is the seed 001 "suspension" (a coordinate held fixed); a nonzero velocity is a
    kinematically driven coordinate (X = x0 + v t at constant speed). The reduced Lagrangian is
    the full one with the prescribed motion substituted, so no model code is written again.

    **Attributes:**

    - `system`: the full system.
    - `suspended`: names of the prescribed coordinates.
    - `position`: their values at t = 0 [m or rad].
    - `velocity`: their constant rates [m/s or rad/s].
    """

    system: AbstractLagrangianSystem
    suspended: tuple[str, ...] = eqx.field(static=True)
    position: Float[Array, " n_suspended"] = eqx.field(converter=jnp.asarray)
    velocity: Float[Array, " n_suspended"] = eqx.field(converter=jnp.asarray)

    def __check_init__(self):
        names = self.system.coordinate_names
        unknown = [n for n in self.suspended if n not in names]
        if unknown:
            raise ValueError(f"cannot suspend {unknown}: the system's coordinates are {names}")
        shape = (len(self.suspended),)
        for field in ("position", "velocity"):
            if jnp.shape(getattr(self, field)) != shape:
                raise ValueError(
                    f"SuspendedSystem.{field} must have shape {shape}, one value per suspended "
                    f"coordinate {self.suspended}; got {jnp.shape(getattr(self, field))}"
                )

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return tuple(n for n in self.system.coordinate_names if n not in self.suspended)

    def _insert(self, free_values, held_values):
        names = self.system.coordinate_names
        if len(names) > _CONCATENATE_MAX_DOF:
            # one gather from [free, held] by a static permutation: a single op at any size
            order = [*(n for n in names if n not in self.suspended), *self.suspended]
            return jnp.concatenate([free_values, held_values])[np.array(
                [order.index(n) for n in names])]  # fmt: skip
        # concatenation with static positions: cheaper than a scatter, and fuses (benchmarks)
        parts, k = [], 0
        for name in names:
            if name in self.suspended:
                parts.append(held_values[self.suspended.index(name)][None])
            else:
                parts.append(free_values[k][None])
                k += 1
        return jnp.concatenate(parts)

    def full_coordinates(self, t: ScalarLike, q: Coordinates) -> Float[Array, " n_full"]:
        """The full system's q from the reduced one."""
        return self._insert(q, (self.position + self.velocity * t).astype(q.dtype))

    def full_velocities(self, qd: Velocities) -> Float[Array, " n_full"]:
        """The full system's q̇ from the reduced one."""
        return self._insert(qd, self.velocity.astype(qd.dtype))

    def full_accelerations(self, qdd: Velocities) -> Float[Array, " n_full"]:
        """The innermost system's q̈ from the reduced one (prescribed coordinates: constant
        speed), as `full_state`."""
        full = self._insert(qdd, jnp.zeros_like(self.velocity, dtype=qdd.dtype))
        return self.system.full_accelerations(full)

    @property
    def innermost(self) -> AbstractLagrangianSystem:
        return self.system.innermost

    def with_innermost(self, system: AbstractLagrangianSystem) -> "SuspendedSystem":
        return dataclasses.replace(self, system=self.system.with_innermost(system))

    def full_state(self, t, q, qd):
        """(q, q̇) of the innermost system: this layer's held coordinates put back, then those
        of the system it suspends, if that is suspended too."""
        return self.system.full_state(t, self.full_coordinates(t, q), self.full_velocities(qd))

    def kinetic_energy(self, t, q, qd):
        return self.system.kinetic_energy(
            t, self.full_coordinates(t, q), self.full_velocities(qd)
        )

    def potential_energy(self, t, q):
        return self.system.potential_energy(t, self.full_coordinates(t, q))

    def dissipation(self, t, q, qd):
        return self.system.dissipation(t, self.full_coordinates(t, q), self.full_velocities(qd))

    def generalized_forces(self, t, q, qd):
        full = self.system.generalized_forces(
            t, self.full_coordinates(t, q), self.full_velocities(qd)
        )
        names = self.system.coordinate_names
        free = np.array([i for i, n in enumerate(names) if n not in self.suspended], dtype=int)
        if len(names) > _CONCATENATE_MAX_DOF:
            return full[free]
        return jnp.stack([full[i] for i in free])

    def prepared(self):
        return dataclasses.replace(self, system=self.system.prepared())

    def contact_guards(self, t, q, qd):
        return self.system.contact_guards(t, self.full_coordinates(t, q), self.full_velocities(qd))

    def with_contact_modes(self, mode):
        return dataclasses.replace(self, system=self.system.with_contact_modes(mode))

    def smoothing_rate(self, t, q, qd):
        return self.system.smoothing_rate(t, self.full_coordinates(t, q), self.full_velocities(qd))

    def has_constant_mass_matrix(self) -> bool:
        # T(q_full(t), q̇_full) keeps a constant M and gains only terms constant in t and q when the
        # prescribed velocity is constant, so the mixed terms still vanish.
        return self.system.has_constant_mass_matrix()


class ConstrainedSuspendedSystem(SuspendedSystem, AbstractConstrainedSystem):
    """A `SuspendedSystem` of a constrained system: the constraints on the free coordinates,
    A_free q̇_free = b − A_held v (the prescribed rates moved to the right-hand side), with the
    same g and names. Built by `suspended_system`."""

    def _columns(self):
        names = self.system.coordinate_names
        free = np.array([i for i, n in enumerate(names) if n not in self.suspended], dtype=int)
        held = np.array([names.index(n) for n in self.suspended], dtype=int)
        return free, held

    @property
    def constraint_names(self) -> tuple[str, ...]:
        return self.system.constraint_names

    @property
    def dependent_coordinates(self) -> tuple[str, ...]:
        return self.system.dependent_coordinates

    def constraint_matrix(self, t, q):
        free, _ = self._columns()
        return self.system.constraint_matrix(t, self.full_coordinates(t, q))[:, free]

    def constraint_rhs(self, t, q):
        _, held = self._columns()
        full = self.full_coordinates(t, q)
        A = self.system.constraint_matrix(t, full)
        return self.system.constraint_rhs(t, full) - A[:, held] @ self.velocity.astype(q.dtype)

    def constraint_position(self, t, q):
        return self.system.constraint_position(t, self.full_coordinates(t, q))


def suspended_system(system: AbstractLagrangianSystem, suspended: tuple[str, ...], position,
                     velocity) -> SuspendedSystem:  # fmt: skip
    """`SuspendedSystem(system, suspended, position, velocity)`, constrained
    (`ConstrainedSuspendedSystem`) when `system` is."""
    constrained = system.constrained
    cls = ConstrainedSuspendedSystem if constrained else SuspendedSystem
    return cls(system, suspended, position, velocity)


def suspend(
    system: AbstractLagrangianSystem,
    values: dict[str, float],
    velocities: dict[str, float] | None = None,
) -> SuspendedSystem:
    """Hold the named coordinates at `values` (or move them at constant `velocities`)."""
    velocities = velocities or {}
    extra = set(velocities) - set(values)
    if extra:
        raise ValueError(f"velocities given for {sorted(extra)} but no value to start from")
    names = tuple(values)
    position = jnp.array([values[n] for n in names], dtype=float)
    velocity = jnp.array([velocities.get(n, 0.0) for n in names], dtype=float)
    return suspended_system(system, names, position, velocity)
