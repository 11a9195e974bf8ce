"""The seed-002 car: drivetrain through the clutch and gearbox multipliers, friction-limited
contact (a wheel in the air feels no road force, wheelspin against its closed form, the energy
balance with the slip dissipation), constraints, static loads."""

import dataclasses
import json
import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq

import jaxhaul as jh
from jaxhaul._mechanics.constraints import constraint_residual
from jaxhaul._simulate.car import car_initial_state, simulate_car
from jaxhaul._vehicle.adaptive_car import (
    AdaptiveCar, AdaptiveCarSystem, ENGINE_RPM, ENGINE_TORQUE, SIGN_WIDTH,
)  # fmt: skip
from jaxhaul._vehicle.base import AIR_DENSITY

from .helpers import cf_label_problems, compiles, finite_difference_grad
from .helpers_solver_bounds import (
    EPS, fd_allowance, global_error, local_error, two_step_allowance,
)  # fmt: skip

CAR = AdaptiveCar()
FLAT = jh.make_road(jh.FlatProfile())
G = float(jh.GRAVITY)


def _total_mass(car):
    return float(car.M_p + car.M1 + car.M2)


def _traction(car, v, throttle):
    """Wheel-side drive force [N]: engine torque through the gear, less both friction torques."""
    speed = float(car.i_k) * v / float(car.r)
    torque = throttle * np.interp(speed * 60 / (2 * np.pi), ENGINE_RPM, ENGINE_TORQUE)
    return (float(car.i_k) * (torque - float(car.M_tr1)) - float(car.M_tr2)) / float(car.r)


def _resistance(car, v):
    return (float(car.f_roll) * _total_mass(car) * G
            + 0.5 * AIR_DENSITY * float(car.drag_area) * v**2)  # fmt: skip


def _equivalent_mass(car):
    """The car's mass plus every rotating inertia referred to X through r and i_k."""
    r, i = float(car.r), float(car.i_k)
    wheel_side = float(car.J_N1 + car.J_k1 + car.J_g + car.J_k2) / r**2
    engine_side = float(car.J_kp + car.J_sts + car.J_dv) * i**2 / r**2
    return _total_mass(car) + wheel_side + engine_side


def test_constant_throttle_accelerates_toward_the_speed_where_traction_equals_resistance():
    throttle = 0.12
    v_star = brentq(lambda v: _traction(CAR, v, throttle) - _resistance(CAR, v), 10.0, 40.0)
    accelerations = []
    for v0 in (0.9 * v_star, v_star, 1.1 * v_star):
        # speed and throttle as arrays: traced, so the three runs share one compiled program
        sol = simulate_car(CAR, FLAT, jnp.asarray(v0), jnp.asarray(throttle), duration=3.0)
        assert int(sol.status) == 0
        a_sim = float(jnp.mean(sol.qdd[-101:, 0]))  # last second: driveline transients gone
        v = float(sol.speed[-51])
        expected = (_traction(CAR, v, throttle) - _resistance(CAR, v)) / _equivalent_mass(CAR)
        # 1e-4 m/s² (0.16 N on the car): what is left of the driveline's torsional transient
        # in a one-second mean; the accelerations themselves are ±0.03 m/s²
        assert a_sim == pytest.approx(expected, abs=1e-4)
        accelerations.append(a_sim)
    assert accelerations[0] > 0.02 and accelerations[2] < -0.02  # toward v* from either side
    assert abs(accelerations[1]) < 1e-4  # v*: traction equals resistance


def _simulate_on_a_bump(road, speed, throttle, car=CAR, settings=jh.SolverSettings()):
    """simulate_car for 3 s with speed and throttle as arrays (traced, not static): the bump
    tests below differ in those, the car's numbers, the bump's numbers and the tolerances
    only, so they share one compile (a flat road is a bump of height 0)."""
    return simulate_car(car, road, jnp.asarray(speed), jnp.asarray(throttle), duration=3.0,
                        settings=settings)  # fmt: skip


