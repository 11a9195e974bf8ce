"""The longitudinal powertrain (jaxhaul._fleet.powertrain, `jaxhaul ramp`): the seed's equivalent
mass against the autodiff mass matrix, the Euler-Lagrange acceleration against the closed form
`(m + m_r) a = F - R - W sin(theta)`, the engine curve's units, the gear rules, the model's ramp
speed against the rule `eta P / (m g (sin + f_r cos))`, jax.grad through the root finder, the
acceleration run against quadrature, and the CLI.

Tolerances (each stated where used): identities that are the same arithmetic in another order
(mass matrix, acceleration, rated power) hold to rounding, 1e-13 relative; root-finding results
(bisection to float64 resolution) to 1e-10; finite differences and quadrature are bounded by their
truncation error (1e-6, 1e-7). Each compares against a value computed independently, so a wrong
term, sign or ratio (errors of percents) fails.
"""

import argparse
import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import optimize

from jaxhaul._config import ConfigError
from jaxhaul._fleet.derived import G, ramp_speed
from jaxhaul._fleet.powertrain import (
    RPM, EngineCurve, LongitudinalPowertrain, accelerate, check_engine_curve, drivetrain,
    equivalent_mass, gear_count, powertrain_parameters, ramp_speed_model, stack_drivetrains,
)  # fmt: skip
from jaxhaul._cli.ramp import add_ramp_parser
from jaxhaul._config.ramp import BATCH_GEARS, parse_ramp_config
from jaxhaul._fleet.vehicle import fleet_names, fleet_vehicle
from jaxhaul._mechanics.euler_lagrange import accelerations, mass_matrix

ROUND = 1e-13  # same arithmetic in another order: rounding only
PRESETS = ("lhd/cat-cl215", "haul-truck/atlas-copco-mt42", "roof-bolter/mean",
           "face-driller/atlas-copco-boomer-282")  # fmt: skip


@pytest.fixture(scope="module")
def cl215():
    v = fleet_vehicle("lhd/cat-cl215")
    return v, drivetrain(v), powertrain_parameters(v)["values"]


# compiled once each for the tests (the systems differ in values only)
_engine = jax.jit(lambda dt, omega: dt.engine(omega))
_mass = jax.jit(lambda system: mass_matrix(system, 0.0, jnp.zeros(1)))
_acc = jax.jit(lambda system, q, qd: accelerations(system, 0.0, q, qd))


def _rule(v, m, grade, fr=None):
    asm, d = v["assumptions"], v["derived"]
    fr = asm["rolling_resistance"] if fr is None else fr
    return ramp_speed(v["si"]["gross_power"], asm["drivetrain_efficiency"], m, grade, fr,
                      d["max_speed"])  # fmt: skip


# --- engine curve --------------------------------------------------------------------------------


def test_torque_curve_units(cl215):
    v, dt, p = cl215
    e = dt.engine
    P, w_r = v["si"]["gross_power"], p["rated_speed_rpm"] * RPM
    # rated power at rated speed, peak torque at its speed: to rounding
    np.testing.assert_allclose(float(e(w_r)) * w_r, P, rtol=ROUND)
    np.testing.assert_allclose(float(e(0.6 * w_r)), 1.3 * P / w_r, rtol=ROUND)
    np.testing.assert_allclose(p["rated_torque"], P / w_r, rtol=ROUND)
    # the power is stationary at rated speed (a maximum): dP/domega -> 0 from below (the
    # governor's kink is at rated speed); 1e-9 below rated, P'' dw ~ 1e-9 P / w_r
    dpower = np.asarray(jax.jit(jax.vmap(jax.grad(lambda w: e(w) * w)))(
        jnp.array([w_r * (1 - 1e-9), 0.9 * w_r])))
    assert abs(dpower[0]) < 1e-7 * P / w_r and dpower[1] > 0.01 * P / w_r
    omega = np.linspace(0.0, 1.2, 4801) * w_r
    torque = np.asarray(_engine(dt, jnp.asarray(omega)))
    power = torque * omega
    assert power.max() <= P * (1 + ROUND)
    assert abs(omega[power.argmax()] - w_r) <= omega[1]  # maximum at rated speed (grid step)
    assert np.all(np.diff(torque) <= 1e-9 * P / w_r)  # non-increasing torque
    # governed cut-off: half the rated torque midway to high idle, zero at and above it
    np.testing.assert_allclose(float(e(w_r * 1.025)), 0.5 * P / w_r, rtol=1e-12)
    assert float(e(w_r * 1.05)) == 0.0 and float(e(w_r * 1.2)) == 0.0


