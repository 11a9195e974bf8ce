"""Where the Lipschitz condition fails (issue 6, item 2): dry friction, contact switching, saturations.

Seed 002 (Dubrovskiy et al., Machines 2021, section 2.5) extends results computed at single
designs to the whole family by Picard's theorem, asserting that the right-hand side of the car's
normal form is Lipschitz; its equations carry sign(ṡ) P dry-friction terms. This script computes,
with `jh.lipschitz_constants` and the designer's bound (`jh.metric_bound`, `jh.check_bound`):

1. Dry friction, `QuarterBench(friction=P, friction_width=v_f)` (P = 200 N, bilateral tire so
   the tire spring is on at every sample): L_x = sup ||dF/dx||₂ and the element shares at
   v_f = 0.1 ... 1e-4 m/s, over the rate slab |z_s_dot|, |z_u_dot| ≤ v_f (positions: the default
   box). The slab is a sub-box of the default box, so its lower bound is one for the default box
   too; the default box itself is also run at the smallest width, to show what uniform sampling
   of ±1 m/s misses. The log-log slope, the crossover width where friction overtakes the tire
   spring, the Gronwall factor (`gronwall_factor`), and the one-sided (logarithmic-norm) constant
   of dF/dx in the energy norm, which does not depend on v_f.
2. The metric's own constant in p: gradients of body_acc_rms and tire_force_min with respect to
   P and c_s through the solver (`evaluate_designs`: reverse mode through Tsit5, rtol 1e-10,
   atol 1e-12) over a 2 cm cosine bump at 10 m/s (1.5 s, saved every 5 ms; the wheel stays on
   the road), at the same widths, checked against central differences (steps 0.5 N and
   2.5 N s/m, and 2 N and 10 N s/m); then the designer's bound over P ∈ [50, 400] N,
   c_s ∈ [1000, 3000] N s/m (16 Sobol designs, safety 1.5) against 64 independent points, at
   v_f = 0.01 and 1e-4 m/s (`metric_bound`, `check_bound`).
3. Unilateral contact: L_x of the default quarter car with its unilateral tire against the
   bilateral one; the lift-off-time bound of tests/test_generalize.py (10 cm bump).
4. Saturations: the adaptive damper's control u ∈ [0, 1] (a logistic switch over
   `control_width`, `damper_control`): skyhook, whose limit (Karnopp's on-off law) jumps, and
   "factory", whose limit c_s ṡ + (c_max − c_s) max(ṡ, 0) is piecewise linear.
5. The seed-002 car: the front axle of the `adaptive-car` preset as a quarter bench, at the car
   model's sign width (`SIGN_WIDTH`, 0.01 m/s).

Usage:
    .venv/bin/python experiments/04_where_lipschitz_fails.py [--out DIR] [--part PART] [--implicit]

PART (default all): friction (1), switches (3's L_x, 4, 5), gradients (2, the widths),
bounds_wide and bounds_narrow (2, the bound at 0.01 and 1e-4 m/s), liftoff (3's bound), or
report (compute nothing). Each part writes DIR/<part>.json (DIR default out/04); the table,
DIR/summary.json and the figures DIR/lipschitz_friction_width.png and
DIR/lipschitz_metric_gradients.png are built from whichever parts are in DIR. `--implicit`
adds the gradient at v_f = 1e-4 m/s through Kvaerno5 (L-stable implicit; rtol 1e-10).
On 2 shared CPU cores (load about 5) the parts took 2-8 minutes each (docs/lipschitz_failures.md).
"""

import argparse
import dataclasses
import json
import time
import tomllib
from importlib import resources
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from scipy.stats import qmc

import jaxhaul as jh
from jaxhaul import check_bound, evaluate_designs, gronwall_factor, metric_bound

SIGN_WIDTH = jh.AdaptiveCar.sign_width  # [m/s]: the car's regularisation of its friction signs

