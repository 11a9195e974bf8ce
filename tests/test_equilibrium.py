"""Static equilibrium against hand calculation, on flat road and on the 7 % grade."""

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
import pytest

import jaxhaul as jh
from jaxhaul._mechanics.euler_lagrange import normal_form
from jaxhaul._simulate.equilibrium import contact_static_equilibrium
from jaxhaul._simulate.ride import ride_system

G = jh.GRAVITY


def _planar_hand(t: jh.PlanarDumpTruck, grade: float, exact: bool = False):
    """Axle loads by moments about the axles; sag from the spring and tire rates."""
    g = G * np.cos(np.arctan(grade))
    L = float(t.a + t.b)
    body_front, body_rear = float(t.m_B) * float(t.b) / L * g, float(t.m_B) * float(t.a) / L * g
    R1, R2 = body_front + float(t.m1) * g, body_rear + float(t.m2) * g
    Z1, Z2 = -R1 / float(t.c_w1), -R2 / float(t.c_w2)
    front = Z1 - body_front / float(t.c_s1)  # body corner heights
    rear = Z2 - body_rear / float(t.c_s2)
    lever = (front - rear) / L  # phi, or sin(phi) for exact kinematics
    phi = np.arcsin(lever) if exact else lever
    Z = front - float(t.a) * lever
    return np.array([Z, phi, Z1, Z2]), np.array([R1, R2])


@pytest.mark.parametrize("grade", [0.0, 0.07])
@pytest.mark.parametrize("kinematics", ["small-angle", "exact"])
def test_planar_truck_sag_and_axle_loads(grade, kinematics):
    truck = jh.PlanarDumpTruck(kinematics=kinematics)
    road = jh.make_road(jh.FlatProfile(), grade=grade)
    scenario = jh.Scenario(speed=8.0, duration=0.1)
    x0, ok = jh.initial_state(truck, road, scenario)
    assert bool(ok)
    q_hand, R_hand = _planar_hand(truck, grade, exact=kinematics == "exact")
    system = jh.ride_system(truck, road, scenario)
    q_full = system.full_coordinates(0.0, x0[:4])
    forces = system.system.tire_forces(0.0, q_full, system.full_velocities(x0[4:]))
    np.testing.assert_allclose(x0[:4], q_hand, rtol=1e-10)
    np.testing.assert_allclose(forces, R_hand, rtol=1e-10)
    if grade:
        np.testing.assert_allclose(forces.sum(), 92.0e3 * G / np.sqrt(1 + grade**2), rtol=1e-12)


def test_spatial_truck_equilibrium_is_the_planar_one_per_corner():
    spatial = jh.SpatialDumpTruck()
    road = jh.make_road(jh.FlatProfile(), grade=0.07)
    x0, ok = jh.initial_state(spatial, road, jh.Scenario(speed=5.0))
    planar = jh.PlanarDumpTruck()  # per-axle rates twice the spatial per-corner defaults
    q_hand, R_hand = _planar_hand(planar, 0.07)
    Z, phi, psi, Z1, Z2, phi1, phi2 = np.asarray(x0[:7])
    np.testing.assert_allclose([Z, phi, Z1, Z2], q_hand, rtol=1e-10)
    np.testing.assert_allclose([psi, phi1, phi2], 0.0, atol=1e-14)


def test_free_x_on_grade_is_held_for_the_start_and_released_at_speed():
    truck = jh.PlanarDumpTruck()
    road = jh.make_road(jh.FlatProfile(), grade=0.07)
    scenario = jh.Scenario(speed=3.0, x0=5.0, drive="torque", drive_torque=0.0, duration=1.0)
    x0, ok = jh.initial_state(truck, road, scenario)
    q_hand, _ = _planar_hand(truck, 0.07)
    np.testing.assert_allclose(x0[:5], [5.0, *q_hand], rtol=1e-10)
    np.testing.assert_allclose(x0[5:], [3.0, 0, 0, 0, 0], atol=0)
    solution = jh.simulate_ride(truck, road, scenario)
    # no drive: the truck decelerates under grade and rolling resistance
    Xdd = float(solution.qdd[0, 0])
    M, alpha = float(truck.m_B + truck.m1 + truck.m2), np.arctan(0.07)
    smooth_sign = 3.0 / np.sqrt(3.0**2 + 0.01**2)  # rolling resistance's regularised sign
    resist = M * G * (np.sin(alpha) + 0.02 * np.cos(alpha) * smooth_sign)
    np.testing.assert_allclose(Xdd, -resist / float(truck.longitudinal_mass()), rtol=1e-10)


