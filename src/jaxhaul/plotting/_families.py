"""Figures of the family analyses: tuning (history, members, response), Lipschitz norms and
term shares, the designer's bound against its check points, calibration fit and residuals.
Each function writes PNG files into a folder and returns their paths."""

import textwrap
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure


def member_label(row, grid_keys, units=None):
    """A member's label from its grid values, each with its unit where `units` (key -> unit)
    gives one, e.g. "speed 8 m/s, m_s 250 kg" (held-out members may lack some keys)."""
    units = units or {}
    parts = [f"{k} {row[k]:g} {units.get(k, '')}".rstrip() for k in grid_keys if k in row]
    if "road" in row:
        parts.append(f"road {row['road']}")
    return ", ".join(parts) or "design"


def metric_label(name: str, width: int = 40) -> str:
    """A ride metric in words with its unit, for an axis: "ISO 2631-1 Wk-weighted RMS body
    vertical acceleration [m/s^2]" (wrapped at `width` characters)."""
    from .._analysis.metrics import METRIC_LONG_NAMES, METRIC_UNITS

    unit = METRIC_UNITS.get(name, "")
    text = f"{METRIC_LONG_NAMES.get(name, name)} [{unit}]" if unit else name
    return textwrap.fill(text, width)


def plot_tune(report: dict, out_dir: Path, units: dict | None = None) -> list[Path]:
    """tune_history.png (the objective over the members, and the loss the optimiser minimised
    with its penalty part, per iteration; the best one marked) and tune_members.png (the
    objective per member, baseline beside tuned, held-out members hatched). `units`: the
    members' keys -> unit, for their labels."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    obj = report["objective"]
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax, ax_loss = fig.subplots(2, 1, sharex=True)
    it = np.arange(len(report["objective_history"]))
    f = lambda xs: np.array([np.nan if x is None else x for x in xs], float)  # noqa: E731
    best = report["best_iteration"]
    ax.plot(it, f(report["objective_history"]), "o-", color="C0", ms=3)
    ax.set_ylabel(metric_label(obj, 32), fontsize=8)
    ax.set_title(f"{report['aggregate']} over the members, per iteration", fontsize=9)
    ax_loss.plot(it, f(report["loss_history"]), "o-", color="C1", ms=3,
                 label="loss: objective / baseline objective + penalty")  # fmt: skip
    ax_loss.plot(it, f(report["penalty_history"]), ":", color="C3",
                 label="penalty (constraints violated)")  # fmt: skip
    ax_loss.set_ylabel("loss [-]")
    ax_loss.set_xlabel("iteration (0: baseline)")
    ax_loss.xaxis.get_major_locator().set_params(integer=True)
    for a in (ax, ax_loss):
        a.axvline(best, color="0.6", lw=0.8)
        a.grid(alpha=0.3)
    ax.annotate(f"best: iteration {best}", (best, 1.0), xycoords=("data", "axes fraction"),
                xytext=(3, -12), textcoords="offset points", fontsize=8, color="0.4")  # fmt: skip
    fig.legend(*ax_loss.get_legend_handles_labels(), fontsize=8, loc="outside lower center",
               ncols=2)
    paths = [out_dir / "tune_history.png"]
    fig.savefig(paths[0], dpi=110)

    rows = [(r, False) for r in zip(report["baseline"]["members"], report["tuned"]["members"])]
    if report["held_out"]:
        rows += [(r, True) for r in zip(report["held_out"]["baseline"]["members"],
                                        report["held_out"]["tuned"]["members"])]  # fmt: skip
    keys = [k for k in rows[0][0][0] if k not in (obj, "status", "road")
            and k not in report["constraints"]]  # fmt: skip
    fig = Figure(figsize=(max(6, 0.9 * len(rows) + 2), 4.8), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(rows))
    before = [np.nan if b[obj] is None else b[obj] for (b, _), _h in rows]
    after = [np.nan if a[obj] is None else a[obj] for (_, a), _h in rows]
    hatch = ["//" if h else "" for _, h in rows]
    for i in range(len(rows)):
        ax.bar(x[i] - 0.2, before[i], 0.4, color="C0", hatch=hatch[i],
               label="baseline" if i == 0 else None)  # fmt: skip
        ax.bar(x[i] + 0.2, after[i], 0.4, color="C2", hatch=hatch[i],
               label="tuned" if i == 0 else None)  # fmt: skip
    labels = [member_label(b, keys, units) + (" (held out)" if h else "") for (b, _), h in rows]
    ax.set_xticks(x, labels, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel(metric_label(obj, 32), fontsize=8)
    fig.legend(loc="outside upper center", ncols=2)
    paths.append(out_dir / "tune_members.png")
    fig.savefig(paths[1], dpi=110)
    return paths


def plot_tune_response(runs: dict, out_dir: Path) -> Path:
    """tune_response.png: body acceleration and tire forces over time, baseline (blue) and
    tuned (green), at one member; one line style per tire, named in the legend. `runs`: `title`,
    `heave` (the body heave coordinate's name), `tires` (the tire names) and `sides`, a list of
    (label, ts [s], body acceleration [m/s²], tire forces (n_time, n_tire) [N])."""
    fig = Figure(figsize=(9, 6), layout="constrained")
    ax_acc, ax_tire = fig.subplots(2, 1, sharex=True)
    styles = ("-", "--", ":", "-.")
    tires = runs.get("tires") or [f"tire {i + 1}" for i in range(np.shape(runs["sides"][0][3])[1])]
    for color, (side, ts, acc, tire) in zip(("C0", "C2"), runs["sides"]):
        ax_acc.plot(ts, acc, color=color, lw=0.9, label=side)
        for j, name in enumerate(tires):
            ax_tire.plot(ts, np.asarray(tire)[:, j] / 1e3, color=color, lw=0.8,
                         ls=styles[j % len(styles)], label=f"{side}, {name}")  # fmt: skip
    ax_acc.set_ylabel(f"body acceleration ({runs['heave']}) [m/s²]")
    ax_tire.set_ylabel("tire normal force [kN]")
    ax_tire.set_xlabel("time [s]")
    for a in (ax_acc, ax_tire):
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax_acc.set_title(runs["title"], fontsize=9)
    path = Path(out_dir) / "tune_response.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def plot_lipschitz(result, out_dir: Path) -> list[Path]:
    """lipschitz_norms.png: histograms of the sampled ||dF/dx|| and ||dF/dp|| with the sampled
    maximum, the lower bound and the upper estimate marked; lipschitz_terms.png: the shares."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(10, 4), layout="constrained")
    labels = (("state", "||dF/dx||, L_x"), ("parameters", "||dF/dp||, L_p"))
    for k, (key, label) in enumerate(labels):
        ax = fig.add_subplot(1, 2, k + 1)
        r = getattr(result, key)
        v = np.asarray(result.sampled_norms)[:, k]
        v = v[np.isfinite(v)]
        if v.size and np.ptp(v) > 0:
            ax.hist(v, bins=50, color="C0", alpha=0.7, label=f"{v.size} samples")
        for value, name, style in ((r["sampled"], "sampled max", ":"),
                                   (r["lower"], "lower bound", "-"),
                                   (r["upper"], "upper estimate", "--")):  # fmt: skip
            if value is not None:
                ax.axvline(value, color="C3", ls=style, label=f"{name} {value:.5g}")
        ax.set_xlabel(f"{label} (induced 2-norm, SI)")
        ax.set_ylabel("samples")
        ax.legend(fontsize=7)
    paths = [out_dir / "lipschitz_norms.png"]
    fig.savefig(paths[0], dpi=110)
    if result.terms:
        fig = Figure(figsize=(7, 0.35 * len(result.terms) + 1.5), layout="constrained")
        ax = fig.add_subplot()
        names = list(result.terms)
        ax.barh(names, [result.terms[n] for n in names], color="C2")
        ax.invert_yaxis()
        ax.set_xlabel("share of ||dF/dx|| at its maximiser")
        paths.append(out_dir / "lipschitz_terms.png")
        fig.savefig(paths[1], dpi=110)
    return paths


def plot_bound(report: dict, out_dir: Path) -> list[Path]:
    """bound_check.png: the metric at the independent points, sorted, inside its [lower, upper]
    from the designs (violations in red); bound_gap.png: the gap per adaptive design, if any."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    c = report["check"]
    m, u = report["metric"], report["units"]
    if c is not None:
        f = lambda xs: np.array([np.nan if x is None else x for x in xs], float)  # noqa: E731
        v, lo, hi = (f([s[k] for s in c["samples"]]) for k in ("value", "lower", "upper"))
        order = np.argsort(v)
        v, lo, hi = v[order], lo[order], hi[order]
        x = np.arange(len(v))
        bad = (v > hi) | (v < lo)
        fig = Figure(figsize=(8, 4.5), layout="constrained")
        ax = fig.add_subplot()
        ax.fill_between(x, lo, hi, color="C0", alpha=0.25, step="mid",
                        label=f"bound from {report['designs']} designs")  # fmt: skip
        ax.plot(x[~bad], v[~bad], "o", ms=3, color="C0", label="computed, inside")
        if bad.any():
            ax.plot(x[bad], v[bad], "o", ms=4, color="C3", label="computed, outside (bound fails)")
        ax.axhline(report["upper"], color="0.4", lw=0.8, ls="--", label="box-wide extremes")
        ax.axhline(report["lower"], color="0.4", lw=0.8, ls="--")
        ax.set_xlabel("independent check point (sorted by value)")
        ax.set_ylabel(f"{m} [{u}]")
        ax.set_title("\n".join(textwrap.wrap(report["statement"], 120)), fontsize=7)
        ax.legend(fontsize=8)
        paths.append(out_dir / "bound_check.png")
        fig.savefig(paths[-1], dpi=110)
    if report["adaptive"]:
        fig = Figure(figsize=(6, 4), layout="constrained")
        ax = fig.add_subplot()
        gaps = report["adaptive"]["gap_history"]
        ax.plot(report["designs"] - len(gaps) + 1 + np.arange(len(gaps)), gaps, "o-")
        if report["adaptive"]["tolerance"] is not None:
            ax.axhline(report["adaptive"]["tolerance"], color="C3", ls="--", label="tolerance")
            ax.legend()
        ax.set_xlabel("designs")
        ax.set_ylabel(f"largest gap upper - lower [{u}]")
        paths.append(out_dir / "bound_gap.png")
        fig.savefig(paths[-1], dpi=110)
    return paths


def plot_calibration(result, out_dir: str | Path, units: dict | None = None) -> list[Path]:
    """Write calibration_fit.png (data and model per output, the σ band of the noise) and
    calibration_residuals.png. `units`: output and parameter names -> unit, for the labels."""
    units = units or {}

    def unit(name):
        return f" [{units[name]}]" if units.get(name) else ""

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    n = len(result.outputs)
    paths = []
    for kind in ("fit", "residuals"):
        fig = Figure(figsize=(8, 2.4 * n + 0.6), layout="constrained")
        axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
        for j, (ax, name) in enumerate(zip(axes, result.outputs)):
            if kind == "fit":
                ax.plot(result.times, result.data[:, j], ".", ms=3, color="0.5", label="data")
                ax.plot(result.times, result.fitted[:, j], "-", color="C0", label="model (fit)")
                ax.legend(loc="best", fontsize=8)
            else:
                ax.plot(result.times, result.residuals[:, j], ".", ms=3, color="C3")
                ax.axhline(0.0, color="k", lw=0.8)
                sigma = result.noise[name]
                for s in (-sigma, sigma):
                    ax.axhline(s, color="0.6", lw=0.8, ls="--")
            ax.set_ylabel(f"{name}{unit(name)}" if kind == "fit"
                          else f"{name}, data − model\n{unit(name).strip()}")  # fmt: skip
            ax.grid(alpha=0.3)
        axes[-1].set_xlabel("time [s]")
        est = ", ".join(f"{k} = {v:.4g}{unit(k)}" for k, v in result.estimates.items())
        fig.suptitle(f"calibration {kind}: {est}", fontsize=9)
        path = out_dir / f"calibration_{kind}.png"
        fig.savefig(path, dpi=110)
        paths.append(path)
    return paths
