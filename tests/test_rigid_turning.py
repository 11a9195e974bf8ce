"""The rigid vehicle's steady turns (jaxhaul._fleet.rigid, .turning, `jaxhaul turn`): the exact
low-speed off-tracking, Gillespie's understeer gradient and steer angle, the tire laws, jax.grad
through the Newton solve, and the config's checks.

The turn is solved from the model's own Euler-Lagrange accelerations; the references here are
independent closed forms (kinematics of rolling without slip; the linear bicycle model).
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhaul._config import ConfigError
from jaxhaul._fleet.rigid import RigidVehicle
from jaxhaul._config.turn import parse_turn_config, run_turn_config
from jaxhaul._fleet.turning import (
    characteristic_speeds, kinematic_radii, offtracking_exact, steady_turn,
    understeer_gradient_formula,
)  # fmt: skip
from jaxhaul._force.slip_tire import saturation_ratio, slip_forces
from jaxhaul._mechanics.euler_lagrange import mass_matrix

G = 9.80665
turn = jax.jit(steady_turn)


def test_mass_matrix_is_constant_and_diagonal():
    """has_constant_mass_matrix() is True: M from autodiff is the same at two random states and
    is diag(m, m, I_z, I_w_f, I_w_r) exactly."""
    veh = RigidVehicle()
    m1 = mass_matrix(veh, 0.3, jnp.array([1.0, -2.0, 0.7, 3.0, 1.0]))
    m2 = mass_matrix(veh, 5.0, jnp.array([-4.0, 1.0, -2.1, 0.0, 9.0]))
    expected = np.diag([veh.m, veh.m, veh.I_z, veh.I_w_f, veh.I_w_r])
    np.testing.assert_array_equal(np.asarray(m1), expected)
    np.testing.assert_array_equal(np.asarray(m2), expected)


def test_low_speed_offtracking_is_exact_formula():
    """At walking pace the tires hardly slip, and the axle radii tend to the kinematic ones:
    off-tracking -> R - sqrt(R^2 - L^2) (R: front axle radius). The slips grow with a_y = u^2/R,
    so the error falls with the speed; at 0.05 m/s it measured 5e-5 relative (tolerance 2e-4)
    and halves at least from 0.1 m/s. Without rolling resistance: the rolling resistance of the
    steered wheel pulls along its heading, a side force on the body that needs slip at any
    speed (a 0.5 % larger front radius at f_r = 0.03)."""
    veh = RigidVehicle(steer=math.radians(10.0), rolling_resistance=0.0)
    front, rear = kinematic_radii(veh.L, math.radians(10.0))
    exact = float(offtracking_exact(front, veh.L))
    assert exact == pytest.approx(float(front - rear), rel=1e-12)  # the two closed forms agree
    errors = []
    for u in (0.1, 0.05):
        out = turn(veh, u)
        assert int(out["status"]) == 0
        errors.append(abs(float(out["offtracking_m"]) / exact - 1.0))
        assert float(out["front_axle_radius_m"]) == pytest.approx(float(front), rel=2e-5)
    assert errors[1] < 2e-4 and errors[1] < 0.5 * errors[0]
    # the seed's R (1 - cos(L/R)) is lower than the exact value
    assert float(front * (1 - jnp.cos(veh.L / front))) < exact


def test_understeer_gradient_against_gillespie():
    """Linear tires: the model's understeer gradient equals W_f/C_af - W_r/C_ar and the steer
    angle delta = L/R + K a_y/g (Gillespie eq. 6-15) at every speed. The model keeps the exact
    kinematics (tangents, cos of the steer angle), so it differs by O(delta^2): 1.4e-4 relative
    measured at 0.25 deg (2.2e-3 at 1 deg); tolerance 5e-4. Gillespie's model has no rolling
    resistance, whose side force at the steered wheel offsets the steer angle (not K)."""
    delta = math.radians(0.25)
    veh = RigidVehicle(steer=delta, tire_model="linear", rolling_resistance=0.0)
    k = float(understeer_gradient_formula(veh))
    assert math.degrees(k) == pytest.approx(2.0067, abs=1e-4)  # the defaults understeer
    for u in (3.0, 8.0, 15.0):
        out = turn(veh, u)
        assert float(out["understeer_gradient"]) == pytest.approx(k, rel=5e-4)
        radius = u / float(out["yaw_rate"])
        steer = veh.L / radius + k * float(out["lateral_acceleration"]) / G
        assert steer == pytest.approx(delta, rel=5e-4)
    v_char, v_crit = characteristic_speeds(veh.L, k)
    assert float(v_char) == pytest.approx(math.sqrt(veh.L * G / k), rel=1e-12)
    assert math.isnan(float(v_crit))


def test_oversteer_and_saturation():
    """Swapping the cornering stiffnesses makes the vehicle oversteer (K < 0, a critical speed);
    a brush tire's local gradient grows as the tires approach the friction limit; past it no
    steady turn exists and the turn is flagged, not returned."""
    over = RigidVehicle(steer=math.radians(0.5), C_alpha_f=7.0e5, C_alpha_r=3.0e5,
                        tire_model="linear")  # fmt: skip
    k = float(understeer_gradient_formula(over))
    assert k < 0 and float(turn(over, 5.0)["understeer_gradient"]) == pytest.approx(k, rel=2e-3)
    assert not math.isnan(float(characteristic_speeds(over.L, k)[1]))
    brush = RigidVehicle(steer=math.radians(6.0))
    gentle, hard = turn(brush, 4.0), turn(brush, 10.0)
    assert float(hard["lateral_acceleration"]) > 2.5  # about 0.3 g
    assert float(hard["understeer_gradient"]) > float(gentle["understeer_gradient"])
    fast = turn(RigidVehicle(steer=math.radians(10.0)), 20.0)  # asks for 6.8 g
    assert int(fast["status"]) == 1 and math.isnan(float(fast["front_axle_radius_m"]))


def test_tire_laws():
    """Both laws have slope C at small slip and never exceed mu N; the brush force reaches mu N
    with zero slope at lambda = 1; combined slip shares one friction circle."""
    n, mu, c = 1.0e4, 0.6, 1.0e5
    for model in ("linear", "fiala"):
        small = slip_forces(0.0, 1e-6, n, c, c, mu, model)[1]
        assert float(small) == pytest.approx(-c * 1e-6, rel=1e-5)
        s = jnp.linspace(-1.0, 1.0, 201)
        fx, fy = slip_forces(0.5 * s, s, n, c, c, mu, model)
        assert float(jnp.max(jnp.hypot(fx, fy))) <= mu * n * (1 + 1e-12)
    slope = jax.grad(lambda p: p * saturation_ratio(p, 1.0, "fiala"))(3.0 - 1e-9)
    assert abs(float(slope)) < 1e-8


def test_gradient_through_the_turn():
    """jax.grad of the front-axle radius w.r.t. the CoG position `a` (implicit differentiation
    of the Newton solve) against central differences (h = 1e-5 m: the radius is smooth, so the
    FD error h^2 R''' ~ 1e-9 is far below the 1e-6 tolerance)."""
    def radius(a):
        return turn(RigidVehicle(steer=math.radians(5.0), a=a), 8.0)["front_axle_radius_m"]

    grad = float(jax.grad(radius)(1.5))
    h = 1e-5
    fd = (float(radius(1.5 + h)) - float(radius(1.5 - h))) / (2 * h)
    assert grad == pytest.approx(fd, rel=1e-6)
    assert abs(grad) > 1.0  # not a trivially zero derivative


def test_turn_config_preset_family():
    """`jaxhaul turn` on the shuttle-car presets (all-wheel steering): both axles on one circle
    (zero off-tracking), radius (L/2)/sin(delta) at low speed, one row per member, the swept path
    from the preset's dimensions."""
    config = parse_turn_config({
        "vehicle": {"presets": ["shuttle-car/mean", "shuttle-car/sandvik-lh208l"], "load": "loaded",
                    "params": {"rolling_resistance": 0.0}},
        "scenario": {"speed": 0.2, "steer_deg": [10.0, 25.0]},
    })  # fmt: skip
    assert len(config.members) == 4
    report = run_turn_config(config)
    assert report["model"] == "rigid-vehicle" and report["status"] == [0, 0, 0, 0]
    for i, deg in enumerate(report["members"]["steer_deg"]):
        L = config.members[i]["params"]["L"]
        assert report["offtracking_m"][i] == pytest.approx(0.0, abs=1e-3)
        assert report["front_axle_radius_m"][i] == pytest.approx(
            0.5 * L / math.sin(math.radians(deg)), rel=1e-3)
        assert 0 < report["inner_radius_m"][i] < report["outer_radius_m"][i]
        assert report["swept_width_m"][i] == pytest.approx(
            report["outer_radius_m"][i] - report["inner_radius_m"][i], rel=1e-12)


@pytest.mark.parametrize("raw, match", [
    ({"scenario": {"speed": 1.0, "steer_deg": 10.0}}, r"\[vehicle\] table is required"),
    ({"vehicle": {"preset": "lhd/nope"}, "scenario": {"speed": 1.0}}, "unknown underground"),
    ({"vehicle": {"model": "rigid-vehicle"}, "scenario": {"speed": 1.0, "articulation_deg": 9}},
     "articulation_deg is for the articulated"),
    ({"vehicle": {"model": "rigid-vehicle"}, "scenario": {"speed": 1.0, "steer_deg": 0.0}},
     "nonzero"),
    ({"vehicle": {"model": "rigid-vehicle", "params": {"mass": 1.0}},
      "scenario": {"speed": 1.0, "steer_deg": 5.0}}, "mass"),
    ({"vehicle": {"model": "rigid-vehicle"}, "scenario": {"speed": -1.0, "steer_deg": 5.0}},
     "speed"),
    ({"vehicle": {"model": "rigid-vehicle"}, "scenario": {"speed": 1.0, "steer_deg": 5.0},
      "body": {"width": 2.0}}, r"\[body\] needs all"),
    # no friction, no lateral force: the steady turn has no meaning (it once answered a front
    # axle radius of -111.7 m with status 0)
    ({"vehicle": {"model": "articulated-vehicle", "params": {"mu": 0.0}},
      "scenario": {"speed": 1.0, "articulation_deg": 30.0}}, r"mu = 0.0: must be > 0"),
    ({"vehicle": {"preset": "shuttle-car/mean", "overrides": {"mu": 0.0}},
      "scenario": {"speed": 1.0, "steer_deg": 10.0}}, r"mu = 0.0 \(preset 'shuttle-car/mean'"),
    ({"vehicle": {"model": "rigid-vehicle", "params": {"m": [1.0e4, -1.0]}},
      "scenario": {"speed": 1.0, "steer_deg": 5.0}}, r"m = -1.0: must be > 0"),
])  # fmt: skip
def test_turn_config_errors(raw, match):
    with pytest.raises(ConfigError, match=match):
        parse_turn_config(raw)


def test_turn_and_ramp_commands(tmp_path, capsys):
    """`jaxhaul turn` and `jaxhaul ramp` end to end (in-process `main`): the contract's JSON keys,
    the results file and the figures; `jaxhaul list` names the turn models."""
    import json

    from jaxhaul._cli import main

    config = tmp_path / "turn.toml"
    config.write_text('[vehicle]\nmodel = "rigid-vehicle"\n[vehicle.params]\n'
                      'tire_model = "linear"\n[scenario]\nspeed = 5.0\nsteer_deg = 2.0\n'
                      '[body]\nfront_overhang = 1.0\nrear_overhang = 1.2\nwidth = 2.4\n')
    out = tmp_path / "turn.json"
    assert main(["turn", str(config), "--json", "--out", str(out), "--plot",
                 str(tmp_path / "plots")]) == 0  # fmt: skip
    shown = json.loads(capsys.readouterr().out)
    assert json.loads(out.read_text()) == shown
    for key in ("front_axle_radius_m", "rear_axle_radius_m", "offtracking_m",
                "understeer_gradient_deg_per_g", "characteristic_speed_m_s", "swept_width_m"):
        assert isinstance(shown[key], float), key
    veh = RigidVehicle(tire_model="linear")
    assert shown["understeer_gradient_formula_deg_per_g"] == pytest.approx(
        math.degrees(float(understeer_gradient_formula(veh))), rel=1e-12)
    assert (tmp_path / "plots" / "turn_radii.png").stat().st_size > 10_000
    assert (tmp_path / "plots" / "turn_swept_path.png").stat().st_size > 10_000

    ramp = tmp_path / "ramp.toml"
    ramp.write_text('[vehicle]\npreset = "lhd/cat-cl215"\n[road]\ngrade = [0.0, 0.142857]\n')
    assert main(["ramp", str(ramp), "--json", "--plot", str(tmp_path / "plots")]) == 0
    report = json.loads(capsys.readouterr().out)
    assert all(0 < m <= r * (1 + 1e-10) for m, r in
               zip(report["ramp_speed_m_s"], report["rule_ramp_speed_m_s"], strict=True))
    assert main(["list"]) == 0
    listing = capsys.readouterr().out
    assert "rigid-vehicle  (RigidVehicle)" in listing and "articulated-vehicle" in listing
    assert "wheelset  (Wheelset)" in listing


def test_load_transfer_on_a_grade_under_traction():
    """Driving straight up a 1 in 8 grade with rear-wheel slip (linear tires, so the forces do
    not depend on the loads and the fixed-point pass is exact): the axle loads are the moment
    balance of the stop analysis (`axle_loads_braking`, an independent implementation) at the
    acceleration the tire forces give, and sum to m g cos(theta) (rel 1e-12)."""
    from jaxhaul._fleet.stopping import axle_loads_braking

    grade = 0.125
    veh = RigidVehicle(tire_model="linear", grade=grade)
    u = 3.0
    qd = jnp.array([u, 0.0, 0.0, u / float(veh.R_w), 1.02 * u / float(veh.R_w)])
    force, normal, (s_x, _) = veh.tire_forces(0.0, jnp.zeros(5), qd)
    assert float(s_x[1]) == pytest.approx(0.02, rel=1e-3)  # rear slip, front free rolling
    f_x = float(force[:, 0].sum())
    assert f_x > 0
    theta = math.atan(grade)
    a_x = (f_x - float(veh.m) * G * math.sin(theta)) / float(veh.m)
    n_f, n_r = axle_loads_braking(veh.m, grade, a_x, veh.L, veh.a, veh.h_cg)
    assert float(normal[0]) == pytest.approx(float(n_f), rel=1e-12)
    assert float(normal[1]) == pytest.approx(float(n_r), rel=1e-12)
    assert float(normal.sum()) == pytest.approx(float(veh.m) * G * math.cos(theta), rel=1e-12)


def test_ackermann_is_accepted_for_the_contracts_ackerman():
    from jaxhaul._fleet.rigid import RigidVehicle

    assert RigidVehicle(steering="ackermann").steering == "ackerman"
    with pytest.raises(ValueError, match="steering must be one of"):
        RigidVehicle(steering="ackermannn")
