"""Derivatives through narrow regularised switches (issue 18, "no silently wrong adjoint").

Where dry friction P tanh(ṡ / v_f) sticks, the suspension's travel decays at
λ = (P / v_f)(1/m_s + 1/m_u); where a groundhook damper switches over a narrow width, the wheel
moves on a mode as fast. An explicit method's error control, left to itself, steps there at the
edge of its stability region: the run stays within tolerance but its derivative does not
(docs/lipschitz_failures.md). The integrator caps each step at `SMOOTHING_STEP / λ` at the
state it starts from (`jaxhaul._simulate.integrate.smoothing_step`, λ from the system's
`smoothing_rate`)."""

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._simulate.integrate import SMOOTHING_STEP
from jaxhaul._vehicle.quarter_bench import QuarterBench

from .helpers_solver_bounds import EPS, local_error, two_step_allowance

ROAD = jh.make_road(jh.CosineBump(0.02, 1.0, 2.0))  # 2 cm over 1 m from x = 2 m
SCENARIO = jh.Scenario(speed=10.0, duration=0.6, save_every=0.005)
# rtol 1e-10: the value noise of the differences (below) stays under 1e-3 of the derivative
SETTINGS = jh.SolverSettings(rtol=1e-10, atol=1e-12)


def _stability(method):
    """(R on a grid of z from the real stability boundary to 0, the grid, the boundary) of
    `method`'s stability function R(z) = 1 + z bᵀ (I − z A)⁻¹ 1, from diffrax's tableau."""
    tableau = getattr(dfx, method)().tableau
    s = len(tableau.b_sol)
    a = np.zeros((s, s))
    for i, row in enumerate(tableau.a_lower):
        a[i + 1, : len(row)] = row
    b = np.asarray(tableau.b_sol, dtype=float)

    def factor(z):
        return 1.0 + z * b @ np.linalg.solve(np.eye(s) - z * a, np.ones(s))

    zs = np.linspace(-8.0, 0.0, 80_001)  # spacing 1e-4
    stable = np.array([abs(factor(z)) <= 1.0 for z in zs])
    boundary = zs[np.argmax(stable)]
    grid = np.linspace(boundary, 0.0, 2001)
    return np.array([factor(z) for z in grid]), grid, boundary


@pytest.mark.parametrize("method", ["Tsit5", "Dopri5", "Dopri8", "Heun"])
def test_the_step_cap_is_half_of_each_methods_stability_interval(method):
    cap = SMOOTHING_STEP[method.lower()]
    factors, grid, boundary = _stability(method)
    # the constants are the half-intervals rounded to 0.01 (and the boundary is found on a
    # 1e-4 grid): 0.005 + 1e-4
    assert abs(cap - abs(boundary) / 2) <= 0.005 + 1e-4
    # on [-cap, 0] the factor falls monotonically from 1 to at most 0.5: the fast mode decays
    inside = grid >= -cap
    assert np.all(np.diff(factors[inside]) >= 0) and 0 < factors[inside][0] <= 0.5


# (vehicle of the parameter, parameter): each derivative through Tsit5 was wrong uncapped, on
# this 0.6 s ride: dry friction at v_f = 1e-4 m/s, d/dP 1.79e-3 against 1.18e-3 m/s² per N
# (forward mode: the same discrete derivative); a groundhook damper switched over 1 mm/s
# (c_s 1500 N s/m), d/dc_max 3.5e79 against 1.8e-4 (reverse mode)
CASES = {
    "dry friction": (lambda p: QuarterBench(friction=p, friction_width=1e-4,
                                            tire_contact="bilateral"), 200.0),
    "groundhook switch": (lambda p: QuarterBench(damper_law="groundhook", c_s=1500.0, c_max=p,
                                                 control_width=1e-3, tire_contact="bilateral"),
                          6000.0),
}  # fmt: skip


def _body_acc_rms(p, make):
    sol = jh.simulate_ride(make(p), ROAD, SCENARIO, SETTINGS)
    value = jnp.sqrt(jnp.mean(sol.qdd[:, 0] ** 2))
    return value, (value, sol)


# reverse mode, one program per case (`make` static)
_value_and_grad = jax.jit(jax.value_and_grad(_body_acc_rms, has_aux=True), static_argnums=1)


