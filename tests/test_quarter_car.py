"""Quarter car against closed-form linear-systems answers (independent of autodiff)."""

import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg

import jaxhaul as jh

from .helpers import flat_road, global_error_bound

M_S, M_U, K_S, K_T, C_S, C_T = 300.0, 40.0, 2.0e4, 2.0e5, 1.5e3, 50.0
TIGHT = jh.SolverSettings(rtol=1e-11, atol=1e-13)


def _car(**kw):
    base = dict(m_s=M_S, m_u=M_U, k_s=K_S, k_t=K_T, c_s=C_S, c_t=C_T, tire_contact="bilateral")
    return jh.QuarterCar(**(base | kw))


def _matrices(c_s=C_S, c_t=C_T):
    M = np.diag([M_S, M_U])
    K = np.array([[K_S, -K_S], [-K_S, K_S + K_T]])
    C = np.array([[c_s, -c_s], [-c_s, c_s + c_t]])
    return M, C, K


def test_static_sag_matches_hand_calculation():
    eq = jh.static_equilibrium(jh.RideSystem(_car(), flat_road()))
    z_u = -(M_S + M_U) * jh.GRAVITY / K_T
    z_s = z_u - M_S * jh.GRAVITY / K_S
    np.testing.assert_allclose(eq.q, [z_s, z_u], rtol=1e-12)


def test_free_response_matches_matrix_exponential():
    system = jh.RideSystem(_car(), flat_road())
    q_eq = jh.static_equilibrium(system).q
    dx0 = np.array([0.02, -0.005, 0.1, 0.0])
    ts = jnp.linspace(0.0, 2.0, 201)
    traj = jh.integrate(system, ts, jnp.concatenate([q_eq, q_eq * 0]) + dx0, TIGHT)
    M, C, K = _matrices()
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ C]])
    exact = np.stack([scipy.linalg.expm(A * t) @ dx0 for t in np.asarray(ts)])
    got = np.concatenate([np.asarray(traj.q) - np.asarray(q_eq), traj.qd], axis=1)
    # the run's global-error bound from its accepted steps and tolerances (damped: no growth),
    # per component scale (q includes the sag: |q| ~ 0.1 m); the expm reference is exact to eps
    scale = np.abs(np.concatenate([traj.q, traj.qd], axis=1)).max(axis=0)
    allowed = global_error_bound(traj.num_steps, 4, TIGHT, scale)
    assert np.all(np.abs(got - exact) <= allowed), (np.abs(got - exact).max(axis=0), allowed)


def test_natural_frequencies_match_closed_form():
    car = _car(c_s=0.0, c_t=0.0)
    system = jh.RideSystem(car, flat_road())
    q_eq = jh.static_equilibrium(system).q
    x_eq = jnp.concatenate([q_eq, jnp.zeros(2)])
    J = jax.jacfwd(lambda x: jh.vector_field(0.0, x, system))(x_eq)
    omega = np.sort(np.abs(np.linalg.eigvals(np.asarray(J)).imag))[::2]
    b = K_S / M_S + (K_S + K_T) / M_U
    disc = np.sqrt(b**2 - 4 * K_S * K_T / (M_S * M_U))
    exact = np.sqrt([(b - disc) / 2, (b + disc) / 2])
    np.testing.assert_allclose(omega, exact, rtol=1e-10)


def test_steady_state_harmonic_amplitude_matches_transfer_function():
    amplitude, wavelength, speed = 0.01, 5.0, 10.0  # 2 Hz, near body resonance (1.3 Hz)
    road = jh.make_road(jh.Harmonic(amplitude, wavelength))
    scenario = jh.Scenario(speed=speed, duration=8.0, save_every=0.005)
    solution = jh.simulate_ride(_car(), road, scenario, TIGHT)
    omega = 2 * np.pi * speed / wavelength
    t = np.asarray(solution.ts)
    late = t >= 5.0  # body transient decays as exp(-0.3 * 8.2 t): < 1e-5 after 5 s
    basis = np.stack([np.sin(omega * t[late]), np.cos(omega * t[late]), np.ones(late.sum())], 1)
    coef, *_ = np.linalg.lstsq(basis, np.asarray(solution.q)[late, 0], rcond=None)
    simulated = np.hypot(coef[0], coef[1]) / amplitude
    M, C, K = _matrices()
    forcing = np.array([0.0, K_T + 1j * omega * C_T])
    H = np.linalg.solve(K - omega**2 * M + 1j * omega * C, forcing)
    # 1e-5: residual transient (< 1e-5 of the response) at solver tolerance 1e-11
    np.testing.assert_allclose(simulated, abs(H[0]), rtol=1e-5)


def test_unilateral_tire_lifts_off_and_reports_zero_force():
    road = jh.make_road(jh.CosineBump(0.12, 0.5, 2.0))
    scenario = jh.Scenario(speed=15.0, duration=1.0, save_every=0.001)
    solution = jh.simulate_ride(jh.QuarterCar(), road, scenario)
    force = np.asarray(solution.tire_force[:, 0])
    assert int(solution.status) == 0
    assert force.min() == 0.0 and np.sum(force == 0.0) > 10  # a real flight phase
    bilateral = jh.simulate_ride(jh.QuarterCar(tire_contact="bilateral"), road, scenario)
    assert float(bilateral.tire_force.min()) < -100.0  # the bilateral tire pulls instead
