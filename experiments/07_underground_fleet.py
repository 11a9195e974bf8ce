"""The whole seed-003 fleet on one figure set (issue 7, item 4): stopping distance against speed
and grade beside the US regulatory limit, the turning envelope, and the ramp speed.

Seed 003 (a database of underground haulage vehicles, for the question whether proximity
detection gives a worker time to get clear) prints masses, power, turning radii and dimensions
of 6 category means and 14 representatives; the presets (docs/underground_fleet.md) derive what
the models need. This script runs the configs in experiments/configs through the same code as
the CLI (`jh.fleet.run_stop`, `jh.fleet.run_turn`, `jh.fleet.run_ramp`):

1. `fleet_stop_all.toml`: every preset loaded and empty, 1-8 m/s and 10 mph, level and 1 in 7
   up and down, friction-limited braking (mu 0.6, rolling resistance 0.03) after the 30 CFR
   57.14101 Table M-1 dead time of its weight class (system response + 1 s operator), against
   the M-1 limit; the gap margin for a person detected 10 m ahead.
2. `fleet_turn_articulated.toml` (no-slip wheels; full and half articulation) and
   `fleet_turn_articulated_tires.toml` (brush tires at 1 and 4 m/s); `fleet_turn_shuttle.toml`
   (the rigid all-wheel-steered shuttle cars at 15 and 30 deg): axle radii, off-tracking and
   swept path, against the printed turning radii where the seed has them.
3. `fleet_ramp_all.toml`: steady full-throttle speed up 0-25 % grades from the powertrain model
   (engine curve, gears), beside the power rule.

Usage:
    .venv/bin/python experiments/07_underground_fleet.py [--out DIR]

Writes DIR (default out/07): summary.md, summary.json and the figures fleet_stop_level.png,
fleet_stop_10mph.png, fleet_turning_envelope.png, fleet_ramp_speed.png. About 2 minutes on 2
CPU cores, compilation included.
"""

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import jaxhaul as jh

CONFIGS = Path(__file__).parent / "configs"
MPH10 = 4.4704  # m/s
CATEGORY_COLOURS = {"lhd": "C0", "roof-bolter": "C1", "shuttle-car": "C2", "haul-truck": "C3",
                    "face-driller": "C4", "production-driller": "C5"}  # fmt: skip


def _category(name: str) -> str:
    return name.split("/")[0]


def _select(report: dict, **where) -> list[int]:
    mem = report["members"]
    return [i for i in range(len(report["status"]))
            if all(mem[k][i] == v for k, v in where.items())]  # fmt: skip