FLAT = jh.make_road(jh.FlatProfile())
LIP_SCENARIO = jh.Scenario(duration=1.0)
# < 200 samples: no extreme-value upper estimate (the lower bound is what grows); the slab boxes
# put the peak inside the sampled region, and the ascent polishes it
LIP = dict(samples=192, ascent_steps=40, bootstrap=20)
WIDTHS = 10.0 ** np.array([-1.0, -1.75, -2.5, -3.25, -4.0])  # [m/s]
FRICTION = 200.0  # [N] (tests/test_lipschitz.py's level; an assumed strut friction, no source)
CAR_FRICTION = 300.0  # [N] per axle: an assumed 150 N per strut (the preset has none)
SKYHOOK_WIDTHS = (0.1, 10.0**-1.5, 0.01)  # [m/s]
FACTORY_WIDTHS = (0.1, 0.001)  # [m/s]
C_MAX = 6000.0  # [N s/m] hard end of the adaptive damper (c_s = 1500 soft end)

RIDE_ROAD = jh.make_road(jh.CosineBump(0.02, 1.0, 2.0))
RIDE_SCENARIO = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)
RIDE_SETTINGS = jh.SolverSettings(rtol=1e-10, atol=1e-12, max_steps=100_000)
IMPLICIT_SETTINGS = jh.SolverSettings(rtol=1e-10, atol=1e-12, max_steps=100_000,
                                      method="kvaerno5")  # fmt: skip
METRICS = ("body_acc_rms", "tire_force_min")
BOX_LO, BOX_HI = np.array([50.0, 1000.0]), np.array([400.0, 3000.0])  # P [N], c_s [N s/m]
BOUND_WIDTHS = (1e-2, 1e-4)
FD_STEPS = ((0.5, 2.5), (2.0, 10.0))  # (P [N], c_s [N s/m])
SAFETY = 1.5


def rate_slab(w):
    return {"z_s_dot": [-w, w], "z_u_dot": [-w, w]}


def lipschitz(vehicle, box=None, **kw):
    r = jh.lipschitz_constants(vehicle, FLAT, LIP_SCENARIO, state_box=box, **{**LIP, **kw})
    return {"L_x": r.state["lower"], "sampled": r.state["sampled"], "upper": r.state["upper"],
            "method": r.state["method"][:60], "terms": {k: v for k, v in r.terms.items() if v},
            "argmax": r.state["argmax"]}  # fmt: skip


def damping_mass(m_s, m_u):
    """m with ||M⁻¹ (c B Bᵀ)||₂ = c / m for a damper between the two masses [kg]."""
    return 1.0 / (np.sqrt(2.0) * np.hypot(1.0 / m_s, 1.0 / m_u))


def energy_constants(bench, widths, key):
    """Per width: (max logarithmic norm of dF/dx, sup ||dF/d(P, c_s)||) in the energy norm
    ||x||² = qᵀKq + q̇ᵀMq̇ (K, M of the linear bilateral car), at 512 states: positions in the
    default box, rates half in the slab ±v_f, half in ±1 m/s."""
    K = np.array([[bench.k_s, -bench.k_s], [-bench.k_s, bench.k_s + bench.k_t]], dtype=float)
    M = np.diag([float(bench.m_s), float(bench.m_u)])
    sq = lambda A: (lambda e, V: V @ np.diag(np.sqrt(e)) @ V.T)(*np.linalg.eigh(A))  # noqa: E731
    W = jnp.asarray(np.block([[sq(K), np.zeros((2, 2))], [np.zeros((2, 2)), sq(M)]]))
    def rhs(t, x, p):  # the ride field F(t, x) with (friction, c_s, friction_width) = p
        v = dataclasses.replace(bench, friction=p[0], c_s=p[1], friction_width=p[2])
        return jh.vector_field(t, x, jh.ride_system(v, FLAT, LIP_SCENARIO))

    u = jax.random.uniform(key, (512, 4), minval=-1.0, maxval=1.0)
    x_eq, _ = jh.initial_state(bench, FLAT, LIP_SCENARIO)

    def one(x, p):
        jx = W @ jax.jacfwd(rhs, argnums=1)(0.0, x, p) @ jnp.linalg.inv(W)
        jp = W @ jax.jacfwd(rhs, argnums=2)(0.0, x, p)
        return jnp.max(jnp.linalg.eigvalsh(0.5 * (jx + jx.T))), jnp.linalg.norm(jp[:, :2], axis=0)

    def at_width(w):
        rates = jnp.where(jnp.arange(512)[:, None] < 256, w, 1.0) * u[:, 2:]
        xs = jnp.concatenate([x_eq[:2] + 0.05 * u[:, :2], rates], axis=1)
        p = jnp.stack([bench.friction, bench.c_s, w])
        mu, lp = jax.vmap(one, in_axes=(0, None))(xs, p)
        return jnp.max(mu), jnp.max(lp, axis=0)

    mu, lp = jax.jit(jax.vmap(at_width))(jnp.asarray(widths))
    return np.asarray(mu).tolist(), np.asarray(lp).tolist()