@pytest.mark.parametrize("cls", [jh.PlanarDumpTruck, jh.SpatialDumpTruck])
def test_centre_of_mass_height_transfers_load_to_the_rear_axle_on_a_grade(cls):
    """Moments about the body centre of mass: ΔR = m_B g sin(alpha) h_cg / L, from the Lagrangian."""
    h_cg, grade = 1.8, 0.07
    truck = cls(h_cg=h_cg)
    road = jh.make_road(jh.FlatProfile(), grade=grade)
    scenario = jh.Scenario(speed=5.0, duration=0.1)
    solution = jh.simulate_ride(truck, road, scenario)
    forces = np.asarray(solution.tire_force[0])
    if cls is jh.SpatialDumpTruck:
        forces = np.array([forces[:2].sum(), forces[2:].sum()])
    planar = jh.PlanarDumpTruck()
    _, R_level = _planar_hand(planar, grade)  # the same truck with h_cg = 0
    transfer = float(planar.m_B) * G * np.sin(np.arctan(grade)) * h_cg / 4.5
    np.testing.assert_allclose(forces, R_level + np.array([-transfer, transfer]), rtol=1e-10)


def test_exact_kinematics_with_centre_of_mass_height_has_a_varying_mass_matrix():
    truck = jh.PlanarDumpTruck(h_cg=1.8, kinematics="exact")
    system = jh.RideSystem(truck, jh.make_road(jh.FlatProfile()))
    assert not system.has_constant_mass_matrix()
    q = jnp.array([0.0, 0.0, 0.3, 0.0, 0.0])
    M = np.asarray(jh.mass_matrix(system, 0.0, q))
    np.testing.assert_allclose(M[0, 2], -float(truck.m_B) * 1.8 * np.cos(0.3), rtol=1e-14)
    np.testing.assert_allclose(M[2, 2], 4.0e5 + 8.0e4 * 1.8**2 * np.cos(0.3) ** 2, rtol=1e-14)


class _Hanging(jh.AbstractLagrangianSystem):
    """A mass on a stiffening spring under gravity: Π = k q²/2 + k3 q⁴/4 − m g q, so Newton
    takes several steps and the root q* solves k q + k3 q³ = m g."""

    m: jax.Array
    k: jax.Array
    k3: jax.Array

    @property
    def coordinate_names(self):
        return ("q",)

    def kinetic_energy(self, t, q, qd):
        return 0.5 * self.m * qd[0] ** 2

    def potential_energy(self, t, q):
        return 0.5 * self.k * q[0] ** 2 + 0.25 * self.k3 * q[0] ** 4 - self.m * 9.81 * q[0]

    def dissipation(self, t, q, qd):
        return 0.0 * qd[0]

    def generalized_forces(self, t, q, qd):
        return jnp.zeros_like(q)

    def has_constant_mass_matrix(self):
        return True


