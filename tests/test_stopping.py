"""Straight-line stops (jaxhaul._fleet.stopping, `jaxhaul stop`): against the closed forms of
constant-force braking, the 30 CFR 57.14101 Table M-1 rule, and jax.grad through the solver.

Tolerances: every force in these stops is constant, so the exact solution is a quadratic in t
during the dead time and, in the speed domain of the braking phase, t(v) linear and x(v)
quadratic; Tsit5 (order 5) integrates both without truncation error, and what is left is
rounding and the controller's rtol 1e-10. A relative 1e-9 therefore catches any modelling or
sign error (those change the answer by percents) with a margin of 10 over the solver tolerance.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhaul._config import ConfigError
from jaxhaul._fleet.derived import G
from jaxhaul._config.stop import parse_stop_config, run_stop_config
from jaxhaul._fleet.stopping import (
    MSHA_TABLE_M1_MISPRINTS, MSHA_TABLE_M1_PRINTED_FT, STOP_INPUTS, STOP_OK, STOP_RUNAWAY,
    closed_form_stop, friction_brake_force, msha_limit_m, msha_rule_table_ft, stop_batch,
    stop_one,
)  # fmt: skip

RTOL = 1e-9
M, L, A, H = 29_000.0, 3.56, 1.23, 0.76  # a loaded CAT CL215-like LHD
V0, DELAY, MU, FR = 4.4704, 1.5, 0.6, 0.03  # 10 mph, 1.5 s dead time


def _case(grade, *, mu=MU, decel=None, m_r=0.0, speed=V0, delay=DELAY, fr=FR):
    brake = (M + m_r) * decel if decel is not None else friction_brake_force(M, grade, mu)
    return dict(m=M, m_r=m_r, grade=grade, rolling_resistance=fr, speed=speed, delay=delay,
                brake_force=float(brake), L=L, a=A, h_cg=H)  # fmt: skip


CASES = [
    _case(0.0),                          # level, friction-limited
    _case(0.125),                        # uphill 1 in 8
    _case(-0.125),                       # downhill 1 in 8
    _case(-0.2, mu=0.6, m_r=2500.0),     # steep downhill, rotating inertia
    _case(0.0, decel=9.66 * 0.3048, fr=0.0),   # prescribed deceleration (M-1's), no resistance
    _case(-0.1, decel=2.5, delay=2.0),   # prescribed deceleration on a downgrade
    _case(0.05, delay=0.0),              # no dead time
    _case(-0.7, mu=0.3),                 # run-away: brakes cannot hold 35 deg downhill
]


@pytest.fixture(scope="module")
def batch():
    inputs = {k: np.array([c[k] for c in CASES]) for k in STOP_INPUTS}
    return {k: np.asarray(v) for k, v in stop_batch(**inputs).items()}


def test_against_closed_form(batch):
    for i, case in enumerate(CASES[:-1]):
        args = {k: case[k] for k in ("m", "m_r", "grade", "rolling_resistance", "speed", "delay",
                                     "brake_force")}  # fmt: skip
        distance, time, dead = closed_form_stop(**args)
        assert batch["status"][i] == STOP_OK, i
        np.testing.assert_allclose(batch["distance_m"][i], distance, rtol=RTOL, err_msg=str(i))
        np.testing.assert_allclose(batch["time_s"][i], time, rtol=RTOL, err_msg=str(i))
        np.testing.assert_allclose(batch["dead_travel_m"][i], dead, rtol=RTOL, atol=1e-12)


def test_friction_limited_by_hand(batch):
    """Level, uphill and downhill written out: a = g (mu cos + f_r cos + sin), d = v t + v1^2/2a."""
    for i, grade in enumerate((0.0, 0.125, -0.125)):
        th = math.atan(grade)
        a_dead = G * (FR * math.cos(th) + math.sin(th))
        a_brake = G * ((MU + FR) * math.cos(th) + math.sin(th))
        v1 = V0 - a_dead * DELAY
        expected = V0 * DELAY - 0.5 * a_dead * DELAY**2 + v1**2 / (2 * a_brake)
        np.testing.assert_allclose(batch["distance_m"][i], expected, rtol=RTOL)
        np.testing.assert_allclose(batch["mean_deceleration"][i], a_brake, rtol=RTOL)
    assert batch["distance_m"][2] > batch["distance_m"][0] > batch["distance_m"][1]


def test_prescribed_deceleration(batch):
    """No resistance: d = v0 delay + v0^2 / (2 d_b), the Table M-1 rule in SI."""
    d_b = 9.66 * 0.3048
    np.testing.assert_allclose(batch["distance_m"][4], V0 * DELAY + V0**2 / (2 * d_b), rtol=RTOL)
    np.testing.assert_allclose(batch["time_s"][4], DELAY + V0 / d_b, rtol=RTOL)
    np.testing.assert_allclose(batch["peak_deceleration"][4], d_b, rtol=RTOL)


def test_runaway_flagged(batch):
    assert batch["status"][-1] == STOP_RUNAWAY
    assert np.isnan(batch["distance_m"][-1])


def test_axle_loads_sum_and_transfer(batch):
    n = batch["axle_load_front_N"][0] + batch["axle_load_rear_N"][0]
    np.testing.assert_allclose(n, M * G, rtol=1e-12)
    static_front = M * G * (L - A) / L
    decel = batch["mean_deceleration"][0]
    np.testing.assert_allclose(batch["axle_load_front_N"][0] - static_front, M * decel * H / L,
                               rtol=1e-9)  # fmt: skip


def test_batch_equals_single_runs(batch):
    for i in (0, 2, 5):
        single = stop_batch(**CASES[i])
        for key in ("distance_m", "time_s", "dead_travel_m"):
            np.testing.assert_allclose(single[key], batch[key][i], rtol=1e-12, err_msg=key)
        assert single["distance_m"].shape == ()


def test_gradients_against_closed_form():
    """d(distance)/d(speed) = delay + v1 / a_b; d(distance)/d(delay) = v1 (1 - a_d / a_b), with
    a_d, a_b the decelerations (positive) of the dead and braking phases."""
    grades = jnp.array([0.0, 0.125, -0.125])
    brakes = jnp.array([friction_brake_force(M, g, MU) for g in grades])

    @jax.jit
    def grads(speed, delay):
        def total(speed, delay):
            def one(s, d, g, b):
                return stop_one(M, 0.0, g, FR, s, d, b, L, A, H)["distance_m"]

            return jnp.sum(jax.vmap(one)(speed, delay, grades, brakes))

        return jax.grad(total, argnums=(0, 1))(speed, delay)

    d_speed, d_delay = grads(jnp.full(3, V0), jnp.full(3, DELAY))
    for i, grade in enumerate(np.asarray(grades)):
        th = math.atan(grade)
        a_d = G * (FR * math.cos(th) + math.sin(th))
        a_b = G * ((MU + FR) * math.cos(th) + math.sin(th))
        v1 = V0 - a_d * DELAY
        np.testing.assert_allclose(d_speed[i], DELAY + v1 / a_b, rtol=1e-8)
        np.testing.assert_allclose(d_delay[i], v1 * (1 - a_d / a_b), rtol=1e-8)


def test_msha_table_regenerated_from_rule():
    rule = msha_rule_table_ft()
    differing = {(k, 10 + j): (MSHA_TABLE_M1_PRINTED_FT[k][j], rule[k][j])
                 for k in range(6) for j in range(11)
                 if rule[k][j] != MSHA_TABLE_M1_PRINTED_FT[k][j]}  # fmt: skip
    assert differing == MSHA_TABLE_M1_MISPRINTS  # one documented misprint, nothing else
    assert len(differing) == 1


def test_msha_limit_lookup():
    lim, k, printed = msha_limit_m(29_000.0, V0)  # 63,939 lb: class 36,000-70,000
    assert (k, printed) == (1, True) and lim == pytest.approx(41 * 0.3048)
    lim, k, printed = msha_limit_m(76_500.0, 3 * 0.44704)  # 168,650 lb, 3 mph: off the table
    assert (k, printed) == (3, False)


def _config(**tables):
    base = {"vehicle": {"preset": "lhd/cat-cl215"}, "scenario": {"speed": V0},
            "brake": {"delay": DELAY}}  # fmt: skip
    for key, table in tables.items():
        base[key] = {**base.get(key, {}), **table} if table is not None else None
    return {k: v for k, v in base.items() if v is not None}


@pytest.mark.parametrize(
    ("tables", "field"),
    [
        ({"scenario": {"speed": -1.0}}, "speed"),
        ({"scenario": {"sped": 1.0}}, "sped"),
        ({"brake": {"mu": 0.6, "deceleration": 3.0}}, "deceleration"),
        ({"brake": {"delay": "soon"}}, "delay"),
        ({"vehicle": {"preset": "lhd/nope"}}, "lhd/nope"),
        ({"vehicle": {"load": "full"}}, "load"),
        ({"vehicle": {"load": []}}, r"load is an empty list"),
        ({"road": {"grade": "steep"}}, "grade"),
        # percent written for a fraction: -10 is -1000 %, which once answered "no stop"
        ({"scenario": {"speed": V0, "grade": -10.0}},
         r"grade = -10.0 is rise over run \(-1000 %\)"),
        ({"sweep": {"params": {"grade": {"values": [0.1, 12.0]}}}}, r"grade = 12.0"),
        ({"sweep": {"params": {"speed": {"range": [1.0], "points": 3}}}}, "range"),
        ({"proximity": {"detection_distance": 0.0}}, "detection_distance"),
    ],
)
def test_config_errors_name_the_field(tables, field):
    with pytest.raises(ConfigError, match=field):
        parse_stop_config(_config(**tables))


def test_a_family_too_large_for_one_run_is_refused_before_it_is_built():
    # 6 speeds x 3 grades x 100 delays x 100 mu: 180 000 members, beyond the 100 000 of one run
    raw = _config(scenario={"speed": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], "grade": [0.0, 0.1, 0.2]},
                  brake={"delay": [0.01 * i for i in range(100)],
                         "mu": [0.3 + 0.001 * i for i in range(100)]})  # fmt: skip
    with pytest.raises(ConfigError, match=r"the family has 180000 members \(.*speed 6.*\); "
                                          r"one run takes at most 100000"):
        parse_stop_config(raw)


def test_an_empty_preset_list_is_refused():
    raw = _config()
    raw["vehicle"] = {"presets": []}
    with pytest.raises(ConfigError, match=r"presets is an empty list"):
        parse_stop_config(raw)


def test_config_family_and_msha_delay(batch):
    """A family from lists (2 grades x 3 speeds) with the M-1 class dead time, checked against
    the closed form; the preset's mu and rolling resistance are the defaults."""
    config = parse_stop_config(_config(
        scenario={"speed": [2.0, 4.4704]}, road={"grade": [0.0, -0.1]},
        brake={"delay": "msha"}, proximity={"detection_distance": 12.0}))  # fmt: skip
    assert len(config.members) == 4
    report = run_stop_config(config)
    m = config.members[0]["m"]
    for i, mem in enumerate(config.members):
        assert mem["delay"] == 2.0  # 63,939 lb: 1 s system response + 1 s operator
        brake = float(friction_brake_force(m, mem["grade"], 0.6))
        distance, _, _ = closed_form_stop(m, 0.0, mem["grade"], 0.03, mem["speed"], 2.0, brake)
        assert report["distance_m"][i] == pytest.approx(float(distance), rel=RTOL)
        assert report["stops_short"][i] == (distance < 12.0)


