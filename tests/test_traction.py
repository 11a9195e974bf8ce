"""Mine-locomotive traction (jaxhaul._rail.traction), train braking (train_braking) and
`jaxhaul traction` (traction_cli): the critical speed and the torque per axle against their
closed forms, the Curtius-Kniffler root against an independent numpy/scipy root, the series
motor voltage against a hand computation, gradients, the braking distance against the fleet's
closed-form stop, and the CLI's report and errors."""

import argparse
import copy
import json
import math
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from jaxhaul._config import ConfigError
from jaxhaul._fleet.derived import G
from jaxhaul._fleet.stopping import closed_form_stop
from jaxhaul._rail.adhesion import (
    ConstantAdhesion,
    CurtiusKniffler,
    falling_adhesion,
    parse_adhesion,
)
from jaxhaul._rail.traction import (
    DCSeriesMotor,
    LocomotiveTraction,
    adhesion_limit,
    critical_speed,
    critical_speed_closed_form,
    max_torque_per_axle,
    max_torque_per_axle_at_slip,
    motor_operating_point,
    power_limit,
    tractive_force,
)
from jaxhaul._cli.traction import add_traction_parser
from jaxhaul._config.traction import parse_traction_config, run_traction
from jaxhaul._rail.train_braking import TrainBraking, braking_check, braking_distance

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "experiments" / "configs" / "traction_mine_locomotive.toml"
MOTOR = DCSeriesMotor(flux_constant=0.0205, resistance=0.2, gear_ratio=14.4, gear_efficiency=0.96,
                      line_voltage=250.0)  # fmt: skip


def _loco(adhesion=0.17, power=42000.0, mass=10000.0, motor=MOTOR):
    law = adhesion if not isinstance(adhesion, float) else ConstantAdhesion(adhesion)
    return LocomotiveTraction(adhesive_mass=mass, n_axles=2.0, wheel_radius=0.34,
                              wheel_power=power, adhesion=law, motor=motor)  # fmt: skip


def _train(mu=0.17, grade=0.0, trailing=60000.0, fraction=0.0, reaction=2.0, k=1.075, w0=0.007):
    law = mu if not isinstance(mu, float) else ConstantAdhesion(mu)
    return TrainBraking(locomotive_mass=10000.0, trailing_mass=trailing,
                        braked_trailing_fraction=fraction, braking_adhesion=law, grade=grade,
                        rolling_resistance=w0, rotating_mass_factor=k,
                        reaction_time=reaction)  # fmt: skip


def test_constant_adhesion_critical_speed_and_torque_closed_form():
    """v* = P / (mu m g) and T = mu m g r / n (rel 1e-12: Newton on log v is exact in one step
    for a constant law, up to rounding), and the two limits meet there."""
    loco = _loco()
    v_star = float(critical_speed(loco))
    assert v_star == pytest.approx(42000.0 / (0.17 * 10000.0 * G), rel=1e-12)
    assert float(critical_speed_closed_form(loco)) == pytest.approx(v_star, rel=1e-12)
    torque = float(max_torque_per_axle(loco, v_star))
    assert torque == pytest.approx(0.17 * 10000.0 * G * 0.34 / 2.0, rel=1e-12)
    # speed independent for a constant law
    np.testing.assert_allclose(np.asarray(max_torque_per_axle(loco, jnp.array([0.3, 7.0]))),
                               torque, rtol=1e-14)  # fmt: skip
    assert float(adhesion_limit(loco, v_star)) == pytest.approx(float(power_limit(loco, v_star)),
                                                                rel=1e-12)  # fmt: skip
    force = np.asarray(tractive_force(loco, jnp.array([1.0, 5.0])))
    np.testing.assert_allclose(force, [0.17 * 10000.0 * G, 42000.0 / 5.0], rtol=1e-14)