def friction_part():
    base = jh.QuarterBench(friction=FRICTION, tire_contact="bilateral")
    m_eff = damping_mass(float(base.m_s), float(base.m_u))
    tire = lipschitz(jh.QuarterBench(tire_contact="bilateral"))
    mus, lps = energy_constants(base, WIDTHS, jax.random.PRNGKey(0))
    rows = []
    for w, mu, lp in zip(WIDTHS, mus, lps):
        bench = jh.QuarterBench(friction=FRICTION, friction_width=float(w), tire_contact="bilateral")
        r = lipschitz(bench, rate_slab(float(w)))
        rows.append({"width": float(w), **r, "friction_line": FRICTION / (m_eff * w),
                     "gronwall_1s": gronwall_factor(r["L_x"], 1.0),
                     "gronwall_1ms": gronwall_factor(r["L_x"], 1e-3),
                     "energy_lognorm": mu, "energy_Lp_P_cs": lp})  # fmt: skip
    L = np.array([r["L_x"] for r in rows])
    dom = np.array([r["terms"].get("suspension friction", 0) > 0.5 for r in rows])
    ratio = np.log([r["terms"]["suspension friction"] / r["terms"]["tire spring"] for r in rows])
    cross = float(np.exp(np.interp(0.0, ratio, np.log(WIDTHS))))  # ratio rises as w falls
    smallest = jh.QuarterBench(friction=FRICTION, friction_width=float(WIDTHS[-1]),
                               tire_contact="bilateral")  # fmt: skip
    default_box = lipschitz(smallest, None, samples=512, ascent_steps=100)
    return {"friction": FRICTION, "m_eff": m_eff, "tire": tire, "rows": rows,
            "slope_all": float(np.polyfit(np.log(WIDTHS), np.log(L), 1)[0]),
            "slope_friction_dominated": float(np.polyfit(np.log(WIDTHS[dom]), np.log(L[dom]), 1)[0]),
            "crossover_shares": cross,
            "crossover_analytic": FRICTION * float(base.m_u) / (m_eff * float(base.k_t)),
            "default_box_smallest": default_box}  # fmt: skip


def damper_part():
    m_s, m_u = 300.0, 40.0
    out = {"c_max": C_MAX, "skyhook": [], "factory": []}
    for w in SKYHOOK_WIDTHS:
        bench = jh.QuarterBench(damper_law="skyhook", c_max=C_MAX, control_width=w,
                                tire_contact="bilateral")  # fmt: skip
        # the peak is at body velocity 0 with |ṡ| large: a slab |z_s_dot| ≤ w² in the ±1 box
        r = lipschitz(bench, {"z_s_dot": [-w * w, w * w], "z_u_dot": [-1.0, 1.0]})
        line = (C_MAX - 1500.0) / (4 * w * w) * np.hypot(1 / m_s, 1 / m_u)  # |ṡ| = 1 m/s
        out["skyhook"].append({"width": w, **r, "line": line})
    for w in FACTORY_WIDTHS:
        bench = jh.QuarterBench(damper_law="factory", c_max=C_MAX, control_width=w,
                                tire_contact="bilateral")  # fmt: skip
        out["factory"].append({"width": w, **lipschitz(bench, rate_slab(w))})
    sky = np.array([r["L_x"] for r in out["skyhook"]])
    dom = np.array([r["terms"].get("suspension damper", 0) > 0.5 for r in out["skyhook"]])
    out["skyhook_slope"] = float(np.polyfit(np.log(np.array(SKYHOOK_WIDTHS)[dom]), np.log(sky[dom]), 1)[0])
    return out