def test_torque_curve_checks():
    # a torque rise below (1 - w_p)/3 would put a hump above the peak; too high a rise or peak
    # speed gives more than the gross power between the peak and rated speeds (at w_p = 0.6 the
    # largest legal rise is about 0.32)
    with pytest.raises(ValueError, match="rise above the peak"):
        check_engine_curve(EngineCurve(1e5, 220.0, 0.1, 0.6, 0.05))
    with pytest.raises(ValueError, match="exceeds the gross power"):
        check_engine_curve(EngineCurve(1e5, 220.0, 0.6, 0.7, 0.05))
    with pytest.raises(ValueError, match="exceeds the gross power"):
        check_engine_curve(EngineCurve(1e5, 220.0, 0.4, 0.6, 0.05))
    check_engine_curve(EngineCurve(1e5, 220.0, 0.35, 0.55, 0.05))  # a legal curve passes


# --- gear rules ----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", PRESETS)
def test_gear_rules(name):
    v = fleet_vehicle(name)
    d, asm = v["derived"], v["assumptions"]
    p = powertrain_parameters(v)["values"]
    dt = drivetrain(v)
    # top gear at rated speed reaches max_speed (to rounding)
    np.testing.assert_allclose(float(dt.gear_top_speeds()[-1]), d["max_speed"], rtol=ROUND)
    ratios = np.asarray(dt.gear_ratios)
    assert ratios[-1] == 1.0 and np.all(np.diff(ratios) < 0)
    # first gear at peak torque climbs 1 in 4 loaded, with rolling resistance (to rounding)
    th = math.atan(0.25)
    traction = p["peak_torque"] * ratios[0] * p["final_drive"] * p["efficiency"] / p["r"]
    need = d["m_loaded"] * G * (math.sin(th) + asm["rolling_resistance"] * math.cos(th))
    np.testing.assert_allclose(traction, need, rtol=ROUND)
    # each upshift at rated speed lands at or above the peak-torque speed, with the fewest gears
    step = ratios[0] / ratios[1]
    assert step <= 1 / 0.6 + 1e-12
    assert len(ratios) == 1 or ratios[0] > (1 / 0.6) ** (len(ratios) - 2)  # one fewer: too few
    assert p["n_gears"] == len(ratios) == gear_count(ratios[0], 0.6)


def test_overrides():
    v = fleet_vehicle("lhd/cat-cl215")
    p = powertrain_parameters(v, {"gear_ratios": [3.0, 1.5, 1.0], "r": 0.7, "I_e": 2.0})
    assert p["provenance"]["gear_ratios"] == p["provenance"]["r"] == "override"
    assert p["values"]["n_gears"] == 3
    dt = drivetrain(v, {"gear_ratios": [3.0, 1.5, 1.0], "r": 0.7})
    np.testing.assert_allclose(float(dt.gear_top_speeds()[-1]), v["derived"]["max_speed"],
                               rtol=ROUND)  # the final drive still follows the top-gear rule
    with pytest.raises(ValueError, match="unknown powertrain override"):
        powertrain_parameters(v, {"gears": 3})


# --- the Lagrangian system -----------------------------------------------------------------------


def test_equivalent_mass_from_autodiff(cl215):
    """M = d2T/dqd2 of the model against m + the seed's m_r, in every gear, with inertias of
    distinct sizes so that a term on the wrong shaft (e.g. I_d at engine speed) would show."""
    v, dt, _ = cl215
    inertias = {"I_e": 1.7, "I_t": 0.9, "I_d": 0.31, "I_w": 433.0}
    m = v["derived"]["m_loaded"]
    for gear in range(dt.n_gears):
        system = LongitudinalPowertrain.in_gear(dt, gear, m, 0.1, 0.03)
        system = LongitudinalPowertrain(m, 0.1, 0.03, system.N_t, system.N_f, system.efficiency,
                                        **inertias, r=system.r, engine=system.engine)
        M = _mass(system)
        m_r = equivalent_mass(**inertias, N_t=float(dt.gear_ratios[gear]),
                              N_f=float(dt.final_drive), r=float(dt.r))
        np.testing.assert_allclose(float(M[0, 0]), m + m_r, rtol=ROUND)
        assert m_r > inertias["I_w"] / float(dt.r) ** 2  # the engine term is in