def test_cli_json_and_plots(tmp_path, capsys):
    """`jaxhaul stop` end to end: the JSON on stdout equals the results file, one figure per
    (preset, load, dead time), and the 10 mph distance is the closed form's."""
    import json

    from jaxhaul._cli import main

    config = tmp_path / "stop.toml"
    config.write_text('[vehicle]\npreset = "lhd/cat-cl215"\n[scenario]\nspeed = [2.0, 4.4704]\n'
                      '[road]\ngrade = [0.0, -0.1]\n[brake]\ndelay = 2.0\n')  # fmt: skip
    out = tmp_path / "r.json"
    argv = ["stop", str(config), "--json", "--out", str(out), "--plot", str(tmp_path / "p")]
    assert main(argv, process=False) == 0
    report = json.loads(capsys.readouterr().out)
    assert report == json.loads(out.read_text())
    pngs = sorted((tmp_path / "p").glob("stop_*.png"))
    assert len(pngs) == 1 and pngs[0].stat().st_size > 10_000
    m = parse_stop_config(_config()).members[0]["m"]
    brake = float(friction_brake_force(m, 0.0, 0.6))
    distance, _, _ = closed_form_stop(m, 0.0, 0.0, 0.03, 4.4704, 2.0, brake)
    i = [k for k, (v, g) in enumerate(zip(report["members"]["speed"], report["members"]["grade"]))
         if v == 4.4704 and g == 0.0][0]  # fmt: skip
    assert report["distance_m"][i] == pytest.approx(float(distance), rel=RTOL)