def contact_part():
    return {"unilateral": lipschitz(jh.QuarterCar()),
            "bilateral": lipschitz(jh.QuarterCar(tire_contact="bilateral"))}


def car_part():
    p = tomllib.loads((resources.files("jaxhaul") / "presets" / "adaptive-car.toml").read_text())["params"]
    m_s = p["M_p"] * p["L2"] / (p["L1"] + p["L2"])  # front axle's static share of the body
    axle = dict(m_s=m_s, m_u=p["M1"], k_s=p["k_s1"], c_s=p["c_s1"], k_t=p["k_t1"], c_t=p["c_t1"])
    m_eff = damping_mass(m_s, p["M1"])
    out = {"axle": axle, "sign_width": SIGN_WIDTH, "preset_friction": float(jh.AdaptiveCar().friction_1),
           "m_eff": m_eff, "assumed_friction": CAR_FRICTION}  # fmt: skip
    out["preset"] = lipschitz(jh.QuarterBench(**axle, friction_width=SIGN_WIDTH),
                              rate_slab(SIGN_WIDTH))  # fmt: skip
    out["with_friction"] = lipschitz(
        jh.QuarterBench(**axle, friction=CAR_FRICTION, friction_width=SIGN_WIDTH),
        rate_slab(SIGN_WIDTH))  # fmt: skip
    out["friction_line"] = CAR_FRICTION / (m_eff * SIGN_WIDTH)
    out["friction_to_match_tire"] = out["preset"]["L_x"] * m_eff * SIGN_WIDTH
    # the car's other sign terms act on shaft speeds; at 5 m/s the wheels turn at v / r
    out["wheel_speed_in_widths_at_5mps"] = 5.0 / 0.31 / SIGN_WIDTH
    return out


def ride(p, settings=RIDE_SETTINGS):
    """(body_acc_rms [m/s²], tire_force_min [N], status, steps) of the bench on the 2 cm bump,
    p = (friction [N], c_s [N s/m], friction_width [m/s])."""
    car = jh.QuarterBench(friction=p[0], c_s=p[1], friction_width=p[2])
    sol = jh.simulate_ride(car, RIDE_ROAD, RIDE_SCENARIO, settings, throw=False)
    m = jh.ride_metrics(sol, car)
    return jnp.stack([m[k] for k in METRICS] + [sol.status.astype(float),
                                                 sol.num_steps.astype(float)])  # fmt: skip


FORWARD = jax.jit(jax.vmap(ride))  # one width per call: the lanes of a vmap share its steps


def central_differences(p0, w):
    """[step][parameter][output] central differences of `ride` at (P, c_s) = p0, both steps."""
    rows = [[p0[0] + s * hP * (j == 0), p0[1] + s * hc * (j == 1), w]
            for hP, hc in FD_STEPS for j in (0, 1) for s in (1, -1)]  # fmt: skip
    out = np.asarray(FORWARD(jnp.asarray(rows))).reshape(2, 2, 2, 4)  # step, parameter, sign, output
    return (out[:, :, 0] - out[:, :, 1]) / (2 * np.array(FD_STEPS))[:, :, None], out


def _designs(n, seed):
    return qmc.scale(qmc.Sobol(2, seed=seed).random(n), BOX_LO, BOX_HI)


def gradient_part():
    """AD (`evaluate_designs`) and central differences at (P, c_s) = (200 N, 1500 N s/m) per width."""
    center = np.array([[FRICTION, 1500.0, w] for w in WIDTHS])
    t0 = time.time()
    ad = {k: evaluate_designs(lambda p, i=i: ride(p)[i], center) for i, k in enumerate(METRICS)}
    t_ad = time.time() - t0
    fd, out = (np.stack(a) for a in zip(*[central_differences((FRICTION, 1500.0), w) for w in WIDTHS]))
    res = {"widths": WIDTHS.tolist(), "seconds_ad": t_ad, "values": {}, "ad": {}, "fd": {},
           "fd_steps": FD_STEPS, "steps": out[:, 0, 0, 0, 3].tolist(),
           "all_ok": bool(np.all(out[..., 2] == 0))}  # fmt: skip
    for i, k in enumerate(METRICS):
        res["values"][k] = ad[k][0].tolist()
        res["ad"][k] = ad[k][1][:, :2].tolist()  # d/dP, d/dc_s
        res["fd"][k] = fd[:, :, :, i].tolist()  # [width][step][P, c_s]
    return res