def test_curtius_kniffler_critical_speed():
    """Curtius-Kniffler: F_a(v*) = F_p(v*) to rel 1e-12 (the root solve's tolerance is 1e-13 in
    log v); equal to an independent scipy brentq on a numpy residual (xtol 1e-14, so rel 1e-11)
    and to the quadratic closed form (rel 1e-12), for two powers."""
    for power in (42000.0, 150000.0):
        loco = _loco(CurtiusKniffler(), power=power)
        v_star = float(critical_speed(loco))
        assert float(adhesion_limit(loco, v_star)) == pytest.approx(power / v_star, rel=1e-12)

        def residual(v, power=power):
            return 10000.0 * G * (0.161 + 7.5 / (3.6 * v + 44.0)) - power / v

        ref = brentq(residual, 1e-3, 1e3, xtol=1e-14, rtol=1e-15)
        assert v_star == pytest.approx(ref, rel=1e-11)
        assert float(critical_speed_closed_form(loco)) == pytest.approx(v_star, rel=1e-12)
    # the law itself: 0.161 + 7.5 / 44 at rest, 0.161 + 7.5 / 64 at 20 km/h (rel 1e-14)
    mu = np.asarray(CurtiusKniffler().coefficient(jnp.array([0.0, 20.0 / 3.6])))
    np.testing.assert_allclose(mu, [0.161 + 7.5 / 44.0, 0.161 + 7.5 / 64.0], rtol=1e-14)


def test_torque_at_slip_velocity():
    """Polach's falling law: at w = 0 the torque is the adhesion-limit torque; at w it is
    mu (1 - A) e^{-B w} + mu A times m g r / n (rel 1e-14, hand computation)."""
    loco = _loco()
    assert float(max_torque_per_axle_at_slip(loco, 2.0, 0.0)) == pytest.approx(
        float(max_torque_per_axle(loco, 2.0)), rel=1e-14)
    hand = 0.17 * (0.6 * math.exp(-0.6 * 0.5) + 0.4) * 10000.0 * G * 0.34 / 2.0
    assert float(max_torque_per_axle_at_slip(loco, 2.0, 0.5, 0.4, 0.6)) == pytest.approx(
        hand, rel=1e-14)
    assert float(falling_adhesion(0.3, 1e6, 0.4, 0.6)) == pytest.approx(0.12, rel=1e-14)


def test_motor_voltage_hand_computation():
    """Series motor: at 1.5 m/s (adhesion limited) and 4.0 m/s (power limited) the voltage is
    k I omega + R I with T_m = F r / (n i eta), I = sqrt(T_m / k), omega = i v / r (computed here
    by hand, rel 1e-13); the power balance U I = F v / (n eta) + R I^2 holds (rel 1e-12)."""
    loco = _loco()
    k, R, i, eta, r = 0.0205, 0.2, 14.4, 0.96, 0.34
    for v, force in ((1.5, 0.17 * 10000.0 * G), (4.0, 42000.0 / 4.0)):
        torque = force * r / (2.0 * i * eta)
        current = math.sqrt(torque / k)
        voltage = k * current * (i * v / r) + R * current
        point = motor_operating_point(loco, jnp.asarray(v))
        assert float(point["torque_nm"]) == pytest.approx(torque, rel=1e-13)
        assert float(point["current_a"]) == pytest.approx(current, rel=1e-13)
        assert float(point["voltage_v"]) == pytest.approx(voltage, rel=1e-13)
        electric = float(point["voltage_v"] * point["current_a"])
        assert electric == pytest.approx(force * v / (2.0 * eta) + R * current**2, rel=1e-12)
    with pytest.raises(ValueError, match="needs a locomotive with a motor"):
        motor_operating_point(_loco(motor=None), 1.0)