def test_fixed_brake_split_brakes_until_the_first_axle_locks():
    """A fixed brake split: at the ideal split (the axle loads' shares under the all-wheel
    friction limit's deceleration) both axles lock together and the force is the all-wheel
    limit mu m g cos(theta) (rel 1e-12: the same linear algebra two ways); at any other split
    it is less, and the axle that limits it carries exactly mu N_axle at the deceleration the
    simulated stop reports (the stop's own axle loads, rel 1e-9 as the module's RTOL)."""
    from jaxhaul._fleet.stopping import axle_loads_braking, split_brake_force

    for grade in (-0.125, 0.0, 0.125):
        full = float(friction_brake_force(M, grade, MU))
        theta = math.atan(grade)
        decel = -(full + M * G * (FR * math.cos(theta) + math.sin(theta))) / M
        n_f, n_r = (float(n) for n in axle_loads_braking(M, grade, decel, L, A, H))
        ideal = n_f / (n_f + n_r)
        assert float(split_brake_force(M, 0.0, grade, FR, MU, ideal, L, A, H)) == \
            pytest.approx(full, rel=1e-12)  # fmt: skip
        for split in (ideal - 0.15, ideal + 0.15):
            force = float(split_brake_force(M, 0.0, grade, FR, MU, split, L, A, H))
            assert force < full * (1 - 1e-3)
            case = dict(_case(grade), brake_force=force)
            out = stop_batch(**case)
            front, rear = float(out["axle_load_front_N"]), float(out["axle_load_rear_N"])
            locked = max(split * force / (MU * front), (1 - split) * force / (MU * rear))
            assert locked == pytest.approx(1.0, rel=1e-9)