def test_constraints_hold_along_the_run_and_the_rear_tire_force_is_rolling_resistance():
    road = jh.make_road(jh.CosineBump(0.03, 1.0, 10.0))
    sol = _simulate_on_a_bump(road, 15.0, 0.2)
    assert int(sol.status) == 0
    system = AdaptiveCarSystem(CAR, road, 0.2)
    # jitted: one compile, not op-by-op dispatch of the vmapped residual
    residuals = jax.jit(jax.vmap(lambda t, q, qd: constraint_residual(system, t, q, qd)))(
        sol.ts, sol.q, sol.qd)  # fmt: skip
    # the clutch and gearbox rows are linear with constant coefficients, so c = A q obeys the
    # linear ODE c'' = -α c' - β c from c = c' = 0, whose solution is 0, and Runge-Kutta
    # steps keep linear invariants exactly: what is left is rounding, a few ulps of the
    # largest rate (angle) per step, accumulated over the accepted steps
    steps = int(sol.num_steps)
    rates, angles_max = float(jnp.max(jnp.abs(sol.qd))), float(jnp.max(jnp.abs(sol.q)))
    assert float(jnp.max(jnp.abs(residuals))) <= steps * 4 * EPS * rates  # [rad/s]
    angles = sol.q[:, 6] - sol.q[:, 5], sol.q[:, 7] - CAR.i_k * sol.q[:, 8]
    drift = max(float(jnp.max(jnp.abs(a))) for a in angles)
    assert drift <= steps * 4 * EPS * angles_max  # [rad]
    # rear wheels (rolling, not driven): the road's force is what turns them against rolling
    # resistance, F_x = -(f N tanh(phi'/w) + J_k2 phi'' / r), the rear patch's equation. Equal
    # to rounding: forces of ~1e4 N through ~100 operations, 1e4 x 1e-16 x 100 = 1e-10 N
    phi_d, phi_dd = sol.qd[:, 11], sol.qdd[:, 11]
    rear = -(CAR.f_roll * sol.normal_force[:, 1] * jnp.tanh(phi_d / SIGN_WIDTH)
             + CAR.J_k2 * phi_dd / CAR.r)  # fmt: skip
    np.testing.assert_allclose(sol.longitudinal_force[:, 1], rear, rtol=0, atol=1e-6)  # N
    # and they creep, not stick: the road pulls a tread back (F_x < 0) only where it slides
    # forward over the road (v_s < 0), and the other way round; the law is odd in the slip
    slip = CAR.r * phi_d - sol.speed
    assert bool(jnp.all(slip * sol.longitudinal_force[:, 1] >= 0.0))
    assert float(jnp.max(jnp.abs(slip))) > 0.0


def test_over_a_high_bump_the_airborne_wheel_feels_no_road_force_and_friction_bounds_it():
    # the contract's case: a 0.12 m x 0.5 m bump at 20 m/s lifts the front wheel
    road = jh.make_road(jh.CosineBump(0.12, 0.5, 5.0))
    sol = _simulate_on_a_bump(road, 20.0, 0.1)
    assert int(sol.status) == 0
    normal, fx = np.asarray(sol.normal_force), np.asarray(sol.longitudinal_force)
    assert normal.min() == 0.0 and np.all(normal >= 0.0)  # separation, and no pull
    air = normal[:, 0] == 0.0
    assert air.sum() >= 2  # the front wheel airborne over several samples
    # F_x = mu N tanh(.), |tanh| <= 1: |F_x| <= mu N at every saved time, exactly in floats
    # (the product (mu N) t with |t| <= 1 rounds to at most mu N), and F_x = 0 where N = 0
    assert np.all(np.abs(fx) <= float(CAR.mu_road) * normal)
    assert np.all(fx[air, 0] == 0.0)
    # in the air the tread spins free of the road: only the tire's torsion turns it,
    # J_N1 phi_N1'' = C_phi1 (phi_k1 - phi_N1) (the seed's no-slip constraint would have held
    # it to the road with a force of the constraint's making); equal to rounding, torques of
    # ~1e3 N m through a few operations: 1e3 x 1e-16 x 10 = 1e-12 N m, allowed 1e-8 N m
    q, qdd = np.asarray(sol.q), np.asarray(sol.qdd)
    torsion = float(CAR.C_phi1) * (q[air, 9] - q[air, 10])
    np.testing.assert_allclose(float(CAR.J_N1) * qdd[air, 10], torsion, rtol=0, atol=1e-8)


@functools.cache
def _spin():
    """A wheelspin run: full throttle on ice (mu_road 0.1) from 20 m/s on a flat road (a bump
    of height 0), at rtol = atol = 1e-12 (`SPIN_SETTINGS`: the tolerances are traced, so this
    is still the compile of the bump tests); run once for the two tests below."""
    car = dataclasses.replace(CAR, mu_road=0.1)
    road = jh.make_road(jh.CosineBump(0.0, 0.5, 5.0))
    return car, _simulate_on_a_bump(road, 20.0, 1.0, car, SPIN_SETTINGS)