def test_the_rate_where_the_friction_sticks_is_that_of_a_damper_between_the_masses():
    vehicle = CASES["dry friction"][0](200.0)
    zero = jnp.zeros(2)
    rate = float(vehicle.smoothing_rate(zero, zero))
    # (P / v_f)(1/m_s + 1/m_u) at ṡ = 0, where tanh(0) = 0 and sech² = 1 exactly: each side is
    # at most 16 roundings of terms of one sign, eps / 2 each, so the two differ by <= 16 eps
    expected = 200.0 / 1e-4 * (1 / float(vehicle.m_s) + 1 / float(vehicle.m_u))
    assert rate == pytest.approx(expected, rel=16 * EPS)
    # inside the layer at ṡ = v_f / 2: sech²(1/2) = 0.786 of it. Autodiff forms it as
    # 1 - tanh², whose relative error is 2 tanh² / sech² = 0.54 times tanh's (XLA's float64
    # tanh: 1 ulp at 0.5 against mpmath; 4 ulp allowed for other CPUs' libraries: 2.2 eps),
    # plus numpy's cosh (1 ulp, squared: 2 eps) and the 16 eps of the products: 32 eps
    inside = float(vehicle.smoothing_rate(zero, jnp.array([0.0, 0.5e-4])))
    assert inside == pytest.approx(expected / np.cosh(0.5) ** 2, rel=32 * EPS)


@pytest.mark.parametrize("case", CASES)
def test_reverse_mode_through_a_narrow_switch_matches_central_differences(case):
    make, p = CASES[case]
    (_, (_, sol)), grad = _value_and_grad(p, make)
    grad = float(grad)

    def fd(step):
        up = float(_value_and_grad(p + step, make)[0][1][0])
        down = float(_value_and_grad(p - step, make)[0][1][0])
        return (up - down) / (2 * step)

    h = p / 400  # 0.5 N, 15 N s/m
    fd_h, fd_10h = fd(h), fd(10 * h)
    # value noise of the differences: one accepted step's local error e in the state
    # (`local_error`) flipping moves the sampled body acceleration by at most
    # max_t Σ_j |∂z̈_s/∂x_j| e_j (the stiff switch makes this large), and the RMS by no more
    # than the largest sample does
    xs = np.concatenate([np.asarray(sol.q), np.asarray(sol.qd)], axis=1)
    e = local_error(SETTINGS.rtol, SETTINGS.atol, xs)
    system = jh.ride_system(make(p), ROAD, jh.Scenario(speed=10.0))
    n = system.n_dof

    def body_acc(t, x):
        return jh.accelerations(system, t, x[:n], x[n:])[0]

    jac = np.asarray(jax.vmap(jax.grad(body_acc, argnums=1))(sol.ts, jnp.asarray(xs)))
    noise = float(np.max(np.abs(jac) @ e))
    allowed = two_step_allowance(grad, fd_h, fd_10h, h, noise)
    assert allowed < 1e-2  # tight enough to see the uncapped errors (0.51 and 2e83)
    assert abs(grad / fd_h - 1) <= allowed


def test_the_cars_rate_where_its_front_friction_sticks_is_its_axles_closed_form():
    from jaxhaul._vehicle.adaptive_car import SIGN_WIDTH, AdaptiveCar, AdaptiveCarSystem

    car = AdaptiveCar(friction_1=300.0)
    system = AdaptiveCarSystem(car, jh.make_road(jh.FlatProfile()))
    zero = jnp.zeros(12)
    # the front row of (∂F/∂q̇) M⁻¹ (∂s/∂q)ᵀ at rest: s_1 = eta1 - Z + L1 theta,
    # s_2 = eta2 - Z - L2 theta, M diagonal. Each side is at most 16 roundings, eps / 2 each;
    # the coupling subtracts two terms of 7.4e-4 (to 1.5e-5), whose roundings are 0.06 eps of
    # the row's 1.24e-2: 16 eps
    M_p, J, M1, L1, L2 = (float(x) for x in (car.M_p, car.J_theta, car.M1, car.L1, car.L2))
    own = 1 / M1 + 1 / M_p + L1**2 / J
    coupling = abs(1 / M_p - L1 * L2 / J)
    expected = 300.0 / SIGN_WIDTH * (own + coupling)
    assert float(system.smoothing_rate(0.0, zero, zero)) == pytest.approx(expected, rel=16 * EPS)