def bound_part(w):
    """The designer's bound over (P, c_s) at width `w`, checked at 64 independent points (not
    when the bound is vacuous: wider than 1e6 x the designs' spread), and central differences at
    the design with the largest AD gradient."""
    res = {}
    rows = np.column_stack([_designs(16, 0), np.full(16, w)])
    for i, k in enumerate(METRICS):
        values, grads = evaluate_designs(lambda p, i=i: ride(p)[i], rows)
        bound = metric_bound(None, rows[:, :2], BOX_LO, BOX_HI, safety=SAFETY,
                             evaluated=(values, grads[:, :2]))  # fmt: skip
        worst = int(np.argmax(bound.gradient_norms))
        fd, _ = central_differences(rows[worst, :2], w)
        res[f"{k}@{w:g}"] = entry = {
            **bound.report(), "gradient_norms": bound.gradient_norms.tolist(),
            "largest_gradient_design": rows[worst, :2].tolist(),
            "fd_gradient_norm_there": [float(np.linalg.norm(fd[j, :, i] * (BOX_HI - BOX_LO)))
                                       for j in range(2)]}  # fmt: skip
        if bound.upper - bound.lower > 1e6 * np.ptp(values):
            entry["check"] = "skipped: the bound is vacuous"
            continue
        metric = lambda p, i=i: ride(jnp.concatenate([p, jnp.full((1,), w)]))[i]  # noqa: E731
        check = check_bound(bound, metric, _designs(64, 1), BOX_LO, BOX_HI)
        entry.update({c: check[c] for c in ("points", "violations", "worst_excess", "holds")},
                     check_range=[float(check["values"].min()), float(check["values"].max())])
    return res


def implicit_part():
    p = jnp.asarray([[FRICTION, 1500.0, WIDTHS[-1]]])
    t0 = time.time()
    out = {k: evaluate_designs(lambda q, i=i: ride(q, IMPLICIT_SETTINGS)[i], p)[1][0, :2].tolist()
           for i, k in enumerate(METRICS)}
    return {"width": float(WIDTHS[-1]), "ad": out, "seconds": time.time() - t0}


def liftoff_part():
    lo, hi = np.array([1000.0, 1.5e4]), np.array([3000.0, 3.0e4])  # c_s, k_s: test_generalize's box
    road = jh.make_road(jh.CosineBump(0.10, 1.0, 2.0))
    scenario = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)

    def metric(p):
        car = jh.QuarterCar(c_s=p[0], k_s=p[1])
        return jh.ride_metrics(jh.simulate_ride(car, road, scenario), car)["liftoff_time"]

    designs = qmc.scale(qmc.Sobol(2, seed=0).random(16), lo, hi)
    bound = metric_bound(metric, designs, lo, hi, safety=SAFETY)
    check = check_bound(bound, metric, qmc.scale(qmc.Sobol(2, seed=1).random(64), lo, hi), lo, hi)
    return {**bound.report(), "max_gradient_norm": float(np.max(bound.gradient_norms)),
            **{c: check[c] for c in ("points", "violations", "worst_excess", "holds")},
            "check_range": [float(check["values"].min()), float(check["values"].max())],
            "designs_lifting_off": int(np.sum(bound.values > 0))}  # fmt: skip


def _fmt(x):
    return "inf" if x == float("inf") else f"{x:.3g}"