SPIN_SETTINGS = jh.SolverSettings(rtol=1e-12, atol=1e-12)


def _spin_errors(sol):
    """Per component of x = (q, q̇), the run's global-error bound (`global_error`)."""
    xs = np.concatenate([np.asarray(sol.q), np.asarray(sol.qd)], axis=1)
    return global_error(int(sol.num_steps), SPIN_SETTINGS.rtol, SPIN_SETTINGS.atol, xs)


def test_wheelspin_accelerates_the_car_as_the_sliding_friction_closed_form():
    car, sol = _spin()
    assert int(sol.status) == 0
    ts, v = np.asarray(sol.ts), np.asarray(sol.speed)
    normal, fx = np.asarray(sol.normal_force), np.asarray(sol.longitudinal_force)
    r, mu = float(car.r), float(car.mu_road)
    slip = r * np.asarray(sol.qd[:, 10]) - v
    later = ts >= 0.1
    # the premise: the front wheel spins so fast that the law saturates, F_x1 = mu N1 tanh(x)
    # with x = slip_stiffness κ / mu and 1 - tanh(x) <= 2 exp(-2x) <= 1e-12 once x >= 14.2;
    # on a flat road N is the static load throughout
    kappa = slip / np.sqrt(v**2 + float(car.slip_speed_floor) ** 2)
    assert np.min(float(car.slip_stiffness) * kappa[later] / mu) >= 14.2
    np.testing.assert_allclose(fx[later, 0], mu * normal[later, 0], rtol=1e-12)
    n1, n2 = normal[0]
    # closed form: (M + J_k2 / r²) v' = mu N1 - f N2 - ½ ρ C_d A v² (the rear wheels roll, so
    # their inertia rides on X; the front tread's rolling resistance acts on the spinning wheel,
    # not on the car), v(t) = sqrt(A/B) tanh(sqrt(AB)(t - t0) + atanh(v0 sqrt(B/A)))
    m_e = _total_mass(car) + float(car.J_k2) / r**2
    a = (mu * n1 - float(car.f_roll) * n2) / m_e
    b = 0.5 * AIR_DENSITY * float(car.drag_area) / m_e
    k0 = int(np.argmax(later))
    v_closed = np.sqrt(a / b) * np.tanh(np.sqrt(a * b) * (ts[later] - ts[k0])
                                        + np.arctanh(v[k0] * np.sqrt(b / a)))  # fmt: skip
    # what the closed form leaves out: the rear wheels' creep, whose change Δv_s2 carries a
    # momentum J_k2 Δv_s2 / r² (so an error of that over m_e in v); and the run's global
    # error bound in X' (its accepted steps' local-error bounds added up, `global_error`)
    rear_slip = r * np.asarray(sol.qd[later, 11]) - v[later]
    allowed = float(car.J_k2) * np.ptp(rear_slip) / r**2 / m_e + _spin_errors(sol)[12]
    np.testing.assert_allclose(v[later], v_closed, rtol=0, atol=allowed)
    assert v[-1] - v[0] > 0.5  # it does accelerate: about 0.43 m/s² on ice