def test_acceleration_closed_form(cl215):
    """accelerations() (autodiff Euler-Lagrange) against (F - R_x - D_A - W sin) / (m + m_r)
    at several speeds, gears, throttles, grades, with drag; to rounding."""
    v, dt, p = cl215
    m = v["derived"]["m_loaded"]
    cases = [(0.5, 0, 1.0, 0.0, 0.0), (2.0, 1, 1.0, 1 / 7, 0.0), (3.7, 2, 0.6, 0.05, 4.0),
             (5.0, 2, 1.0, -0.1, 4.0), (1.2, 0, 0.3, 0.2, 0.0)]  # fmt: skip
    for speed, gear, u, grade, cda in cases:
        system = LongitudinalPowertrain.in_gear(dt, gear, m, grade, 0.03, u, cda)
        a = float(_acc(system, jnp.array([3.0]), jnp.array([speed]))[0])
        n_tf = float(dt.gear_ratios[gear]) * p["final_drive"]
        omega = n_tf * speed / p["r"]
        traction = u * float(dt.engine(omega)) * n_tf * p["efficiency"] / p["r"]
        th = math.atan(grade)
        resist = m * G * (0.03 * math.cos(th) + math.sin(th)) + 0.5 * 1.2 * cda * speed**2
        m_r = equivalent_mass(p["I_e"], p["I_t"], p["I_d"], p["I_w"],
                              float(dt.gear_ratios[gear]), p["final_drive"], p["r"])
        np.testing.assert_allclose(a, (traction - resist) / (m + m_r), rtol=1e-12, atol=1e-14)


# --- ramp speed: model against the rule ----------------------------------------------------------


@pytest.fixture(scope="module")
def family():
    """Every preset, loaded and empty, on the level, 1 in 10, 1 in 7, 1 in 5 and 0.7 (too steep),
    plus for four presets the grade at which the rule speed is the top speed of gear 1 and of the
    top gear (the engine then runs at rated power there): one vmapped call."""
    members = []
    for name in fleet_names():
        v = fleet_vehicle(name)
        for load in ("loaded", "empty"):
            for grade in (0.0, 0.1, 1 / 7, 0.2, 0.7):
                members.append((name, v, load, grade, "grid"))
    for name in PRESETS:
        v = fleet_vehicle(name)
        dt = drivetrain(v)
        m, fr = v["derived"]["m_loaded"], v["assumptions"]["rolling_resistance"]
        eta, P = v["assumptions"]["drivetrain_efficiency"], v["si"]["gross_power"]
        for k in (0, dt.n_gears - 1):
            target = eta * P / (m * G * float(dt.gear_top_speeds()[k]))  # sin + f_r cos
            grade = math.tan(optimize.brentq(
                lambda th: math.sin(th) + fr * math.cos(th) - target, 0.0, 1.0, xtol=1e-15))
            members.append((name, v, "loaded", grade, f"rated-in-gear-{k}"))
    dts = {n: drivetrain(fleet_vehicle(n)) for n in {mem[0] for mem in members}}
    ms = np.array([mem[1]["derived"][f"m_{mem[2]}"] for mem in members])
    grades = np.array([mem[3] for mem in members])
    frs = np.array([mem[1]["assumptions"]["rolling_resistance"] for mem in members])
    # in chunks of 16 members with 5 gears: the program `jaxhaul ramp` compiles for test_ramp_cli
    chunks = []
    for lo in range(0, len(members), 16):
        idx = [min(i, len(members) - 1) for i in range(lo, lo + 16)]
        stacked = stack_drivetrains([dts[members[i][0]] for i in idx], n_gears=BATCH_GEARS)
        chunks.append(ramp_speed_model(stacked, ms[idx], grades[idx], frs[idx]))
    out = {k: np.concatenate([np.asarray(c[k]) for c in chunks])[: len(members)]
           for k in chunks[0]}  # fmt: skip
    rule = np.array([_rule(mem[1], m, g) for mem, m, g in zip(members, ms, grades, strict=True)])
    return members, dts, ms, grades, frs, out, rule


