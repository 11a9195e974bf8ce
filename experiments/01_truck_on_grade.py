"""Seed 000 study: the planar and spatial dump trucks climbing a 7 % grade over an obstacle.

Runs experiments/configs/spatial_truck_grade.toml (10 s; irregularities and a 0.2 m bump on the
left track) and experiments/configs/planar_truck_grade.toml (20 s; the same road on the single
track), writes for each

- OUT/<name>.nc: the result Dataset (netCDF),
- OUT/<name>/*.png: the seed-000 figure set (jaxhaul.plotting.plot_run),

- OUT/<name>/frf_*.png: amplitude-frequency characteristics (body, pitch, roll accelerations,
  suspension travel, dynamic tire load per unit road height; with and without the wheelbase delay),

and OUT/summary.md: a per-run table (body acceleration, ISO 2631-1 Wk RMS and VDV, suspension
travel, energy dissipated, lift-off, solver steps, wall times, status), a per-corner table (tire
force range, lift-off time, suspension travel from static equilibrium), the modes tables and the
figures embedded.

Usage: python experiments/01_truck_on_grade.py --out out   (about a minute on a 2-core CPU)
"""

import argparse
import time
from pathlib import Path

import numpy as np

import jaxhaul as jh
import jaxhaul.plotting

CONFIGS = Path(__file__).resolve().parent / "configs"
RUNS = ("spatial_truck_grade", "planar_truck_grade")


def run_metrics(ds) -> dict:
    """Per-run scalars (SI units) of a single-design result Dataset (its `ride_metrics`)."""
    return {
        "body_acc_peak": float(ds.body_acc_peak),
        "body_acc_rms": float(ds.body_acc_rms),
        "wk_rms": float(ds.iso2631_wk_rms),
        "wk_vdv": float(ds.iso2631_wk_vdv),
        "compression_max": float(ds.suspension_compression_max),
        "extension_max": float(ds.suspension_extension_max),
        "energy": float(ds.energy_dissipated),
        "liftoff_time": float(ds.liftoff_time),
        "steps": int(ds.num_steps),
        "status": int(ds.status),
        "reason": str(ds.reason.values),
    }


def linear_analysis(config, out_dir: Path) -> dict:
    """Modes table and amplitude-frequency characteristics (FRF plots) about the equilibrium."""
    modes = jh.ride_modes(config.vehicle, config.road, config.scenario)
    f = np.geomspace(0.2, 30.0, 400)
    spatial = "psi" in config.vehicle.coordinate_names
    responses = {
        "both tracks, wheelbase delay": jh.frequency_response(
            config.vehicle, config.road, config.scenario, f, track="both"),
        "both tracks, no delay": jh.frequency_response(
            config.vehicle, config.road, config.scenario, f, track="both", wheelbase_delay=False),
    }  # fmt: skip
    if spatial:
        responses["left track only, delay"] = jh.frequency_response(
            config.vehicle, config.road, config.scenario, f, track="left")
    paths = jaxhaul.plotting.plot_frf_set(responses, out_dir)
    return {"report": modes.report(), "notes": modes.equilibrium.notes, "frf": paths}


def corner_metrics(ds) -> list[dict]:
    """Per-tire (and, where the names match, per-suspension) scalars."""
    dt = float(ds.time.values[1] - ds.time.values[0])
    rows = []
    suspensions = [str(n) for n in ds.suspension.values]
    for tire in (str(n) for n in ds.tire.values):
        f = ds.tire_force.sel(tire=tire).values
        row = {
            "tire": tire,
            "force_min": float(f.min()),
            "force_max": float(f.max()),
            "liftoff": float((ds.tire_in_contact.sel(tire=tire).values == 0).sum() * dt),
        }
        if tire in suspensions:
            s = ds.suspension_compression.sel(suspension=tire).values
            row["compression_max"] = float((s - s[0]).max())
            row["extension_max"] = float((s[0] - s).max())
        rows.append(row)
    return rows