def test_the_energy_balance_holds_with_the_slip_dissipation():
    # E(t) - E(0) = W_engine - W_dissipated, each loss written out here from the model's
    # statement (not from its generalized forces), the tire slip's F_x v_s among them
    from jaxhaul._simulate.car import BAUMGARTE
    from jaxhaul._mechanics.constraints import constrained_normal_form
    from jaxhaul._simulate.integrate import solve_end_state

    car, sol = _spin()
    road = jh.make_road(jh.CosineBump(0.0, 0.5, 5.0))
    system = AdaptiveCarSystem(car, road, 1.0)
    field = constrained_normal_form(system, baumgarte=BAUMGARTE)
    c = car
    sign = lambda v: jnp.tanh(v / SIGN_WIDTH)  # noqa: E731

    def powers(t, x):
        """[W]: the engine's, the losses but slip, the tires' slip F_x v_s."""
        q, qd = x[:12], x[12:]
        engine = c.engine_torque(qd[5], 1.0) * qd[5]
        susp, tire = system.damper_powers(t, q, qd)
        normal = system.normal_forces(t, q, qd)
        losses = (jnp.sum(susp) + jnp.sum(tire)
                  + c.K_TP1 * (qd[6] - qd[7]) ** 2 + c.K_TP2 * (qd[8] - qd[9]) ** 2
                  + c.M_tr1 * sign(qd[5]) * qd[5] + c.M_tr2 * sign(qd[8]) * qd[8]
                  + c.f_roll * c.r * (normal[0] * sign(qd[10]) * qd[10]
                                      + normal[1] * sign(qd[11]) * qd[11])
                  + 0.5 * AIR_DENSITY * c.drag_area * jnp.abs(qd[0]) ** 3)  # fmt: skip
        return jnp.stack([engine, losses, jnp.sum(system.slip_powers(t, q, qd))])

    @jax.jit
    def works(ts, xs):
        def one(t0, t1, x0):
            rhs = lambda t, y: jnp.concatenate([field(t, y[:24]), powers(t, y[:24])])  # noqa: E731
            y1, _ = solve_end_state(rhs, t0, t1, jnp.concatenate([x0, jnp.zeros(3)]),
                                    rtol=1e-13, atol=1e-13, max_steps=65_536)  # fmt: skip
            return y1[24:]

        return jax.vmap(one)(ts[:-1], ts[1:], xs[:-1])

    every = slice(None, None, 20)  # 0.2 s intervals
    ts = sol.ts[every]
    xs = jnp.concatenate([sol.q, sol.qd], axis=1)[every]
    w = np.concatenate([np.zeros((1, 3)), np.cumsum(np.asarray(works(ts, xs)), axis=0)])
    energy = jax.vmap(lambda t, x: system.kinetic_energy(t, x[:12], x[12:])
                      + system.potential_energy(t, x[:12]))(ts, xs)  # fmt: skip
    delta = np.asarray(energy - energy[0])
    residual = delta - (w[:, 0] - w[:, 1] - w[:, 2])
    # the works are integrated from each saved state (rtol 1e-13, a tenth of the run's), so the
    # residual is the run's own error carried into E: at most Σ_i max |∂E/∂x_i| e_i, with e_i
    # the run's global-error bound of component i (`_spin_errors`)
    every_state = jnp.concatenate([sol.q, sol.qd], axis=1)  # the max over all saved states
    grads = jax.vmap(jax.grad(lambda x, t: system.kinetic_energy(t, x[:12], x[12:])
                              + system.potential_energy(t, x[:12])))(every_state, sol.ts)
    allowed = float(np.sum(np.max(np.abs(np.asarray(grads)), axis=0) * _spin_errors(sol)))
    scale = max(np.max(np.abs(delta)), np.max(np.abs(w)))
    assert np.max(np.abs(residual)) <= allowed < 1e-6 * scale, (residual, allowed, scale)
    # the slip's share: mu N1 v_s, some 900 N at 5-24 m/s over 3 s, tens of kJ, so the books
    # would not balance without it by far more than the allowance
    assert w[-1, 2] > 1e4 and w[-1, 2] > 1e3 * 1e-6 * scale


def test_static_axle_loads_are_the_lever_rule():
    x0, ok = eqx.filter_jit(car_initial_state)(CAR, FLAT, 0.0)  # jitted: a quarter of the time
    assert bool(ok)
    system = AdaptiveCarSystem(CAR, FLAT)
    normal = eqx.filter_jit(system.normal_forces)(0.0, x0[:12], x0[12:])
    L = float(CAR.L1 + CAR.L2)
    front = (float(CAR.M_p) * float(CAR.L2) / L + float(CAR.M1)) * G
    rear = (float(CAR.M_p) * float(CAR.L1) / L + float(CAR.M2)) * G
    np.testing.assert_allclose(normal, [front, rear], rtol=1e-10)


# Gradients by forward mode (two directions: i_k and c_s1), rtol 1e-12 / atol 1e-14 so that one
# step's local error, the value noise of a central difference, is far below its truncation
GRAD_SETTINGS = jh.SolverSettings(rtol=1e-12, atol=1e-14, adjoint="forward")


def _car_outputs(theta, height, throttle):
    """(speed gained in 0.5 s, eta1, Z and theta at 1.5 s) from 20 m/s over a cosine bump of
    `height` [m] (0: a flat road) 0.5 m long at 5 m, with (i_k, c_s1) = theta; and the run."""
    car = dataclasses.replace(CAR, i_k=theta[0], c_s1=theta[1])
    road = jh.make_road(jh.CosineBump(height, 0.5, 5.0))
    sol = simulate_car(car, road, 20.0, throttle, duration=1.5, settings=GRAD_SETTINGS)
    outputs = jnp.stack([sol.speed[50] - sol.speed[0], sol.q[-1, 3], sol.q[-1, 1], sol.q[-1, 2]])
    return outputs, (outputs, sol)


