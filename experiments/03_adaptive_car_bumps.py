"""Seed 002 on the full car: does an adaptive suspension do what the paper claims over single bumps?

The paper's claim (../shared/spec/models-adaptive-car.md): with an adaptive suspension, compared
with the standard suspension, (a) wheel separation disappears over the whole speed range, (b) body
vertical acceleration falls by more than 2x, (c) body vibration amplitude falls by more than 2x.
This script checks it on the whole car (model `adaptive-car`, `AdaptiveCar`, docs/adaptive_car.md:
pitch-plane saloon, drivetrain, unilateral tires) driving over standard single irregularities.

1. Irregularities (`jh.CosineBump`, h = H/2 (1 − cos(2π (x − x_0)/ℓ)) on [x_0, x_0 + ℓ]):
   - "bump": H = +0.05 m, ℓ = 0.5 m: a short, sharp obstacle of speed-bump / kerb-edge size,
     the usual single test input for ride and wheel-hop (at 5-30 m/s it is crossed in
     0.1-0.017 s, a pulse that reaches the wheel-hop band, about 11 Hz here).
   - "dip": H = −0.05 m, ℓ = 1.0 m: a pothole of the same depth, longer (0.2-0.03 s), the
     input that unloads the wheel first, so the one most likely to separate it.
   Both start at x_0 = 3.0 m. The car starts at X = 0 (body centre of mass) in static
   equilibrium, so the front wheel (at X + L1 = 1.05 m) reaches the irregularity after 1.95 m
   and the rear one (at X − L2) after 4.66 m: at 5 m/s the rear wheel leaves the dip at about
   1.15 s, which leaves at least 0.85 s of the default 2 s run for the body to settle.
   Speeds: --speeds points (default 8) evenly spaced over [--v-min, --v-max] = [5, 30] m/s; each
   run starts rolling at that speed with a constant throttle of 0.1 (`THROTTLE`), so the speed
   drifts a little over the run (reported: the end-of-run speed change).
2. Designs. Standard: `AdaptiveCar()` defaults (passive, c_s1 = 4000, c_s2 = 3600 N s/m).
   Adaptive: for each damper law in --laws (default skyhook, groundhook, factory), a 2 x 2 grid,
   c_s = {0.3, 0.6} x the standard's (the soft end) and c_max = {2, 3} x the standard's (the
   hard end), front and rear scaled alike, control_width 0.05 m/s, all else as the standard.
   Per irregularity and law the member with the least
       J = mean_v body_acc_peak / body_acc_peak_std + 10 * mean_v liftoff_time / duration
   is selected (a design that separates is penalised). This is a selection from a small sweep,
   not a gradient tuning (the bench experiment 02_adaptive_bench.py tunes by gradient): the
   "optimal choice of parameters" of the claim is approximated only by the grid's best member.
   Failed runs (status != 0, e.g. max_steps reached) are flagged, listed in the summary and
   excluded from J and from the verdicts; a member with fewer failed runs is preferred over
   any J (failures are never dropped silently).
3. Metrics per run (`ride_metrics`, over the saved samples): liftoff_time [s] (any tire with
   F ≤ 0), tire_force_ratio_min (min F / F_static, 0 when a wheel separates), body_acc_peak
   [m/s²] (body CoG vertical acceleration), suspension_travel_max [m] (max |s − s_static| over
   both axles), and computed here the body vibration amplitude max |Z(t) − Z(0)| [m] and the
   pitch amplitude max |θ(t) − θ(0)| [rad]. Ratios standard / adaptive per speed.
   Verdicts per irregularity and law: (a) holds if the selected design's liftoff_time is 0 at
   every speed (the speeds where the standard separates are counted beside); (b) and (c) hold if
   the ratio standard / adaptive of body_acc_peak (b), of the body displacement amplitude (c) is
   ≥ 2 at every speed. The min and max ratio over speeds are stated either way.

Resolution: every metric is over the saved samples. Against --save-every 0.001 (standard and
skyhook c_s x0.3, x0.6 with c_max x2, at 5 and 30 m/s, both irregularities) the default 0.005 s
gives lift-off times within 0.002 s, body displacement and suspension travel within 1 %, but
under-reads the body acceleration peak at 30 m/s by up to 18 % (the 0.5 m bump is crossed in
0.017 s); at 5 m/s within 2 %. No verdict changed: the acceleration ratios stayed below 1.2.

Usage:
    .venv/bin/python experiments/03_adaptive_car_bumps.py [--out DIR] [--speeds N] [--v-min V]
        [--v-max V] [--duration S] [--save-every S] [--laws skyhook groundhook factory]

Writes DIR (default out/03_adaptive_car_bumps)/summary.md (settings, the selected designs and
their parameters, the grid's objectives, the tables, the verdicts), DIR/results.json (every run
of every design) and one figure per irregularity, DIR/<irregularity>.png (body acceleration peak,
lift-off time, body displacement amplitude and suspension travel against speed).
Default settings take about 55 s on a 2-core CPU (JIT compilation included: one compilation
per damper law, about 12 s each; a compiled design over 8 speeds takes 0.1-0.2 s).
"""

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from matplotlib.figure import Figure