def table(r):
    """The measured numbers as markdown lines."""
    out = []
    if "friction" in r:
        f = r["friction"]
        out += [f"## 1. Dry friction P = {f['friction']:g} N (bilateral tire; tire spring alone: "
                f"L_x = {f['tire']['L_x']:.4g} 1/s), m_eff = {f['m_eff']:.3g} kg",
                "| v_f [m/s] | L_x [1/s] | P/(m_eff v_f) | friction share | tire share | "
                "Gronwall factor 1 s / 1 ms [s] | energy log-norm [1/s] |", "|---|---|---|---|---|---|---|"]
        for row in f["rows"]:
            t = row["terms"]
            out.append(f"| {row['width']:.3g} | {row['L_x']:.4g} | {row['friction_line']:.4g} | "
                       f"{t.get('suspension friction', 0):.3f} | {t.get('tire spring', 0):.3f} | "
                       f"{_fmt(row['gronwall_1s'])} / {_fmt(row['gronwall_1ms'])} | "
                       f"{row['energy_lognorm']:.2g} |")
        d = f["default_box_smallest"]
        out += [f"slope all widths {f['slope_all']:.3f}; friction-dominated {f['slope_friction_dominated']:.3f}; "
                f"crossover (shares) {f['crossover_shares']:.3g} m/s, analytic P m_u/(m_eff k_t) "
                f"{f['crossover_analytic']:.3g} m/s",
                f"default box (rates ±1 m/s, 512 samples, 100 ascent steps) at v_f = "
                f"{WIDTHS[-1]:g}: L_x lower {d['L_x']:.4g} (sampled {d['sampled']:.4g})",
                f"energy-norm sup ||dF/dP||, ||dF/dc_s|| at the smallest width: "
                f"{f['rows'][-1]['energy_Lp_P_cs'][0]:.3g}, {f['rows'][-1]['energy_Lp_P_cs'][1]:.3g}"
                f" (at v_f = 0.1: {f['rows'][0]['energy_Lp_P_cs'][0]:.3g}, "
                f"{f['rows'][0]['energy_Lp_P_cs'][1]:.3g})", ""]
    if "gradients" in r:
        g = r["gradients"]
        out += ["## 2. Metric gradients through the solver (AD) and central differences (FD, two steps)",
                "| v_f | metric | value | dm/dP AD | FD h=0.5 | FD h=2 | dm/dc_s AD | FD h=2.5 | FD h=10 |",
                "|---|---|---|---|---|---|---|---|---|"]
        for k in METRICS:
            for j, w in enumerate(g["widths"]):
                a, fd, v = g["ad"][k][j], g["fd"][k][j], g["values"][k][j]
                out.append(f"| {w:.3g} | {k} | {v:.6g} | {a[0]:.5g} | {fd[0][0]:.5g} | {fd[1][0]:.5g} "
                           f"| {a[1]:.5g} | {fd[0][1]:.5g} | {fd[1][1]:.5g} |")
        out += [f"steps per run: {', '.join(f'{s:.0f}' for s in g['steps'])}; all status 0: "
                f"{g['all_ok']}; AD of 5 widths x 2 metrics: {g['seconds_ad']:.0f} s", ""]
    if "bounds" in r:
        out += [f"16 Sobol designs, P in [{BOX_LO[0]:g}, {BOX_HI[0]:g}] N, c_s in [{BOX_LO[1]:g}, "
                f"{BOX_HI[1]:g}] N s/m, safety {SAFETY:g}",
                "| bound (metric@v_f) | L | consistent | violations | worst excess | bound [lower, upper] "
                "| 64 points range | largest AD gradient norm, FD there (two steps) |",
                "|---|---|---|---|---|---|---|---|"]
        for name, b in r["bounds"].items():
            fdn = ", ".join(f"{v:.4g}" for v in b["fd_gradient_norm_there"])
            if "points" in b:
                check = (f"{b['violations']}/{b['points']} | {b['worst_excess']:.3g} | [{b['lower']:.4g}, "
                         f"{b['upper']:.4g}] | [{b['check_range'][0]:.4g}, {b['check_range'][1]:.4g}]")
            else:
                check = f"{b['check']} | | [{b['lower']:.4g}, {b['upper']:.4g}] |"
            out.append(f"| {name} | {b['lipschitz']:.4g} | {b['consistent']} | {check} | "
                       f"{max(b['gradient_norms']):.4g}; {fdn} |")
        out.append("")
    if "implicit" in r:
        m = r["implicit"]
        out += [f"Kvaerno5 AD at v_f = {m['width']:g}: " + ", ".join(
            f"{k}: dP {v[0]:.5g}, dc_s {v[1]:.5g}" for k, v in m["ad"].items()) + f" ({m['seconds']:.0f} s)", ""]
    if "contact" in r:
        c = r["contact"]
        out += ["## 3. Unilateral contact",
                f"L_x quarter car: unilateral {c['unilateral']['L_x']:.6g}, bilateral "
                f"{c['bilateral']['L_x']:.6g} ({c['bilateral']['method'][:5]})"]
    if "liftoff" in r:
        lo = r["liftoff"]
        out += [f"liftoff_time bound (10 cm bump, 16 designs, {lo['designs_lifting_off']} lift off): "
                f"L = {lo['lipschitz']:.3g}, consistent {lo['consistent']}, violations "
                f"{lo['violations']}/{lo['points']}, worst excess {lo['worst_excess']:.3g} s, "
                f"64 points range [{lo['check_range'][0]:.3g}, {lo['check_range'][1]:.3g}] s", ""]
    if "damper" in r:
        d = r["damper"]
        out += [f"## 4. Adaptive damper (c_s 1500, c_max {d['c_max']:g} N s/m, bilateral tire)",
                "| law | control_width [m/s] | L_x [1/s] | (c_max - c_s)/(4 w²) ‖(1/m_s, 1/m_u)‖ | damper share |",
                "|---|---|---|---|---|"]
        for law in ("skyhook", "factory"):
            for row in d[law]:
                out.append(f"| {law} | {row['width']:.3g} | {row['L_x']:.4g} | "
                           f"{row.get('line', float('nan')):.4g} | "
                           f"{row['terms'].get('suspension damper', 0):.3f} |")
        out += [f"skyhook slope (damper-dominated widths) {d['skyhook_slope']:.3f}", ""]
    if "car" in r:
        c = r["car"]
        out += ["## 5. Seed-002 car, front axle as a quarter bench",
                f"axle {', '.join(f'{k}={v:.4g}' for k, v in c['axle'].items())}; sign width "
                f"{c['sign_width']:g} m/s; preset friction {c['preset_friction']:g} N; m_eff {c['m_eff']:.3g} kg",
                f"L_x preset (no friction) {c['preset']['L_x']:.4g} 1/s; with P = {c['assumed_friction']:g} N: "
                f"{c['with_friction']['L_x']:.4g} (friction share "
                f"{c['with_friction']['terms'].get('suspension friction', 0):.3f}; P/(m_eff v_f) = "
                f"{c['friction_line']:.4g}); friction matching the tire: {c['friction_to_match_tire']:.4g} N; "
                f"wheel speed at 5 m/s = {c['wheel_speed_in_widths_at_5mps']:.3g} sign widths", ""]
    return out


