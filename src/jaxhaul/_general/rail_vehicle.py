"""Rail vehicles assembled from a description: bodies, couplings and transmission members as
for road vehicles, running at `speed` V on wheelsets with wheel-rail contact
(models-rail.md; docs/general_vehicle.md).

The coordinates are measured in a frame moving along the track at V, from the static equilibrium
on the perfect track: gravity is balanced there by the wheels' `static_load` and the springs'
static deflections, so it is left out of Pi (the elements are linear, so the dynamics about
that state are unchanged). At each wheel (side s = +1 left, -1 right) of a wheelset with rolling
radius r0, contact half-distance l0 and equivalent conicity gamma, the contact point
P_s = O + (0, s l0, -r0) of the wheelset body moves by u(P_s), and with the track's lateral
alignment y_t(x) and rail heights z_s(x) at x = V t + position:

    y_rel = u_y(O) - y_t                              lateral position on the track [m]
    xi_x  = u_x'(P_s) / V - s gamma y_rel / r0        longitudinal creepage (spin: -pitch')
    xi_y  = (u_y'(P_s) - y_t') / V - yaw              lateral creepage
    delta = z_s - u_z(P_s),  N = static_load + k_v delta + c_v delta'      normal load [N]

Creep forces `F = -(f11 xi_x, f22 xi_y)` (linear), or saturated at `mu max(N, 0)` by
Shen-Hedrick-Elkins or by Polach's method (with adhesion falling with slip velocity), act at
P_s by virtual work; the vertical contact is a spring and damper
(`1/2 k_v delta^2` in Pi, `1/2 c_v delta'^2` in D); flange contact is a one-sided lateral spring
of the wheelset on the track after the clearance, in Pi (its force is `flange_force`; its
stiffness is that of flange contact and rail in series), with the track's lateral viscous
resistance `flange_damping` while engaged; each flange's engagement is a contact event
(`contact_guards`).
With one wheelset on springs to the ground, linear creep and only (y, yaw) free, these are the
`wheelset` model's equations term for term (tests/test_general_vehicle.py).
"""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._mechanics.system import AbstractLagrangianSystem
from .._rail.saturation import polach, shen_hedrick_elkins
from .._rail.track import AbstractTrack, PerfectTrack
from .._rail.wheel_profile import flange_force
from .bodies import DescribedBodies, body_motion
from .classes import class_from_description
from .description import Description, DescriptionError, read_description

LOAD_FLOOR = 1.0  # [N]: the adhesion limit of a lifted wheel (N <= 0) is mu x 1 N, not a 0/0


def _f(x):
    return jnp.asarray(x, dtype=float)