import jaxhaul as jh  # float64 on import
from jaxhaul import AdaptiveCar, ride_metrics, simulate_car_ride

ADAPTIVE = ("skyhook", "groundhook", "factory")
STANDARD = AdaptiveCar()  # passive, c_s1 = 4000, c_s2 = 3600 N s/m
IRREGULARITIES = {  # name: (height [m], length [m], start [m])
    "bump": (0.05, 0.5, 3.0),
    "dip": (-0.05, 1.0, 3.0),
}
SOFT = (0.3, 0.6)  # c_s factors (the adaptive damper's soft end) x the standard's
HARD = (2.0, 3.0)  # c_max factors x the standard's c_s
CONTROL_WIDTH = 0.05  # [m/s]
THROTTLE = 0.1  # constant; the car rolls from the scenario speed and slows a little
W_SEP = 10.0  # weight of the lift-off term in the selection objective
SETTINGS = jh.SolverSettings(max_steps=400_000)  # rtol 1e-8 (the default)
METRICS = ("liftoff_time", "tire_force_ratio_min", "body_acc_peak", "body_acc_rms",
           "suspension_travel_max", "separated_time_r0", "liftoff_onset", "tire_force_min",
           "energy_dissipated")  # fmt: skip
COLORS = {"standard": "k", "skyhook": "C0", "groundhook": "C1", "factory": "C2"}


# ---------------------------------------------------------------- runs

def make_design(law, soft, hard):
    s1, s2 = STANDARD.c_s1.item(), STANDARD.c_s2.item()
    return dataclasses.replace(STANDARD, damper_law=law, c_s1=soft * s1, c_s2=soft * s2,
                               c_max1=hard * s1, c_max2=hard * s2,
                               control_width=CONTROL_WIDTH)  # fmt: skip


def design_params(car):
    return {k: getattr(car, k).item() for k in ("c_s1", "c_s2", "c_max1", "c_max2",
                                                "control_width")}  # fmt: skip


@eqx.filter_jit
def run_speeds(car, road, speeds, duration, save_every):
    """The car over `road` from each of `speeds` [m/s] (vmapped): the scalar metrics per speed.
    `duration`, `save_every` are Python floats (static); one compilation per damper law."""

    def one(v):
        scenario = jh.Scenario(speed=v, duration=duration, save_every=save_every,
                               throttle=THROTTLE)  # fmt: skip
        sol = simulate_car_ride(car, road, scenario, SETTINGS)
        m = ride_metrics(sol, car)
        out = {k: m[k] for k in METRICS}
        out["body_disp_amplitude"] = jnp.max(jnp.abs(sol.q[:, 1] - sol.q[0, 1]))
        out["pitch_amplitude"] = jnp.max(jnp.abs(sol.q[:, 2] - sol.q[0, 2]))
        out["speed_end"] = sol.qd[-1, 0]
        out["status"] = sol.status
        out["num_steps"] = sol.num_steps
        return out

    return eqx.filter_vmap(one)(speeds)


def evaluate(car, road, speeds, args):
    t0 = time.perf_counter()
    r = run_speeds(car, road, jnp.asarray(speeds), float(args.duration), float(args.save_every))
    r = jax.tree_util.tree_map(np.asarray, jax.block_until_ready(r))
    r = {k: v.tolist() for k, v in r.items()}
    r["ok"] = [s == 0 for s in r["status"]]
    r["wall_s"] = time.perf_counter() - t0
    return r


def _good(run, key):
    """The metric per speed, NaN where the run failed."""
    return np.where(np.asarray(run["ok"]), np.asarray(run[key], dtype=float), np.nan)


