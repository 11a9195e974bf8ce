"""A ride vehicle on a road: the Lagrangian system that jaxhaul integrates."""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._custom_types import Coordinates, Scalar, ScalarLike, TireVector, Velocities
from .._force.tire import tire_damper_force, tire_elastic_energy, tire_force
from .._mechanics.system import AbstractLagrangianSystem
from .._mechanics.virtual_work import deflection_jacobians, deflection_rate, virtual_work
from .._road.base import Road
from .base import AIR_DENSITY, AbstractRideVehicle, AbstractTruck

ROLLING_SIGN_WIDTH = 0.01  # [m/s]: rolling resistance reverses smoothly through |X'| < 1 cm/s


def _f(x):
    return jnp.asarray(x, dtype=float)


class RideSystem(AbstractLagrangianSystem):
    """`vehicle` on `road`: Π, D and Q assembled from the vehicle's elements.

        Π = V_gravity + ½ Σ k_s s² + Σ tire spring energy,   D = ½ Σ c_s ṡ² (+ ½ Σ c_t δ̇², bilateral)
        Q = Σ (∂δ/∂q)ᵀ F_nc (unilateral tire damping, which cannot pull) + Q_X (drive)

    For vehicles without a longitudinal coordinate (the quarter car) the contact travels at
    x = x0 + speed t. For trucks X is a coordinate: free (with `drive_torque`, rolling resistance,
    drag and grade acting on it) or driven at constant speed through `SuspendedSystem`.

    **Attributes:**

    - `vehicle`: the design.
    - `road`: the road and grade.
    - `x0` [m], `speed` [m/s]: contact travel of a vehicle without X.
    - `drive_torque` [N m]: total drive torque at the wheels, acting on a free X.
    - `longitudinal_free`: False when X is prescribed (suspended): its drive, rolling and
      drag forces are then not formed (they would be discarded).
    - `contact_input`, `contact_input_rate` [m, m/s]: extra road height under each tire,
      u + u' t, on top of the road (zero by default): the road input of linear analyses, whose
      derivatives with respect to u and u' at t = 0 give the input matrices.
    """

    vehicle: AbstractRideVehicle
    road: Road
    x0: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    speed: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    drive_torque: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    longitudinal_free: bool = eqx.field(static=True, default=True)
    contact_input: Float[Array, " n_tire"] | None = None
    contact_input_rate: Float[Array, " n_tire"] | None = None

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return self.vehicle.coordinate_names

    def has_constant_mass_matrix(self) -> bool:
        return self.vehicle.has_constant_mass_matrix()

    def _travel(self, t, q):
        name = self.vehicle.longitudinal
        if name is None:
            return self.x0 + self.speed * t
        return q[self.coordinate_names.index(name)]

    def tire_compression(self, t: ScalarLike, q: Coordinates) -> TireVector:
        """δ = h(x_contact) − z_wheel [m] per tire (> 0 when compressed)."""
        x = self._travel(t, q) + self.vehicle.contact_offsets()
        h = jnp.stack([self.road.height(x[i], side) for i, side in
                       enumerate(self.vehicle.tire_sides)])  # fmt: skip
        if self.contact_input is not None:
            h = h + self.contact_input
        if self.contact_input_rate is not None:
            h = h + self.contact_input_rate * t
        return h - self.vehicle.wheel_heights(q)

    def tire_forces(self, t: ScalarLike, q: Coordinates, qd: Velocities) -> TireVector:
        """Normal force of each tire on its wheel [N] (> 0 pushing up)."""
        delta, rate = deflection_rate(self.tire_compression, t, q, qd)
        v = self.vehicle
        return tire_force(delta, rate, v.tire_rates(), v.tire_damping(), v.tire_contact)

    def kinetic_energy(self, t, q, qd):
        return self.vehicle.kinetic_energy(q, qd)

    def potential_energy(self, t, q):
        v = self.vehicle
        s = v.suspension_compression(q)
        delta = self.tire_compression(t, q)
        tires = tire_elastic_energy(delta, v.tire_rates(), v.tire_contact)
        return (
            v.gravity_potential(q, self.road.angle)
            + 0.5 * jnp.sum(v.suspension_rates() * s**2)
            + jnp.sum(tires)
        )

    def dissipation(self, t, q, qd):
        v = self.vehicle
        _, s_rate = jax.jvp(v.suspension_compression, (q,), (qd,))
        D = 0.5 * jnp.sum(v.suspension_damping() * s_rate**2)
        if v.tire_contact == "bilateral":
            _, delta_rate = deflection_rate(self.tire_compression, t, q, qd)
            D = D + 0.5 * jnp.sum(v.tire_damping() * delta_rate**2)
        return D

    def generalized_forces(self, t, q, qd):
        v = self.vehicle
        Q = jnp.zeros_like(q)
        longitudinal = isinstance(v, AbstractTruck) and self.longitudinal_free
        if v.tire_contact == "unilateral" or longitudinal:
            delta, ddt, J = deflection_jacobians(self.tire_compression, t, q)
            rate = ddt + J @ qd
            force = tire_force(delta, rate, v.tire_rates(), v.tire_damping(), v.tire_contact)
            if v.tire_contact == "unilateral":
                # the spring part c max(δ, 0) is in Π; the clamped damper acts by virtual work
                damper = tire_damper_force(delta, rate, v.tire_rates(), v.tire_damping(), "unilateral")
                Q = Q + virtual_work(J, damper)
            if longitudinal:
                Q = Q + self._longitudinal_forces(qd, force)
        return Q

    def _longitudinal_forces(self, qd, normal_forces):
        v = self.vehicle
        i = self.coordinate_names.index(v.longitudinal)
        Xd = qd[i]
        smooth_sign = Xd / jnp.sqrt(Xd**2 + ROLLING_SIGN_WIDTH**2)
        rolling = jnp.sum(v.rolling_resistance() * jnp.maximum(normal_forces, 0.0)) * smooth_sign
        drag = 0.5 * AIR_DENSITY * v.drag() * Xd * jnp.abs(Xd)
        return jnp.zeros_like(qd).at[i].set(self.drive_torque / v.wheel_radius() - rolling - drag)

    def damper_powers(self, t: ScalarLike, q: Coordinates, qd: Velocities):
        """Power dissipated in each suspension damper and each tire's damping [W] (≥ 0)."""
        v = self.vehicle
        _, s_rate = jax.jvp(v.suspension_compression, (q,), (qd,))
        delta, rate = deflection_rate(self.tire_compression, t, q, qd)
        damper = tire_damper_force(delta, rate, v.tire_rates(), v.tire_damping(), v.tire_contact)
        return v.suspension_damping() * s_rate**2, damper * rate
