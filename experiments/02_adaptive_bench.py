"""Seed 002 on the bench: does a tuned adaptive suspension do what the paper claims?

The paper's claim (../shared/spec/models-adaptive-car.md): with an optimal choice of adaptive
suspension parameters, compared with the standard suspension, (a) wheel separation disappears over
the whole frequency range, (b) body vertical acceleration falls by more than 2x, (c) body
vibration amplitude falls by more than 2x. This script checks it on the bench stand
(`quarter-bench`, docs/bench.md): a passenger-car corner on a support moving h = A sin(2π f t).

1. The standard suspension: `QuarterBench()` defaults (passive, c_s = 1500 N s/m), swept over
   log-spaced frequencies (0.5-20 Hz) with `bench_sweep`, at each amplitude A [m].
2. Gradient-based tuning (optax Adam, jax.grad through a vmap of `bench_run` over training
   frequencies) of the damper laws "skyhook", "groundhook", "factory" (c_s, c_max,
   control_width) and, as a control, "passive" (c_s alone); friction = 0. Parameters are
   bounded by a logistic map of unconstrained values (log scale for c_s and the width):
   c_s in [200, 6000] N s/m, c_max in [c_s, 10000] N s/m, control_width in [0.005, 0.5] m/s
   (and k_s in [1e4, 4e4] N/m with --tune-spring). The objective, per amplitude:
       J = mean_f acc(f) / acc_std(f)                                  (body acceleration)
           + w_sep    * mean_f relu(margin_target - force_margin(f))   (separation)
           + w_travel * relu(max_f travel(f) / (travel_limit * travel_std) - 1)
           [+ w_disp  * mean_f disp(f) / disp_std(f)]                  (optional, default off)
   with travel_std the standard's max travel over the sweep of step 1. The best iterate is kept.
3. Evaluation on a denser held-out frequency grid (`bench_sweep`, 5 periods x 200 samples,
   settling for the design's `bench_settle_time`) of the standard, the tuned designs and two
   references at the tuning box's corner, not tuned (skyhook and groundhook with c_s = 200,
   c_max = 10000 N s/m, widths 0.01 and 0.05 m/s: the soft-minimum, hard-maximum regime): onset,
   separated fraction, body acceleration and displacement amplitudes [m/s², m], suspension
   travel [m]; ratios against the standard; a verdict on each claim per amplitude, and a bound
   (`contact_bound`) on the body acceleration that permanent contact forces at large A.

Suspension travel is not a `BenchRun` field. With q = (z_s, z_u) up from the spring-free
configuration, the suspension compression is s = z_u - z_s; the tire compression is δ = h - z_u
(contact offset 0, the support at x = f·λ·t on a road of wavelength λ = 1 m: h = A sin(2π f t)),
and `wheel_support_distance` = -δ, so z_u = h + wheel_support_distance; `body_disp` = z_s - mean.
Hence s = h + wheel_support_distance - body_disp + const, and the travel is its half range [m]
(checked against the linear closed form |Z_u - Z_s| at 1 and 3 Hz, 2e-5 relative).

Usage:
    .venv/bin/python experiments/02_adaptive_bench.py [--out DIR] [--amplitude A] [--also A2 ...]
        [--iterations N] [--train-points N] [--points N] [--eval-points N] [--lr LR]
        [--laws skyhook groundhook factory passive] [--w-sep W] [--w-travel W] [--w-disp W]
        [--tune-spring] [--no-references] [--eval-settle-min S]
    amplitudes [m]: --amplitude (default 0.05, the seed's) and --also (default 0.02 0.01).

Writes DIR/summary.md (settings, the table, the verdicts), DIR/results.json and figures
DIR/body_acc.png, DIR/separation.png, DIR/travel_disp.png, DIR/tuning_history.png.
Default settings take about 6.5 minutes on a 2-core CPU (JIT compilation included).
"""

import argparse
import json
import math
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import optax
from matplotlib.figure import Figure

from jaxhaul import (  # float64 on import
    bench_run,
    bench_settle_time,
    bench_sweep,
    QuarterBench,
    SolverSettings,
)

F_LO, F_HI = 0.5, 20.0  # [Hz]: the frequency range of the claim
C_S_BOUNDS = (200.0, 6000.0)  # [N s/m]
C_MAX_HI = 10000.0  # [N s/m]; c_max in [c_s, C_MAX_HI]
WIDTH_BOUNDS = (0.005, 0.5)  # [m/s]
K_S_BOUNDS = (1.0e4, 4.0e4)  # [N/m] (--tune-spring)
ADAPTIVE = ("skyhook", "groundhook", "factory")
STANDARD = QuarterBench()  # passive, c_s = 1500 N s/m, k_s = 2e4 N/m
START = {"c_s": 1000.0, "c_max": 4000.0, "control_width": 0.05}  # adaptive start; passive: 1500
# hand-picked references at the tuning box's corner (soft minimum, hard maximum, sharp switch),
# evaluated but not tuned: where a one-start local tuning does not go
# (groundhook with a 0.01 m/s switch chatters at 50 mm: over 1e6 steps at 15 of 37 frequencies)
REFERENCES = {"skyhook": {"c_s": C_S_BOUNDS[0], "c_max": C_MAX_HI, "control_width": 0.01},
              "groundhook": {"c_s": C_S_BOUNDS[0], "c_max": C_MAX_HI, "control_width": 0.05}}