def test_stop_config_takes_a_brake_split():
    base = {"vehicle": {"preset": "lhd/cat-cl215"}, "scenario": {"speed": V0}}
    report = run_stop_config(parse_stop_config({**base, "brake": {"split_front": [0.5, 0.7]}}))
    all_wheels = run_stop_config(parse_stop_config(base))
    assert report["members"]["split_front"] == [0.5, 0.7]
    assert min(report["distance_m"]) > all_wheels["distance_m"][0]
    with pytest.raises(ConfigError, match="split_front"):
        parse_stop_config({**base, "brake": {"split_front": 1.5}})
    with pytest.raises(ConfigError, match="split_front"):
        parse_stop_config({**base, "brake": {"split_front": 0.5, "deceleration": 3.0}})


def test_preset_patterns_expand_in_table_order():
    from jaxhaul._fleet.vehicle import expand_preset_names, fleet_names

    assert expand_preset_names(["*"]) == fleet_names()
    lhd = expand_preset_names(["lhd/*"])
    assert lhd[0] == "lhd/mean" and len(lhd) == 4 and all(n.startswith("lhd/") for n in lhd)
    assert expand_preset_names(["lhd/mean", "lhd/*"]) == lhd  # no duplicates
    with pytest.raises(ValueError, match="unknown underground fleet preset 'bus/\\*'"):
        expand_preset_names(["bus/*"])
