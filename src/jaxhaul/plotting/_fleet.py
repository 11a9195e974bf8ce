"""Figures of the underground fleet: stopping distance against speed per grade, with the
30 CFR 57.14101 Table M-1 limit."""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .._fleet.stopping import (
    FT, MPH, MSHA_CLASS_LABELS, MSHA_SPEEDS_MPH, MSHA_TABLE_M1_PRINTED_FT, msha_rule_distance_ft,
)  # fmt: skip
from ._turn import _nan


def plot_stop(report: dict, directory: Path) -> list[Path]:
    """Stopping distance vs speed, one line per grade, one figure per (preset, load, delay), with
    the 30 CFR 57.14101 Table M-1 limit of the preset's weight class (printed points and the
    rule's curve)."""

    directory.mkdir(parents=True, exist_ok=True)
    mem = report["members"]
    n = len(mem["preset"])
    groups: dict = {}
    for i in range(n):
        groups.setdefault((mem["preset"][i], mem["load"][i], mem["delay"][i]), []).append(i)
    paths = []
    for (name, load, delay), idx in groups.items():
        fig = stop_figure(report, idx)
        path = directory / f"stop_{name.replace('/', '_')}_{load}_delay{delay:g}.png"
        fig.savefig(path, dpi=120)
        paths.append(path)
    return paths


def stop_figure(report: dict, idx: list[int]) -> Figure:
    """The figure of members `idx` of a stop report (one preset, load and dead time): distance
    against speed per grade, the M-1 rule's curve over the speeds (around the speed, for one)
    and the limit at each member's speed."""
    mem = report["members"]
    name, load, delay = mem["preset"][idx[0]], mem["load"][idx[0]], mem["delay"][idx[0]]
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    grades = sorted({mem["grade"][i] for i in idx})
    for g in grades:
        sel = sorted((i for i in idx if mem["grade"][i] == g), key=lambda i: mem["speed"][i])
        ax.plot([mem["speed"][i] for i in sel], _nan(report["distance_m"][i] for i in sel),
                "o-", label=f"grade {g:+.3f}")  # fmt: skip
    k = MSHA_CLASS_LABELS.index(report["msha_weight_class"][idx[0]].removesuffix(" lb"))
    lo, hi = min(mem["speed"][i] for i in idx), max(mem["speed"][i] for i in idx)
    if hi - lo < 1e-9 * hi:  # one speed: the rule drawn around it, so that it shows
        lo, hi = 0.5 * lo, 1.5 * hi
    speeds = np.linspace(lo, hi)
    ax.plot(speeds, [msha_rule_distance_ft(k, s / MPH) * FT for s in speeds], "k--",
            label=f"30 CFR 57.14101 M-1 rule ({MSHA_CLASS_LABELS[k]} lb)")  # fmt: skip
    ax.plot([mem["speed"][i] for i in idx], _nan(report["msha_limit_m"][i] for i in idx), "kx",
            label="M-1 limit at the members' speeds")  # fmt: skip
    ax.plot([s * MPH for s in MSHA_SPEEDS_MPH],
            [d * FT for d in MSHA_TABLE_M1_PRINTED_FT[k]], "ks", ms=3, label="M-1 printed")
    ax.set_xlim(speeds[0] * 0.9, speeds[-1] * 1.05)
    ax.set_xlabel("initial speed [m/s]")
    ax.set_ylabel("stopping distance [m]")
    ax.set_title(f"{name} ({load}), dead time {delay:g} s", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig
