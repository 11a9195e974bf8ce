"""Figures of the family analyses: tuning (history, members, response), Lipschitz norms and
term shares, the designer's bound against its check points, calibration fit and residuals.
Each function writes PNG files into a folder and returns their paths."""

import textwrap
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure


def member_label(row, grid_keys):
    """A member's label from its grid values (held-out members may lack some keys)."""
    parts = [f"{k}={row[k]:g}" for k in grid_keys if k in row]
    if "road" in row:
        parts.append(f"road {row['road']}")
    return ", ".join(parts) or "design"


def plot_tune(report: dict, out_dir: Path) -> list[Path]:
    """tune_history.png (objective and loss per iteration) and tune_members.png (the objective
    per member, baseline beside tuned, held-out members hatched)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    obj = report["objective"]
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.add_subplot()
    it = np.arange(len(report["objective_history"]))
    f = lambda xs: np.array([np.nan if x is None else x for x in xs], float)  # noqa: E731
    ax.plot(it, f(report["objective_history"]), label=f"{report['aggregate']} {obj}")
    ax.set_xlabel("iteration")
    ax.set_ylabel(obj)
    ax2 = ax.twinx()
    ax2.plot(it, f(report["loss_history"]), color="C1", ls="--", label="loss (normalised + penalty)")
    ax2.set_ylabel("loss [-]")
    ax.axvline(report["best_iteration"], color="0.6", lw=0.8)
    fig.legend(loc="outside upper center", ncols=2)
    paths = [out_dir / "tune_history.png"]
    fig.savefig(paths[0], dpi=110)

    rows = [(r, False) for r in zip(report["baseline"]["members"], report["tuned"]["members"])]
    if report["held_out"]:
        rows += [(r, True) for r in zip(report["held_out"]["baseline"]["members"],
                                        report["held_out"]["tuned"]["members"])]  # fmt: skip
    keys = [k for k in rows[0][0][0] if k not in (obj, "status", "road")
            and k not in report["constraints"]]  # fmt: skip
    fig = Figure(figsize=(max(6, 0.9 * len(rows) + 2), 4.5), layout="constrained")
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
    ax.set_xticks(x, [member_label(b, keys) + (" (held out)" if h else "") for (b, _), h in rows],
                  rotation=30, ha="right")  # fmt: skip
    ax.set_ylabel(obj)
    ax.legend()
    paths.append(out_dir / "tune_members.png")
    fig.savefig(paths[1], dpi=110)
    return paths


def plot_tune_response(runs: dict, out_dir: Path) -> Path:
    """tune_response.png: body acceleration and tire forces over time, baseline and tuned, at one
    member. `runs`: `title`, `heave` (the body heave coordinate's name) and `sides`, a list of
    (label, ts [s], body acceleration [m/s²], tire forces (n_time, n_tire) [N])."""
    fig = Figure(figsize=(9, 5.5), layout="constrained")
    ax_acc, ax_tire = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
    for color, (side, ts, acc, tire) in zip(("C0", "C2"), runs["sides"]):
        ax_acc.plot(ts, acc, color=color, lw=0.9, label=side)
        ax_tire.plot(ts, np.asarray(tire) / 1e3, color=color, lw=0.8)
    ax_acc.set_ylabel(f"body acceleration ({runs['heave']}) [m/s²]")
    ax_tire.set_ylabel("tire forces [kN]")
    ax_tire.set_xlabel("time [s]")
    ax_acc.legend()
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


def plot_calibration(result, out_dir: str | Path) -> list[Path]:
    """Write calibration_fit.png (data and model per output) and calibration_residuals.png."""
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
            ax.set_ylabel(name if kind == "fit" else f"{name}\ndata − model")
        axes[-1].set_xlabel("time [s]")
        est = ", ".join(f"{k}={v:.4g}" for k, v in result.estimates.items())
        fig.suptitle(f"calibration {kind}: {est}", fontsize=9)
        path = out_dir / f"calibration_{kind}.png"
        fig.savefig(path, dpi=110)
        paths.append(path)
    return paths