def friction_figure(r, path):
    import matplotlib.pyplot as plt

    f = r["friction"]
    w = np.array([row["width"] for row in f["rows"]])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    ax.loglog(w, [row["L_x"] for row in f["rows"]], "o-", label=f"L_x, dry friction P = {f['friction']:g} N")
    grid = np.geomspace(w.min(), w.max(), 50)
    ax.loglog(grid, f["friction"] / (f["m_eff"] * grid), "k--", lw=1,
              label=f"P / (m v_f), m = {f['m_eff']:.3g} kg")  # fmt: skip
    ax.axhline(f["tire"]["L_x"], color="gray", lw=1, label=f"tire spring alone ({f['tire']['L_x']:.3g})")
    ax.loglog([w[-1]], [f["default_box_smallest"]["L_x"]], "kx", ms=8,
              label="friction, default box (rates ±1 m/s, 512 samples)")  # fmt: skip
    if "damper" in r:
        d = r["damper"]
        sw = np.array([row["width"] for row in d["skyhook"]])
        ax.loglog(sw, [row["L_x"] for row in d["skyhook"]], "s-", label="L_x, skyhook vs control_width")
        ax.loglog(sw, [row["line"] for row in d["skyhook"]], "C1:", lw=1, label="Δc / (4 w²) ‖(1/m_s, 1/m_u)‖")
        ax.loglog([row["width"] for row in d["factory"]], [row["L_x"] for row in d["factory"]], "^",
                  label="L_x, factory law vs control_width")  # fmt: skip
    ax.set_xlabel("smoothing width [m/s]")
    ax.set_ylabel("L_x = sup ||dF/dx||₂ [1/s]")
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(True, which="both", lw=0.3)
    for name in ("suspension friction", "tire spring", "suspension spring", "suspension damper"):
        bx.semilogx(w, [row["terms"].get(name, 0) for row in f["rows"]], "o-", label=name)
    bx.axvline(f["crossover_shares"], color="gray", lw=1, ls=":")
    bx.set_xlabel("friction width v_f [m/s]")
    bx.set_ylabel("share of ||dF/dx|| at the maximiser")
    bx.legend(fontsize=7)
    bx.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def gradient_figure(r, path):
    import matplotlib.pyplot as plt

    g = r["gradients"]
    w = np.array(g["widths"])
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, k in enumerate(METRICS):
        for j, (pname, style) in enumerate((("P", "-"), ("c_s", "--"))):
            fd = np.array([g["fd"][k][n][0][j] for n in range(len(w))])
            ad = np.array([g["ad"][k][n][j] for n in range(len(w))])
            ax.loglog(w, np.abs(fd / fd[0]), f"C{2 * i + j}{style}", label=f"|∂{k}/∂{pname}|, FD")
            ax.loglog(w, np.abs(ad / fd[0]), f"C{2 * i + j}o", mfc="none", label="|AD| (Tsit5)")
            if "implicit" in r:
                ax.loglog([r["implicit"]["width"]], [abs(r["implicit"]["ad"][k][j] / fd[0])],
                          f"C{2 * i + j}+", ms=9, label="AD (Kvaerno5)")  # fmt: skip
    if "friction" in r:
        L = np.array([row["L_x"] for row in r["friction"]["rows"]])
        ax.loglog(w, L / L[0], "k:", label="L_x (for comparison)")
    ax.set_xlabel("friction width v_f [m/s]")
    ax.set_ylabel("relative to its FD value at v_f = 0.1 m/s")
    ax.legend(fontsize=6, ncol=2)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


