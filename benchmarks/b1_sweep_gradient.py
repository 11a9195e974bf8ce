"""B1 gradient: d(sweep objective)/d(every design's parameters) against the forward sweep.

The objective is the mean over designs of the RMS body vertical acceleration of benchmark B1
(planar truck, X driven at 10 m/s, bilateral tires, Tsit5 rtol 1e-6 / atol 1e-8, 1001 saves).
`eqx.filter_grad` differentiates through diffrax (RecursiveCheckpointAdjoint) for every design at
once; the gradient is checked against central differences for two parameters of one design
(at rtol 1e-10: at the working tolerance a central difference is itself ~1e-2 wrong).
Usage: .venv/bin/python benchmarks/b1_sweep_gradient.py [--designs 256] [--repeats 3]
"""

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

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
    base = {k: v for k, v in PARAMS.items() if k not in ("c_s1", "c_s2", "mu_s1", "mu_s2")}
    cs, mus = design_arrays(*design_grid(args.designs))
    trucks = eqx.filter_vmap(lambda c, m: jh.PlanarDumpTruck(
        **base, c_s1=c[0], c_s2=c[1], mu_s1=m[0], mu_s2=m[1], tire_contact="bilateral",
    ))(jnp.asarray(cs), jnp.asarray(mus))  # fmt: skip

    def objective(trucks):
        batch = eqx.filter_vmap(
            lambda tr: jh.simulate_ride(tr, road, scenario, settings, throw=False))(trucks)
        return jnp.mean(jnp.sqrt(jnp.mean(batch.qdd[:, :, 1] ** 2, axis=1)))

    forward = eqx.filter_jit(objective)
    gradient = eqx.filter_jit(eqx.filter_grad(objective))
    times = {}
    for name, fn in (("forward", forward), ("gradient", gradient)):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(trucks))
        first = time.perf_counter() - t0
        runs = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            jax.block_until_ready(fn(trucks))
            runs.append(time.perf_counter() - t0)
        times[name] = {"first": first, "median": statistics.median(runs)}
    # Correctness at a tight tolerance on design 0 alone: at the working rtol 1e-6 a central
    # difference with h = 1e-4 carries ~1e-6/1e-4 = 1e-2 relative solver noise (10-15 % seen).
    tight = jh.SolverSettings(rtol=1e-10, atol=1e-12, max_steps=100_000)
    one = jax.tree_util.tree_map(lambda x: x[:1], trucks)

    def objective_tight(trucks):
        batch = eqx.filter_vmap(
            lambda tr: jh.simulate_ride(tr, road, scenario, tight, throw=False))(trucks)
        return jnp.mean(jnp.sqrt(jnp.mean(batch.qdd[:, :, 1] ** 2, axis=1)))

    grads = eqx.filter_jit(eqx.filter_grad(objective_tight))(one)
    tight_forward = eqx.filter_jit(objective_tight)
    checks = {}
    for name in ("c_s1", "mu_s2"):
        value = float(getattr(one, name)[0])
        h = 1e-4 * value

        def shifted(delta, name=name):
            leaf = getattr(one, name) + delta
            return float(tight_forward(eqx.tree_at(lambda t: getattr(t, name), one, leaf)))

        fd = (shifted(h) - shifted(-h)) / (2 * h)
        ad = float(getattr(grads, name)[0])
        checks[name] = {"autodiff": ad, "central_difference": fd, "rel_err": abs(ad - fd) / abs(fd)}
    ratio = times["gradient"]["median"] / times["forward"]["median"]
    lines = [
        f"## B1 sweep gradient: {args.designs} designs, medians of {args.repeats}",
        "",
        "| pass | first call (incl. compile) [s] | run [s] | per design [ms] |",
        "|---|---|---|---|",
    ]
    for name, t in times.items():
        lines.append(f"| {name} | {t['first']:.2f} | {t['median']:.3f} "
                     f"| {1e3 * t['median'] / args.designs:.3f} |")  # fmt: skip
    lines += ["", f"gradient / forward: {ratio:.2f}x (target <= 3x)", ""]
    for name, c in checks.items():
        lines.append(f"- design 0 at rtol 1e-10, d objective / d {name}: autodiff {c['autodiff']:.6e}, central "
                     f"difference {c['central_difference']:.6e}, rel. err {c['rel_err']:.1e}")
    lines.append(f"- load average {os.getloadavg()[0]:.1f}; XLA_FLAGS {os.environ.get('XLA_FLAGS')}")
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "b1_gradient.md").write_text(text)
    (args.out / "b1_gradient.json").write_text(json.dumps({"times": times, "checks": checks,
                                                           "ratio": ratio}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