def test_critical_speed_gradients():
    """jax.grad through the root solve (implicit differentiation): constant law against the
    closed-form derivatives dv*/dP = 1 / (mu m g), dv*/dm = -P / (mu m^2 g) (rel 1e-10);
    Curtius-Kniffler against a central difference (rel 1e-6: step 1 W on 42 kW, truncation
    error of order 1e-9 and rounding of order 1e-10)."""
    loco = _loco()
    grads = eqx.filter_jit(eqx.filter_grad(critical_speed))(loco)
    assert float(grads.wheel_power) == pytest.approx(1.0 / (0.17 * 10000.0 * G), rel=1e-10)
    assert float(grads.adhesive_mass) == pytest.approx(-42000.0 / (0.17 * 1e8 * G), rel=1e-10)
    assert float(grads.adhesion.value) == pytest.approx(-42000.0 / (0.17**2 * 1e4 * G),
                                                        rel=1e-10)  # fmt: skip

    @jax.jit
    def v_of_power(p):
        return critical_speed(_loco(CurtiusKniffler(), power=p))

    g = float(jax.jit(jax.grad(v_of_power))(jnp.asarray(42000.0)))
    fd = (float(v_of_power(jnp.asarray(42001.0))) - float(v_of_power(jnp.asarray(41999.0)))) / 2.0
    assert g == pytest.approx(fd, rel=1e-6)


def test_critical_speed_vmaps_over_designs():
    """A batch of designs (vmap over the constructor) gives each design's closed form
    (rel 1e-12)."""
    powers = jnp.array([20000.0, 42000.0, 90000.0])
    batch = jax.vmap(lambda p: critical_speed(_loco(power=p)))(powers)
    np.testing.assert_allclose(np.asarray(batch), np.asarray(powers) / (0.17 * 1e4 * G),
                               rtol=1e-12)  # fmt: skip


@pytest.mark.parametrize("grade", [0.0, -0.005, 0.02])
def test_braking_distance_closed_form(grade):
    """Constant braking adhesion: reaction plus braked distance equal the fleet's independent
    closed-form stop (`_fleet.stopping.closed_form_stop` with m_r = (k - 1) M and the brake force
    mu m_b g cos(theta)) and the hand formula v_1^2 / (2 d) (rel 1e-12: the quadrature is exact
    on the linear integrand), on the level, a downgrade and an upgrade; braked trailing wagons
    add their share."""
    for fraction in (0.0, 0.5):
        train = _train(grade=grade, fraction=fraction)
        out = braking_distance(train, 3.5)
        total = 70000.0
        braked = 10000.0 + fraction * 60000.0
        theta = math.atan(grade)
        brake = 0.17 * braked * G * math.cos(theta)
        ref, _, dead = closed_form_stop(total, 0.075 * total, grade, 0.007, 3.5, 2.0, brake)
        assert float(out["braking_distance_m"]) == pytest.approx(ref, rel=1e-12)
        assert float(out["reaction_distance_m"]) == pytest.approx(dead, rel=1e-12)
        d = (brake + total * G * (0.007 * math.cos(theta) + math.sin(theta))) / (1.075 * total)
        v1 = 3.5 - 2.0 * G * (0.007 * math.cos(theta) + math.sin(theta)) / 1.075
        assert float(out["braked_distance_m"]) == pytest.approx(v1**2 / (2 * d), rel=1e-12)
        assert bool(out["can_stop"])


def test_braking_distance_speed_dependent_adhesion():
    """Curtius-Kniffler braking adhesion: the 32-node Gauss-Legendre braked distance equals
    scipy's adaptive quad of v / d(v) (rel 1e-10; quad's epsrel 1e-13)."""
    train = _train(mu=CurtiusKniffler(), grade=-0.005)
    out = braking_distance(train, 4.0)
    theta = math.atan(-0.005)
    resist = G * (0.007 * math.cos(theta) + math.sin(theta)) / 1.075

    def decel(v):
        mu = 0.161 + 7.5 / (3.6 * v + 44.0)
        return mu * 10000.0 * G * math.cos(theta) / (1.075 * 70000.0) + resist

    v1 = 4.0 - resist * 2.0
    ref, _ = quad(lambda v: v / decel(v), 0.0, v1, epsabs=0.0, epsrel=1e-13)
    assert float(out["braked_distance_m"]) == pytest.approx(ref, rel=1e-10)