# one compiled program for the two tests below, the differences included: the outputs, the run
# and their derivatives in (i_k, c_s1), the road's height and the throttle traced
_car_jacobian = eqx.filter_jit(jax.jacfwd(_car_outputs, has_aux=True))
THETA = np.array([float(CAR.i_k), float(CAR.c_s1)])


def _at(theta, height, throttle):
    jac, (outputs, sol) = _car_jacobian(jnp.asarray(theta), jnp.asarray(height),
                                        jnp.asarray(throttle))  # fmt: skip
    return np.asarray(jac), np.asarray(outputs), sol


def _one_step_errors(sol):
    """One accepted step's local error bound per state component (`local_error`)."""
    xs = np.concatenate([np.asarray(sol.q), np.asarray(sol.qd)], axis=1)
    return local_error(GRAD_SETTINGS.rtol, GRAD_SETTINGS.atol, xs)


def test_gradient_of_speed_gain_wrt_gear_ratio_matches_finite_differences():
    # the speed gained in 0.5 s from 20 m/s at throttle 0.3 on a flat road, smooth in i_k (the
    # engine in the flat part of its curve)
    h = 1e-3
    jac, _, sol = _at(THETA, 0.0, 0.3)
    grad = float(jac[0, 0])

    def gain(i_k):
        return float(_at(np.array([i_k, THETA[1]]), 0.0, 0.3)[1][0])

    fd = finite_difference_grad(gain, THETA[0], h)
    # `fd_allowance`: truncation (h / i_k)² / 6; noise from one step's local error in the
    # speed, sqrt(24) (rtol |Ẋ| + atol) (the start speed is exact)
    assert int(sol.status) == 0
    allowed = fd_allowance(THETA[0], h, grad, float(_one_step_errors(sol)[12]))
    assert allowed < 1e-3, allowed
    assert abs(grad / fd - 1) < allowed, (grad, fd, allowed)


def test_gradients_across_the_front_wheel_leaving_the_road_match_central_differences():
    # a 12 cm bump at 20 m/s throws the front wheel off the road, and it lands again (its tire
    # damped: the force jumps at the landing); with contact events (the default) the steps end
    # at both switches and the saltation term is in the derivative. eta1, Z and theta at the
    # end, against central differences in c_s1 at h and 10 h (`two_step_allowance`); without
    # events eta1's and Z's errors were 4.5e-5 and 7.1e-5 (rtol 1e-10), above the allowance
    h = 10.0  # N s/m, on c_s1 = 4000
    jac, _, sol = _at(THETA, 0.12, 0.1)
    assert int(sol.status) == 0 and float(np.asarray(sol.normal_force).min()) == 0.0

    def fd(step):
        up = _at(THETA + [0.0, step], 0.12, 0.1)[1]
        down = _at(THETA - [0.0, step], 0.12, 0.1)[1]
        return (up - down)[1:] / (2 * step)

    fd_h, fd_10h = fd(h), fd(10 * h)
    e = _one_step_errors(sol)
    for k, (name, index) in enumerate((("eta1", 3), ("Z", 1), ("theta", 2))):
        grad = float(jac[k + 1, 1])
        allowed = two_step_allowance(grad, float(fd_h[k]), float(fd_10h[k]), h, float(e[index]))
        assert allowed < 1e-5, (name, allowed)  # a real check: the events-off errors fail it
        assert abs(grad / fd_h[k] - 1) < allowed, (name, grad, fd_h[k], allowed)


CAR_CONFIG = """
[vehicle]
preset = "adaptive-car"
[road]
type = "bump"
height = 0.06
length = 0.5
position = 5.0
[scenario]
speed = 20.0
throttle = 0.12
duration = 1.0
save_every = 0.005
[sweep]
plan = "grid"
[sweep.params]
c_s1 = { range = [2000.0, 8000.0], points = 2 }
"""


def test_the_preset_is_the_documented_default_car():
    config = jh.parse_config({"vehicle": {"preset": "adaptive-car"}})
    assert config.model == "adaptive-car"
    for f in dataclasses.fields(AdaptiveCar):
        if f.name not in ("damper_law", "tire_contact"):
            assert float(getattr(config.vehicle, f.name)) == float(getattr(CAR, f.name)), f.name