# the same corners with the hard switch itself (`control_switch = "on-off"`, its sliding motion
# resolved at control_rate 1000 1/s, docs/models.md): the limit the sharp logistic approaches
ON_OFF_REFERENCES = {law: {"c_s": C_S_BOUNDS[0], "c_max": C_MAX_HI, "control_switch": "on-off"}
                     for law in ("skyhook", "groundhook")}  # fmt: skip
EVAL_SETTINGS = SolverSettings(max_steps=1_000_000)  # rtol 1e-8, atol 1e-9 (the defaults)


# ---------------------------------------------------------------- parameterisation

def _logit(p):
    return math.log(p / (1.0 - p))


def _log_bounded(x, lo, hi):
    """exp of a logistic map of x onto [log lo, log hi]."""
    return jnp.exp(math.log(lo) + (math.log(hi) - math.log(lo)) * jax.nn.sigmoid(x))


def _log_bounded_inv(v, lo, hi):
    return _logit((math.log(v) - math.log(lo)) / (math.log(hi) - math.log(lo)))


def initial_theta(law: str, tune_spring: bool) -> dict:
    """Unconstrained parameters at the start: the standard for passive, START otherwise."""
    c_s = STANDARD.c_s.item() if law == "passive" else START["c_s"]
    theta = {"c_s": _log_bounded_inv(c_s, *C_S_BOUNDS)}
    if law != "passive":
        theta["c_max"] = _logit((START["c_max"] - c_s) / (C_MAX_HI - c_s))
        theta["width"] = _log_bounded_inv(START["control_width"], *WIDTH_BOUNDS)
    if tune_spring:
        theta["k_s"] = _log_bounded_inv(STANDARD.k_s.item(), *K_S_BOUNDS)
    # strong float64 (not weak-typed): optax's updates are strong, and a weak start would make
    # the second iteration recompile
    return {k: jnp.asarray(v, dtype=jnp.float64) for k, v in theta.items()}


def physical(law: str, theta: dict) -> dict:
    """The QuarterBench parameters [SI] of unconstrained `theta`."""
    c_s = _log_bounded(theta["c_s"], *C_S_BOUNDS)
    p = {"c_s": c_s, "friction": jnp.asarray(0.0)}
    if law != "passive":
        p["c_max"] = c_s + (C_MAX_HI - c_s) * jax.nn.sigmoid(theta["c_max"])
        p["control_width"] = _log_bounded(theta["width"], *WIDTH_BOUNDS)
    if "k_s" in theta:
        p["k_s"] = _log_bounded(theta["k_s"], *K_S_BOUNDS)
    return p


def design(law: str, params: dict) -> QuarterBench:
    return QuarterBench(damper_law=law, **params)


# ---------------------------------------------------------------- measurements

def travel_amplitude(runs, amplitude):
    """Half range [m] of the suspension compression s = h + wheel_support_distance - body_disp
    (+ const) over each run's window; `runs` batched over frequencies (see the docstring)."""
    f = jnp.asarray(runs.frequency)[..., None]
    s = amplitude * jnp.sin(2 * jnp.pi * f * runs.ts) + runs.wheel_support_distance - runs.body_disp
    return 0.5 * (jnp.max(s, axis=-1) - jnp.min(s, axis=-1))


def _tile(car, n):
    """The car with every array leaf broadcast to a leading batch axis of n.

    Works around jaxhaul: jax.grad of jax.vmap(bench_run) over frequencies with the car closed
    over (unbatched) raises "ValueError: at vmap out_axes[0], got axis spec None but output was
    batched on axis 0" in the transpose of the static equilibrium's implicit root-find
    derivative (optimistix). A car batched along the frequencies differentiates fine.
    """
    return jax.tree_util.tree_map(lambda x: jnp.broadcast_to(x, (n,) + x.shape), car)


def make_training(train_f, settle, periods, samples, settings, weights):
    """The jitted training-set runs and (objective, aux) value-and-grad, per damper law."""
    train_f = jnp.asarray(train_f)
    n = train_f.shape[0]

    def runs_of(car, amplitude):
        def one(f, c):
            return bench_run(c, amplitude, f, settle, periods, samples, settings)

        return jax.vmap(one)(train_f, _tile(car, n))

    def objective(theta, law, amplitude, ref):
        r = runs_of(design(law, physical(law, theta)), amplitude)
        travel = travel_amplitude(r, amplitude)
        acc = jnp.mean(r.body_acc_amplitude / ref["acc"])
        disp = jnp.mean(r.body_disp_amplitude / ref["disp"])
        sep = jnp.mean(jax.nn.relu(weights["margin_target"] - r.force_margin))
        travel_ratio = jnp.max(travel) / ref["travel_max"]
        trav = jax.nn.relu(travel_ratio / weights["travel_limit"] - 1.0)
        j = acc + weights["sep"] * sep + weights["travel"] * trav + weights["disp"] * disp
        aux = {"acc_ratio": acc, "disp_ratio": disp, "sep_penalty": sep,
               "travel_ratio": travel_ratio, "min_margin": jnp.min(r.force_margin),
               "status": jnp.max(r.status)}  # fmt: skip
        return j, aux

    runs = jax.jit(runs_of)
    value_and_grad = jax.jit(jax.value_and_grad(objective, has_aux=True), static_argnames="law")
    return runs, value_and_grad


