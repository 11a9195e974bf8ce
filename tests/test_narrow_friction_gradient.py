"""Derivatives through narrow regularised dry friction (issue 18, "no silently wrong adjoint").

Where P tanh(ṡ / v_f) sticks, the suspension's travel decays at λ = (P / v_f)(1/m_s + 1/m_u),
and an explicit method's error control, left to itself, steps there at the edge of its
stability region: the run stays within tolerance but its derivative does not (docs/
lipschitz_failures.md). The integrator caps the steps at `SMOOTHING_STEP / λ`
(`jaxhaul._simulate.integrate.smoothing_step_cap`). Measured on the run below without the
cap: reverse mode 0.51 relative off (1.79e-3 against 1.18e-3 m/s² per N); with it, 1.8e-5."""

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._simulate.integrate import SMOOTHING_STEP, smoothing_step_cap
from jaxhaul._vehicle.quarter_bench import QuarterBench

from .helpers_solver_bounds import local_error, two_step_allowance

FRICTION, WIDTH = 200.0, 1e-4  # [N], [m/s]: the width at which reverse mode had the wrong sign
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


def _body_acc_rms(p):
    vehicle = QuarterBench(friction=p, friction_width=WIDTH, tire_contact="bilateral")
    sol = jh.simulate_ride(vehicle, ROAD, SCENARIO, SETTINGS)
    value = jnp.sqrt(jnp.mean(sol.qdd[:, 0] ** 2))
    return value, (value, sol)


_value_and_grad = jax.jit(jax.value_and_grad(_body_acc_rms, has_aux=True))  # reverse mode


def test_reverse_mode_through_narrow_dry_friction_matches_central_differences():
    (_, (_, sol)), grad = _value_and_grad(FRICTION)
    grad = float(grad)
    vehicle = QuarterBench(friction=FRICTION, friction_width=WIDTH, tire_contact="bilateral")
    system = jh.ride_system(vehicle, ROAD, jh.Scenario(speed=10.0))
    # the cap binds: at least duration / cap steps (the error control's own steps were 5420)
    cap = float(smoothing_step_cap(system))
    rate = FRICTION / WIDTH * (1 / float(vehicle.m_s) + 1 / float(vehicle.m_u))
    assert cap == pytest.approx(SMOOTHING_STEP["tsit5"] / rate, rel=1e-12)
    assert int(sol.num_steps) >= SCENARIO.duration / cap

    def fd(step):
        up = float(_value_and_grad(FRICTION + step)[0][1][0])
        down = float(_value_and_grad(FRICTION - step)[0][1][0])
        return (up - down) / (2 * step)

    h = 0.5  # [N]
    fd_h, fd_10h = fd(h), fd(10 * h)
    # value noise of the differences: one accepted step's local error e in the state
    # (`local_error`) flipping moves the sampled body acceleration by at most
    # max_t Σ_j |∂z̈_s/∂x_j| e_j (the stiff friction term makes this ~ P / (v_f m_s) e(ṡ)), and
    # the RMS by no more than the largest sample does
    xs = np.concatenate([np.asarray(sol.q), np.asarray(sol.qd)], axis=1)
    e = local_error(SETTINGS.rtol, SETTINGS.atol, xs)
    n = system.n_dof

    def body_acc(t, x):
        return jh.accelerations(system, t, x[:n], x[n:])[0]

    jac = np.asarray(jax.vmap(jax.grad(body_acc, argnums=1))(sol.ts, jnp.asarray(xs)))
    noise = float(np.max(np.abs(jac) @ e))
    allowed = two_step_allowance(grad, fd_h, fd_10h, h, noise)
    assert allowed < 1e-2  # tight enough to see the uncapped run's 0.51
    assert abs(grad / fd_h - 1) <= allowed
