"""The mine locomotive on a measured-looking track (issue item 5): its sub-models, a stiffness
sweep, traction and braking, and the hunting stability of its lateral sub-model.

The track files in experiments/data are generated irregularities (FRA track-class spectra, sum
of harmonics with random phases: `jaxhaul.rail.generate_track`; each file's
header says how): `track_fra_class2.csv` (a poor mine track), `track_fra_class4.csv`, and
`track_fra_class2_alignment.csv` (the class-2 alignment with level rails, for the lateral
sub-model) and `track_fra_class2_profile.csv` (the class-2 profile, the mean of the two rails,
with no cross-level and no alignment, for the vertical sub-model: a sub-model holds its
suspended coordinates at zero, the wheelsets' roll among them in the vertical one, so a
cross-level under it would press one wheel of each wheelset into its rail).
`--regenerate-tracks` writes them again (they are deterministic). The script runs
the configs in experiments/configs through the same code as the CLI (`run_rail_simulation` of
`jaxhaul simulate`, `jh.rail.run_traction`, `jh.rail.run_stability`):

a. `loco_track_vertical.toml`, `loco_track_lateral.toml`, `loco_track_full.toml`: the 28 t
   four-axle locomotive (model "mine-locomotive") at 5 m/s over the class-2 track as its
   vertical (20 coordinates; profile only), lateral (29; alignment only) and full (69; the
   whole track) sub-model: wheel loads (dynamic over
   static, max and min), lateral positions, flange forces, creepages, run times; a figure of the
   sub-models against the full model.
b. `loco_kpz_sweep.toml`: three primary vertical stiffnesses k_pz in one vmapped batch (vertical
   sub-model): the largest wheel load against k_pz.
c. `traction_mine_locomotive.toml` (constant adhesion 0.17) and
   `loco_traction_curtius_kniffler.toml`: tractive force against speed, critical speed, torque
   per axle, motor voltage.
d. Braking of the traction config's train (its [braking] table, varied here) on downgrades of
   0-40 per mille with goods (60 t trailing) and with people (20 t of man-riding cars), the
   locomotive braking alone and with every wagon braked, against the 40 m / 20 m rule.
e. `loco_stability_lateral.toml`: eigenvalues of the lateral sub-model over 2-80 m/s and its
   critical speed.

Usage:
    .venv/bin/python experiments/08_mine_locomotive.py [--out DIR] [--quick] [--no-docs]
        [--regenerate-tracks]

Writes DIR (default out/08): summary.md, summary.json and the figures loco_track.png,
loco_submodels.png, loco_rail_run_full.png, loco_kpz_sweep.png, loco_traction.png,
loco_braking.png, loco_stability.png; copies them to docs/figures/ unless --no-docs. `--quick`
runs 0.6 s instead of 2 s (a smoke test; the wheelsets then barely leave the lead-in). About 5.5
minutes on 2 CPU cores (most of it the three time runs: the creep damping 2 f22 / V makes the
ODE stiff for the explicit solver), compilation included.
"""

import argparse
import copy
import json
import shutil
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

import jaxhaul as jh
from jaxhaul.config import read_toml, run_rail_simulation
from jaxhaul.plotting import plot_rail_run, plot_stability
from jaxhaul.rail import (
    band_variance,
    FRA_CLASSES,
    fra_psd,
    generate_track,
    read_track_csv,
    TabulatedTrack,
    track_header,
    write_track_csv,
)

HERE = Path(__file__).resolve().parent
CONFIGS, DATA = HERE / "configs", HERE / "data"
DOCS = HERE.parent / "docs" / "figures"
# the shipped tracks: (file, class, seed); 400 m at 0.25 m, wavelengths 1-50 m; lead-in to 4 m:
# a whole spacing past the leading wheelset (3.6 m), so the track under it is zero at t = 0
TRACKS = (("track_fra_class2.csv", 2, 2), ("track_fra_class4.csv", 4, 4))
LENGTH, SPACING, BAND, TAPER = 400.0, 0.25, (1.0, 50.0), (4.0, 1.0)
SUBMODELS = ("vertical", "lateral", "full")
GRADES = np.linspace(0.0, 0.040, 9)  # per unit, downhill
TRAINS = {  # name: (cargo, trailing mass [kg], braked trailing fraction)
    "goods, locomotive brakes": ("goods", 60000.0, 0.0),
    "goods, all wagons braked": ("goods", 60000.0, 1.0),
    "people, locomotive brakes": ("people", 20000.0, 0.0),
    "people, all wagons braked": ("people", 20000.0, 1.0),
}