class AbstractDescribedRailVehicle(AbstractLagrangianSystem):
    """A rail vehicle defined by its `description` (a class constant); fields: the named
    parameters, `speed` [m/s] and `track` (its irregularities). Build a class with
    `described_rail_vehicle`."""

    description: eqx.AbstractClassVar[Description]
    speed: eqx.AbstractVar[Float[Array, ""]]
    track: eqx.AbstractVar[AbstractTrack]
    arrays: eqx.AbstractVar[dict | None]
    contact_mode: eqx.AbstractVar[Array | None]  # flanges held engaged/released (events)

    def parts(self) -> DescribedBodies:
        return DescribedBodies(self.description, lambda name: getattr(self, name), self.arrays)

    def prepared(self):
        """A copy with every design-dependent array evaluated once (an integrator's steps then
        only do the vectorised element algebra; see `AbstractLagrangianSystem.prepared`)."""
        return dataclasses.replace(self, arrays=self.parts().all_arrays())

    def has_constant_mass_matrix(self) -> bool:
        return True

    def _wheelset(self, key):
        return self.parts().wheelset_vector(key)

    def _contact_points(self):
        """(n_ws, 2, 3) contact points (left, right) in the vehicle frame at rest [m]."""
        parts = self.parts()
        origins = parts.origins()[np.array([w.body for w in self.description.wheelsets])]
        l0, r0 = self._wheelset("l0"), self._wheelset("r0")
        side = jnp.asarray([[1.0, -1.0]])
        offset = jnp.stack([jnp.zeros((len(l0), 2)), side * l0[:, None],
                            jnp.broadcast_to(-r0[:, None], (len(l0), 2))], axis=-1)
        return origins[:, None, :] + offset

    def contact_displacements(self, q):
        """(n_ws, 2, 3) displacements of the contact points [m]."""
        bodies = [w.body for w in self.description.wheelsets for _ in (0, 1)]
        points = self._contact_points().reshape(-1, 3)
        return self.parts().displacements(q, bodies, points).reshape(-1, 2, 3)

    def _centre_lateral(self, q):
        parts = self.parts()
        bodies = [w.body for w in self.description.wheelsets]
        return parts.displacements(q, bodies, parts.origins()[np.array(bodies)])[:, 1]

    def _track_inputs(self, t):
        """Rails under each wheelset at time t: lateral alignment (n_ws,), its rate, and the
        rail heights (n_ws, 2) and their rates [m, m/s]."""
        x = self.speed * t + self._wheelset("position")
        lateral = jax.jvp(lambda s: self.track.alignment(s), (x,), (jnp.full_like(x, self.speed),))
        vertical = jax.jvp(lambda s: self.track.rail_heights(s), (x,),
                           (jnp.full_like(x, self.speed),))  # fmt: skip
        return lateral, vertical

    def _yaw(self, q):
        return body_motion(self.description, q)[np.array([w.body for w in
                                                          self.description.wheelsets]), 5]

    def vertical_compressions(self, t, q, qd):
        """(delta, delta') (n_ws, 2) of the vertical wheel-rail contacts [m, m/s]."""
        _, (z, zd) = self._track_inputs(t)
        return (z - self.contact_displacements(q)[..., 2],
                zd - self.contact_displacements(qd)[..., 2])

    def lateral_positions(self, t, q):
        """y_rel (n_ws,) [m]: each wheelset's lateral position on the track."""
        (y_t, _), _ = self._track_inputs(t)
        return self._centre_lateral(q) - y_t

    def normal_loads(self, t, q, qd):
        """N (n_ws, 2) [N] (left, right): static load plus the contact spring and damper."""
        delta, delta_rate = self.vertical_compressions(t, q, qd)
        return (self._wheelset("static_load")[:, None] + self._wheelset("vertical_stiffness")[:, None]
                * delta + self._wheelset("vertical_damping")[:, None] * delta_rate)  # fmt: skip

    def creepages(self, t, q, qd):
        """(xi_x, xi_y) each (n_ws, 2) [-]."""
        (y_t, yd_t), _ = self._track_inputs(t)
        velocity = self.contact_displacements(qd)
        y_rel = self._centre_lateral(q) - y_t
        side = jnp.asarray([[1.0, -1.0]])
        gamma, r0 = self._wheelset("gamma"), self._wheelset("r0")
        xi_x = velocity[..., 0] / self.speed - side * (gamma * y_rel / r0)[:, None]
        xi_y = (velocity[..., 1] - yd_t[:, None]) / self.speed - self._yaw(q)[:, None]
        return xi_x, xi_y

    def creep_forces(self, t, q, qd):
        """(F_x, F_y) each (n_ws, 2) [N] on the wheels, by each wheelset's saturation law."""
        xi_x, xi_y = self.creepages(t, q, qd)
        fx = -self._wheelset("f11")[:, None] * xi_x
        fy = -self._wheelset("f22")[:, None] * xi_y
        laws = np.array([w.saturation for w in self.description.wheelsets])[:, None]
        if (laws != "linear").any():
            load = jnp.maximum(self.normal_loads(t, q, qd), LOAD_FLOOR)
            mu = jnp.broadcast_to(self._wheelset("mu")[:, None], fx.shape)
            if (laws == "shen-hedrick-elkins").any():
                sx, sy = jnp.vectorize(shen_hedrick_elkins)(fx, fy, load, mu)
                fx = jnp.where(laws == "shen-hedrick-elkins", sx, fx)
                fy = jnp.where(laws == "shen-hedrick-elkins", sy, fy)
            if (laws == "polach").any():
                # Polach's force depends on the contact only through G a b C_jj = f_jj
                each = lambda key: jnp.broadcast_to(self._wheelset(key)[:, None], fx.shape)  # noqa
                one = jnp.ones_like(fx)

                def law(sx, sy, n, f11, f22, m, A, B, ka, ks):
                    return polach(sx, sy, n, 1.0, 1.0, 1.0, f11, f22, speed=self.speed,
                                  static_friction=m, limit_ratio=A, decay=B, k_a=ka, k_s=ks)

                px, py = jnp.vectorize(law)(xi_x, xi_y, load, each("f11") * one,
                                            each("f22") * one, mu, each("polach_ratio"),
                                            each("polach_decay"), each("k_a"), each("k_s"))
                fx = jnp.where(laws == "polach", px, fx)
                fy = jnp.where(laws == "polach", py, fy)
        return fx, fy

    def contact_guards(self, t, q, qd):
        """Switching functions of the flanges [m], (2 n_ws,): y_rel - c then -y_rel - c per
        wheelset, > 0 where that flange is in contact (`flange_force`'s kinks, where the track's
        `flange_damping` engages): contact events end steps there."""
        y = self.lateral_positions(t, q)
        c = self._wheelset("flange_clearance")
        return jnp.concatenate([y - c, -y - c])

    def with_contact_modes(self, mode):
        """This vehicle with each flange's contact held at `mode` (bool, `contact_guards`'
        order): the spring and damping of an engaged flange act whatever the gap, a released
        one's not at all, over a step between contact events."""
        return dataclasses.replace(self, contact_mode=mode)

    def _flange_engaged(self, y):
        """(engaged beyond +c, engaged beyond -c) per wheelset: the held modes, or by the gap."""
        c = self._wheelset("flange_clearance")
        if self.contact_mode is None:
            return y - c > 0, -y - c > 0
        n = c.shape[0]
        return self.contact_mode[:n], self.contact_mode[n:]

    def flange_energy(self, t, q):
        """1/2 k (|y_rel| - c)^2 beyond the clearance, summed [J]."""
        y = self.lateral_positions(t, q)
        k, c = self._wheelset("flange_stiffness"), self._wheelset("flange_clearance")
        plus, minus = self._flange_engaged(y)
        gap = jnp.where(plus, (y - c) ** 2, 0.0) + jnp.where(minus, (-y - c) ** 2, 0.0)
        return 0.5 * jnp.sum(k * gap)

    def kinetic_energy(self, t, q, qd):
        return self.parts().kinetic_energy(q, qd)

    def potential_energy(self, t, q):
        parts = self.parts()
        s = parts.element_deflections(q)
        delta, _ = self.vertical_compressions(t, q, jnp.zeros_like(q))
        return 0.5 * (jnp.sum(parts.element_rates() * s**2)
                      + jnp.sum(self._wheelset("vertical_stiffness")[:, None] * delta**2)) \
            + self.flange_energy(t, q)  # fmt: skip

    def dissipation(self, t, q, qd):
        parts = self.parts()
        rates = jax.jvp(parts.element_deflections, (q,), (qd,))[1]
        _, delta_rate = self.vertical_compressions(t, q, qd)
        return 0.5 * (jnp.sum(parts.element_damping() * rates**2)
                      + jnp.sum(self._wheelset("vertical_damping")[:, None] * delta_rate**2))

    def flange_damping_forces(self, t, q, qd):
        """(n_ws,) [N]: the track's lateral viscous resistance -c y_rel' while a flange is in
        contact (|y_rel| > clearance), zero otherwise."""
        y = self.lateral_positions(t, q)
        (_, yd_t), _ = self._track_inputs(t)
        rate = self._centre_lateral(qd) - yd_t
        plus, minus = self._flange_engaged(y)
        return jnp.where(plus | minus, -self._wheelset("flange_damping") * rate, 0.0)

    def generalized_forces(self, t, q, qd):
        fx, fy = self.creep_forces(t, q, qd)
        force = jnp.stack([fx, fy, jnp.zeros_like(fx)], axis=-1)
        _, pullback = jax.vjp(self.contact_displacements, q)
        _, lateral = jax.vjp(self._centre_lateral, q)
        return pullback(force)[0] + lateral(self.flange_damping_forces(t, q, qd))[0] \
            + self.parts().drive_forces(q)  # fmt: skip

    def contact_outputs(self, t, q, qd) -> dict:
        """Wheel-rail quantities at one state: normal loads, creepages, creep forces (each
        (n_ws, 2), left then right), lateral positions and flange forces (n_ws,) [N, -, m]."""
        y = self.lateral_positions(t, q)
        k, c = self._wheelset("flange_stiffness"), self._wheelset("flange_clearance")
        xi_x, xi_y = self.creepages(t, q, qd)
        fx, fy = self.creep_forces(t, q, qd)
        return {"normal_load_n": self.normal_loads(t, q, qd), "creepage_x": xi_x,
                "creepage_y": xi_y, "creep_force_x_n": fx, "creep_force_y_n": fy,
                "lateral_position_m": y,
                "flange_force_n": jnp.vectorize(flange_force)(y, k, c)
                + self.flange_damping_forces(t, q, qd)}