def tune(law, amplitude, ref, value_and_grad, args):
    """Adam on the unconstrained parameters; returns the best iterate and the history."""
    theta = initial_theta(law, args.tune_spring)
    opt = optax.adam(args.lr)
    state = opt.init(theta)
    history, best = [], None
    for it in range(args.iterations):
        t0 = time.perf_counter()
        (j, aux), g = value_and_grad(theta, law, amplitude, ref)
        j = float(j)
        p = {k: float(v) for k, v in physical(law, theta).items()}
        finite = np.isfinite(j) and all(np.all(np.isfinite(np.asarray(v))) for v in g.values())
        row = {"iteration": it, "objective": j, **{k: float(v) for k, v in aux.items()},
               "params": p, "finite": bool(finite), "wall_s": 0.0}  # fmt: skip
        if finite and int(aux["status"]) == 0 and (best is None or j < best["objective"]):
            best = row
        if not finite:  # skip the step, keep the moments
            g = jax.tree_util.tree_map(jnp.zeros_like, g)
        updates, state = opt.update(g, state, theta)
        theta = optax.apply_updates(theta, updates)
        row["wall_s"] = time.perf_counter() - t0
        history.append(row)
        ps = " ".join(f"{k}={v:.4g}" for k, v in p.items() if k != "friction")
        print(f"  [{law:10s} A={amplitude * 1e3:.0f} mm] it {it:2d}  J={j:.4f}  "
              f"acc={row['acc_ratio']:.3f} sep={row['sep_penalty']:.3f} "
              f"travel={row['travel_ratio']:.2f}x min_margin={row['min_margin']:+.3f}  {ps}  "
              f"({row['wall_s']:.1f} s)", flush=True)  # fmt: skip
    if best is None:
        best = history[0]
    return best, history


def evaluate(car, amplitude, freqs, settle_min=0.0):
    """`bench_sweep` (5 periods x 200 samples, `EVAL_SETTINGS`) and the scalar metrics of the
    claims [SI], over the frequencies that ran (status 0). Settling: the car's `bench_settle_time`
    (which takes an adaptive damper at its softest, c_s), at least `settle_min` [s]."""
    t0 = time.perf_counter()
    res = bench_sweep(car, amplitude, freqs, settle=max(bench_settle_time(car), settle_min),
                      settings=EVAL_SETTINGS)  # fmt: skip
    r = res.runs
    ok = np.asarray(r.status) == 0

    def good(x):
        return np.where(ok, np.asarray(x), np.nan)

    travel = good(travel_amplitude(r, amplitude))
    acc, disp = good(r.body_acc_amplitude), good(r.body_disp_amplitude)
    metrics = {
        "onset_hz": res.onset_hz,
        "max_separated_fraction": float(np.nanmax(good(r.separated_fraction))),
        "min_force_margin": float(np.nanmin(good(r.force_margin))),
        "max_acc": float(np.nanmax(acc)),
        "mean_acc": float(np.nanmean(acc)),
        "max_disp": float(np.nanmax(disp)),
        "mean_disp": float(np.nanmean(disp)),
        "low_f_disp": float(disp[0]),
        "max_travel": float(np.nanmax(travel)),
        "settle_s": res.settle,
        "n_failed": int((~ok).sum()),
        "status_max": int(np.max(np.asarray(r.status))),
        "notes": res.notes,
        "wall_s": time.perf_counter() - t0,
    }
    all_travel = np.asarray(travel_amplitude(r, amplitude))  # failed frequencies included
    curves = {**res.report(), "travel_amplitude": [float(v) for v in all_travel]}
    return metrics, curves


def contact_bound(car, amplitude, freqs, static_force):
    """Least body acceleration amplitude [m/s²] that permanent contact forces, per frequency.

    In a periodic steady state with the wheel always on the support (c_t = 0: F = k_t δ), the
    mean tire force is the weight W = static_force, so δ ≥ 0 has mean δ_s = W / k_t and the
    fundamentals obey |δ_1| ≤ 2 δ_s and |F_1| ≤ 2 W (a nonnegative signal's fundamental is at
    most twice its mean). The wheel then moves |Z_u1| ≥ A − 2 δ_s, and the suspension force,
    which also drives the body, is |S_1| ≥ m_u ω² (A − 2 δ_s) − 2 W; the body's fundamental
    acceleration
    is |S_1| / m_s, and a half peak-to-peak is at least π/4 of a fundamental amplitude.
    Vacuous (0) when A ≤ 2 δ_s. Independent of the suspension: a necessary condition for (a).
    """
    w2 = (2 * np.pi * np.asarray(freqs)) ** 2
    k_t, m_u, m_s = car.k_t.item(), car.m_u.item(), car.m_s.item()
    delta_s = static_force / k_t
    s1 = m_u * w2 * max(amplitude - 2 * delta_s, 0.0) - 2 * static_force
    return np.pi / 4 * np.maximum(s1, 0.0) / m_s


