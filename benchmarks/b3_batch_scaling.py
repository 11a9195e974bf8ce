#!/usr/bin/env python
"""Benchmark B3 (spec/benchmarks.md): the B1 sweep at batch sizes B = 1 ... 16384.

Run from the repository root:

    .venv/bin/python benchmarks/b3_batch_scaling.py [--out benchmarks/out] [--with-65536]

The jaxhaul B1 sweep (`b1_planar_truck_sweep.build_jax()["jaxhaul_sweep"]`: the planar dump
truck as `jh.ride_system` builds it, `eqx.filter_jit(eqx.filter_vmap(one_design))`, Tsit5,
PIDController rtol 1e-6 atol 1e-8, 1001 save times on [0, 10] s) is run at each B on B1's
design grid (`design_grid(B)`: a sqrt(B) x sqrt(B) grid over geomspace(0.5, 2)). Each B runs in
its own subprocess, so that its peak memory (`ru_maxrss`) is its own and no compile cache is
shared. Reported per B: compile time (first call - median run), the median of the timed runs
(3 repeats up to B = 4096, 2 above), the time per design and its ratio to that at B = 1024,
accepted steps (mean and max over designs: `vmap(diffeqsolve)` runs max(steps) iterations for the
whole batch), and peak resident memory (total, and the increase over the process just before the
batch is built and run).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

from xla_flags import set_cpu_flag  # noqa: E402

set_cpu_flag()  # before JAX starts: the flag jaxhaul's own programs carry

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import b1_planar_truck_sweep as b1  # noqa: E402  (the problem, its jaxhaul sweep, helpers)

BATCHES = (1, 16, 256, 1024, 4096, 16384)
OPTIONAL = 65536
REFERENCE_B = 1024
WORKER_TIMEOUT_S = 420


def maxrss_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB


def worker(B, repeats, jax_threads, batch_steps, chunk):
    """Runs one batch size; prints one JSON line."""
    pool = b1.limit_xla_threads() if jax_threads == "1" else "XLA default (all cores)"
    J = b1.build_jax()
    block = J["block"]
    jnp = J["jnp"]
    rss_start = maxrss_mib()
    c_scale, mu_scale = b1.design_grid(B)
    if batch_steps == "shared":
        designs = jnp.stack([jnp.asarray(c_scale), jnp.asarray(mu_scale)], axis=1)
        sweep = J["jaxhaul_sweep_shared"]
    else:
        designs = J["make_trucks"](c_scale, mu_scale)
        sweep = J["jaxhaul_sweep"]
    size = min(B, chunk)  # designs in chunks of `size` through one compiled function (a sweep)
    chunks = [J["jax"].tree_util.tree_map(lambda x, i=i: x[i:i + size], designs)
              for i in range(0, B, size)]  # fmt: skip

    def run():
        outs = [b1.to_numpy(block(sweep(c))) for c in chunks]  # each chunk to the host, as a sweep
        return {k: np.concatenate([o[k] for o in outs]) for k in outs[0]}

    t_first, out = b1.timed(run, None)
    rss_after_first = maxrss_mib()
    times = []
    for _ in range(repeats):
        times.append(b1.timed(run, None)[0])
    med = statistics.median(times)
    return dict(
        B=B,
        grid_side=int(round(np.sqrt(B))),
        repeats=repeats,
        batch_steps=batch_steps,
        chunk=size,
        first_call_s=t_first,
        run_times_s=times,
        run_median_s=med,
        compile_s=t_first - med,
        per_design_ms=med / B * 1e3,
        mean_accepted_steps=float(np.mean(out["steps"])),
        max_accepted_steps=int(np.max(out["steps"])),
        mean_rejected_steps=float(np.mean(out["rejected"])),
        all_successful=bool(np.all(out["ok"])),
        # design 0 is the (0.5, 0.5) corner and design B-1 the (2, 2) corner of every grid
        acc_rms_first=float(out["acc_rms"][0]),
        acc_rms_last=float(out["acc_rms"][-1]),
        maxrss_start_mib=rss_start,
        maxrss_after_first_call_mib=rss_after_first,
        maxrss_peak_mib=maxrss_mib(),
        xla_cpu_pool=pool,
        xla_flags=os.environ.get("XLA_FLAGS", ""),
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("benchmarks/out"))
    ap.add_argument("--batches", default=",".join(map(str, BATCHES)))
    ap.add_argument("--with-65536", action="store_true",
                    help=f"also B = {OPTIONAL} (several GB of memory, minutes)")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats for B <= 4096")
    ap.add_argument("--repeats-large", type=int, default=2, help="timed repeats for B > 4096")
    ap.add_argument("--jax-threads", choices=("1", "all"), default="1",
                    help="XLA CPU pool: 1 thread (default, as B1) or XLA's default")
    ap.add_argument("--batch-steps", choices=("independent", "shared"), default="independent",
                    help="vmap(diffeqsolve) (each design its own steps) or one system")
    ap.add_argument("--chunk", type=int, default=16384,
                    help="largest batch in one call: larger B run in chunks of this size")
    ap.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker is not None:
        print(json.dumps(worker(args.worker, args.repeats, args.jax_threads, args.batch_steps,
                                args.chunk)))  # fmt: skip
        return 0

    t_script = time.perf_counter()
    load_start = os.getloadavg()
    batches = [int(s) for s in args.batches.split(",") if s]
    if args.with_65536 and OPTIONAL not in batches:
        batches.append(OPTIONAL)
    results = {}
    for B in batches:
        repeats = args.repeats if B <= 4096 else args.repeats_large
        cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", str(B),
               "--repeats", str(repeats), "--jax-threads", args.jax_threads,
               "--batch-steps", args.batch_steps, "--chunk", str(args.chunk)]  # fmt: skip
        load = os.getloadavg()[0]
        start = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=WORKER_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            results[B] = dict(B=B, status=f"timed out (> {WORKER_TIMEOUT_S} s)")
            print(f"B={B}: timed out", file=sys.stderr)
            continue
        if proc.returncode != 0:
            results[B] = dict(B=B, status=f"failed (rc {proc.returncode})",
                              stderr=proc.stderr[-3000:])  # fmt: skip
            print(f"B={B}: failed\n{proc.stderr[-3000:]}", file=sys.stderr)
            continue
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        r.update(status="ok", subprocess_wall_s=time.perf_counter() - start, load_before=load)
        results[B] = r
        print(f"B={B}: {r['per_design_ms']:.3f} ms/design, compile {r['compile_s']:.1f} s, "
              f"peak {r['maxrss_peak_mib']:.0f} MiB, steps {r['mean_accepted_steps']:.0f} "
              f"({r['max_accepted_steps']})", file=sys.stderr)  # fmt: skip

    ok = {B: r for B, r in results.items() if r["status"] == "ok"}
    ref = ok.get(REFERENCE_B)
    for r in ok.values():
        r["ratio_vs_B1024"] = r["per_design_ms"] / ref["per_design_ms"] if ref else None
        r["peak_increase_mib"] = r["maxrss_peak_mib"] - r["maxrss_start_mib"]
        r["peak_increase_kib_per_design"] = r["peak_increase_mib"] * 1024 / r["B"]
    # the (0.5, 0.5) and (2, 2) corner designs are in every grid: same answers at every B?
    square = [r for r in ok.values() if r["grid_side"] ** 2 == r["B"]]  # corners in the grid
    first = [r["acc_rms_first"] for r in square]
    last = [r["acc_rms_last"] for r in square if r["B"] > 1]
    spread = max(
        (max(v) - min(v)) / abs(np.mean(v)) if len(v) > 1 else 0.0 for v in (first, last or [1.0])
    )

    lines = [f"## B3 batch scaling: the B1 jaxhaul sweep at B designs, {args.batch_steps} steps, "
             f"chunks of up to {args.chunk}", ""]
    lines.append(
        "| B | compile [s] | run [s] (median) | per design [ms] | vs B = 1024 "
        "| accepted steps mean (max) | peak RSS [MiB] | RSS increase [MiB] (KiB/design) |"
    )
    lines.append("|---|---|---|---|---|---|---|---|")
    for B, r in results.items():
        if r["status"] != "ok":
            lines.append(f"| {B} | {r['status']} | | | | | | |")
            continue
        ratio = f"{r['ratio_vs_B1024']:.2f}x" if r["ratio_vs_B1024"] is not None else "-"
        lines.append(
            f"| {B} | {r['compile_s']:.1f} | {r['run_median_s']:.3f} "
            f"({len(r['run_times_s'])} runs) | {r['per_design_ms']:.3f} | {ratio} "
            f"| {r['mean_accepted_steps']:.0f} ({r['max_accepted_steps']}) "
            f"| {r['maxrss_peak_mib']:.0f} | {r['peak_increase_mib']:.0f} "
            f"({r['peak_increase_kib_per_design']:.1f}) |"
        )
    lines.append("")
    xla_flags = next((r["xla_flags"] for r in ok.values()), "")
    pool = next((r["xla_cpu_pool"] for r in ok.values()), "")
    lines.append(
        "Notes: one subprocess per B (its own compile, its own peak memory). compile = first "
        "call - median run. Peak RSS: `ru_maxrss` of the subprocess at its end; the increase is "
        "over its `ru_maxrss` just before the batch is built (jaxhaul imported, XLA client "
        "started), so it includes the compile and the (B, 1001, 8) saved states. Designs on a "
        "sqrt(B) x sqrt(B) grid over geomspace(0.5, 2) (B1's grid at B = 1024; its corners are "
        "in every square grid: acc RMS of the corner designs agrees across those B to "
        f"{spread:.0e} relative). All designs successful: "
        f"{all(r['all_successful'] for r in ok.values())}. XLA CPU pool: {pool}; XLA_FLAGS: "
        f"{xla_flags or '(none)'}. Machine: {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs, 1-min load average {load_start[0]:.1f} at the start, "
        f"{os.getloadavg()[0]:.1f} at the end (other jobs share these cores: compare ratios "
        "within one run)."
    )
    table = "\n".join(lines)
    print(table)

    import diffrax
    import equinox
    import jax
    import jaxlib

    args.out.mkdir(parents=True, exist_ok=True)
    stem = "b3" if args.batch_steps == "independent" else "b3_shared"
    (args.out / f"{stem}.md").write_text(table + "\n")
    raw = dict(
        benchmark="B3",
        batches=batches,
        reference_B=REFERENCE_B,
        results={str(B): r for B, r in results.items()},
        corner_acc_rms_relative_spread=spread,
        xla_cpu_pool=pool,
        xla_flags=xla_flags,
        load_average_start=load_start,
        load_average_end=os.getloadavg(),
        settings=dict(rtol=b1.RTOL, atol=b1.ATOL, max_steps=b1.MAX_STEPS, n_save=b1.N_SAVE,
                      t0=b1.T0, t1=b1.T1, speed=b1.SPEED, params=b1.PARAMS),  # fmt: skip
        versions=dict(python=sys.version.split()[0], jax=jax.__version__,
                      jaxlib=jaxlib.__version__, diffrax=diffrax.__version__,
                      equinox=equinox.__version__, numpy=np.__version__),  # fmt: skip
        machine=dict(platform=platform.platform(), processor=platform.processor(),
                     cpus=os.cpu_count(), memory_gib=os.sysconf("SC_PAGE_SIZE")
                     * os.sysconf("SC_PHYS_PAGES") / 2**30),  # fmt: skip
        total_script_s=time.perf_counter() - t_script,
    )
    (args.out / f"{stem}.json").write_text(json.dumps(raw, indent=2) + "\n")
    print(f"\nwrote {args.out / (stem + '.md')} and {args.out / (stem + '.json')} "
          f"({raw['total_script_s']:.0f} s total)", file=sys.stderr)  # fmt: skip
    return 0 if len(ok) == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