def test_equilibrium_derivative_is_the_implicit_function_and_zero_where_no_root():
    def root(k, **kw):
        return jh.static_equilibrium(_Hanging(jnp.asarray(2.0), k, jnp.asarray(4.0e3)), **kw)

    def q_and_ok(k, **kw):  # the derivatives' function, with (q, converged) as aux
        eq = root(k, **kw)
        return eq.q[0], (eq.q[0], eq.result == optx.RESULTS.successful)

    # one compiled program per mode and options: the root, its flag and dq/dk together
    modes = [jax.jit(mode(q_and_ok, has_aux=True)) for mode in (jax.jacfwd, jax.jacrev)]
    k = jnp.asarray(50.0)
    q = float(modes[1](k)[1][0])
    # the closed form: differentiating k q + k3 q³ = m g gives dq/dk = −q / (k + 3 k3 q²). Newton
    # stops at |q̈| <= atol = 1e-10 m/s², so q is within 1e-10 m / (k + 3 k3 q²) / m of the
    # root, relative 1e-11 here; the implicit derivative, exact at q, carries the same relative
    # error, and float64 rounding adds ~1e-15: 1e-9 bounds both
    expected = -q / (50.0 + 3 * 4.0e3 * q**2)
    assert abs(q * (50.0 + 4.0e3 * q**2) - 2.0 * 9.81) <= 1e-9 * 2.0 * 9.81
    for derivative in modes:
        dq, (_, ok) = derivative(k)
        assert bool(ok)
        np.testing.assert_allclose(float(dq), expected, rtol=1e-9)
    # one Newton step from the default start cannot converge: the failure is in `result` and
    # the derivative is 0, not an error from a linear solve on the failed root
    for derivative in (jax.jacfwd, jax.jacrev):
        one_step = functools.partial(q_and_ok, max_steps=1, throw=False)
        dq, (_, ok) = jax.jit(derivative(one_step, has_aux=True))(k)
        assert not bool(ok) and float(dq) == 0.0


@eqx.filter_jit
def _at_rest(truck, road, scenario):
    """(ok, tire forces [N], q̈ with the unilateral law [m/s²]) at the ride's start state."""
    x0, ok = jh.initial_state(truck, road, scenario)
    system = ride_system(truck, road, scenario)
    n = system.n_dof
    q = system.full_coordinates(0.0, x0[:n])
    forces = system.system.tire_forces(0.0, q, jnp.zeros_like(q))
    return ok, forces, normal_form(system, 0.0)(0.0, x0)[n:]


def test_a_front_wheel_over_a_deep_pothole_leaves_the_truck_on_three_wheels():
    # the front-left wheel over a 1.5 m deep pothole at the start: with every tire in contact
    # (the first pass) the diagonally opposite rear-right tire would pull; the active set
    # releases it, and the truck rests on three wheels
    truck = jh.SpatialDumpTruck()
    front_left = float(truck.contact_offsets()[0])
    scenario = jh.Scenario(speed=10.0)
    loads = {}
    for depth in (1.5, 0.0):  # the pothole, and no pothole (one program for both)
        road = jh.make_road(jh.CosineBump(-depth, 1.0, front_left - 0.5), track="left")
        ok, loads[depth], qdd = _at_rest(truck, road, scenario)
        assert bool(ok)
        # at rest with the unilateral law itself: Newton stops at |q̈| <= atol = 1e-10 m/s²
        # (max norm), and evaluating q̈ rounds at eps x 5e5 N / 4e3 kg ~ 3e-14 m/s²
        assert float(jnp.max(jnp.abs(qdd))) <= 1e-10 + 1e-13, qdd
    assert loads[1.5][3] == 0.0 and np.all(loads[1.5][:3] > 0.0)  # FL, FR, RL, RR
    # both carry the weight: |q̈| <= 1e-10 m/s² leaves at most ~1e-5 N of 9e5 N unbalanced
    np.testing.assert_allclose(loads[1.5].sum(), loads[0.0].sum(), rtol=1e-10)
    # one pass alone (every tire in contact) is not settled: a failure, not a tire that pulls
    hole = jh.make_road(jh.CosineBump(-1.5, 1.0, front_left - 0.5), track="left")
    eq, _ = eqx.filter_jit(contact_static_equilibrium)(ride_system(truck, hole, scenario),
                                                       max_passes=1, throw=False)  # fmt: skip
    assert eq.result != optx.RESULTS.successful
