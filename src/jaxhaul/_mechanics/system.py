"""The Lagrangian system: the one abstraction the mechanics layer knows."""

import abc

import equinox as eqx

from .._custom_types import Coordinates, Scalar, ScalarLike, Velocities


class AbstractLagrangianSystem(eqx.Module):
    """A mechanical system given by its energies; jaxhaul derives the equations of motion.

    The Euler-Lagrange equations

        d/dt ∂T/∂q̇ − ∂T/∂q + ∂Π/∂q + ∂D/∂q̇ = Q

    are formed by autodiff in `jaxhaul.accelerations`. Sign conventions: `Q` is the generalized
    force doing positive work `Q · q̇` on the system; the Rayleigh function `D` is half the
    dissipated power of a linear damper, so its force on the system is `−∂D/∂q̇`.
    """

    @property
    @abc.abstractmethod
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the generalized coordinates, in order (the length fixes `n_dof`)."""

    @abc.abstractmethod
    def kinetic_energy(self, t: ScalarLike, q: Coordinates, qd: Velocities) -> Scalar:
        """T(t, q, q̇) [J]. Must be at most quadratic in `qd`: M = ∂²T/∂q̇² is then exact."""

    @abc.abstractmethod
    def potential_energy(self, t: ScalarLike, q: Coordinates) -> Scalar:
        """Π(t, q) [J]: gravity, springs and elastic contacts."""

    @abc.abstractmethod
    def dissipation(self, t: ScalarLike, q: Coordinates, qd: Velocities) -> Scalar:
        """Rayleigh function D(t, q, q̇) [W]; the damping force is −∂D/∂q̇."""

    @abc.abstractmethod
    def generalized_forces(self, t: ScalarLike, q: Coordinates, qd: Velocities) -> Coordinates:
        """Q(t, q, q̇) [N or N m per coordinate] of elements with no potential or Rayleigh form.

        Use `jaxhaul.virtual_work` to map the force F of an element with compression `s(t, q)`
        to `Q = −(∂s/∂q)ᵀ F`.
        """

    @property
    def constrained(self) -> bool:
        """Whether constraints act (`AbstractConstrainedSystem`): the vector field is then
        `constrained_normal_form`, never `normal_form`, which would drop them."""
        return False

    @abc.abstractmethod
    def has_constant_mass_matrix(self) -> bool:
        """Structural flag: True when T = ½ q̇ᵀ M q̇ with M independent of t and q.

        Then M is formed once per design and the mixed terms of d/dt ∂T/∂q̇ are known to vanish
        (not computed as zeros). A test checks the flag against autodiff for every vehicle.
        """

    @property
    def n_dof(self) -> int:
        return len(self.coordinate_names)

    @property
    def innermost(self) -> "AbstractLagrangianSystem":
        """The system under every reduction layer (a `SuspendedSystem`'s). Default: itself."""
        return self

    def with_innermost(self, system: "AbstractLagrangianSystem") -> "AbstractLagrangianSystem":
        """This system with `innermost` replaced by `system` (the same layers around it)."""
        return system

    def full_state(self, t: ScalarLike, q: Coordinates, qd: Velocities):
        """(q, q̇) of the system this one reduces, with every held coordinate put back (a
        `SuspendedSystem`'s, through all its layers). Default: (q, q̇) themselves."""
        return q, qd

    def full_accelerations(self, qdd: Velocities):
        """q̈ of the system this one reduces (as `full_state`). Default: q̈ itself."""
        return qdd

    def prepared(self) -> "AbstractLagrangianSystem":
        """The system with its design-dependent constants evaluated once (by `normal_form`,
        before any step): the same equations, cheaper to evaluate. Default: itself."""
        return self

    def smoothing_rate(self, t: ScalarLike, q: Coordinates, qd: Velocities) -> Scalar | None:
        """The rate [1/s] of the fastest mode that the system's regularised switches set at
        this state, or None (the default) when it has none: dry friction P tanh(ṡ / v_f)
        sticks as a damper of P / v_f N s/m. An explicit method's steps are capped by it
        (`jaxhaul._simulate.integrate.smoothing_step`): unchecked, its error control steps
        there at the edge of its stability region, where the state stays within tolerance but
        its derivative, which the error control never sees, comes out wrong
        (docs/lipschitz_failures.md)."""
        return None

    def contact_guards(self, t: ScalarLike, q: Coordinates, qd: Velocities):
        """Switching functions of the system's one-sided contacts (> 0 engaged), or None when
        nothing switches. With `with_contact_modes`, lets the integrator end steps at contact
        changes (`SolverSettings.contact_events`)."""
        return None

    def with_contact_modes(self, mode) -> "AbstractLagrangianSystem":
        """The system with each contact's state held at `mode` (bool, True engaged)."""
        raise NotImplementedError(f"{type(self).__name__} has no switching contacts")
