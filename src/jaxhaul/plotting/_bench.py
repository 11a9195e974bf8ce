"""Figures of the bench stand: the frequency sweep, and the seed's four traces (Figures 3-4)."""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure


def plot_bench_sweep(result) -> Figure:
    """Minimum force ratio, separated fraction and body amplitudes against frequency."""
    r = result.runs
    f = result.frequencies
    fig = Figure(figsize=(9, 6.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    panels = (
        (r.min_force_ratio, "min tire force / static force [-]"),
        (r.separated_fraction, "fraction of time separated [-]"),
        (r.body_acc_amplitude, "body acceleration amplitude [m/s²]"),
        (np.asarray(r.body_disp_amplitude) * 1e3, "body displacement amplitude [mm]"),
    )
    for ax, (y, label) in zip(axes, panels):
        ax.plot(f, np.asarray(y), "o-", ms=3)
        ax.set_ylabel(label)
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.3)
        if result.onset_hz is not None:
            ax.axvline(result.onset_hz, color="C3", ls="--", lw=1,
                       label=f"onset {result.onset_hz:.2f} Hz")  # fmt: skip
    axes[1].plot(f, np.asarray(r.separated_fraction_r0), "s--", ms=3, label="R > R0 (seed)")
    for ax in axes:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    for ax in axes[2:]:
        ax.set_xlabel("support frequency [Hz]")
    fig.suptitle(f"Bench stand, support amplitude {result.amplitude * 1e3:g} mm")
    return fig


def plot_bench_traces(result, index: int) -> Figure:
    """The seed's curves A-D at one frequency: tire force, body acceleration, wheel-to-support
    distance R − R0 and body displacement, over the measured window."""
    r = result.runs
    t = np.asarray(r.ts[index])
    t = t - t[0]
    fig = Figure(figsize=(9, 7), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    panels = (
        (r.tire_force[index], "A: tire force [N]"),
        (r.body_acc[index], "B: body acceleration [m/s²]"),
        (np.asarray(r.wheel_support_distance[index]) * 1e3, "C: R − R0 [mm]"),
        (np.asarray(r.body_disp[index]) * 1e3, "D: body displacement [mm]"),
    )
    for ax, (y, label) in zip(axes, panels):
        ax.plot(t, np.asarray(y), lw=1)
        ax.set_ylabel(label, fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[2].axhline(0.0, color="k", lw=0.5)
    axes[-1].set_xlabel("time in the measured window [s]")
    fig.suptitle(f"Bench stand at {float(result.frequencies[index]):.2f} Hz, amplitude "
                 f"{result.amplitude * 1e3:g} mm")  # fmt: skip
    return fig


def plot_bench(result, out_dir: Path) -> list[Path]:
    """Write the sweep figure and the traces at the most-separated frequency (or the highest)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    separated = np.asarray(result.runs.separated_fraction)
    index = int(np.argmax(separated)) if separated.max() > 0 else len(separated) - 1
    paths = []
    for name, fig in (("bench_sweep.png", plot_bench_sweep(result)),
                      ("bench_traces.png", plot_bench_traces(result, index))):  # fmt: skip
        path = out_dir / name
        fig.savefig(path, dpi=120)
        paths.append(path)
    return paths