PARTS = {"friction": {"friction": friction_part},
         "switches": {"contact": contact_part, "damper": damper_part, "car": car_part},
         "gradients": {"gradients": gradient_part},
         "bounds_wide": {"bounds": lambda: bound_part(BOUND_WIDTHS[0])},
         "bounds_narrow": {"bounds": lambda: bound_part(BOUND_WIDTHS[1])},
         "liftoff": {"liftoff": liftoff_part}}  # fmt: skip


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/04"))
    ap.add_argument("--part", choices=(*PARTS, "all", "report"), default="all",
                    help="what to compute (report: nothing, rebuild the table and figures)")
    ap.add_argument("--implicit", action="store_true", help="Kvaerno5 gradient at the smallest width")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for part, fns in PARTS.items():
        if args.part not in (part, "all"):
            continue
        res = {}
        for name, fn in fns.items():
            t0 = time.time()
            res[name] = fn()
            print(f"{name}: {time.time() - t0:.0f} s", flush=True)
        (args.out / f"{part}.json").write_text(json.dumps(res, indent=1))
    if args.implicit:
        (args.out / "implicit.json").write_text(json.dumps({"implicit": implicit_part()}, indent=1))
    r = {}
    for part in (*PARTS, "implicit"):
        if (args.out / f"{part}.json").exists():
            for key, value in json.loads((args.out / f"{part}.json").read_text()).items():
                r[key] = {**r.get(key, {}), **value} if key == "bounds" else value
    (args.out / "summary.json").write_text(json.dumps(r, indent=1))
    print("\n".join(table(r)))
    if "friction" in r:
        friction_figure(r, args.out / "lipschitz_friction_width.png")
    if "gradients" in r:
        gradient_figure(r, args.out / "lipschitz_metric_gradients.png")


if __name__ == "__main__":
    main()