# ---------------------------------------------------------------- report

def verdicts(amplitude, std, designs):
    """Plain verdicts on claims (a), (b), (c) for one amplitude. `designs`: {label: entry} with
    entry["law"], entry["reference"] (a box-corner design, not tuned) and entry["metrics"]."""
    adaptive = {k: d["metrics"] for k, d in designs.items() if d["law"] in ADAPTIVE}
    control = {k: d["metrics"] for k, d in designs.items() if d["law"] == "passive"}

    def ratio(key, m):
        return std[key] / m[key]

    def no_sep(m):
        return m["onset_hz"] is None and m["max_separated_fraction"] == 0

    sep_ok = [k for k, m in adaptive.items() if no_sep(m)]
    acc2 = [k for k, m in adaptive.items() if ratio("max_acc", m) > 2]
    disp2 = [k for k, m in adaptive.items() if ratio("max_disp", m) > 2]
    all3 = [k for k in adaptive if k in sep_ok and k in acc2 and k in disp2]
    best_sep = min(adaptive, key=lambda k: (adaptive[k]["max_separated_fraction"],
                                            -(adaptive[k]["onset_hz"] or 1e9)))  # fmt: skip
    best_acc = max(adaptive, key=lambda k: ratio("max_acc", adaptive[k]))
    best_disp = max(adaptive, key=lambda k: ratio("max_disp", adaptive[k]))
    bs = adaptive[best_sep]
    tuned_low = sorted(d["metrics"]["low_f_disp"] for d in designs.values()
                       if d["law"] in ADAPTIVE and not d["reference"])  # fmt: skip
    lo, hi = tuned_low[0] * 1e3, tuned_low[-1] * 1e3  # [mm]
    low_text = (f"{lo:.1f}" if f"{lo:.1f}" == f"{hi:.1f}" else f"{lo:.1f}-{hi:.1f}") + " mm"

    def who(names):
        return ", ".join(names)

    def control_note(test):
        hits = [k for k, m in control.items() if test(m)]
        if not hits:
            return ""
        return f" The passive control does too ({who(hits)}): no adaptive advantage."

    mm = f"A = {amplitude * 1e3:.0f} mm"
    lines = [
        f"- **(a) separation disappears over {F_LO:g}-{F_HI:g} Hz** ({mm}): "
        + (f"REPRODUCED by {who(sep_ok)}." + control_note(no_sep) if sep_ok else
           f"NOT reproduced: every adaptive design separates. Least separation: {best_sep}, "
           f"onset {_hz(bs['onset_hz'])}, "
           f"max separated fraction {bs['max_separated_fraction']:.3f} "
           f"(standard: onset {_hz(std['onset_hz'])}, {std['max_separated_fraction']:.3f})."),
        f"- **(b) body acceleration falls by more than 2x** (peak over frequency, {mm}): "
        + (f"REPRODUCED by {who(acc2)}" if acc2 else "NOT reproduced")
        + f"; best {best_acc}: standard/design peak ratio "
        f"{ratio('max_acc', adaptive[best_acc]):.2f} "
        f"(mean over frequency {ratio('mean_acc', adaptive[best_acc]):.2f}).",
        f"- **(c) body vibration amplitude falls by more than 2x** (peak over frequency, {mm}): "
        + (f"REPRODUCED by {who(disp2)}" if disp2 else "NOT reproduced")
        + f"; best {best_disp}: standard/design peak ratio "
        f"{ratio('max_disp', adaptive[best_disp]):.2f} "
        f"(mean over frequency {ratio('mean_disp', adaptive[best_disp]):.2f}). At {F_LO:g} Hz "
        f"the tuned adaptive designs still carry the body with the support ({low_text} against "
        f"A = {amplitude * 1e3:.0f} mm), which alone caps their peak ratio at "
        f"{std['max_disp'] / tuned_low[0]:.2f}.",
        f"- **All three by one design** ({mm}): " + (who(all3) if all3 else "none") + ".",
    ]
    return lines, {"no_separation": sep_ok, "acc_below_half": acc2, "disp_below_half": disp2,
                   "all_three": all3}  # fmt: skip


def _hz(x):
    return "none" if x is None else f"{x:.2f} Hz"


