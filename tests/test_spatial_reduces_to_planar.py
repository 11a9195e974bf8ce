"""Suspending the spatial truck's roll coordinates, on identical tracks, gives the planar truck."""

import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh

from .helpers import global_error_bound

SETTINGS = jh.SolverSettings(rtol=1e-11, atol=1e-13)


@pytest.mark.parametrize("contact", ["unilateral", "bilateral"])
def test_spatial_truck_with_roll_suspended_is_the_planar_truck(contact):
    spatial = jh.SpatialDumpTruck(tire_contact=contact)
    per_axle = {
        name: 2 * float(getattr(spatial, name))
        for name in ("c_s1", "c_s2", "mu_s1", "mu_s2", "c_w1", "c_w2", "mu_w1", "mu_w2")
    }
    planar = jh.PlanarDumpTruck(tire_contact=contact, **per_axle)
    road = jh.make_road(jh.SumProfile((jh.Harmonic(0.03, 6.0), jh.CosineBump(0.25, 1.0, 8.0))))
    x0, v = 0.0, 10.0
    reduced = jh.SuspendedSystem(
        jh.RideSystem(spatial, road), ("X", "psi", "phi1", "phi2"),
        jnp.array([x0, 0.0, 0.0, 0.0]), jnp.array([v, 0.0, 0.0, 0.0]),
    )  # fmt: skip
    planar_system = jh.ride_system(planar, road, jh.Scenario(speed=v, x0=x0))
    assert reduced.coordinate_names == planar_system.coordinate_names == ("Z", "phi", "Z1", "Z2")

    # start Newton with the tires closed (an open unilateral contact has no stiffness)
    bilateral = jh.PlanarDumpTruck(tire_contact="bilateral", **per_axle)
    guess = jh.static_equilibrium(jh.ride_system(bilateral, road, jh.Scenario(speed=v, x0=x0))).q
    q_eq = jh.static_equilibrium(planar_system, q_guess=guess).q
    np.testing.assert_allclose(jh.static_equilibrium(reduced, q_guess=guess).q, q_eq, rtol=1e-12)
    start = jnp.concatenate([q_eq, jnp.zeros(4)])
    ts = jnp.linspace(0.0, 2.0, 201)
    a = jh.integrate(reduced, ts, start, SETTINGS)
    b = jh.integrate(planar_system, ts, start, SETTINGS)
    assert float(jnp.max(jnp.abs(b.q[:, 2] - q_eq[2]))) > 0.05  # the bump really moves the axle
    # the same ODE with different rounding, so possibly different steps: each run is within its
    # global-error bound of the exact solution (helpers.global_error_bound, from the accepted
    # steps and the tolerances, per coordinate scale), so they differ by at most the sum
    scale = np.abs(np.asarray(b.q)).max(axis=0)
    allowed = sum(global_error_bound(r.num_steps, 8, SETTINGS, scale) for r in (a, b))
    assert np.all(np.abs(np.asarray(a.q) - np.asarray(b.q)) <= allowed), allowed

    forces = lambda sys, q, qd: sys.system.tire_forces(
        0.7, sys.full_coordinates(0.7, q), sys.full_velocities(qd)
    )
    i = 70  # t = 0.7 s, on the bump
    f_spatial = forces(reduced, a.q[i], a.qd[i])
    f_planar = forces(planar_system, a.q[i], a.qd[i])
    np.testing.assert_allclose([f_spatial[0] + f_spatial[1], f_spatial[2] + f_spatial[3]],
                               f_planar, rtol=1e-12)  # fmt: skip
