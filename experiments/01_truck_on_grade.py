"""Seed 000 study: the planar and spatial dump trucks climbing a 7 % grade over an obstacle.

Runs experiments/configs/spatial_truck_grade.toml (10 s; irregularities and a 0.2 m bump on the
left track) and experiments/configs/planar_truck_grade.toml (20 s; the same road on the single
track), writes for each

- OUT/<name>.nc: the result Dataset (netCDF),
- OUT/<name>/*.png: the seed-000 figure set (jaxhaul.plotting.plot_run),

and OUT/summary.md: a per-run table (body vertical acceleration, suspension travel, energy
dissipated, solver steps, wall times, status) and a per-corner table (tire force range, lift-off
time, suspension travel from static equilibrium).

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
    """Per-run scalars (SI units) of a single-design result Dataset."""
    t = ds.time.values
    dt = float(t[1] - t[0])
    acc = ds.body_acc.values
    s = ds.suspension_compression.values
    travel = s - s[0]  # from the static equilibrium at t = 0
    return {
        "body_acc_peak": float(np.abs(acc).max()),
        "body_acc_rms": float(np.sqrt(np.mean(acc**2))),
        "compression_max": float(travel.max()),
        "extension_max": float((-travel).max()),
        "energy": float(np.trapezoid(ds.power_dissipated.values, t)),
        "steps": int(ds.num_steps),
        "status": int(ds.status),
        "reason": str(ds.reason.values),
        "dt": dt,
    }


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
        "suspensions. Energy: trapezoid of the total power dissipated over time. Wall time: the "
        "first call includes JIT compilation; the second is the same run compiled.",
        "",
        "| run | model | duration [s] | body acc peak [m/s²] | body acc RMS [m/s²] "
        "| max compression [mm] | max extension [mm] | energy dissipated [kJ] | solver steps "
        "| wall time, first [s] | wall time, compiled [s] | status |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for name, r in results.items():
        m = r["run"]
        status = "ok" if m["status"] == 0 else f"failed ({m['status']}: {m['reason']})"
        lines.append(
            f"| {name} | {r['model']} | {r['duration']:g} | {m['body_acc_peak']:.3f} "
            f"| {m['body_acc_rms']:.3f} | {1e3 * m['compression_max']:.1f} "
            f"| {1e3 * m['extension_max']:.1f} | {m['energy'] / 1e3:.1f} | {m['steps']} "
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
        print(f"[{name}]   wrote {nc} and {len(paths)} figures to {out / name}/", flush=True)
        results[name] = {
            "model": config.model,
            "duration": config.scenario.duration,
            "run": run_metrics(ds),
            "corners": corner_metrics(ds),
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
