"""A ride vehicle on a road: the Lagrangian system that jaxhaul integrates."""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float

from .._custom_types import Coordinates, Scalar, ScalarLike, TireVector, Velocities
from .._force.tire import contact_guard, tire_damper_force, tire_elastic_energy, tire_force
from .._mechanics.constraints import AbstractConstrainedSystem
from .._mechanics.euler_lagrange import generalized_force_balance, mass_matrix
from .._mechanics.system import AbstractLagrangianSystem
from .._mechanics.virtual_work import deflection_jacobians, deflection_rate, virtual_work
from .._road.base import Road
from .._road.base import FlatProfile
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
    drag and grade acting on it) or prescribed, X = x0 + speed t (`longitudinal_free=False`,
    with X suspended at the same motion by `SuspendedSystem`, as `jh.ride_system` builds it).

    **Attributes:**

    - `vehicle`: the design.
    - `road`: the road and grade.
    - `x0` [m], `speed` [m/s]: contact travel of a vehicle without X, or of a prescribed X.
    - `drive_torque` [N m]: total drive torque at the wheels, acting on a free X.
    - `longitudinal_free`: False when X is prescribed (suspended) at x0 + speed t: the road
      under the tires is then a function of t alone (evaluated once for a whole batch of designs
      that share t), and the drive, rolling and drag forces on X are not formed (they would be
      discarded).
    - `contact_input`, `contact_input_rate` [m, m/s]: extra road height under each tire,
      u + u' t, on top of the road (zero by default): the road input of linear analyses, whose
      derivatives with respect to u and u' at t = 0 give the input matrices.
    - `contact_mode`: None (the unilateral tires switch by themselves), or a bool per tire held
      fixed (True: in contact): the system over one step between contact events
      (`with_contact_modes`, `contact_guards`; `SolverSettings.contact_events`).
    - `switch_control`: None, or the control u per on-off switch of the suspension held at
      these values (what `switch_controls` evaluates the accelerations with).
    """

    vehicle: AbstractRideVehicle
    road: Road
    x0: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    speed: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    drive_torque: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    longitudinal_free: bool = eqx.field(static=True, default=True)
    contact_input: Float[Array, " n_tire"] | None = None
    contact_input_rate: Float[Array, " n_tire"] | None = None
    contact_mode: Bool[Array, " n_tire"] | None = None
    switch_control: Float[Array, " n_switch"] | None = None

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return self.vehicle.coordinate_names

    def has_constant_mass_matrix(self) -> bool:
        return self.vehicle.has_constant_mass_matrix()

    def _travel(self, t, q):
        name = self.vehicle.longitudinal
        if name is None or not self.longitudinal_free:
            return self.x0 + self.speed * t
        return q[self.coordinate_names.index(name)]

    @property
    def travel_prescribed(self) -> bool:
        """True when the tires travel along x0 + speed t, whatever q is."""
        return self.vehicle.longitudinal is None or not self.longitudinal_free

    def road_input(self, t: ScalarLike) -> tuple[TireVector, TireVector]:
        """(u, u̇) [m, m/s]: the road under each tire at time t, written as a height u + u̇ t that
        has the road's value and rate at t (prescribed travel only). See `on_road_input`."""
        if not self.travel_prescribed:
            raise ValueError("road_input needs prescribed travel (longitudinal_free=False)")

        offsets = self.vehicle.contact_offsets()

        def heights(tau):
            # one scalar position per tire, offset taken first: XLA fuses the road into the
            # loops of the batched equations, and a scalar of t alone is then hoisted out of
            # them (a vector of positions indexed inside them is recomputed per element, 15x)
            travel = self.x0 + self.speed * tau
            return jnp.stack([self.road.height(travel + offsets[i], side) for i, side in
                              enumerate(self.vehicle.tire_sides)])  # fmt: skip

        t = jnp.asarray(t, dtype=float)
        h, rate = jax.jvp(heights, (t,), (jnp.ones_like(t),))
        return h - rate * t, rate

    def tire_compression(self, t: ScalarLike, q: Coordinates) -> TireVector:
        """δ = h(x_contact) − z_wheel [m] per tire (> 0 when compressed)."""
        travel, offsets = self._travel(t, q), self.vehicle.contact_offsets()
        h = jnp.stack([self.road.height(travel + offsets[i], side) for i, side in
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
        return tire_force(delta, rate, v.tire_rates(), v.tire_damping(), v.tire_contact,
                          self.contact_mode)  # fmt: skip

    def contact_guards(self, t: ScalarLike, q: Coordinates, qd: Velocities) -> TireVector | None:
        """Switching function of each unilateral tire [m] (`jaxhaul._force.tire.contact_guard`):
        > 0 in contact; None for bilateral tires (nothing switches)."""
        v = self.vehicle
        if v.tire_contact != "unilateral":
            return None
        delta, rate = deflection_rate(self.tire_compression, t, q, qd)
        return contact_guard(delta, rate, v.tire_rates(), v.tire_damping())

    def smoothing_rate(self, t, q, qd):
        rate = self.vehicle.smoothing_rate(q, qd)
        controls = self.switch_controls(t, q, qd)
        if controls is None:
            return rate
        # in a sliding layer g decays at the switch rate: an explicit step's mode there
        _, in_layer = controls
        layer = jnp.where(jnp.any(in_layer), self.vehicle.switch_rate(), 0.0)
        return layer if rate is None else jnp.maximum(rate, layer)

    def switch_controls(self, t, q, qd):
        """(u, in a sliding layer) per on-off switch of the suspension (`switch_guards`) at
        (t, q, q̇): its control u ∈ [0, 1]; None without switches.

        u = 1 where g > 0, else 0, away from the switch. Near it the control is set from the
        rates ġ(0) and ġ(1) at the soft and the hard side (each with the other switches at
        their own sides; ġ is affine in u, which scales a force): where the hard side drives g
        down and the soft side drives it up, the trajectory slides on g = 0, and u is
        Filippov's equivalent control, which keeps it there (the skyhook body held still);
        where both drive g the same way, the trajectory crosses. With a = max(ġ(0), 0),
        b = max(−ġ(1), 0) and α = `switch_rate()` [1/s], u = clip((α g + a) / (a + b), 0, 1)
        gives ġ = −α g while sliding, a layer of width (a + b) / α in g, and meets the hard
        law at the layer's edges, so u is continuous wherever a + b > 0 (where a + b = 0 the
        switch repels and the hard law holds). The layer's dynamics are those of α alone, not
        of the switch's sharpness: an explicit method steps through it at h ~ 1 / α, where a
        logistic switch of width w needs h ~ w² (`damper_control`). For unconstrained
        vehicles without a free X (accelerations M⁻¹ f)."""
        v = self.vehicle
        g = v.switch_guards(q, qd)
        if g is None:
            return None
        if self.switch_control is not None:
            return self.switch_control, jnp.zeros(g.shape, bool)
        if self.constrained or v.longitudinal is not None:
            raise ValueError(f"{type(v).__name__}: on-off switches (switch_guards) are resolved "
                             "from the accelerations M⁻¹ f of a vehicle without constraints or a "
                             "longitudinal coordinate; use control_switch = \"smooth\"")
        hard = jnp.where(g > 0, 1.0, 0.0)
        M = mass_matrix(self, t, q)

        def g_rate(u):
            held = dataclasses.replace(self, switch_control=u)
            qdd = jnp.linalg.solve(M, generalized_force_balance(held, t, q, qd))
            return jax.jvp(v.switch_guards, (q, qd), (qd, qdd))[1]

        eye = jnp.eye(g.shape[0], dtype=bool)
        soft = jax.vmap(lambda e: g_rate(jnp.where(e, 0.0, hard)))(eye).diagonal()
        stiff = jax.vmap(lambda e: g_rate(jnp.where(e, 1.0, hard)))(eye).diagonal()
        a, b = jnp.maximum(soft, 0.0), jnp.maximum(-stiff, 0.0)
        resolved = a + b > 0
        x = (v.switch_rate() * g + a) / jnp.where(resolved, a + b, 1.0)
        u = jnp.where(resolved, jnp.clip(x, 0.0, 1.0), hard)
        in_layer = resolved & (x > 0) & (x < 1)
        return u, in_layer

    def with_contact_modes(self, mode) -> "RideSystem":
        """This system with each tire's contact state held at `mode` (bool per tire)."""
        return dataclasses.replace(self, contact_mode=mode)

    def _suspension_forces(self, t, q, qd, s_rate):
        """The vehicle's `suspension_forces`, its on-off switches at `switch_controls`."""
        controls = self.switch_controls(t, q, qd)
        if controls is None:
            return self.vehicle.suspension_forces(q, qd, s_rate)
        return self.vehicle.suspension_forces(q, qd, s_rate, switch_mode=controls[0])

    def prepared(self) -> "RideSystem":
        """With the vehicle's constants evaluated once, where it has a `prepared()` (vehicles
        from a description)."""
        prepare = getattr(self.vehicle, "prepared", None)
        return self if prepare is None else dataclasses.replace(self, vehicle=prepare())

    def kinetic_energy(self, t, q, qd):
        return self.vehicle.kinetic_energy(q, qd)

    def potential_energy(self, t, q):
        v = self.vehicle
        s = v.suspension_compression(q)
        delta = self.tire_compression(t, q)
        tires = tire_elastic_energy(delta, v.tire_rates(), v.tire_contact, self.contact_mode)
        return v.gravity_potential(q, self.road.angle) + v.suspension_energy(s) + jnp.sum(tires)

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
        if v.has_suspension_forces():
            J_s = jax.jacfwd(v.suspension_compression)(q)  # s depends on q only: ṡ = J_s q̇
            Q = Q + virtual_work(J_s, self._suspension_forces(t, q, qd, J_s @ qd))
        longitudinal = isinstance(v, AbstractTruck) and self.longitudinal_free
        if v.tire_contact == "unilateral" or longitudinal:
            delta, ddt, J = deflection_jacobians(self.tire_compression, t, q)
            rate = ddt + J @ qd
            mode = self.contact_mode
            force = tire_force(delta, rate, v.tire_rates(), v.tire_damping(), v.tire_contact, mode)
            if v.tire_contact == "unilateral":
                # the spring part c max(δ, 0) is in Π; the clamped damper acts by virtual work
                damper = tire_damper_force(delta, rate, v.tire_rates(), v.tire_damping(),
                                           "unilateral", mode)  # fmt: skip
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
        suspension = v.suspension_damping() * s_rate**2
        if v.has_suspension_forces():
            suspension = suspension + self._suspension_forces(t, q, qd, s_rate) * s_rate
        return suspension, damper * rate


class ConstrainedRideSystem(RideSystem, AbstractConstrainedSystem):
    """A `RideSystem` of a vehicle with constraints (`AbstractRideVehicle.constraint_names`):
    the vehicle's A(q) q̇ = 0 and g(q), solved by multipliers. Built by `make_ride_system`."""

    @property
    def constraint_names(self) -> tuple[str, ...]:
        return tuple(self.vehicle.constraint_names)

    @property
    def dependent_coordinates(self) -> tuple[str, ...]:
        return tuple(self.vehicle.dependent_coordinates)

    def constraint_matrix(self, t, q):
        return self.vehicle.constraint_matrix(q)

    def constraint_position(self, t, q):
        return self.vehicle.constraint_position(q)


def has_constraints(vehicle) -> bool:
    """True for a ride vehicle that names constraints (`constraint_names`)."""
    return len(getattr(vehicle, "constraint_names", ())) > 0


def make_ride_system(vehicle: AbstractRideVehicle, road: Road, **options) -> RideSystem:
    """`RideSystem(vehicle, road, **options)`, constrained (`ConstrainedRideSystem`) when the
    vehicle names constraints."""
    cls = ConstrainedRideSystem if has_constraints(vehicle) else RideSystem
    return cls(vehicle, road, **options)


def ride_core(system: AbstractLagrangianSystem) -> RideSystem | None:
    """The `RideSystem` inside `system` (itself, or the one a `SuspendedSystem` reduces)."""
    core = system.innermost
    return core if isinstance(core, RideSystem) else None


def with_contact_inputs(system: AbstractLagrangianSystem, u, ud) -> AbstractLagrangianSystem:
    """`system` with the extra road height u + u̇ t under each tire [m, m/s]."""
    core = ride_core(system)
    if core is None:
        raise TypeError(f"{type(system).__name__} has no road contacts to take an input")
    return system.with_innermost(dataclasses.replace(core, contact_input=u, contact_input_rate=ud))


def road_input_at(system: AbstractLagrangianSystem, t: ScalarLike):
    """(u, u̇) of `RideSystem.road_input` for a ride system whose tires travel independently of
    q; None for any other system (a free X: the road under the tires then depends on q)."""
    core = ride_core(system)
    if core is None or not core.travel_prescribed:
        return None
    return core.road_input(t)


def on_road_input(system: AbstractLagrangianSystem, road_input) -> AbstractLagrangianSystem:
    """`system` with its road replaced by `road_input` = (u, u̇) from `road_input_at(system, t)`:
    a flat road of the same grade, and the height u + u̇ t under the tires (added to any contact
    input), equal to the road in value and time rate at that t. Evaluated once per stage outside
    a batch of designs, the road is then not recomputed per design (or per element, as XLA's
    fusion does with a road formed inside each design's equations). None: `system` as is."""
    if road_input is None:
        return system
    core = ride_core(system)
    u, ud = road_input
    if core.contact_input is not None:
        u = u + core.contact_input
    if core.contact_input_rate is not None:
        ud = ud + core.contact_input_rate
    flat = Road(FlatProfile(), FlatProfile(), core.road.grade)
    frozen = dataclasses.replace(core, road=flat, contact_input=u, contact_input_rate=ud)
    return system.with_innermost(frozen)
