"""B1 gradient: d(sweep objective)/d(every design's parameters) against the forward sweep.

The objective is the mean over designs of the RMS body vertical acceleration of benchmark B1
(planar truck, X driven at 10 m/s, bilateral tires, Tsit5 rtol 1e-6 / atol 1e-8, 1001 saves).
`jax.grad` differentiates through diffrax (RecursiveCheckpointAdjoint) with respect to the four
suspension parameters of every design at once, for both ways a batch steps: "independent"
(vmap of single runs, each its own steps) and "shared" (the batch as one system,
`simulate_ride_shared`). The gradient is checked against central differences for two parameters
of one design (at rtol 1e-10: at the working tolerance a central difference is itself ~1e-2
wrong).
Usage: .venv/bin/python benchmarks/b1_sweep_gradient.py [--designs 256] [--repeats 3]
"""

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

from xla_flags import set_cpu_flag  # noqa: E402

set_cpu_flag()  # before JAX starts: the flag jaxhaul's own programs carry

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from b1_planar_truck_sweep import (  # noqa: E402
    BUMP, design_arrays, design_grid, HARMONICS, limit_xla_threads, PARAMS, SPEED,
)  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=256)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--max-steps", type=int, default=16_384, help="diffrax step budget")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/out"))
    args = ap.parse_args(argv)
    limit_xla_threads()
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    import jaxhaul as jh

    road = jh.make_road(jh.SumProfile((*(jh.Harmonic(a, w) for a, w in HARMONICS),
                                       jh.CosineBump(*BUMP))))  # fmt: skip
    scenario = jh.Scenario(speed=SPEED, duration=10.0, save_every=0.01)
    settings = jh.SolverSettings(rtol=1e-6, atol=1e-8, dtmax=10.0, max_steps=args.max_steps)
    import dataclasses

    from jaxhaul._simulate.ride import simulate_ride_shared

    names = ("c_s1", "c_s2", "mu_s1", "mu_s2")
    base = jh.PlanarDumpTruck(**{k: v for k, v in PARAMS.items() if k not in names},
                              tire_contact="bilateral")  # fmt: skip
    cs, mus = design_arrays(*design_grid(args.designs))
    rows = jnp.asarray(np.concatenate([cs, mus], axis=1))  # (B, 4): c_s1, c_s2, mu_s1, mu_s2

    def make(row):
        return dataclasses.replace(base, **{n: row[i] for i, n in enumerate(names)})

    def objective(rows, batch_steps, settings=settings):
        settings = dataclasses.replace(settings, batch_steps=batch_steps)
        if batch_steps == "shared":
            batch = simulate_ride_shared(make, rows, road, scenario, settings)
        else:
            batch = jax.vmap(lambda r: jh.simulate_ride(make(r), road, scenario, settings,
                                                        throw=False))(rows)  # fmt: skip
        return jnp.mean(jnp.sqrt(jnp.mean(batch.qdd[:, :, 1] ** 2, axis=1)))

    times, checks = {}, {}
    tight = jh.SolverSettings(rtol=1e-10, atol=1e-12, max_steps=100_000)
    for mode in ("independent", "shared"):
        forward = jax.jit(lambda r, mode=mode: objective(r, mode))
        gradient = jax.jit(jax.grad(lambda r, mode=mode: objective(r, mode)))
        for name, fn in (("forward", forward), ("gradient", gradient)):
            t0 = time.perf_counter()
            jax.block_until_ready(fn(rows))
            first = time.perf_counter() - t0
            runs = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                jax.block_until_ready(fn(rows))
                runs.append(time.perf_counter() - t0)
            times[f"{mode} {name}"] = {"first": first, "median": statistics.median(runs)}
        # Correctness at a tight tolerance on two designs: at the working rtol 1e-6 a central
        # difference with h = 1e-4 carries ~1e-6/1e-4 = 1e-2 relative solver noise.
        two = rows[:2]
        tight_forward = jax.jit(lambda r, mode=mode: objective(r, mode, tight))
        grads = jax.jit(jax.grad(lambda r, mode=mode: objective(r, mode, tight)))(two)
        for j, name in ((0, "c_s1"), (3, "mu_s2")):
            h = 1e-4 * float(two[0, j])
            fd = (float(tight_forward(two.at[0, j].add(h)))
                  - float(tight_forward(two.at[0, j].add(-h)))) / (2 * h)  # fmt: skip
            ad = float(grads[0, j])
            checks[f"{mode} {name}"] = {"autodiff": ad, "central_difference": fd,
                                        "rel_err": abs(ad - fd) / abs(fd)}  # fmt: skip
    ratios = {m: times[f"{m} gradient"]["median"] / times[f"{m} forward"]["median"]
              for m in ("independent", "shared")}  # fmt: skip
    lines = [
        f"## B1 sweep gradient: {args.designs} designs, medians of {args.repeats}",
        "",
        "| pass | first call (incl. compile) [s] | run [s] | per design [ms] |",
        "|---|---|---|---|",
    ]
    for name, t in times.items():
        lines.append(f"| {name} | {t['first']:.2f} | {t['median']:.3f} "
                     f"| {1e3 * t['median'] / args.designs:.3f} |")  # fmt: skip
    lines.append("")
    for mode, ratio in ratios.items():
        lines.append(f"- {mode} steps: gradient / forward {ratio:.2f}x (target <= 3x)")
    lines.append("")
    for name, c in checks.items():
        lines.append(f"- {name.split()[0]} steps, design 0 at rtol 1e-10, d objective / d "
                     f"{name.split()[1]}: autodiff {c['autodiff']:.6e}, central difference "
                     f"{c['central_difference']:.6e}, rel. err {c['rel_err']:.1e}")
    lines.append(f"- load average {os.getloadavg()[0]:.1f}; XLA_FLAGS {os.environ.get('XLA_FLAGS')}")
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "b1_gradient.md").write_text(text)
    (args.out / "b1_gradient.json").write_text(json.dumps({"times": times, "checks": checks,
                                                           "ratios": ratios}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