def objective(run, std, duration):
    """(n_failed, J) of a design: J over the speeds where it and the standard ran."""
    ok = np.asarray(run["ok"]) & np.asarray(std["ok"])
    if not ok.any():
        return int((~np.asarray(run["ok"])).sum()), math.inf
    acc = np.asarray(run["body_acc_peak"])[ok] / np.asarray(std["body_acc_peak"])[ok]
    lift = np.asarray(run["liftoff_time"])[ok] / duration
    return int((~np.asarray(run["ok"])).sum()), float(acc.mean() + W_SEP * lift.mean())


# ---------------------------------------------------------------- verdicts

def verdict(name, law, sel, std, speeds):
    """Verdict lines and flags on (a), (b), (c) for one irregularity and one law's design."""
    ok = np.asarray(sel["ok"]) & np.asarray(std["ok"])
    excluded = [f"{v:.2f}" for v, o in zip(speeds, ok) if not o]
    note = f" (failed runs excluded at {', '.join(excluded)} m/s)" if excluded else ""
    v = np.asarray(speeds)[ok]
    lift_a = np.asarray(sel["liftoff_time"])[ok]
    lift_s = np.asarray(std["liftoff_time"])[ok]
    acc_r = np.asarray(std["body_acc_peak"])[ok] / np.asarray(sel["body_acc_peak"])[ok]
    disp_r = (np.asarray(std["body_disp_amplitude"])[ok]
              / np.asarray(sel["body_disp_amplitude"])[ok])  # fmt: skip
    if not ok.any():
        return [f"- {name}, {law}: no speed ran for both designs; no verdict."], {}
    std_sep = lift_s > 0
    a = bool(np.all(lift_a == 0))
    removed = int(np.sum(std_sep & (lift_a == 0)))
    b, c = bool(np.all(acc_r >= 2)), bool(np.all(disp_r >= 2))

    def yes(x):
        return "HOLDS" if x else "does NOT hold"

    sep = lift_a > 0
    sep_speeds = ("all speeds" if sep.all() else
                  (", ".join(f"{x:.2f}" for x in v[sep]) + " m/s") if sep.any() else "no speed")
    vacuous = "" if std_sep.any() else " (the standard never separates: (a) is vacuous here)"
    lines = [
        f"- **{name}, {law}** (a) separation disappears: {yes(a)}. Standard separates at "
        f"{int(std_sep.sum())} of {v.size} speeds "
        f"(liftoff {lift_s.min():.3f}-{lift_s.max():.3f} s); "
        f"{law} separates at {int((lift_a > 0).sum())} (at {sep_speeds}; liftoff "
        f"{lift_a.min():.3f}-{lift_a.max():.3f} s) and removes it at {removed} of the standard's "
        f"{int(std_sep.sum())}{note}{vacuous}.",
        f"- **{name}, {law}** (b) body acceleration falls > 2x: {yes(b)}. Ratio standard/{law} of "
        f"body_acc_peak {acc_r.min():.2f}-{acc_r.max():.2f} over speeds (at least 2 at "
        f"{int((acc_r >= 2).sum())} of {v.size}).",
        f"- **{name}, {law}** (c) body vibration amplitude falls > 2x: {yes(c)}. Ratio "
        f"standard/{law} of max|Z − Z0| {disp_r.min():.2f}-{disp_r.max():.2f} over speeds (at "
        f"least 2 at {int((disp_r >= 2).sum())} of {v.size}).",
    ]
    flags = {"a": a, "b": b, "c": c, "acc_ratio_min": float(acc_r.min()),
             "acc_ratio_max": float(acc_r.max()), "disp_ratio_min": float(disp_r.min()),
             "disp_ratio_max": float(disp_r.max()), "std_separating_speeds": int(std_sep.sum()),
             "design_separating_speeds": int((lift_a > 0).sum()),
             "separation_removed_at": removed, "speeds_compared": int(v.size),
             "excluded_speeds": excluded}  # fmt: skip
    return lines, flags


# ---------------------------------------------------------------- report

def _f(x, fmt):
    return "—" if x is None or not np.isfinite(x) else format(x, fmt)