def table(std, designs):
    head = ("| design | parameters | onset [Hz] | max sep. fraction | max acc [m/s²] | mean acc "
            "[m/s²] | max disp [mm] | mean disp [mm] | max travel [mm] | acc ratio (peak / mean) "
            "| disp ratio (peak / mean) | travel / standard |")
    rows = [head, "|" + "---|" * 12]

    def row(name, m, params):
        r = f"{std['max_acc'] / m['max_acc']:.2f} / {std['mean_acc'] / m['mean_acc']:.2f}"
        d = f"{std['max_disp'] / m['max_disp']:.2f} / {std['mean_disp'] / m['mean_disp']:.2f}"
        rows.append(
            f"| {name} | {params} | {_hz(m['onset_hz']).replace(' Hz', '')} | "
            f"{m['max_separated_fraction']:.3f} | {m['max_acc']:.2f} | {m['mean_acc']:.2f} | "
            f"{m['max_disp'] * 1e3:.1f} | {m['mean_disp'] * 1e3:.1f} | "
            f"{m['max_travel'] * 1e3:.1f} | "
            f"{r} | {d} | {m['max_travel'] / std['max_travel']:.2f} |")

    row("standard", std, "c_s = 1500")
    for name, d in designs.items():
        row(name, d["metrics"], _params_text(d["params"]))
    return rows


def _params_text(p):
    names = {"c_s": "c_s", "c_max": "c_max", "control_width": "w", "k_s": "k_s"}
    return ", ".join(f"{names[k]} = " + (f"{v:.0f}" if v >= 100 else f"{v:.3g}")
                     for k, v in p.items() if k in names)  # fmt: skip



def _two_row_figure(amps, curves, top, bottom, n, path):
    """2 x n panels, one column per amplitude: `top` and `bottom` = (axes method, result key,
    scale, y label), one curve per design."""
    fig = Figure(figsize=(6 * n, 7), layout="constrained")
    for i, a in enumerate(amps):
        axes = fig.add_subplot(2, n, i + 1), fig.add_subplot(2, n, n + i + 1)
        for label, c, kw in curves(a):
            for ax, (method, key, scale, _) in zip(axes, (top, bottom)):
                getattr(ax, method)(c["frequencies_hz"], np.asarray(c[key]) * scale, label=label,
                                    **kw)  # fmt: skip
        axes[0].set(title=f"A = {float(a) * 1e3:.0f} mm", ylabel=top[3])
        axes[1].set(xlabel="support frequency [Hz]", ylabel=bottom[3])
        for ax in axes:
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=8)
    fig.savefig(path, dpi=120)
    return path

def figures(out, results, laws):
    colors = {"standard": "k", "skyhook": "C0", "groundhook": "C1", "factory": "C2",
              "passive": "C3"}  # fmt: skip
    amps = list(results["amplitudes"])
    n = len(amps)

    def curves(a):
        """(label, curves, line style) of the standard, the tuned and the box-corner designs."""
        block = results["amplitudes"][a]
        yield "standard", block["standard"]["curves"], {"color": "k", "marker": "o", "ms": 3}
        for label, d in block["designs"].items():
            style = ({"ls": "--", "marker": "x", "ms": 4} if d["reference"]
                     else {"ls": "-", "marker": "o", "ms": 3})  # fmt: skip
            yield label, d["curves"], {"color": colors[d["law"]], **style}

    paths = []
    # body acceleration amplitude
    fig = Figure(figsize=(6 * n, 4.2), layout="constrained")
    for i, a in enumerate(amps):
        ax = fig.add_subplot(1, n, i + 1)
        for label, c, kw in curves(a):
            ax.loglog(c["frequencies_hz"], c["body_acc_amplitude"], label=label, **kw)
        ax.set(title=f"A = {float(a) * 1e3:.0f} mm", xlabel="support frequency [Hz]",
               ylabel="body acceleration amplitude [m/s²]")  # fmt: skip
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    paths.append(out / "body_acc.png")
    fig.savefig(paths[-1], dpi=120)

    # separation (min force ratio, separated fraction); body displacement and suspension travel
    for name, top, bottom in (
        ("separation.png", ("semilogx", "min_force_ratio", 1.0, "min tire force / static"),
         ("semilogx", "separated_fraction", 1.0, "separated fraction of the window")),
        ("travel_disp.png", ("loglog", "body_disp_amplitude", 1e3, "body displacement amplitude [mm]"),
         ("semilogx", "travel_amplitude", 1e3, "suspension travel amplitude [mm]")),
    ):  # fmt: skip
        paths.append(_two_row_figure(amps, curves, top, bottom, n, out / name))

    # tuning histories: objective and its acceleration part
    fig = Figure(figsize=(6 * n, 7), layout="constrained")
    for i, a in enumerate(amps):
        ax1, ax2 = fig.add_subplot(2, n, i + 1), fig.add_subplot(2, n, n + i + 1)
        for law in laws:
            h = results["amplitudes"][a]["designs"][f"{law} (tuned)"]["history"]
            it = [r["iteration"] for r in h]
            ax1.plot(it, [r["objective"] for r in h], "-o", ms=3, label=law, color=colors[law])
            ax2.plot(it, [r["acc_ratio"] for r in h], "-o", ms=3, label=f"{law}: acc ratio",
                     color=colors[law])  # fmt: skip
            ax2.plot(it, [r["sep_penalty"] for r in h], "--", color=colors[law],
                     label=f"{law}: separation penalty")  # fmt: skip
        ax1.set(title=f"A = {float(a) * 1e3:.0f} mm", ylabel="objective J")
        ax2.set(xlabel="Adam iteration", ylabel="terms of J (training set)")
        for ax in (ax1, ax2):
            ax.grid(True, alpha=0.3)
        ax1.legend(fontsize=8)
        ax2.legend(fontsize=7, ncol=2)
    paths.append(out / "tuning_history.png")
    fig.savefig(paths[-1], dpi=120)
    return paths


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.ndarray, jax.Array)):
        return _jsonable(np.asarray(x).tolist())
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