def test_ramp_speed_at_or_below_rule(family):
    members, _, _, grades, _, out, rule = family
    ok = out["can_climb"]
    kinds = np.array([mem[4] for mem in members])
    assert ok[grades < 0.5].all() and not ok[grades > 0.5].any()  # 0.7 is beyond first gear
    assert np.all(out["gear"][~ok] == -1) and np.all(np.isnan(out["speed"][~ok]))
    # the model can only be at or below the rule (its power is at most P): to root precision
    assert np.all(out["speed"][ok] <= rule[ok] * (1 + 1e-10))
    # and is below it somewhere (the gears do not keep the engine at rated power)
    assert np.min(out["speed"][ok] / rule[ok]) < 0.9
    # level road: top gear governed at max_speed, the rule's cap: equal
    level = (grades == 0.0) & (kinds == "grid")
    assert out["governed"][level].all()
    np.testing.assert_allclose(out["speed"][level], rule[level], rtol=1e-12)
    # rated power reachable in some gear at the rule's speed: equal (bisection: 1e-10)
    rated = np.char.startswith(kinds.astype(str), "rated")
    assert rated.sum() == 2 * len(PRESETS)
    np.testing.assert_allclose(out["speed"][rated], rule[rated], rtol=1e-10)
    np.testing.assert_allclose(out["engine_speed"][rated] / RPM, 2100.0, rtol=1e-10)


def test_ramp_speed_root_independent(family):
    """The speed of the chosen gear against scipy's brentq on the same traction curve, and no
    other gear faster (brute force over a grid of speeds); root precision 1e-10."""
    members, dts, ms, grades, frs, out, _ = family
    for i in range(0, len(members), 7):
        if not out["can_climb"][i] or out["governed"][i]:
            continue
        dt = dts[members[i][0]]
        th = math.atan(grades[i])
        resist = ms[i] * G * (math.sin(th) + frs[i] * math.cos(th))
        n = float(dt.gear_ratios[out["gear"][i]] * dt.final_drive)
        r, eta = float(dt.r), float(dt.efficiency)

        def excess(speed, n=n, r=r, eta=eta, resist=resist, dt=dt):
            return float(_engine(dt, jnp.asarray(n * speed / r))) * n * eta / r - resist

        top = float(dt.engine.omega_rated) * r / n
        root = optimize.brentq(excess, 1e-9, top, xtol=1e-14, rtol=1e-15)
        np.testing.assert_allclose(out["speed"][i], root, rtol=1e-10)
        for k, n_t in enumerate(np.asarray(dt.gear_ratios)):
            nk = float(n_t * dt.final_drive)
            speeds = np.linspace(1e-3, float(dt.engine.omega_rated) * r / nk, 400)
            force = np.asarray(_engine(dt, jnp.asarray(nk * speeds / r))) * nk * eta / r
            assert not np.any((force > resist * (1 + 1e-9)) & (speeds > out["speed"][i] *
                                                                  (1 + 1e-9))), (i, k)


def test_grad_ramp_speed_mass(cl215):
    """jax.grad of the model's ramp speed w.r.t. the mass (implicit-function derivative through
    the bisection) against central differences, h = 1e-6 m. The differences' truncation error was
    measured to scale as h^2 (2e-6 at h = 1e-4 m, 2e-8 at 1e-5 m), so about 2e-10 here; rounding
    of the root, ~1e-15 v / (2 h), is about 1e-10 of the derivative: rtol 1e-8."""
    v, dt, _ = cl215
    m0, grade, fr = v["derived"]["m_loaded"], 1 / 7, 0.03

    def speed(m):
        return ramp_speed_model(dt, m, grade, fr)["speed"]

    out = ramp_speed_model(dt, m0, grade, fr)
    assert not bool(out["governed"])  # on the torque curve, not at a gear's rated speed
    g = float(jax.grad(speed)(jnp.asarray(m0)))
    h = 1e-6 * m0
    fd = (float(speed(m0 + h)) - float(speed(m0 - h))) / (2 * h)
    assert g < 0
    np.testing.assert_allclose(g, fd, rtol=1e-8)


# --- acceleration from rest ----------------------------------------------------------------------


