#!/usr/bin/env python
"""What a constraint costs: the same tractor and semi-trailer written two ways.

- `TrailerTruck`: the trailer hung on the fifth wheel by its coordinates (6 coordinates, the
  plain Euler-Lagrange normal form, M inverted once per design);
- `HitchedTrailerTruck`: the trailer a free body held at the fifth wheel by a holonomic
  constraint (7 coordinates, 1 multiplier, the saddle-point solve of size 8 at every stage,
  Baumgarte α = β = 10 /s).

Both from experiments/trailer_truck/trailer_truck.py, over the 10 cm bump at 15 m/s for 3 s
(601 save times, Tsit5, rtol 1e-8, atol 1e-9: the defaults). Reported for each: compile and
median run of one `jh.simulate_ride`, accepted steps, one right-hand-side evaluation (jitted,
median of 2000 calls), and a batch of `--designs` trailer loads (`jh.simulate_ride_batch`,
independent steps), with the ratios hitched / plain, and the largest difference of the shared
coordinates between the two runs (the price is in time, not accuracy).

Run from the repository root (about 3 minutes on the 2-core machine):

    .venv/bin/python benchmarks/b4_constraints.py [--designs 64] [--repeats 3] [--out benchmarks/out]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

from xla_flags import set_cpu_flag  # noqa: E402

set_cpu_flag()  # before JAX starts: the flag jaxhaul's own programs carry

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "experiments" / "trailer_truck"))

import equinox as eqx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxhaul as jh  # noqa: E402
from jaxhaul._simulate.ride import initial_state, ride_field  # noqa: E402
from trailer_truck import HitchedTrailerTruck, TrailerTruck  # noqa: E402

ROAD = jh.make_road(jh.CosineBump(0.1, 2.0, 10.0))
SCENARIO = jh.Scenario(speed=15.0, duration=3.0, save_every=0.005)
SHARED = [0, 1, 3, 4, 5, 6]  # the hitched truck's columns of TrailerTruck's coordinates


def _block(tree):
    return jax.block_until_ready(tree)


def _timed(fn, repeats):
    t0 = time.perf_counter()
    out = _block(fn())
    first = time.perf_counter() - t0
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _block(fn())
        runs.append(time.perf_counter() - t0)
    median = statistics.median(runs)
    return out, first - median, median


def _rhs_time(cls, calls=2000):
    vehicle = cls()
    system = jh.ride_system(vehicle, ROAD, SCENARIO)
    field = ride_field(system, vehicle)
    x0, _ = initial_state(vehicle, ROAD, SCENARIO)
    rhs = jax.jit(lambda t, x: field(t, x))
    _block(rhs(0.5, x0))
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(calls):
            y = rhs(0.5, x0)
        _block(y)
        times.append((time.perf_counter() - t0) / calls)
    return statistics.median(times)


def measure(cls, designs, repeats):
    single, compile_s, run_s = _timed(lambda: jh.simulate_ride(cls(), ROAD, SCENARIO), repeats)
    loads = jnp.linspace(8000.0, 25000.0, designs)
    batch_vehicles = eqx.filter_vmap(lambda m: cls(m_t=m))(loads)
    batch, batch_compile_s, batch_s = _timed(
        lambda: jh.simulate_ride_batch(batch_vehicles, ROAD, SCENARIO), repeats)  # fmt: skip
    assert int(single.status) == 0 and np.all(np.asarray(batch.status) == 0)
    return single, {
        "compile_s": compile_s, "run_s": run_s, "steps": int(single.num_steps),
        "rhs_us": 1e6 * _rhs_time(cls), "batch_compile_s": batch_compile_s, "batch_s": batch_s,
        "batch_per_design_ms": 1e3 * batch_s / designs,
    }  # fmt: skip


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default="benchmarks/out")
    args = parser.parse_args(argv)
    plain_run, plain = measure(TrailerTruck, args.designs, args.repeats)
    hitched_run, hitched = measure(HitchedTrailerTruck, args.designs, args.repeats)
    difference = float(np.max(np.abs(np.asarray(hitched_run.q)[:, SHARED] - np.asarray(plain_run.q))))
    rows = [("compile, one run [s]", "compile_s", "{:.2f}"), ("one run [s]", "run_s", "{:.3f}"),
            ("accepted steps", "steps", "{:d}"), ("right-hand side [µs]", "rhs_us", "{:.1f}"),
            (f"compile, batch of {args.designs} [s]", "batch_compile_s", "{:.2f}"),
            (f"batch of {args.designs} [s]", "batch_s", "{:.3f}"),
            ("per design in the batch [ms]", "batch_per_design_ms", "{:.2f}")]  # fmt: skip
    lines = ["| | TrailerTruck (6 coordinates) | HitchedTrailerTruck (7 + 1 multiplier) | ratio |",
             "|---|---|---|---|"]  # fmt: skip
    for label, key, fmt in rows:
        lines.append(f"| {label} | {fmt.format(plain[key])} | {fmt.format(hitched[key])} | "
                     f"{hitched[key] / plain[key]:.2f} |")  # fmt: skip
    lines.append(f"\nLargest difference of the shared coordinates between the runs: {difference:.2e}"
                 " m or rad (both at rtol 1e-8).")  # fmt: skip
    table = "\n".join(lines)
    print(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "b4_constraints.md").write_text(table + "\n")
    versions = {m.__name__: m.__version__ for m in (jax, eqx, np)}
    (out / "b4_constraints.json").write_text(json.dumps(
        {"plain": plain, "hitched": hitched, "difference": difference, "designs": args.designs,
         "repeats": args.repeats, "versions": versions}, indent=2))  # fmt: skip


if __name__ == "__main__":
    main()