# ---------------------------------------------------------------- main

def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/adaptive_bench"))
    ap.add_argument("--amplitude", type=float, default=0.05,
                    help="support amplitude [m] (seed: 0.05)")
    ap.add_argument("--also", type=float, nargs="*", default=[0.02, 0.01],
                    help="further amplitudes [m] (default 0.02 0.01; none: --also)")
    ap.add_argument("--points", type=int, default=24, help="standard sweep frequencies (step 1)")
    ap.add_argument("--train-points", type=int, default=12,
                    help="training frequencies (4 of them in the body-resonance band)")
    ap.add_argument("--eval-points", type=int, default=36, help="held-out evaluation frequencies")
    ap.add_argument("--iterations", type=int, default=15, help="Adam iterations per design")
    ap.add_argument("--lr", type=float, default=0.2,
                    help="Adam step on the unconstrained parameters")
    ap.add_argument("--laws", nargs="+", default=[*ADAPTIVE, "passive"])
    ap.add_argument("--no-references", action="store_true",
                    help="skip the box-corner skyhook and groundhook references")
    ap.add_argument("--tune-spring", action="store_true", help="also tune k_s in [1e4, 4e4] N/m")
    ap.add_argument("--margin-target", type=float, default=0.05)
    ap.add_argument("--w-sep", type=float, default=10.0,
                    help="separation weight (1 was too weak to remove a marginal separation)")
    ap.add_argument("--travel-limit", type=float, default=1.5,
                    help="travel allowed, times the standard's max travel")
    ap.add_argument("--w-travel", type=float, default=10.0)
    ap.add_argument("--w-disp", type=float, default=0.0,
                    help="weight of mean normalised body displacement in J (default off)")
    ap.add_argument("--eval-settle-min", type=float, default=0.0,
                    help="least settling time [s] of the evaluation sweeps")
    ap.add_argument("--train-periods", type=int, default=3)
    ap.add_argument("--train-samples", type=int, default=100)
    ap.add_argument("--train-rtol", type=float, default=1e-6)
    args = ap.parse_args()
    t_start = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    amplitudes = [args.amplitude, *args.also]
    laws = list(args.laws)
    for law in laws:
        if law not in (*ADAPTIVE, "passive"):
            raise SystemExit(f"unknown law {law!r}")

    sweep_f = np.geomspace(F_LO, F_HI, args.points)
    # training frequencies strictly inside the range, log-spaced plus 4 in the body-resonance
    # band (0.9-1.6 Hz, where a soft design's displacement peak would fall between log points);
    # the held-out grid denser and disjoint
    train_f = np.unique(np.concatenate([np.geomspace(0.6, 18.0, max(args.train_points - 4, 2)),
                                        np.geomspace(0.9, 1.6, 4)]))  # fmt: skip
    eval_f = np.geomspace(F_LO, F_HI, args.eval_points)
    if np.any(np.isclose(eval_f[:, None], train_f[None, :], rtol=1e-3)):
        eval_f = np.geomspace(F_LO, F_HI, args.eval_points + 1)
    settle = bench_settle_time(STANDARD)  # [s], once, from the standard car (tuning only)
    settings = SolverSettings(rtol=args.train_rtol, atol=1e-3 * args.train_rtol)
    weights = {"margin_target": args.margin_target, "sep": args.w_sep, "travel": args.w_travel,
               "travel_limit": args.travel_limit, "disp": args.w_disp}  # fmt: skip
    runs_of, value_and_grad = make_training(train_f, settle, args.train_periods,
                                            args.train_samples, settings, weights)  # fmt: skip
    static_deflection = None
    arguments = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    results = {"settings": {**arguments,
                            "train_frequencies_hz": train_f, "eval_frequencies_hz": eval_f,
                            "sweep_frequencies_hz": sweep_f, "tuning_settle_s": settle,
                            "bounds": {"c_s": C_S_BOUNDS, "c_max": [None, C_MAX_HI],
                                       "control_width": WIDTH_BOUNDS, "k_s": K_S_BOUNDS},
                            "start": START},
               "amplitudes": {}}  # fmt: skip

    print(f"tuning settle {settle:.2f} s; training {train_f.round(2).tolist()} Hz; "
          f"held-out grid {eval_f.size} points", flush=True)  # fmt: skip
    for a in amplitudes:
        key = f"{a:g}"
        print(f"\n=== A = {a * 1e3:.0f} mm ===", flush=True)
        # 1. the standard suspension
        std_sweep, std_curves = evaluate(STANDARD, a, sweep_f, args.eval_settle_min)
        static_deflection = std_curves["static_tire_force"] / STANDARD.k_t.item()
        print(f"standard sweep ({sweep_f.size} points): onset {_hz(std_sweep['onset_hz'])}, "
              f"max sep {std_sweep['max_separated_fraction']:.3f}, max acc "
              f"{std_sweep['max_acc']:.2f} m/s², max travel "
              f"{std_sweep['max_travel'] * 1e3:.1f} mm "
              f"({std_sweep['wall_s']:.1f} s)", flush=True)  # fmt: skip
        r = runs_of(STANDARD, a)  # the reference on the training set, tuning settings
        ref = {"acc": r.body_acc_amplitude, "disp": r.body_disp_amplitude,
               "travel_max": jnp.asarray(std_sweep["max_travel"])}  # fmt: skip
        # 2. tuning
        designs = {}
        for law in laws:
            t0 = time.perf_counter()
            best, history = tune(law, a, ref, value_and_grad, args)
            designs[f"{law} (tuned)"] = {"law": law, "reference": False, "params": best["params"],
                            "best_iteration": best["iteration"],
                            "best_objective": best["objective"], "history": history,
                            "tuning_wall_s": time.perf_counter() - t0}  # fmt: skip
            print(f"  {law}: best J = {best['objective']:.4f} at iteration {best['iteration']} "
                  f"({_params_text(best['params'])}; "
                  f"{designs[f'{law} (tuned)']['tuning_wall_s']:.0f} s)",
                  flush=True)  # fmt: skip
        # 3. held-out evaluation
        std_eval, std_eval_curves = evaluate(STANDARD, a, eval_f, args.eval_settle_min)
        std_eval["max_travel_sweep"] = std_sweep["max_travel"]
        if not args.no_references:  # the tuning box's corners, not tuned
            for law, p in REFERENCES.items():
                designs[f"{law}, box corner"] = {"law": law, "reference": True, "params": p}
            for law, p in ON_OFF_REFERENCES.items():
                designs[f"{law}, on-off corner"] = {"law": law, "reference": True, "params": p}
        for label, d in designs.items():
            m, c = evaluate(design(d["law"], d["params"]), a, eval_f, args.eval_settle_min)
            d["metrics"], d["curves"] = m, c
            print(f"  eval {label}: onset {_hz(m['onset_hz'])}, max sep "
                  f"{m['max_separated_fraction']:.3f}, max acc {m['max_acc']:.2f}, max disp "
                  f"{m['max_disp'] * 1e3:.1f} mm, max travel {m['max_travel'] * 1e3:.1f} mm "
                  f"(settle {m['settle_s']:.1f} s, {m['wall_s']:.1f} s)", flush=True)  # fmt: skip
        bound = contact_bound(STANDARD, a, eval_f, std_curves["static_tire_force"])
        results["amplitudes"][key] = {
            "amplitude_m": a, "static_tire_deflection_m": static_deflection,
            "contact_bound_acc": bound,
            "standard": {"sweep": std_sweep, "sweep_curves": std_curves, "metrics": std_eval,
                         "curves": std_eval_curves},
            "designs": designs,
        }  # fmt: skip

    # 4. the report
    lines = ["# Seed 002 on the bench: tuned adaptive suspension vs the standard", ""]
    lines += [
        "Claim (../shared/spec/models-adaptive-car.md): with optimal adaptive suspension "
        "parameters, compared with the standard suspension, (a) wheel separation disappears over "
        "the whole frequency range, (b) body vertical acceleration falls by more than 2x, (c) body "
        "vibration amplitude falls by more than 2x.", "",
        "## What was run", "",
        f"- Corner: `QuarterBench()` defaults (m_s = 300 kg, m_u = 40 kg, k_s = 2e4 N/m, "
        f"k_t = 2e5 N/m, c_t = 0); standard: passive c_s = 1500 N s/m. Static tire deflection "
        f"{static_deflection * 1e3:.1f} mm.",
        f"- Support: h = A sin(2π f t), A = {', '.join(f'{a * 1e3:.0f} mm' for a in amplitudes)}; "
        f"{F_LO:g}-{F_HI:g} Hz.",
        f"- Tuning: optax Adam (lr {args.lr} on unconstrained parameters), {args.iterations} "
        f"iterations per design and amplitude, jax.grad through a vmap of `bench_run` over "
        f"{train_f.size} training frequencies {np.round(train_f, 2).tolist()} Hz; "
        f"{args.train_periods} periods x {args.train_samples} samples, rtol {args.train_rtol:g}, "
        f"settle {settle:.2f} s (the standard's `bench_settle_time`). Best iterate kept.",
        f"- Parameters: laws {', '.join(laws)}; c_s in [{C_S_BOUNDS[0]:g}, {C_S_BOUNDS[1]:g}] "
        f"N s/m, c_max in [c_s, {C_MAX_HI:g}] N s/m, control_width in [{WIDTH_BOUNDS[0]:g}, "
        f"{WIDTH_BOUNDS[1]:g}] m/s, friction 0"
        + (f", k_s in [{K_S_BOUNDS[0]:g}, {K_S_BOUNDS[1]:g}] N/m" if args.tune_spring else
           ", k_s = 2e4 N/m fixed") + "; passive tunes c_s only. Adaptive start: "
        f"c_s = {START['c_s']:g}, c_max = {START['c_max']:g}, w = {START['control_width']:g}.",
        f"- Objective: mean_f acc/acc_std + {args.w_sep:g} mean_f relu({args.margin_target:g} − "
        f"force_margin) + {args.w_travel:g} relu(max_f travel / ({args.travel_limit:g} x "
        f"standard's max travel) − 1)"
        + (f" + {args.w_disp:g} mean_f disp/disp_std" if args.w_disp else "") + ".",
        ("" if args.no_references else
         f"- References (not tuned): skyhook and groundhook at the tuning box's corner, "
         f"c_s = {C_S_BOUNDS[0]:g}, c_max = {C_MAX_HI:g} N s/m, w = "
         f"{REFERENCES['skyhook']['control_width']:g} (skyhook), "
         f"{REFERENCES['groundhook']['control_width']:g} m/s (groundhook; 0.01 chatters at 50 "
         f"mm) (dashed in the figures): the soft-minimum, hard-maximum regime a one-start local "
         f"tuning does not reach; and the same corners with the hard switch itself "
         f"(`control_switch = \"on-off\"`, its sliding motion resolved: docs/models.md).\n")
        + f"- Evaluation: `bench_sweep` on {eval_f.size} log-spaced held-out frequencies "
        f"({F_LO:g}-{F_HI:g} Hz; none coincides with a training frequency), its defaults "
        f"(5 periods x 200 samples, rtol 1e-8; max_steps {EVAL_SETTINGS.max_steps:g}), settling "
        f"for max(the design's `bench_settle_time` (adaptive damper at its softest, c_s), "
        f"{args.eval_settle_min:g} s). Metrics over the frequencies that ran (status 0).",
        "- Travel: half range of the suspension compression s = z_u − z_s = h + "
        "wheel_support_distance − body_disp (+ const). Amplitudes are half peak-to-peak. "
        "Ratios are standard / design (> 2: the claim's factor), travel design / standard.",
        "",
    ]
    all_verdicts = {}
    for key, block in results["amplitudes"].items():
        a = block["amplitude_m"]
        std = block["standard"]["metrics"]
        metrics = {k: d["metrics"] for k, d in block["designs"].items()}
        lines += [f"## A = {a * 1e3:.0f} mm", ""]
        lines += table(std, block["designs"])
        v_lines, v = verdicts(a, std, block["designs"])
        all_verdicts[key] = v
        block["verdicts"] = v
        lines += ["", "Verdicts (adaptive designs, tuned and box corners; passive is the control):",
                  ""] + v_lines
        b = np.asarray(block["contact_bound_acc"])
        if b.max() > 0:
            lines += [f"- **Bound (any suspension, c_t = 0)**: a wheel that never leaves the "
                      f"support "
                      f"forces a body acceleration amplitude of at least {b.max():.2f} m/s² at "
                      f"{eval_f[int(b.argmax())]:.1f} Hz (A > 2 δ_s = "
                      f"{2 * block['static_tire_deflection_m'] * 1e3:.1f} mm; see "
                      f"`contact_bound`), against the standard's peak {std['max_acc']:.2f} m/s²: "
                      f"(a) and (b) together need a peak ratio of at most "
                      f"{std['max_acc'] / b.max():.2f}" + (", so they cannot both hold here."
                      if std["max_acc"] / b.max() < 2 else ".")]  # fmt: skip
        else:
            lines += [f"- Bound: A ≤ 2 δ_s = "
                      f"{2 * block['static_tire_deflection_m'] * 1e3:.1f} mm, so "
                      "the contact bound of `contact_bound` does not rule out (a) with (b)."]
        statuses = [std["status_max"]] + [m["status_max"] for m in metrics.values()]
        notes = [n for m in [std, *metrics.values()] for n in m["notes"]]
        if max(statuses) != 0 or notes:
            lines += ["", f"Solver notes: statuses {statuses}; {notes}"]
        lines += [""]
    lines += ["## Overall", "", "| A [mm] | (a) no separation | (b) acc < 1/2 | (c) disp < 1/2 | "
              "all three by one design |", "|---|---|---|---|---|"]
    for key, v in all_verdicts.items():
        cells = [", ".join(v[k]) or "no" for k in ("no_separation", "acc_below_half",
                                                   "disp_below_half", "all_three")]  # fmt: skip
        lines.append(f"| {float(key) * 1e3:.0f} | " + " | ".join(cells) + " |")
    lines += ["", "(cells: the adaptive designs that meet the claim; peak over frequency.)", ""]
    wall = time.perf_counter() - t_start
    results["wall_s"] = wall
    paths = figures(args.out, results, laws)
    lines += ["## Figures", ""] + [f"![{p.stem}]({p.name})" for p in paths]
    lines += ["", f"Run time {wall:.0f} s (2-core CPU, JIT compilation included)."]
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    (args.out / "results.json").write_text(json.dumps(_jsonable(results), indent=1))
    print("\n" + "\n".join(lines))
    print(f"\nwrote {args.out}/summary.md, results.json, {', '.join(p.name for p in paths)}; "
          f"{wall:.0f} s")  # fmt: skip


if __name__ == "__main__":
    main()
