"""Calibration example: recover a quarter car's damping, stiffness and a clock offset from a
noisy synthetic "measurement", through `jaxhaul calibrate` (docs/calibration.md).

1. The measurement: `jh.QuarterCar(c_s=1500, k_s=2e4)` over a 5 cm cosine bump at 10 m/s,
   body acceleration and tire force every 0.02 s, on a data clock running 13 ms ahead of the
   model's, with Gaussian noise σ = 0.2 m/s² and 100 N (about 10 % of each signal's std).
2. The config: `experiments/configs/quarter_car_calibrate.toml` fits c_s, k_s and time_shift
   from a start 33 % and 50 % off and zero offset.
3. `jaxhaul calibrate CONFIG OUT/measured.csv --plot OUT`, in process; the estimates with their
   standard errors against the truth, printed and written to OUT/summary.md.

Usage: python experiments/06_calibrate_quarter_car.py [--out out/06] [--seed 0]
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np

import jaxhaul as jh
from jaxhaul.cli import main

CONFIG = Path(__file__).resolve().parent / "configs" / "quarter_car_calibrate.toml"
TRUTH = {"c_s": 1500.0, "k_s": 2.0e4, "time_shift": 0.013}
SIGMA = {"body_acc": 0.2, "tire_force:tire": 100.0}  # [m/s², N]


def measurement(seed: int) -> tuple[np.ndarray, dict]:
    """(times [s], column -> values) of the synthetic measurement on the data clock."""
    car = jh.QuarterCar(c_s=TRUTH["c_s"], k_s=TRUTH["k_s"])
    road = jh.make_road(jh.CosineBump(0.05, 1.0, 2.0))
    sol = jh.simulate_ride(car, road, jh.Scenario(speed=10.0, duration=1.5, save_every=0.005))
    rng = np.random.default_rng(seed)
    model = {"body_acc": np.asarray(sol.qdd)[::4, 0], "tire_force:tire": np.asarray(sol.tire_force)[::4, 0]}
    times = np.asarray(sol.ts)[::4] + TRUTH["time_shift"]
    keep = times <= 1.5  # inside the scenario's duration
    return times[keep], {k: (v + rng.normal(size=v.shape) * SIGMA[k])[keep] for k, v in model.items()}


def main_(out: Path, seed: int) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    times, columns = measurement(seed)
    csv = out / "measured.csv"
    header = ",".join(["time", *columns])
    rows = np.column_stack([times, *columns.values()])
    np.savetxt(csv, rows, delimiter=",", header=header, comments="", fmt="%.9g")
    start = time.perf_counter()
    argv = ["calibrate", str(CONFIG), str(csv), "--out", str(out / "calibration.json"), "--plot", str(out)]
    rc = main(argv, process=False)
    wall = time.perf_counter() - start
    result = json.loads((out / "calibration.json").read_text()) if rc == 0 else None
    return {"rc": rc, "wall_s": wall, "result": result}


def summary(run: dict) -> str:
    r = run["result"]
    lines = ["# Calibration example (experiments/06_calibrate_quarter_car.py)", "",
             f"`jaxhaul calibrate` rc {run['rc']}, {run['wall_s']:.1f} s wall (incl. compilation)", "",
             "| parameter | truth | estimate | std error | (estimate - truth) / se |",
             "|---|---|---|---|---|"]  # fmt: skip
    for name, truth in TRUTH.items():
        est, se = r["estimates"][name], r["std_errors"][name]
        lines.append(f"| {name} | {truth:g} | {est:.6g} | {se:.3g} | {(est - truth) / se:+.2f} |")
    lines += ["", f"condition number {r['condition_number']:.3g}, residual variance "
                  f"{r['residual_variance']:.3f}, {r['num_steps']} Levenberg-Marquardt steps, "
                  f"warnings: {r['warnings'] or 'none'}", "",
              "![fit](calibration_fit.png)", "", "![residuals](calibration_residuals.png)"]  # fmt: skip
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/06"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    run = main_(args.out, args.seed)
    if run["result"] is None:
        raise SystemExit(f"jaxhaul calibrate failed with exit code {run['rc']}")
    text = summary(run)
    (args.out / "summary.md").write_text(text)
    print(text)