def speed_table(speeds, std, selected):
    head = ("| v [m/s] | design | status | liftoff [s] | F_min/F_static | body acc peak [m/s²] | "
            "body disp amp [mm] | pitch amp [mrad] | susp. travel max [mm] | acc ratio std/ad | "
            "disp ratio std/ad | Δv [m/s] |")
    rows = [head, "|" + "---|" * 12]
    for i, v in enumerate(speeds):
        for label, r in (("standard", std), *selected.items()):
            ok = r["ok"][i]
            if label == "standard" or not (ok and std["ok"][i]):
                ar = dr = "—"
            else:
                ar = f"{std['body_acc_peak'][i] / r['body_acc_peak'][i]:.2f}"
                dr = f"{std['body_disp_amplitude'][i] / r['body_disp_amplitude'][i]:.2f}"
            if not ok:
                rows.append(f"| {v:.2f} | {label} | FAILED ({r['status'][i]}) |" + " — |" * 9)
                continue
            rows.append(
                f"| {v:.2f} | {label} | ok | {r['liftoff_time'][i]:.3f} | "
                f"{r['tire_force_ratio_min'][i]:.3f} | {r['body_acc_peak'][i]:.2f} | "
                f"{r['body_disp_amplitude'][i] * 1e3:.2f} | {r['pitch_amplitude'][i] * 1e3:.2f} | "
                f"{r['suspension_travel_max'][i] * 1e3:.1f} | {ar} | {dr} | "
                f"{r['speed_end'][i] - v:+.3f} |")
    return rows


def grid_table(members):
    rows = ["| law | c_s factor | c_max factor | c_s1, c_s2 [N s/m] | c_max1, c_max2 [N s/m] | "
            "J | failed runs | selected |", "|" + "---|" * 8]
    for m in members:
        p = m["params"]
        rows.append(f"| {m['law']} | {m['soft']:g} | {m['hard']:g} | {p['c_s1']:.0f}, "
                    f"{p['c_s2']:.0f} | {p['c_max1']:.0f}, {p['c_max2']:.0f} | "
                    f"{_f(m['objective'], '.4f')} | {m['n_failed']} | "
                    f"{'**yes**' if m['selected'] else ''} |")  # fmt: skip
    return rows


def figure(path, name, speeds, std, selected, labels):
    panels = (("body_acc_peak", 1.0, "body acceleration peak [m/s²]"),
              ("liftoff_time", 1.0, "lift-off time (any wheel) [s]"),
              ("body_disp_amplitude", 1e3, "body displacement amplitude max|Z−Z0| [mm]"),
              ("suspension_travel_max", 1e3,
               "suspension travel max |s−s_static| [mm]"))  # fmt: skip
    fig = Figure(figsize=(11, 8), layout="constrained")
    h, ell, x0 = IRREGULARITIES[name]
    fig.suptitle(f"adaptive-car over the {name}: H = {h * 1e3:+.0f} mm, ℓ = {ell:g} m "
                 f"(standard vs each law's selected design)")  # fmt: skip
    for i, (key, scale, ylabel) in enumerate(panels):
        ax = fig.add_subplot(2, 2, i + 1)
        ax.plot(speeds, _good(std, key) * scale, "-o", color="k", ms=4, label="standard")
        for law, r in selected.items():
            ax.plot(speeds, _good(r, key) * scale, "-o", color=COLORS[law], ms=4,
                    label=labels[law])  # fmt: skip
        ax.set(xlabel="speed [m/s]", ylabel=ylabel)
        ax.grid(True, alpha=0.3)
        if i == 0:
            ax.legend(fontsize=8)
    fig.savefig(path, dpi=120)
    return path


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.ndarray, jax.Array)):
        return _jsonable(np.asarray(x).tolist())
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return _jsonable(x.item())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _label(law, p):
    return f"{law} (c_s1 {p['c_s1']:.0f}, c_max1 {p['c_max1']:.0f})"


# ---------------------------------------------------------------- main