def write_tracks() -> list[Path]:
    """(Re)write the generated track files of experiments/data (deterministic)."""
    paths = []
    for name, cls, seed in TRACKS:
        track = generate_track(LENGTH, SPACING, cls, seed, BAND, taper=TAPER)
        header = track_header(LENGTH, SPACING, cls, seed, BAND, taper=TAPER)
        paths.append(write_track_csv(DATA / name, track, header=header))
        if cls == 2:
            z = np.zeros_like(np.asarray(track.s))
            level = TabulatedTrack(track.s, z, z, track.y)
            paths.append(write_track_csv(
                DATA / "track_fra_class2_alignment.csv", level,
                header=header + "\nalignment only: z_left = z_right = 0 (for the lateral "
                "sub-model)"))  # fmt: skip
            profile = (track.z_left + track.z_right) / 2
            paths.append(write_track_csv(
                DATA / "track_fra_class2_profile.csv",
                TabulatedTrack(track.s, profile, profile, z),
                header=header + "\nprofile only: z_left = z_right = (z_left + z_right) / 2, y = 0 "
                "(for the vertical sub-model)"))  # fmt: skip
    return paths


def _config(name: str, duration: float | None = None) -> dict:
    """A config as a dict with its track file made absolute (and the duration overridden)."""
    raw = copy.deepcopy(read_toml(CONFIGS / name))
    if "track" in raw:
        raw["track"]["file"] = str((CONFIGS / raw["track"]["file"]).resolve())
    if duration is not None:
        raw["scenario"]["duration"] = duration
    return raw