def stopping(out: Path) -> dict:
    report = jh.fleet.run_stop(CONFIGS / "fleet_stop_all.toml")
    mem = report["members"]
    names = list(dict.fromkeys(mem["preset"]))
    # stopping distance at 10 mph, loaded, each grade, against the M-1 limit
    table = []
    for name in names:
        row = {"preset": name}
        for grade, label in ((-0.142857, "down"), (0.0, "level"), (0.142857, "up")):
            (i,) = _select(report, preset=name, load="loaded", grade=grade, speed=MPH10)
            row[label] = report["distance_m"][i]
            row[f"{label}_reason"] = report["reason"][i]
            row["limit"] = report["msha_limit_m"][i]
            row["class"] = report["msha_weight_class"][i]
            row["delay"] = mem["delay"][i]
        (i,) = _select(report, preset=name, load="empty", grade=0.0, speed=MPH10)
        row["level_empty"] = report["distance_m"][i]
        table.append(row)

    # Friction-limited stops do not depend on the mass: the presets of one weight class (one
    # dead time) share one curve. One line per class, its M-1 limit dashed in the same colour.
    fig = Figure(figsize=(12.0, 4.4), layout="constrained")
    axes = fig.subplots(1, 3, sharey=True)
    classes = sorted({row["class"] for row in table}, key=lambda c: float(
        c.split("-")[0].replace(",", "")))  # fmt: skip
    speeds = np.linspace(1.0, 8.0, 50)
    for ax, (grade, title) in zip(axes, ((-0.142857, "1 in 7 downhill"), (0.0, "level"),
                                         (0.142857, "1 in 7 uphill")), strict=True):  # fmt: skip
        for k, gross in enumerate(classes):
            members = [r["preset"] for r in table if r["class"] == gross]
            idx = sorted(_select(report, preset=members[0], load="loaded", grade=grade),
                         key=lambda i: mem["speed"][i])  # fmt: skip
            ax.plot([mem["speed"][i] for i in idx],
                    [np.nan if report["distance_m"][i] is None else report["distance_m"][i]
                     for i in idx], "o-", color=f"C{k}", ms=3,
                    label=f"{gross} ({len(members)} presets)")  # fmt: skip
            mass = jh.fleet.fleet_vehicle(members[0])["derived"]["m_loaded"]
            limit = [jh.fleet.msha_limit_m(mass, v)[0] for v in speeds]
            ax.plot(speeds, limit, "--", color=f"C{k}", lw=0.8)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("initial speed [m/s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("stopping distance [m] (dashed: Table M-1 rule)")
    axes[0].legend(fontsize=7, title="M-1 weight class", title_fontsize=7)
    fig.suptitle("Fleet presets, loaded: friction-limited stop (mu 0.6, f_r 0.03) after the "
                 "Table M-1 dead time; uphill runs that stop in the dead time are left out",
                 fontsize=9)  # fmt: skip
    fig.savefig(out / "fleet_stop_level.png", dpi=130)

    fig = Figure(figsize=(9.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(table))
    for k, (label, marker) in enumerate((("down", "v"), ("level", "o"), ("up", "^"))):
        ax.plot(x, [np.nan if r[label] is None else r[label] for r in table], marker,
                label=f"grade {label} (1 in 7)" if label != "level" else "level")  # fmt: skip
    ax.plot(x, [r["limit"] for r in table], "k_", ms=14, mew=2, label="Table M-1 limit")
    ax.set_xticks(x, [r["preset"] for r in table], rotation=70, fontsize=6, ha="right")
    ax.set_ylabel("stopping distance from 10 mph [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(out / "fleet_stop_10mph.png", dpi=130)
    level = [r for r in table if r["level"] is not None]
    return {"table": table, "members": len(report["status"]),
            "not_ok": {reason: report["reason"].count(reason)
                       for reason in set(report["reason"]) if reason},
            "within_limit_level_10mph": sum(r["level"] <= r["limit"] for r in level),
            "stops_short_10m": sum(bool(s) for s in report["stops_short"] if s is not None),
            "stops_short_of": sum(s is not None for s in report["stops_short"])}  # fmt: skip


def turning(out: Path) -> dict:
    art = jh.fleet.run_turn(CONFIGS / "fleet_turn_articulated.toml")
    tires = jh.fleet.run_turn(CONFIGS / "fleet_turn_articulated_tires.toml")
    shuttle = jh.fleet.run_turn(CONFIGS / "fleet_turn_shuttle.toml")
    rows = []
    for report, angle in ((art, "articulation_deg"), (shuttle, "steer_deg")):
        mem = report["members"]
        full = max(mem[angle])
        for i in _select(report, **{angle: full}):
            si = jh.fleet.fleet_vehicle(mem["preset"][i])["si"]
            rows.append({
                "preset": mem["preset"][i], "angle_deg": full, "input": angle,
                "front_axle_radius_m": report["front_axle_radius_m"][i],
                "rear_axle_radius_m": report["rear_axle_radius_m"][i],
                "offtracking_m": report["offtracking_m"][i],
                "inner_radius_m": report.get("inner_radius_m", [None] * 99)[i],
                "outer_radius_m": report.get("outer_radius_m", [None] * 99)[i],
                "swept_width_m": report.get("swept_width_m", [None] * 99)[i],
                "printed_inner_m": si.get("inner_turning_radius"),
                "printed_outer_m": si.get("outer_turning_radius"),
            })  # fmt: skip
    slip = []
    mem = tires["members"]
    for i in range(len(tires["status"])):
        slip.append({"preset": mem["preset"][i], "speed": mem["speed"][i],
                     "front_axle_radius_m": tires["front_axle_radius_m"][i],
                     "rear_axle_radius_m": tires["rear_axle_radius_m"][i],
                     "offtracking_m": tires["offtracking_m"][i],
                     "kinematic_m": tires["front_axle_radius_kinematic_m"][i],
                     "slip_front_deg": tires["slip_angle_front_deg"][i],
                     "slip_rear_deg": tires["slip_angle_rear_deg"][i]})  # fmt: skip

    fig = Figure(figsize=(9.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(rows))
    for k, r in enumerate(rows):
        colour = CATEGORY_COLOURS[_category(r["preset"])]
        if r["outer_radius_m"] is not None:
            ax.plot([k, k], [r["inner_radius_m"], r["outer_radius_m"]], "-", color=colour, lw=6,
                    alpha=0.5, solid_capstyle="butt")  # fmt: skip
        ax.plot(k, r["front_axle_radius_m"], "k.", ms=4)
        if r["printed_inner_m"] is not None:
            ax.plot(k, r["printed_inner_m"], "kx", ms=5)
            ax.plot(k, r["printed_outer_m"], "kx", ms=5)
    ax.plot([], [], "k.", label="front axle path")
    ax.plot([], [], "kx", label="printed inner / outer turning radius")
    ax.plot([], [], "-", color="grey", lw=6, alpha=0.5, label="swept path (model)")
    ax.set_xticks(x, [f"{r['preset']} ({r['angle_deg']:g} deg)" for r in rows], rotation=70,
                  fontsize=6, ha="right")  # fmt: skip
    ax.set_ylabel("radius from the turn centre [m]")
    ax.set_title("Turning envelope at full steering input, 1 m/s (articulated: no-slip wheels; "
                 "shuttle cars: all-wheel steer, brush tires)", fontsize=8)  # fmt: skip
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(out / "fleet_turning_envelope.png", dpi=130)
    printed = [r for r in rows if r["printed_inner_m"] is not None and r["inner_radius_m"]]
    outer_ok = [r for r in printed if abs(r["outer_radius_m"] / r["printed_outer_m"] - 1) < 1e-6]
    return {"full_lock": rows, "slip": slip,
            "inner_worst_rel": max(abs(r["inner_radius_m"] / r["printed_inner_m"] - 1)
                                   for r in printed),
            "outer_worst_rel_where_matched": max(
                abs(r["outer_radius_m"] / r["printed_outer_m"] - 1) for r in outer_ok),
            "outer_matched": [r["preset"] for r in outer_ok],
            "outer_wider": [r["preset"] for r in printed if r not in outer_ok]}  # fmt: skip


def ramp(out: Path) -> dict:
    report = jh.fleet.run_ramp(CONFIGS / "fleet_ramp_all.toml")
    mem = report["members"]
    names = list(dict.fromkeys(mem["preset"]))
    fig = Figure(figsize=(7.5, 5.0), layout="constrained")
    ax = fig.add_subplot()
    at_ramp = []
    for name in names:
        idx = sorted(_select(report, preset=name), key=lambda i: mem["grade"][i])
        speeds = [np.nan if report["ramp_speed_m_s"][i] is None else report["ramp_speed_m_s"][i]
                  for i in idx]  # fmt: skip
        ax.plot([100 * mem["grade"][i] for i in idx], speeds, "-", lw=0.9,
                color=CATEGORY_COLOURS[_category(name)])  # fmt: skip
        (i,) = _select(report, preset=name, grade=0.142857)
        at_ramp.append({"preset": name, "model_m_s": report["ramp_speed_m_s"][i],
                        "rule_m_s": report["rule_ramp_speed_m_s"][i], "gear": report["gear"][i]})
    for cat, colour in CATEGORY_COLOURS.items():
        ax.plot([], [], color=colour, label=cat)
    ax.set_xlabel("grade [%]")
    ax.set_ylabel("steady full-throttle speed, loaded [m/s]")
    ax.set_title("Ramp speed from the powertrain model (engine curve, gears)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(out / "fleet_ramp_speed.png", dpi=130)
    return {"one_in_seven": at_ramp,
            "cannot_climb": sum(1 for s in report["status"] if s != 0)}  # fmt: skip


def _fmt(x, spec="6.2f"):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def write_summary(out: Path, results: dict, seconds: dict) -> None:
    stop, turn, rmp = results["stop"], results["turn"], results["ramp"]
    lines = ["# Experiment 07: the seed-003 fleet", "",
             "## Stopping from 10 mph (4.47 m/s), loaded, friction-limited (mu 0.6, f_r 0.03), "
             "Table M-1 dead time", "",
             "| preset | M-1 class [lb] | dead time [s] | 1 in 7 down [m] | level [m] | "
             "1 in 7 up [m] | level, empty [m] | M-1 limit [m] |", "|" + "---|" * 8]  # fmt: skip
    for r in stop["table"]:
        up = _fmt(r["up"]) if r["up"] is not None else "stops in the dead time"
        lines.append(f"| {r['preset']} | {r['class']} | {r['delay']:g} | {_fmt(r['down'])} | "
                     f"{_fmt(r['level'])} | {up} | {_fmt(r['level_empty'])} | "
                     f"{r['limit']:.2f} |")  # fmt: skip
    lines += ["", f"Within the M-1 limit on the level: {stop['within_limit_level_10mph']} of "
              f"{len(stop['table'])}. Stops short of a person detected 10 m ahead: "
              f"{stop['stops_short_10m']} of {stop['stops_short_of']} runs that stop. Runs not "
              f"ok (of {stop['members']}): {stop['not_ok']}.", "",
              "## Turning at full steering input, 1 m/s", "",
              "| preset | input [deg] | front axle R [m] | rear axle R [m] | off-tracking [m] | "
              "inner [m] | outer [m] | swept width [m] | printed inner / outer [m] |",
              "|" + "---|" * 9]  # fmt: skip
    for r in turn["full_lock"]:
        printed = (f"{r['printed_inner_m']:.3f} / {r['printed_outer_m']:.3f}"
                   if r["printed_inner_m"] is not None else "-")  # fmt: skip
        lines.append(f"| {r['preset']} | {r['angle_deg']:g} | {_fmt(r['front_axle_radius_m'], '.3f')} "
                     f"| {_fmt(r['rear_axle_radius_m'], '.3f')} | {_fmt(r['offtracking_m'], '.4f')} "
                     f"| {_fmt(r['inner_radius_m'], '.3f')} | {_fmt(r['outer_radius_m'], '.3f')} | "
                     f"{_fmt(r['swept_width_m'], '.3f')} | {printed} |")  # fmt: skip
    lines += ["", f"The printed inner turning radius is reproduced by the model to "
              f"{turn['inner_worst_rel']:.1e} (relative, worst) for every articulated preset; "
              f"the printed outer radius to {turn['outer_worst_rel_where_matched']:.1e} for "
              f"{len(turn['outer_matched'])} of them. For the other "
              f"{len(turn['outer_wider'])} ({', '.join(turn['outer_wider'])}) the printed length "
              f"leaves the far end a longer overhang than the outer corner's, and a full-width "
              f"body there sweeps wider than the printed outer radius (the real far ends are "
              f"narrower or rounded).", "",
              "Brush tires (Fiala) at full articulation, against the no-slip front-axle radius:",
              "", "| preset | speed [m/s] | front R [m] | no-slip R [m] | off-tracking [m] | "
              "slip front / rear [deg] |", "|" + "---|" * 6]  # fmt: skip
    for r in turn["slip"]:
        lines.append(f"| {r['preset']} | {r['speed']:g} | {_fmt(r['front_axle_radius_m'], '.3f')} "
                     f"| {r['kinematic_m']:.3f} | {_fmt(r['offtracking_m'], '.3f')} | "
                     f"{_fmt(r['slip_front_deg'], '.2f')} / {_fmt(r['slip_rear_deg'], '.2f')} |")
    lines += ["", "## Ramp speed up 1 in 7, loaded, full throttle", "",
              "| preset | model [m/s] | gear | power rule [m/s] |", "|---|---|---|---|"]
    for r in rmp["one_in_seven"]:
        lines.append(f"| {r['preset']} | {_fmt(r['model_m_s'], '.3f')} | {r['gear']} | "
                     f"{_fmt(r['rule_m_s'], '.3f')} |")
    lines += ["", f"Wall time: {', '.join(f'{k} {v:.1f} s' for k, v in seconds.items())} "
              f"(compilation included)."]  # fmt: skip
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    (out / "summary.json").write_text(json.dumps({**results, "seconds": seconds}, indent=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="out/07", help="output folder")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results, seconds = {}, {}
    for key, part in (("stop", stopping), ("turn", turning), ("ramp", ramp)):
        start = time.perf_counter()
        results[key] = part(out)
        seconds[key] = time.perf_counter() - start
        print(f"{key}: {seconds[key]:.1f} s", flush=True)
    write_summary(out, results, seconds)
    print((out / "summary.md").read_text())


if __name__ == "__main__":
    main()