def test_cannot_stop_is_flagged():
    """A long train braked by a 10 t locomotive at mu 0.09 on a 2 % downgrade runs away:
    can_stop False, NaN distances, not within the limit, no exception; a train on a steep
    upgrade that stops during the dead time reports v0^2 / (2 d0) (rel 1e-12)."""
    runaway = _train(mu=0.09, grade=-0.02, trailing=200000.0)
    out = braking_check(runaway, 3.5, "goods")
    assert out["can_stop"] is False and out["within_limit"] is False
    assert math.isnan(out["braking_distance_m"]) and "cannot stop" in out["reason"]
    uphill = _train(grade=0.3, reaction=5.0)
    d0 = G * (0.007 * math.cos(math.atan(0.3)) + math.sin(math.atan(0.3))) / 1.075
    out = braking_distance(uphill, 2.0)
    assert bool(out["can_stop"])
    assert float(out["braking_distance_m"]) == pytest.approx(4.0 / (2 * d0), rel=1e-12)
    assert float(out["braked_distance_m"]) == 0.0
    with pytest.raises(ValueError, match="cargo must be one of"):
        braking_check(_train(), 3.5, "coal")


CONFIG = {
    "vehicle": {
        "model": "mine-locomotive",
        "params": {"adhesive_mass": 10000.0, "n_axles": 2, "wheel_radius": 0.34,
                   "wheel_power": 42000.0, "adhesion": 0.17},
        "motor": {"flux_constant": 0.0205, "resistance": 0.2, "gear_ratio": 14.4,
                  "gear_efficiency": 0.96, "line_voltage": 250.0},
    },
    "scenario": {"speeds": {"range": [0.25, 6.0], "points": 24}},
    "braking": {"trailing_mass": 60000.0, "speed": 3.5, "reaction_time": 2.0, "grade": -0.005,
                "cargo": "people", "rolling_resistance": 0.007, "rotating_mass_factor": 1.075},
}  # fmt: skip


def test_run_traction_report():
    """The contract's keys; the critical speed and torque are the closed forms (rel 1e-12);
    the force array is the lesser limit; the line-voltage speed has U = 250 V (rel 1e-9, Brent
    to 1e-10 m/s); the people train's 32 m exceeds the 20 m limit."""
    report = run_traction(copy.deepcopy(CONFIG))
    for key in ("critical_speed_m_s", "max_torque_per_axle_nm", "speeds_m_s", "tractive_force_n",
                "adhesion_limit_n", "power_limit_n", "motor_voltage_v", "braking", "units"):
        assert key in report
    assert report["critical_speed_m_s"] == pytest.approx(42000.0 / (1700.0 * G), rel=1e-12)
    assert report["critical_speed_in_range"] is True
    assert report["max_torque_per_axle_nm"] == pytest.approx(850.0 * G * 0.34, rel=1e-12)
    assert len(report["speeds_m_s"]) == len(report["motor_voltage_v"]) == 24
    np.testing.assert_allclose(report["tractive_force_n"],
                               np.minimum(report["adhesion_limit_n"], report["power_limit_n"]),
                               rtol=1e-15)  # fmt: skip
    loco, *_ = parse_traction_config(copy.deepcopy(CONFIG))
    v_line = report["line_voltage_speed_m_s"]
    assert float(motor_operating_point(loco, v_line)["voltage_v"]) == pytest.approx(250.0,
                                                                                    rel=1e-9)
    braking = report["braking"]
    assert braking["braking_limit_m"] == 20.0 and braking["within_limit"] is False
    assert braking["braking_distance_m"] == pytest.approx(31.977, abs=1e-3)
    json.dumps(report)  # JSON-ready
    no_motor = copy.deepcopy(CONFIG)
    del no_motor["vehicle"]["motor"], no_motor["braking"]
    no_motor["vehicle"]["params"]["adhesion"] = "curtius-kniffler"
    report = run_traction(no_motor)
    assert "motor_voltage_v" not in report and "braking" not in report
    assert report["critical_speed_m_s"] == pytest.approx(report["critical_speed_closed_form_m_s"],
                                                         rel=1e-12)  # fmt: skip