def track_figure(out: Path) -> dict:
    """The generated tracks: the first 60 m and the periodogram against the FRA spectra."""
    fig = Figure(figsize=(12.0, 7.0), layout="constrained")
    axes = fig.subplots(2, 2)
    stats = {}
    for k, (name, cls, seed) in enumerate(TRACKS):
        t = read_track_csv(DATA / name)
        s = np.asarray(t.s)
        zl, zr, y = (np.asarray(v) for v in (t.z_left, t.z_right, t.y))
        parts = {"profile": (zl + zr) / 2, "crosslevel": zl - zr, "alignment": y}
        stats[name] = {"class": cls, "seed": seed,
                       **{f"{c}_rms_mm": 1e3 * float(np.sqrt(np.mean(v[s > 5.0] ** 2)))
                          for c, v in parts.items()},
                       **{f"{c}_band_rms_mm": 1e3 * float(np.sqrt(band_variance(cls, c, LENGTH)))
                          for c in parts}}  # fmt: skip
        ax = axes[0, k]
        near = s <= 60.0
        ax.plot(s[near], 1e3 * zl[near], lw=0.9, label="left rail height")
        ax.plot(s[near], 1e3 * zr[near], lw=0.9, label="right rail height")
        ax.plot(s[near], 1e3 * y[near], lw=0.9, label="alignment")
        ax.set_title(f"{name}: FRA class {cls}, seed {seed}", fontsize=9)
        ax.set_xlabel("distance s [m]")
        ax.set_ylabel("irregularity [mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        ax = axes[1, k]
        full = s > TAPER[0] + TAPER[1]
        for j, (comp, v) in enumerate(parts.items()):
            x = v[full] - v[full].mean()
            n = x.size
            spec = np.fft.rfft(x * np.hanning(n))
            om = 2 * np.pi * np.fft.rfftfreq(n, SPACING)
            # one-sided periodogram [m^2/(rad/m)], Hann window power-normalised
            pxx = 2 * SPACING * np.abs(spec) ** 2 / (2 * np.pi * np.sum(np.hanning(n) ** 2))
            band = (om >= 2 * np.pi / BAND[1]) & (om <= 2 * np.pi / BAND[0])
            ax.loglog(om[band], pxx[band], lw=0.5, color=f"C{j}", alpha=0.6)
            ax.loglog(om[band], fra_psd(om[band], cls, comp), color=f"C{j}", lw=2,
                      label=f"{comp}: FRA class {cls}")  # fmt: skip
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("spatial angular frequency Omega [rad/m]")
        ax.set_ylabel("one-sided PSD [m^2/(rad/m)]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle("Generated track irregularities (thin: periodogram of the file; thick: the "
                 "FRA spectrum)", fontsize=9)  # fmt: skip
    fig.savefig(out / "loco_track.png", dpi=120)
    return stats


def _run_stats(ds, static: float) -> dict:
    load = ds.normal_load_n.values  # (time, wheelset, side)
    return {
        "coordinates": int(ds.sizes["coordinate"]), "status": str(ds.reason.values),
        "num_steps": int(ds.num_steps), "static_wheel_load_n": static,
        "wheel_load_ratio_max": float(load.max() / static),
        "wheel_load_ratio_min": float(load.min() / static),
        "wheel_load_ratio_max_per_wheel": (load.max(axis=0) / static).round(4).tolist(),
        "lateral_position_max_mm": float(1e3 * np.abs(ds.lateral_position_m.values).max()),
        # the flange force is signed (the side of the contact): its magnitude
        "flange_force_max_n": float(np.abs(ds.flange_force_n.values).max()),
        "flange_contact_share": float(np.mean(ds.flange_force_n.values != 0)),
        "creepage_x_max": float(np.abs(ds.creepage_x.values).max()),
        "creepage_y_max": float(np.abs(ds.creepage_y.values).max()),
        "creep_force_y_max_n": float(np.abs(ds.creep_force_y_n.values).max()),
    }  # fmt: skip


def submodels(out: Path, duration: float | None) -> dict:
    runs, stats, seconds = {}, {}, {}
    for sub in SUBMODELS:
        start = time.perf_counter()
        ds = run_rail_simulation(_config(f"loco_track_{sub}.toml", duration))
        seconds[sub] = time.perf_counter() - start
        runs[sub] = ds
        print(f"  {sub}: {seconds[sub]:.1f} s, {int(ds.num_steps)} steps, {ds.reason.values}",
              flush=True)  # fmt: skip
    static = float(runs["full"].normal_load_n.isel(time=0).mean())
    for sub, ds in runs.items():
        stats[sub] = dict(_run_stats(ds, static), run_time_s=seconds[sub])
    plot_rail_run(runs["full"], out / "full")
    shutil.copy(out / "full" / "rail_run.png", out / "loco_rail_run_full.png")

    fig = Figure(figsize=(12.0, 7.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    t = runs["full"].time.values
    for sub, ls in (("full", "-"), ("vertical", "--")):
        load = runs[sub].normal_load_n.sel(wheelset="ws1") / static
        axes[0].plot(t, load.sel(side="left"), ls, lw=1.0, color="C0", label=f"ws1 left, {sub}")
        axes[0].plot(t, load.mean("side"), ls, lw=1.0, color="C3",
                     label=f"ws1 mean of both wheels, {sub}")  # fmt: skip
    axes[0].set_ylabel("wheel load / static")
    for sub, ls in (("full", "-"), ("lateral", "--")):
        for w in ("ws1", "ws4"):
            v = runs[sub].lateral_position_m.sel(wheelset=w) * 1e3
            axes[1].plot(t, v, ls, lw=1.0, label=f"{w}, {sub}")
            f = runs[sub].flange_force_n.sel(wheelset=w) * 1e-3
            axes[2].plot(t, f, ls, lw=1.0, label=f"{w}, {sub}")
            c = runs[sub].creepage_y.sel(wheelset=w, side="left") * 1e3
            axes[3].plot(t, c, ls, lw=1.0, label=f"{w} left, {sub}")
    axes[1].set_ylabel("lateral position on the track [mm]")
    axes[2].set_ylabel("flange force [kN]")
    axes[3].set_ylabel("lateral creepage [1e-3]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    for ax in axes[2:]:
        ax.set_xlabel("time [s]")
    fig.suptitle("Mine locomotive at 5 m/s on the FRA class-2 track: sub-models (dashed) "
                 "against the full 69-coordinate model (solid); lateral sub-model on the "
                 "alignment only", fontsize=9)  # fmt: skip
    fig.savefig(out / "loco_submodels.png", dpi=120)
    # agreement of the sub-models with the full model on the quantity each is for
    # the vertical sub-model sees the profile (the mean of the rails): compare wheelset loads
    v_full = runs["full"].normal_load_n.values.mean(axis=-1)
    v_vert = runs["vertical"].normal_load_n.values.mean(axis=-1)
    y_full = runs["full"].lateral_position_m.values
    y_lat = runs["lateral"].lateral_position_m.values
    agreement = {
        "wheelset_mean_load_max_abs_difference_vertical_vs_full_n":
            float(np.abs(v_full - v_vert).max()),
        "wheel_load_rms_dynamic_full_n": float(np.sqrt(np.mean((v_full - static) ** 2))),
        "lateral_position_max_abs_difference_lateral_vs_full_mm":
            float(1e3 * np.abs(y_full - y_lat).max()),
    }  # fmt: skip
    return {"runs": stats, "agreement": agreement,
            "duration_s": float(runs["full"].time.values[-1])}


def kpz_sweep(out: Path, duration: float | None) -> dict:
    start = time.perf_counter()
    ds = run_rail_simulation(_config("loco_kpz_sweep.toml", duration))
    seconds = time.perf_counter() - start
    static = float(ds.normal_load_n.isel(design=0, time=0).mean())
    kpz = ds.k_pz.values
    load = ds.normal_load_n.values  # (design, time, wheelset, side)
    ratio_max = (load.max(axis=(1, 2, 3)) / static).tolist()
    ratio_min = (load.min(axis=(1, 2, 3)) / static).tolist()
    rms = np.sqrt(np.mean((load - static) ** 2, axis=(1, 2, 3))).tolist()
    fig = Figure(figsize=(11.0, 4.0), layout="constrained")
    ax, ts = fig.subplots(1, 2)
    ax.plot(kpz / 1e6, ratio_max, "o-", label="max")
    ax.plot(kpz / 1e6, ratio_min, "s-", label="min")
    ax.set_xlabel("primary vertical stiffness k_pz [MN/m]")
    ax.set_ylabel("wheel load / static (all wheels)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    for d in range(kpz.size):
        ts.plot(ds.time.values, load[d, :, 0, 0] / static, lw=1.0,
                label=f"k_pz {kpz[d] / 1e6:.2f} MN/m")  # fmt: skip
    ts.set_xlabel("time [s]")
    ts.set_ylabel("ws1 left wheel load / static")
    ts.grid(alpha=0.3)
    ts.legend(fontsize=8)
    fig.suptitle("Vertical sub-model at 5 m/s on the class-2 track: primary stiffness sweep "
                 "(one vmapped batch)", fontsize=9)  # fmt: skip
    fig.savefig(out / "loco_kpz_sweep.png", dpi=120)
    return {"k_pz_n_m": kpz.tolist(), "wheel_load_ratio_max": ratio_max,
            "wheel_load_ratio_min": ratio_min, "wheel_load_dynamic_rms_n": rms,
            "status": [str(r) for r in ds.reason.values], "run_time_s": seconds}  # fmt: skip


def traction(out: Path) -> dict:
    reports = {"constant 0.17": jh.rail.run_traction(CONFIGS / "traction_mine_locomotive.toml"),
               "Curtius-Kniffler": jh.rail.run_traction(
                   CONFIGS / "loco_traction_curtius_kniffler.toml")}  # fmt: skip
    fig = Figure(figsize=(11.0, 4.2), layout="constrained")
    force, volt = fig.subplots(1, 2)
    for k, (label, r) in enumerate(reports.items()):
        v = np.asarray(r["speeds_m_s"])
        force.plot(v, np.asarray(r["adhesion_limit_n"]) / 1e3, "--", color=f"C{k}", lw=0.9,
                   label=f"adhesion limit, {label}")  # fmt: skip
        force.plot(v, np.asarray(r["tractive_force_n"]) / 1e3, "-", color=f"C{k}", lw=2,
                   label=f"available, {label}")  # fmt: skip
        force.axvline(r["critical_speed_m_s"], color=f"C{k}", lw=0.8, ls=":")
        volt.plot(v, r["motor_voltage_v"], "o-", ms=3, color=f"C{k}", label=label)
    v = np.asarray(reports["constant 0.17"]["speeds_m_s"])
    force.plot(v, np.asarray(reports["constant 0.17"]["power_limit_n"]) / 1e3, "k:",
               label="power limit (42 kW)")  # fmt: skip
    force.set_ylim(0, 1.3 * max(reports["Curtius-Kniffler"]["adhesion_limit_n"]) / 1e3)
    force.set_xlabel("speed [m/s]")
    force.set_ylabel("tractive force [kN]")
    force.grid(alpha=0.3)
    force.legend(fontsize=7)
    volt.axhline(250.0, color="k", lw=0.8, label="line 250 V")
    volt.set_xlabel("speed [m/s]")
    volt.set_ylabel("terminal voltage per motor [V]")
    volt.grid(alpha=0.3)
    volt.legend(fontsize=7)
    fig.suptitle("10 t trolley locomotive (traction_mine_locomotive.toml): tractive force and "
                 "motor voltage; dotted verticals: critical speeds", fontsize=9)  # fmt: skip
    fig.savefig(out / "loco_traction.png", dpi=120)
    keys = ("critical_speed_m_s", "critical_speed_closed_form_m_s", "max_torque_per_axle_nm",
            "line_voltage_speed_m_s", "creep", "braking")  # fmt: skip
    return {label: {k: r.get(k) for k in keys} for label, r in reports.items()}


def braking(out: Path) -> dict:
    base = read_toml(CONFIGS / "traction_mine_locomotive.toml")
    rows = {}
    for name, (cargo, mass, fraction) in TRAINS.items():
        rows[name] = []
        for grade in GRADES:
            raw = copy.deepcopy(base)
            raw["braking"].update(cargo=cargo, trailing_mass=mass,
                                  braked_trailing_fraction=fraction, grade=-float(grade))
            b = jh.rail.run_traction(raw)["braking"]
            rows[name].append({"grade_per_mille": round(1e3 * float(grade), 6), **b})
    fig = Figure(figsize=(8.0, 4.8), layout="constrained")
    ax = fig.add_subplot()
    for k, (name, rs) in enumerate(rows.items()):
        d = [np.nan if r["braking_distance_m"] is None else r["braking_distance_m"] for r in rs]
        ax.plot(1e3 * GRADES, d, "o-" if "goods" in name else "s--", color=f"C{k}",
                ms=7 - 2 * (k % 2), label=name)  # fmt: skip
    ax.axhline(40.0, color="k", lw=1.5, label="rule: 40 m with goods")
    ax.axhline(20.0, color="k", lw=1.5, ls="--", label="rule: 20 m with people")
    ax.set_xlabel("downgrade [per mille]")
    ax.set_ylabel("braking distance from 3.5 m/s [m] (gaps: cannot stop)")
    ax.set_ylim(0, 80)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.suptitle("10 t locomotive, 2 s dead time, braking adhesion 0.17; goods 60 t, people "
                 "20 t trailing", fontsize=9)  # fmt: skip
    fig.savefig(out / "loco_braking.png", dpi=120)
    summary = {}
    for name, rs in rows.items():
        ok = [r["grade_per_mille"] for r in rs if r["within_limit"]]
        stops = [r["grade_per_mille"] for r in rs if r["can_stop"]]
        summary[name] = {"steepest_within_limit_per_mille": max(ok) if ok else None,
                         "steepest_that_stops_per_mille": max(stops) if stops else None}
    return {"rows": rows, "summary": summary}


def stability(out: Path) -> dict:
    start = time.perf_counter()
    report = jh.rail.run_stability(CONFIGS / "loco_stability_lateral.toml")
    seconds = time.perf_counter() - start
    plot_stability(report, out / "stability")
    shutil.copy(out / "stability" / "stability.png", out / "loco_stability.png")
    return {"critical_speed_m_s": report["critical_speed_m_s"],
            "frequency_hz": report["frequency_hz"],
            "unstable_at_lowest_speed": report.get("unstable_at_lowest_speed"),
            "speeds_m_s": report["speeds_m_s"], "max_real_part": report["max_real_part"],
            "run_time_s": seconds}  # fmt: skip


def _f(x, spec=".3f"):
    return "-" if x is None else format(x, spec)


def write_summary(out: Path, results: dict, seconds: dict) -> None:
    trk, sub, kpz = results["tracks"], results["submodels"], results["kpz"]
    tr, br, st = results["traction"], results["braking"], results["stability"]
    lines = ["# Experiment 08: the mine locomotive on a generated FRA track", "",
             "## Tracks (400 m, 0.25 m, wavelengths 1-50 m; RMS past the lead-in / of the "
             "spectrum over the band)", "",
             "| file | class | seed | profile [mm] | cross-level [mm] | alignment [mm] |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    for name, s in trk.items():
        lines.append(f"| {name} | {s['class']} | {s['seed']} | "
                     + " | ".join(f"{s[c + '_rms_mm']:.2f} / {s[c + '_band_rms_mm']:.2f}"
                                  for c in ("profile", "crosslevel", "alignment")) + " |")
    lines += ["", f"## (a) Sub-models at 5 m/s over the class-2 track, {sub['duration_s']:g} s",
              "", "| sub-model | coordinates | run time [s] | steps | wheel load max / min "
              "(/ static) | lateral position max [mm] | flange force max [kN] | in flange "
              "contact | creepage x / y max | status |", "|" + "---|" * 10]  # fmt: skip
    for name, r in sub["runs"].items():
        lines.append(f"| {name} | {r['coordinates']} | {r['run_time_s']:.1f} | {r['num_steps']} "
                     f"| {r['wheel_load_ratio_max']:.3f} / {r['wheel_load_ratio_min']:.3f} | "
                     f"{r['lateral_position_max_mm']:.2f} | {r['flange_force_max_n'] / 1e3:.2f} "
                     f"| {100 * r['flange_contact_share']:.1f} % | {r['creepage_x_max']:.2e} / "
                     f"{r['creepage_y_max']:.2e} | {r['status'] or 'ok'} |")  # fmt: skip
    a = sub["agreement"]
    static = sub["runs"]["full"]["static_wheel_load_n"]
    lines += ["", f"Static wheel load {static / 1e3:.2f} kN. Vertical sub-model (profile "
              f"only) against the full model (whole track): the mean load of a wheelset's two "
              f"wheels differs by at most "
              f"{a['wheelset_mean_load_max_abs_difference_vertical_vs_full_n'] / 1e3:.3f} kN "
              f"(the full model's dynamic wheel-load RMS is "
              f"{a['wheel_load_rms_dynamic_full_n'] / 1e3:.3f} kN). "
              f"Lateral sub-model (alignment only) against the full model (whole track): "
              f"lateral positions differ by at most "
              f"{a['lateral_position_max_abs_difference_lateral_vs_full_mm']:.3f} mm. Run times "
              f"include compilation.", "",
              "## (b) Primary vertical stiffness (vertical sub-model, one batch, "
              f"{kpz['run_time_s']:.1f} s)", "",
              "| k_pz [MN/m] | wheel load max / static | min / static | dynamic RMS [kN] | "
              "status |", "|---|---|---|---|---|"]  # fmt: skip
    for k, hi, lo, rms, s in zip(kpz["k_pz_n_m"], kpz["wheel_load_ratio_max"],
                                 kpz["wheel_load_ratio_min"], kpz["wheel_load_dynamic_rms_n"],
                                 kpz["status"], strict=True):  # fmt: skip
        lines.append(f"| {k / 1e6:.2f} | {hi:.3f} | {lo:.3f} | {rms / 1e3:.3f} | {s or 'ok'} |")
    lines += ["", "## (c) Traction (10 t trolley locomotive, 42 kW at the wheels)", "",
              "| adhesion | critical speed [m/s] | closed form [m/s] | max torque per axle "
              "[N m] | at 0.5 m/s slip [N m] | motor reaches 250 V at [m/s] |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    for label, r in tr.items():
        creep = (r.get("creep") or {}).get("max_torque_per_axle_at_slip_nm")
        lines.append(f"| {label} | {_f(r['critical_speed_m_s'], '.4f')} | "
                     f"{_f(r['critical_speed_closed_form_m_s'], '.4f')} | "
                     f"{_f(r['max_torque_per_axle_nm'], '.1f')} | {_f(creep, '.1f')} | "
                     f"{_f(r['line_voltage_speed_m_s'], '.3f')} |")  # fmt: skip
    lines += ["", "## (d) Braking from 3.5 m/s, 2 s dead time, braking adhesion 0.17, "
              "rolling resistance 0.007", "",
              "| train | " + " | ".join(f"{1e3 * g:g}" for g in GRADES) + " per mille | "
              "steepest within the rule |", "|" + "---|" * (len(GRADES) + 2)]  # fmt: skip
    for name, rs in br["rows"].items():
        cells = [("no stop" if r["braking_distance_m"] is None else
                  f"{r['braking_distance_m']:.1f}" + ("" if r["within_limit"] else " (over)"))
                 for r in rs]  # fmt: skip
        steep = br["summary"][name]["steepest_within_limit_per_mille"]
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {_f(steep, 'g')} |")
    crit = st["critical_speed_m_s"]
    lines += ["", "## (e) Stability of the lateral sub-model (29 coordinates), 2-80 m/s, "
              f"{len(st['speeds_m_s'])} speeds ({st['run_time_s']:.1f} s)", "",
              (f"Critical speed {crit:.4g} m/s at {st['frequency_hz']:.4g} Hz." if crit is not None
               else "Stable over the whole range: no eigenvalue crosses into the right half "
               "plane.") + (" Unstable already at the lowest speed."
                            if st.get("unstable_at_lowest_speed") else "")
              + f" Largest real part: {min(st['max_real_part']):.4g} to "
              f"{max(st['max_real_part']):.4g} 1/s over the range.", "",
              f"Wall time: {', '.join(f'{k} {v:.1f} s' for k, v in seconds.items())} "
              f"(compilation included)."]  # fmt: skip
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    (out / "summary.json").write_text(json.dumps({**results, "seconds": seconds}, indent=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="out/08", help="output folder")
    parser.add_argument("--quick", action="store_true", help="0.6 s time runs (smoke test)")
    parser.add_argument("--no-docs", action="store_true", help="do not copy the figures to "
                        "docs/figures")  # fmt: skip
    parser.add_argument("--regenerate-tracks", action="store_true",
                        help="write the generated track files of experiments/data again")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.regenerate_tracks or not all((DATA / n).exists() for n, _, _ in TRACKS):
        for p in write_tracks():
            print(f"wrote {p}")
    duration = 0.6 if args.quick else None
    results, seconds = {}, {}
    parts = (("tracks", lambda: track_figure(out)), ("traction", lambda: traction(out)),
             ("braking", lambda: braking(out)), ("stability", lambda: stability(out)),
             ("kpz", lambda: kpz_sweep(out, duration)),
             ("submodels", lambda: submodels(out, duration)))  # fmt: skip
    for key, part in parts:
        start = time.perf_counter()
        results[key] = part()
        seconds[key] = time.perf_counter() - start
        print(f"{key}: {seconds[key]:.1f} s", flush=True)
    results["fra_classes"] = {str(k): dict(zip(("A_v", "A_a", "Omega_s", "Omega_c"), v,
                                               strict=True))
                              for k, v in FRA_CLASSES.items()}  # fmt: skip
    write_summary(out, results, seconds)
    if not args.no_docs:
        DOCS.mkdir(parents=True, exist_ok=True)
        for name in ("loco_track", "loco_submodels", "loco_rail_run_full", "loco_kpz_sweep",
                     "loco_traction", "loco_braking", "loco_stability"):  # fmt: skip
            shutil.copy(out / f"{name}.png", DOCS / f"{name}.png")
    print((out / "summary.md").read_text())


if __name__ == "__main__":
    main()