def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/03_adaptive_car_bumps"))
    ap.add_argument("--speeds", type=int, default=8, help="number of speeds")
    ap.add_argument("--v-min", type=float, default=5.0, help="lowest speed [m/s]")
    ap.add_argument("--v-max", type=float, default=30.0, help="highest speed [m/s]")
    ap.add_argument("--duration", type=float, default=2.0, help="run duration [s]")
    ap.add_argument("--save-every", type=float, default=0.005, help="save interval [s]")
    ap.add_argument("--laws", nargs="+", default=list(ADAPTIVE), choices=ADAPTIVE)
    args = ap.parse_args()
    t_start = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    speeds = np.linspace(args.v_min, args.v_max, args.speeds)
    laws = list(args.laws)

    def elapsed():
        return f"{time.perf_counter() - t_start:.1f} s"

    results = {"settings": {**{k: (str(v) if isinstance(v, Path) else v)
                               for k, v in vars(args).items()},
                            "speeds_m_s": speeds, "throttle": THROTTLE, "w_sep": W_SEP,
                            "soft_factors": SOFT, "hard_factors": HARD,
                            "control_width": CONTROL_WIDTH, "rtol": SETTINGS.rtol,
                            "atol": SETTINGS.atol, "max_steps": SETTINGS.max_steps,
                            "irregularities": {k: {"height_m": h, "length_m": ell,
                                                   "position_m": x0}
                                               for k, (h, ell, x0) in IRREGULARITIES.items()},
                            "standard": design_params(STANDARD)},
               "irregularities": {}}  # fmt: skip
    print(f"speeds {np.round(speeds, 2).tolist()} m/s; {args.duration:g} s runs saved every "
          f"{args.save_every:g} s; laws {', '.join(laws)}", flush=True)  # fmt: skip

    failures, verdict_lines, all_flags = [], {}, {}
    for name, (h, ell, x0) in IRREGULARITIES.items():
        print(f"\n=== {name}: H = {h * 1e3:+.0f} mm, length {ell:g} m at {x0:g} m ===", flush=True)
        road = jh.make_road(jh.CosineBump(h, ell, x0))
        std = evaluate(STANDARD, road, speeds, args)
        print(f"  standard: liftoff {np.round(std['liftoff_time'], 3).tolist()} s, acc peak "
              f"{np.round(std['body_acc_peak'], 2).tolist()} m/s² ({std['wall_s']:.1f} s; "
              f"total {elapsed()})", flush=True)  # fmt: skip
        failures += [(name, "standard", v, s) for v, s, o in
                     zip(speeds, std["status"], std["ok"]) if not o]  # fmt: skip
        members = []
        for law in laws:
            for soft in SOFT:
                for hard in HARD:
                    car = make_design(law, soft, hard)
                    r = evaluate(car, road, speeds, args)
                    n_failed, j = objective(r, std, args.duration)
                    members.append({"law": law, "soft": soft, "hard": hard,
                                    "params": design_params(car), "objective": j,
                                    "n_failed": n_failed, "selected": False,
                                    "runs": r})  # fmt: skip
                    failures += [(name, f"{law} x{soft:g}/x{hard:g}", v, s) for v, s, o in
                                 zip(speeds, r["status"], r["ok"]) if not o]  # fmt: skip
                    print(f"  {law:10s} c_s x{soft:g} c_max x{hard:g}: J = {j:.4f}, failed "
                          f"{n_failed}, liftoff max {max(r['liftoff_time']):.3f} s "
                          f"({r['wall_s']:.1f} s; total {elapsed()})", flush=True)  # fmt: skip
        selected, labels = {}, {}
        for law in laws:
            mine = [m for m in members if m["law"] == law]
            best = min(mine, key=lambda m: (m["n_failed"], m["objective"]))
            best["selected"] = True
            selected[law] = best["runs"]
            labels[law] = _label(law, best["params"])
            print(f"  selected {labels[law]}: J = {best['objective']:.4f}", flush=True)
        lines, flags = [], {}
        for law in laws:
            ls, fl = verdict(name, law, selected[law], std, speeds)
            lines += ls
            flags[law] = fl
        any_line = "- **{}, any law**: (a) {}; (b) {}; (c) {}; all three by one law: {}.".format(
            name, *(", ".join(l for l in laws if flags[l].get(k)) or "none"
                    for k in ("a", "b", "c")),
            ", ".join(l for l in laws if all(flags[l].get(k) for k in "abc")) or "none")
        lines.append(any_line)
        verdict_lines[name], all_flags[name] = lines, flags
        print("\n".join(lines), flush=True)
        fig = figure(args.out / f"{name}.png", name, speeds, std, selected, labels)
        results["irregularities"][name] = {
            "height_m": h, "length_m": ell, "position_m": x0, "standard": std,
            "members": members, "selected": {law: {"label": labels[law], "params": next(
                m["params"] for m in members if m["law"] == law and m["selected"])}
                for law in laws},
            "verdicts": flags, "verdict_lines": lines, "figure": str(fig)}  # fmt: skip

    wall = time.perf_counter() - t_start
    results["wall_s"] = wall
    results["failed_runs"] = [{"irregularity": n, "design": d, "speed": v, "status": s}
                              for n, d, v, s in failures]  # fmt: skip

    # the report
    sp = results["settings"]["standard"]
    L = ["# Seed 002 on the full car: adaptive suspension vs the standard over single bumps", ""]
    L += [
        "Claim (../shared/spec/models-adaptive-car.md): with an adaptive suspension, compared "
        "with the standard one, (a) wheel separation disappears over the whole speed range, (b) "
        "body vertical acceleration falls by more than 2x, (c) body vibration amplitude falls by "
        "more than 2x.", "",
        "## What was run", "",
        "- Car: `AdaptiveCar()` (model `adaptive-car`). Standard: passive, "
        f"c_s1 = {sp['c_s1']:.0f}, "
        f"c_s2 = {sp['c_s2']:.0f} N s/m; k_s1 = 5e4, k_s2 = 4.4e4 N/m; k_t = 4.6e5 N/m, "
        "c_t = 200 N s/m; M_p = 1350, M1 = 90, M2 = 80 kg; L1 = 1.05, L2 = 1.66 m.",
        "- Irregularities (`jh.CosineBump`, start 3.0 m; the front wheel starts at 1.05 m): "
        + "; ".join(f"{k} H = {hh * 1e3:+.0f} mm, ℓ = {ll:g} m"
                    for k, (hh, ll, _) in IRREGULARITIES.items()) + ".",
        f"- Speeds: {', '.join(f'{v:.2f}' for v in speeds)} m/s (initial; constant throttle "
        f"{THROTTLE:g}, Δv in the tables is the end-of-run change). Runs {args.duration:g} s, "
        f"saved every {args.save_every:g} s; rtol {SETTINGS.rtol:g}, atol {SETTINGS.atol:g}, "
        f"max_steps {SETTINGS.max_steps}.",
        f"- Adaptive designs: laws {', '.join(laws)}; per law the 2 x 2 grid c_s = "
        f"{{{', '.join(f'{s:g}' for s in SOFT)}}} x standard, c_max = "
        f"{{{', '.join(f'{s:g}' for s in HARD)}}} x standard (front and rear alike), "
        f"control_width {CONTROL_WIDTH:g} m/s. Selection per irregularity and law (a sweep, not "
        f"gradient tuning): least J = mean_v acc_peak/acc_peak_std + {W_SEP:g} mean_v "
        "liftoff_time/duration, fewest failed runs first.",
        "- Verdicts: (a) the selected design's liftoff_time (any tire F ≤ 0) is 0 at every "
        "speed; (b), (c) the ratio standard/adaptive of body_acc_peak, of max|Z − Z0| is ≥ 2 at "
        "every speed. Failed runs are excluded and listed.",
        "- Resolution: metrics are over the saved samples; at 0.005 s the body acceleration peak "
        "at 30 m/s is under-read by up to about 18 % (see the script's docstring; "
        "--save-every 0.001 resolves it).",
        f"- Wall time: {wall:.0f} s on this machine ({len(failures)} failed runs).", "",
        "## Verdicts", "",
    ]
    for name in IRREGULARITIES:
        L += verdict_lines[name]
    L += ["", "## Failed runs", ""]
    L += ([f"- {n}, {d}, {v:.2f} m/s: status {s}" for n, d, v, s in failures]
          or ["None: every run returned status 0."])  # fmt: skip
    for name, block in results["irregularities"].items():
        h, ell, _ = IRREGULARITIES[name]
        sel = {law: next(m["runs"] for m in block["members"] if m["law"] == law and m["selected"])
               for law in laws}  # fmt: skip
        L += ["", f"## {name}: H = {h * 1e3:+.0f} mm, ℓ = {ell:g} m", "",
              f"![{name}]({name}.png)", "", "### The grid and the selected designs", ""]
        L += grid_table(block["members"])
        L += ["", "### Per speed (standard and each law's selected design)", ""]
        L += speed_table(speeds, block["standard"], sel)
    (args.out / "summary.md").write_text("\n".join(L) + "\n")
    (args.out / "results.json").write_text(json.dumps(_jsonable(results), indent=1))
    figs = ", ".join(f"{n}.png" for n in IRREGULARITIES)
    print(f"\nwrote {args.out}/summary.md, results.json, {figs} ({wall:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