def described_rail_vehicle(source, *, class_name: str | None = None, module: str | None = None,
                           speed: float = 10.0, parameter_info: dict | None = None):
    """A rail vehicle class from a description (TOML path or dict) with `[[wheelsets]]`.

    Fields: the description's `[parameters]`, `speed` [m/s] (default `speed`) and `track`
    (default the perfect track). `parameter_info`: name -> (unit, description) of the
    parameters, the class's `parameter_info` (`jaxhaul list --json`)."""
    description, _ = read_description(source)
    if not description.wheelsets:
        raise DescriptionError("a rail vehicle needs [[wheelsets]]")
    if description.wheels:
        raise DescriptionError("a rail vehicle has [[wheelsets]], not road [[wheels]]")
    fields = {
        "speed": (Float[Array, ""], eqx.field(converter=_f, default=float(speed))),
        "track": (AbstractTrack, eqx.field(default_factory=PerfectTrack)),
        "arrays": (dict | None, eqx.field(default=None)),
        "contact_mode": (Array | None, eqx.field(default=None)),
    }
    constants = {"coordinate_names": description.coordinate_names,
                 "coordinate_units": description.coordinate_units,
                 "parameter_info": dict(parameter_info or {})}  # fmt: skip
    return class_from_description(description, AbstractDescribedRailVehicle,
                                  constants=constants, fields=fields, class_name=class_name,
                                  module=module)  # fmt: skip
