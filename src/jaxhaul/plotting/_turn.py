"""Figures of `jaxhaul turn`: axle path radii and off-tracking against the steering input, and
the swept path (outer and inner radius) of each member's steady turn."""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure


def _nan(values):
    return [np.nan if v is None else v for v in values]


def plot_turn(report: dict, directory: Path) -> list[Path]:
    """`turn_radii.png`: front and rear axle radii (model and low-speed kinematics) and the
    off-tracking against the steer or articulation angle, one line per (preset, load, speed);
    `turn_swept_path.png` (where the report has swept paths): the swept annulus of each
    member at the largest angle, with its axle paths. Returns the files written."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    mem = report["members"]
    angle = "steer_deg" if report["model"] == "rigid-vehicle" else "articulation_deg"
    n = len(mem["preset"])
    groups: dict = {}
    for i in range(n):
        groups.setdefault((mem["preset"][i], mem["load"][i], mem["speed"][i]), []).append(i)
    fig = Figure(figsize=(10.0, 4.8), layout="constrained")
    ax_r, ax_o = fig.subplots(1, 2)
    for k, ((name, load, speed), idx) in enumerate(groups.items()):
        idx = sorted(idx, key=lambda i: mem[angle][i])
        x = [mem[angle][i] for i in idx]
        label = f"{name or report['model']} {load} {speed:g} m/s".replace("  ", " ")
        color = f"C{k % 10}"
        ax_r.plot(x, _nan(report["front_axle_radius_m"][i] for i in idx), "o-", color=color,
                  label=f"{label}: front")  # fmt: skip
        ax_r.plot(x, _nan(report["rear_axle_radius_m"][i] for i in idx), "s--", color=color,
                  ms=3, label="rear")  # fmt: skip
        ax_o.plot(x, _nan(report["offtracking_m"][i] for i in idx), "o-", color=color,
                  label=label)  # fmt: skip
        if "offtracking_kinematic_m" in report:
            ax_o.plot(x, _nan(report["offtracking_kinematic_m"][i] for i in idx), ":",
                      color=color)  # fmt: skip
    ax_r.set_xlabel(f"{angle.removesuffix('_deg')} angle [deg]")
    ax_r.set_ylabel("axle path radius [m]")
    ax_r.set_title("front (solid, circles) and rear (dashed) axle", fontsize=8)
    ax_o.set_xlabel(f"{angle.removesuffix('_deg')} angle [deg]")
    ax_o.set_ylabel("off-tracking [m]")
    ax_o.set_title("front minus rear axle radius (dotted: low-speed kinematics, no slip)",
                   fontsize=8)  # fmt: skip
    for ax in (ax_r, ax_o):
        ax.grid(alpha=0.3)
    handles, labels = ax_o.get_legend_handles_labels()  # one entry per member
    fig.legend(handles, labels, loc="outside lower center", ncols=min(3, len(labels)),
               fontsize=7)  # fmt: skip
    paths = [directory / "turn_radii.png"]
    fig.savefig(paths[0], dpi=120)
    if "swept_width_m" in report:
        paths.append(_plot_swept(report, angle, directory / "turn_swept_path.png"))
    return paths


def _plot_swept(report: dict, angle: str, path: Path) -> Path:
    mem = report["members"]
    best: dict = {}
    for i, name in enumerate(mem["preset"]):
        if report["status"][i] != 0 or report["swept_width_m"][i] is None:
            continue
        key = (name, mem["load"][i])
        if key not in best or abs(mem[angle][i]) > abs(mem[angle][best[key]]):
            best[key] = i
    fig = Figure(figsize=(6.4, 6.0), layout="constrained")
    ax = fig.add_subplot()
    phi = np.linspace(0.0, 0.5 * np.pi, 200)
    for k, ((name, load), i) in enumerate(best.items()):
        color = f"C{k % 10}"
        outer, inner = report["outer_radius_m"][i], report["inner_radius_m"][i]
        ax.plot(outer * np.cos(phi), outer * np.sin(phi), color=color,
                label=f"{name or report['model']} {load}: {mem[angle][i]:g} deg, swept "
                f"{report['swept_width_m'][i]:.2f} m")  # fmt: skip
        ax.plot(inner * np.cos(phi), inner * np.sin(phi), color=color)
        for key, style in (("front_axle_radius_m", "--"), ("rear_axle_radius_m", ":")):
            r = report[key][i]
            ax.plot(r * np.cos(phi), r * np.sin(phi), style, color=color, lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("distance from the turn centre [m]")
    ax.set_ylabel("[m]")
    ax.set_title("Swept path in the steady turn (solid: outer and inner edge; dashed: front "
                 "axle; dotted: rear axle)", fontsize=8)  # fmt: skip
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=120)
    return path