def test_accelerate_against_quadrature(cl215):
    """Time and distance to 5 m/s (through two upshifts) and to 2 m/s up 1 in 10, against
    Gauss-Legendre quadrature (64 points) of dv / a and v dv / a on each piece between the shift
    speeds and the peak-torque speeds (where the torque curve has kinks in its second
    derivative), a = (F - R) / (m + m_r) of the engaged gear. On those smooth pieces the
    quadrature is exact to rounding; the solver's rtol is 1e-10, so rtol 1e-8."""
    v, dt, p = cl215
    m = v["derived"]["m_loaded"]
    cases = [(0.0, 5.0), (0.1, 2.0)]
    run = jax.jit(lambda g, s: accelerate(dt, m, g, 0.03, s))  # one program for all calls
    results = [run(grade, target) for grade, target in cases]
    # above the steady ramp speed (2.517 m/s on 1 in 7): never reached, flagged
    late = run(1 / 7, 3.0)
    assert not bool(late["reached"]) and np.isnan(float(late["time_s"]))
    tops = np.asarray(dt.gear_top_speeds())
    nodes, weights = np.polynomial.legendre.leggauss(64)
    for i, (grade, target) in enumerate(cases):
        th = math.atan(grade)
        resist = m * G * (math.sin(th) + 0.03 * math.cos(th))
        edges = [0.0] + [t for t in tops[:-1] if t < target] + [target]
        t_sum = x_sum = 0.0
        for k, (lo, hi) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
            n = float(dt.gear_ratios[k]) * p["final_drive"]
            m_eq = m + equivalent_mass(p["I_e"], p["I_t"], p["I_d"], p["I_w"],
                                       float(dt.gear_ratios[k]), p["final_drive"], p["r"])
            peak = 0.6 * tops[k]  # the peak-torque speed in this gear
            for a, b in ((lo, peak), (peak, hi)) if lo < peak < hi else ((lo, hi),):
                s = 0.5 * (a + b) + 0.5 * (b - a) * nodes
                torque = np.asarray(_engine(dt, jnp.asarray(n * s / p["r"])))
                acc = (torque * n * p["efficiency"] / p["r"] - resist) / m_eq
                t_sum += 0.5 * (b - a) * np.sum(weights / acc)
                x_sum += 0.5 * (b - a) * np.sum(weights * s / acc)
        out = results[i]
        assert bool(out["reached"])
        np.testing.assert_allclose(float(out["time_s"]), t_sum, rtol=1e-8)
        np.testing.assert_allclose(float(out["distance_m"]), x_sum, rtol=1e-8)


# --- CLI -----------------------------------------------------------------------------------------


def test_ramp_cli(tmp_path, capsys):
    config = tmp_path / "ramp.toml"
    config.write_text(
        '[vehicle]\npresets = ["lhd/cat-cl215", "haul-truck/atlas-copco-mt42"]\n'
        'load = ["loaded", "empty"]\n[road]\ngrade = [0.0, 0.142857, 0.7]\n'
        '[powertrain]\nrated_speed_rpm = 2000.0\n'
    )
    parser = argparse.ArgumentParser()
    add_ramp_parser(parser.add_subparsers())
    out = tmp_path / "out" / "ramp.json"
    args = parser.parse_args(["ramp", str(config), "--json", "--out", str(out), "--plot",
                              str(tmp_path / "plots")])  # fmt: skip
    rc = args.func(args)
    assert rc == 3  # grade 0.7 cannot be climbed
    report = json.loads(out.read_text())
    assert json.loads(capsys.readouterr().out) == report
    n = 2 * 2 * 3
    for key in ("ramp_speed_m_s", "gear", "engine_speed_rpm", "rule_ramp_speed_m_s"):
        assert len(report[key]) == n
    assert report["can_climb"] == [g != 0.7 for g in report["members"]["grade"]]
    # member 1: CL215 loaded on 1 in 7, against the model called directly with the override
    v = fleet_vehicle("lhd/cat-cl215")
    direct = ramp_speed_model(drivetrain(v, {"rated_speed_rpm": 2000.0}), v["derived"]["m_loaded"],
                              0.142857, 0.03)  # fmt: skip
    np.testing.assert_allclose(report["ramp_speed_m_s"][1], float(direct["speed"]), rtol=1e-12)
    assert report["gear"][1] == int(direct["gear"]) + 1
    np.testing.assert_allclose(report["engine_speed_rpm"][0], 2000.0, rtol=1e-12)  # governed
    np.testing.assert_allclose(report["rule_ramp_speed_m_s"][1],
                               _rule(v, v["derived"]["m_loaded"], 0.142857), rtol=1e-12)
    assert report["powertrain"]["lhd/cat-cl215"]["rated_speed_rpm"] == 2000.0
    assert len(list((tmp_path / "plots").glob("ramp_*.png"))) == 2
    with pytest.raises(ConfigError, match="unknown key"):
        parse_ramp_config({"vehicle": {"preset": "lhd/mean"}, "road": {"grade": 0.1},
                           "powertrain": {"rated_rpm": 2000}})  # fmt: skip