def summary_markdown(results: dict) -> str:
    lines = [
        "# Seed 000: dump trucks on a 7 % grade over a 0.2 m obstacle",
        "",
        "Body acceleration: body centre-of-mass vertical acceleration over the saved samples. "
        "Suspension travel: from the static equilibrium at t = 0 (compression > 0), over all "
        "suspensions. Energy: dissipated in all dampers (Simpson over the samples). ISO 2631-1: "
        "Wk-weighted body acceleration. Lift-off: time with any tire off the ground. Wall time: the "
        "first call includes JIT compilation; the second is the same run compiled.",
        "",
        "| run | model | duration [s] | body acc peak [m/s²] | body acc RMS [m/s²] "
        "| ISO 2631 Wk RMS [m/s²] | VDV [m/s^1.75] "
        "| max compression [mm] | max extension [mm] | energy dissipated [kJ] | lift-off [s] "
        "| solver steps | wall time, first [s] | wall time, compiled [s] | status |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for name, r in results.items():
        m = r["run"]
        status = "ok" if m["status"] == 0 else f"failed ({m['status']}: {m['reason']})"
        lines.append(
            f"| {name} | {r['model']} | {r['duration']:g} | {m['body_acc_peak']:.3f} "
            f"| {m['body_acc_rms']:.3f} | {m['wk_rms']:.3f} | {m['wk_vdv']:.3f} "
            f"| {1e3 * m['compression_max']:.1f} "
            f"| {1e3 * m['extension_max']:.1f} | {m['energy'] / 1e3:.1f} "
            f"| {m['liftoff_time']:.2f} | {m['steps']} "
            f"| {r['wall_first']:.1f} | {r['wall_compiled']:.1f} | {status} |"
        )
    lines += [
        "",
        "Per tire: normal force range, lift-off time (sum of the save interval over samples "
        "with the tire off the ground) and the suspension travel of that corner from static "
        "equilibrium.",
        "",
        "| run | tire | min force [kN] | max force [kN] | lift-off [s] | max compression [mm] "
        "| max extension [mm] |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for name, r in results.items():
        for c in r["corners"]:
            comp = f"{1e3 * c['compression_max']:.1f}" if "compression_max" in c else "-"
            ext = f"{1e3 * c['extension_max']:.1f}" if "extension_max" in c else "-"
            lines.append(
                f"| {name} | {c['tire']} | {c['force_min'] / 1e3:.1f} | {c['force_max'] / 1e3:.1f} "
                f"| {c['liftoff']:.2f} | {comp} | {ext} |"
            )
    for name, r in results.items():
        report = r["linear"]["report"]
        lines += ["", f"## {name}: modes about the static equilibrium (bilateral tires, X driven)",
                  "", "| mode | frequency [Hz] | damping ratio | label |", "|---:|---:|---:|---|"]
        for k, (fr, z, label) in enumerate(zip(report["frequencies_hz"], report["damping_ratios"],
                                                report["labels"]), start=1):  # fmt: skip
            lines.append(f"| {k} | {fr:.3f} | {z:.3f} | {label} |")
        loads = ", ".join(f"{t} {v / 1e3:.1f} kN" for t, v in report["static_tire_forces"].items())
        lines += ["", f"Static tire forces: {loads}."]
        lines += [f"Note: {n}" for n in r["linear"]["notes"]]
        lines += ["", "Figures (time histories, then amplitude-frequency characteristics):", ""]
        lines += [f"![{p.stem}]({name}/{p.name})" for p in r["figures"]]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out", help="output directory (default: out)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    results = {}
    for name in RUNS:
        path = CONFIGS / f"{name}.toml"
        config = jh.load_config(path)
        print(f"[{name}] {config.model}, {config.scenario.duration:g} s at "
              f"{config.scenario.speed:g} m/s on a {100 * float(config.road.grade):g} % grade ...",
              flush=True)  # fmt: skip
        t0 = time.perf_counter()
        ds = jh.run_config(config)
        wall_first = time.perf_counter() - t0
        t0 = time.perf_counter()
        jh.run_config(config)  # the same run again, compiled: the cost of one more run
        wall_compiled = time.perf_counter() - t0
        status = "ok" if int(ds.status) == 0 else f"FAILED: {ds.reason.values}"
        print(f"[{name}]   {int(ds.num_steps)} solver steps, {wall_first:.1f} s "
              f"(incl. compile), {wall_compiled:.1f} s compiled, {status}", flush=True)  # fmt: skip
        nc = out / f"{name}.nc"
        jh.write_dataset(ds, nc)
        paths = jaxhaul.plotting.plot_run(ds, out / name)
        linear = linear_analysis(config, out / name)
        paths += linear["frf"]
        print(f"[{name}]   wrote {nc} and {len(paths)} figures to {out / name}/", flush=True)
        results[name] = {
            "model": config.model,
            "duration": config.scenario.duration,
            "run": run_metrics(ds),
            "corners": corner_metrics(ds),
            "linear": linear,
            "figures": paths,
            "wall_first": wall_first,
            "wall_compiled": wall_compiled,
        }
    text = summary_markdown(results)
    (out / "summary.md").write_text(text)
    print(f"wrote {out / 'summary.md'} (total {time.perf_counter() - t_start:.1f} s)\n")
    print(text)
    return 0 if all(r["run"]["status"] == 0 for r in results.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