def test_traction_parser_end_to_end(tmp_path, capsys):
    """`jaxhaul traction` through its argparse parser: the example config, --json, --out and
    --plot (the JSON printed equals the file; the figure exists)."""
    parser = argparse.ArgumentParser()
    add_traction_parser(parser.add_subparsers(dest="command"))
    out = tmp_path / "result.json"
    args = parser.parse_args(["traction", str(EXAMPLE), "--json", "--out", str(out), "--plot",
                              str(tmp_path / "fig")])  # fmt: skip
    assert args.func(args) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads(out.read_text())
    assert (tmp_path / "fig" / "traction.png").stat().st_size > 0
    assert printed["braking"]["within_limit"] is True
    assert printed["creep"]["max_torque_per_axle_at_slip_nm"] < printed["max_torque_per_axle_nm"]
    args = parser.parse_args(["traction", str(EXAMPLE)])
    assert args.func(args) == 0
    assert "critical speed: 2.5193 m/s" in capsys.readouterr().out


def _bad(path, value):
    raw = copy.deepcopy(CONFIG)
    table = raw
    for key in path[:-1]:
        table = table[key]
    if value is None:
        del table[path[-1]]
    else:
        table[path[-1]] = value
    return raw


@pytest.mark.parametrize("path, value, match", [
    (("vehicle", "model"), "wheelset", r"model must be one of \['mine-locomotive'\]"),
    (("vehicle", "params", "adhesion"), "wet", r"adhesion must be a number .*curtius-kniffler"),
    (("vehicle", "params", "adhesion"), 1.5, r"adhesion must be in \(0, 1\]"),
    (("vehicle", "params", "adhesion"), None, r"adhesion is required"),
    (("vehicle", "params", "n_axles"), 2.5, r"n_axles must be an integer"),
    (("vehicle", "params", "wheel_power"), -1.0, r"wheel_power must be > 0"),
    (("vehicle", "params", "adhesive_mas"), 1.0, r"unknown key 'adhesive_mas'.*adhesive_mass"),
    (("vehicle", "motor", "flux_constant"), None, r"\[vehicle.motor\] flux_constant is required"),
    (("vehicle", "motor", "gear_efficiency"), 1.2, r"gear_efficiency must be in \(0, 1\]"),
    (("scenario", "speeds"), None, r"\[scenario\] speeds is required"),
    (("scenario", "speeds"), [2.0, 1.0], r"at least 2 increasing positive speeds"),
    (("braking", "cargo"), "coal", r"\[braking\] cargo must be one of \['goods', 'people'\]"),
    (("braking", "speed"), None, r"\[braking\] speed is required"),
    (("braking", "braking_adhesion"), "icy", r"\[braking\] braking_adhesion must be a number"),
    (("braking", "rotating_mass_factor"), 0.9, r"rotating_mass_factor .* must be >= 1"),
])  # fmt: skip
def test_bad_configs_name_the_field(path, value, match):
    with pytest.raises(ConfigError, match=match):
        run_traction(_bad(path, value))


def test_parse_adhesion():
    assert isinstance(parse_adhesion(0.17), ConstantAdhesion)
    assert isinstance(parse_adhesion("curtius-kniffler"), CurtiusKniffler)
    with pytest.raises(ConfigError, match=r"\[vehicle.params\] adhesion must be a number"):
        parse_adhesion(True)