def test_cli_simulates_and_sweeps_the_car_over_a_bump(tmp_path):
    import xarray as xr

    from jaxhaul._cli import main

    path = tmp_path / "car.toml"
    path.write_text(CAR_CONFIG)
    assert main(["simulate", str(path), "--out", str(tmp_path / "car.nc")]) == 0
    ds = xr.open_dataset(tmp_path / "car.nc")
    with compiles() as compiled:  # the same config again: the programs of the first run
        again = jh.run_config(jh.load_config(path))
    assert sum(compiled.values()) == 0, compiled
    np.testing.assert_array_equal(again["q"].values, ds["q"].values)
    assert list(ds["tire"].values) == ["front", "rear"]
    assert list(ds["coordinate"].values) == list(AdaptiveCar.coordinate_names)
    assert list(ds["constraint"].values) == list(AdaptiveCar.constraint_names)
    # the road under the front wheel is the bump at X(t) + L1, from the profile's formula
    x_front = ds["q"].sel(coordinate="X").values + float(CAR.L1)
    u = np.clip((x_front - 5.0) / 0.5, 0.0, 1.0)
    bump = 0.5 * 0.06 * (1.0 - np.cos(2 * np.pi * u))
    # the same formula rounded differently: x_front to eps of itself (up to 25 m) takes u to
    # 2 eps 25 / 0.5 plus its own rounding, and the bump is π H-Lipschitz in u (H = 0.06),
    # plus eps H for the cosine and the products
    atol = 0.06 * EPS * (np.pi * (2 * 25.0 / 0.5 + 4) + 4)
    np.testing.assert_allclose(ds["road_height"].sel(tire="front").values, bump, atol=atol)
    # a 6 cm bump at 20 m/s throws the front wheel off the road: both separation criteria
    # see it, after the bump is reached and within the run
    assert float(ds["tire_force_min"]) == 0.0
    assert 0.01 < float(ds["liftoff_time"]) < 0.5 and float(ds["separated_time_r0"]) > 0.01
    reach = (5.0 - float(CAR.L1)) / 20.0
    assert reach < float(ds["liftoff_onset"]) < 1.0
    assert np.all(np.isfinite(ds["multipliers"].values))
    # the contract's friction-limited contact: the road force along it, per tire, in N; 0 in
    # the air, and at most mu_road N everywhere (as the run's own test above, here in the file)
    fx, normal = ds["tire_longitudinal_force"], ds["tire_force"]
    assert fx.dims == ("time", "tire") and fx.attrs["units"] == "N"
    assert bool((fx.values[normal.values == 0.0] == 0.0).all())
    assert bool((np.abs(fx.values) <= float(CAR.mu_road) * normal.values).all())
    assert json.loads(ds.attrs["vehicle_parameters"])["mu_road"] == 0.8
    assert cf_label_problems(ds) == []  # every variable with a parseable unit and a long_name
    assert ds["multipliers"].attrs["units"] == "N m"  # clutch and gearbox torques
    # the intervals add up to the time off the ground (each to within one save interval)
    durations = ds["separation_end"].values - ds["separation_start"].values
    assert durations.size == int(ds["liftoff_count"])
    assert float(durations.sum()) == pytest.approx(float(ds["liftoff_time_total"]),
                                                   abs=0.005 * durations.size)  # fmt: skip
    assert main(["sweep", str(path), "--out", str(tmp_path / "sweep.nc"), "--quiet"]) == 0
    sweep = xr.open_dataset(tmp_path / "sweep.nc")
    assert sweep.sizes["design"] == 2 and np.all(sweep["status"].values == 0)
    # the single run is the sweep's first design (c_s1 = 2000 is not the preset's 4000)
    assert float(sweep["body_acc_rms"][0]) != pytest.approx(float(ds["body_acc_rms"]), rel=1e-3)


def test_car_config_errors_name_the_field():
    base = {"vehicle": {"model": "adaptive-car"}}
    with pytest.raises(jh.ConfigError, match=r"throttle must be in \[0, 1\]"):
        jh.parse_config({**base, "scenario": {"throttle": 1.5}})
    with pytest.raises(jh.ConfigError, match="drive_torque: the adaptive-car"):
        jh.parse_config({**base, "scenario": {"drive_torque": 100.0}})
    with pytest.raises(jh.ConfigError, match="kinematics"):
        jh.parse_config({"vehicle": {"model": "adaptive-car", "kinematics": "exact"}})
    with pytest.raises(jh.ConfigError, match="throttle drives the adaptive-car"):
        jh.parse_config({"vehicle": {"model": "quarter-car"}, "scenario": {"throttle": 0.1}})
