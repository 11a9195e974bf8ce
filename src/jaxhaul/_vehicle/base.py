"""Ride vehicles: design parameters plus the geometry of their springs, dampers and tires."""

import abc
from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._custom_types import Coordinates, Scalar, Velocities

GRAVITY = 9.80665  # standard gravity [m/s^2]
AIR_DENSITY = 1.2  # [kg/m^3], sea level at 20 °C

KINEMATICS = ("small-angle", "exact")


def check_kinematics(kinematics: str) -> str:
    if kinematics not in KINEMATICS:
        raise ValueError(f"kinematics must be one of {KINEMATICS}; got {kinematics!r}")
    return kinematics


class AbstractRideVehicle(eqx.Module):
    """A vehicle with suspension elements between bodies and point-contact tires on the road.

    Fields are the design parameters (arrays, so they can be swept, fitted and differentiated)
    plus two structural options: `tire_contact` ("unilateral" or "bilateral") and `kinematics`
    ("small-angle" or "exact"). The vehicle gives its kinetic energy, gravity potential and the
    deflections of its elements as functions of the coordinates; `RideSystem` puts it on a road
    and assembles Π, D and Q from them.

    Coordinates are measured from the spring-free configuration, z up, pitch nose-up, roll left
    side up (ISO 8855; see docs/models.md).

    **Constraints (optional).** A vehicle whose coordinates are tied by kinematic constraints
    A(q) q̇ = 0 (a hitch, a rigid link, rolling without slip) names them in `constraint_names`
    and gives `constraint_matrix` (and `constraint_position` g(q), with A = ∂g/∂q, for holonomic
    ones). The ride pipeline then solves them by Lagrange multipliers (`jaxhaul.
    AbstractConstrainedSystem`): equilibrium, simulation (multipliers among the outputs) and
    sweeps; linear analyses (modes, frequency response) eliminate the `dependent_coordinates`,
    one per constraint. `baumgarte` = (α, β) [1/s] sets the drift control of the integration.
    """

    constraint_names: ClassVar[tuple[str, ...]] = ()
    dependent_coordinates: ClassVar[tuple[str, ...]] = ()
    baumgarte: ClassVar[tuple[float, float]] = (10.0, 10.0)

    coordinate_names: eqx.AbstractClassVar[tuple[str, ...]]
    coordinate_units: eqx.AbstractClassVar[tuple[str, ...]]
    tire_names: eqx.AbstractClassVar[tuple[str, ...]]
    suspension_names: eqx.AbstractClassVar[tuple[str, ...]]
    tire_sides: eqx.AbstractClassVar[tuple[int, ...]]
    body_heave: eqx.AbstractClassVar[str]
    longitudinal: eqx.AbstractClassVar[str | None]
    tire_contact: eqx.AbstractVar[str]
    kinematics: eqx.AbstractVar[str]

    @abc.abstractmethod
    def kinetic_energy(self, q: Coordinates, qd: Velocities) -> Scalar:
        """T [J], quadratic in `qd`."""

    @abc.abstractmethod
    def has_constant_mass_matrix(self) -> bool:
        """Structural: True when T = ½ q̇ᵀ M q̇ with M independent of q (see RideSystem)."""

    @abc.abstractmethod
    def gravity_potential(self, q: Coordinates, angle: Scalar) -> Scalar:
        """Gravity potential [J] on a grade of `angle` [rad]."""

    @abc.abstractmethod
    def suspension_compression(self, q: Coordinates) -> Float[Array, " n_suspension"]:
        """Compression of each suspension element [m] (> 0 when the ends approach)."""

    @abc.abstractmethod
    def wheel_heights(self, q: Coordinates) -> Float[Array, " n_tire"]:
        """Height of each tire's wheel point over the undeformed road plane [m]."""

    @abc.abstractmethod
    def contact_offsets(self) -> Float[Array, " n_tire"]:
        """Position of each contact patch ahead of the body centre of mass along x [m]."""

    @abc.abstractmethod
    def suspension_rates(self) -> Float[Array, " n_suspension"]:
        """Stiffness of each suspension element [N/m]."""

    @abc.abstractmethod
    def suspension_damping(self) -> Float[Array, " n_suspension"]:
        """Damping coefficient of each suspension element [N s/m]."""

    @abc.abstractmethod
    def tire_rates(self) -> Float[Array, " n_tire"]:
        """Vertical stiffness of each tire [N/m]."""

    @abc.abstractmethod
    def tire_damping(self) -> Float[Array, " n_tire"]:
        """Vertical damping of each tire [N s/m]."""

    @abc.abstractmethod
    def positive_parameters(self) -> dict[str, Float[Array, "..."]]:
        """Parameters that must be > 0 (masses, inertias, lengths), by name, for validation."""

    def smoothing_rate(self, q: Coordinates, qd: Velocities) -> Scalar | None:
        """The rate [1/s] of the fastest mode the vehicle's regularised switches set at this
        state, None without any (`AbstractLagrangianSystem.smoothing_rate`)."""
        return None

    def constraint_matrix(self, q: Coordinates) -> Float[Array, "n_constraint n_dof"]:
        """A(q), one row per name in `constraint_names`: the constraints A(q) q̇ = 0 (only for a
        vehicle with constraints)."""
        raise NotImplementedError(
            f"{type(self).__name__} names constraints {self.constraint_names} but has no "
            f"constraint_matrix(q): give the rows of A(q) q' = 0, shape "
            f"({len(self.constraint_names)}, {len(self.coordinate_names)})"
        )

    def constraint_position(self, q: Coordinates) -> Float[Array, " n_constraint"] | None:
        """g(q) [units of the rows] with ∂g/∂q = A for holonomic constraints (drift control of
        positions); None (default) when only the rates are constrained."""
        return None

    def suspension_energy(self, s: Float[Array, " n_suspension"]) -> Scalar:
        """Elastic energy of the suspension at compressions `s` [J]: ½ Σ k s² (linear springs).
        Override for nonlinear elements (`jaxhaul._force.suspension`)."""
        return 0.5 * jnp.sum(self.suspension_rates() * s**2)

    def has_suspension_forces(self) -> bool:
        """Structural flag: True when `suspension_forces` adds forces (adaptive dampers, dry
        friction) to the linear dampers of `suspension_damping`."""
        return False

    def suspension_forces(self, q: Coordinates, qd, s_rate) -> Float[Array, " n_suspension"]:
        """Suspension forces beyond the linear dampers [N], > 0 pushing the bodies apart, from
        the state and the compression rates `s_rate` [m/s] (only if `has_suspension_forces`).
        A vehicle with `switch_guards` also takes `switch_mode=`: the control u per switch."""
        return jnp.zeros_like(s_rate)

    def switch_guards(self, q: Coordinates, qd: Velocities) -> Float[Array, " n_switch"] | None:
        """Switching functions g of the suspension's on-off switches (an on-off damper: u = 1
        where g > 0, else 0), or None (the default: nothing in the suspension switches). The
        ride system resolves their sliding motion on g = 0 (`RideSystem.switch_controls`) at
        the rate `switch_rate()` [1/s]."""
        return None

    def switch_rate(self) -> Scalar:
        """Rate [1/s] at which a sliding on-off switch holds g = 0 (`switch_guards`)."""
        raise NotImplementedError(f"{type(self).__name__} has no on-off switches")


# descriptive names of the seed-000 trucks' rates (there `c_` is a stiffness and `mu_` a
# damping, while the quarter car and the seed-002 car write `k_` and `c_`): alias -> name
SEED000_TRUCK_ALIASES = {
    "suspension_stiffness_front": "c_s1", "suspension_stiffness_rear": "c_s2",
    "suspension_damping_front": "mu_s1", "suspension_damping_rear": "mu_s2",
    "tire_stiffness_front": "c_w1", "tire_stiffness_rear": "c_w2",
    "tire_damping_front": "mu_w1", "tire_damping_rear": "mu_w2",
}  # fmt: skip


class AbstractTruck(AbstractRideVehicle):
    """A ride vehicle with a longitudinal coordinate X, rolling wheels and a drive."""

    @abc.abstractmethod
    def wheel_radius(self) -> Scalar:
        """Rolling radius r [m]: drive torque at the wheels / r is the traction force."""

    @abc.abstractmethod
    def rolling_resistance(self) -> Float[Array, " n_tire"]:
        """Rolling-resistance coefficient of each tire [-]."""

    @abc.abstractmethod
    def drag(self) -> Scalar:
        """Aerodynamic drag area C_d A [m^2]."""
