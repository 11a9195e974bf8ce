#!/usr/bin/env python
"""Benchmark B2 (spec/benchmarks.md): cost of autodiff-formed equations against degrees of freedom.

Run from the repository root:

    .venv/bin/python benchmarks/b2_degrees_of_freedom.py [--out benchmarks/out] [--repeats 5]
    .venv/bin/python benchmarks/b2_degrees_of_freedom.py --only-described [--out benchmarks/out]

What it measures, all in this one process (sympy in time-limited subprocesses):

- A chain of n bodies (n = 2, 5, 10, 20, 40, 69): masses m_i joined by springs k_i and dampers c_i
  to each other, the first to a ground that moves harmonically, u(t) = A sin(w t). It is written
  here as a user's own `jh.AbstractLagrangianSystem`:
      T = sum m_i v_i^2 / 2,  Pi = sum k_i (q_i - q_{i-1})^2 / 2,  D = sum c_i (v_i - v_{i-1})^2 / 2,
  with q_0 = u(t), v_0 = u'(t). Each chain's right-hand side is checked against a hand-written
  numpy one at a random state (relative 1e-10) before anything is timed.
- The project's vehicles, `jh.ride_system(vehicle, road, jh.Scenario(speed=10.0))` on the B1 road:
  QuarterCar, PlanarDumpTruck, SpatialDumpTruck (default parameters).
- Vehicles from the generalised description (`jaxhaul._general`, issue 8): the general dump
  truck (`presets/descriptions/general_dump_truck.toml`, 12 coordinates, X prescribed by
  `ride_system` as for the hand-written trucks), and the 69-coordinate mine locomotive
  (`mine_locomotive_description()`) at 5 m/s on a smooth harmonic track (lateral alignment and
  rail heights, below), as three systems: the vertical sub-model (only the z and pitch slots of
  the non-spinning bodies free, 20 coordinates), the lateral one (y, roll, yaw: 29) and the full
  69 coordinates; the others are held at 0 by `jh.suspend`. Designs: every parameter kept, the
  primary and secondary vertical rates k_pz and k_sz over a 16 x 16 grid on geomspace(0.5, 2).
  Their diffeqsolve runs over [0, 0.5] s from the static equilibrium of the perfect track
  (x = 0), timed once. `--only-described` runs these rows (and SpatialDumpTruck beside them)
  alone and writes b2_described.{md,json}; `--skip-described` leaves them out.

For each system: compile time of `jit(normal_form(system))` (one evaluation of x' = F(t, x),
lowering + XLA compile) and of a short `diffeqsolve` (Tsit5, PIDController rtol 1e-6 atol 1e-8,
t in [0, 1] s); the right-hand-side evaluation time (median of repeats, after compile) for one
system and vmapped over 256 designs (chain: k and c scaled over a 16 x 16 grid; vehicles: every
parameter scaled by a factor in [0.9, 1.1]); for the chains also a hand-written JAX right-hand side
beside it. For n <= 8 (n = 2, 3, 5, 8) sympy's derivation: direct Euler-Lagrange equations with
symbolic parameters, then M and f by `linear_eq_to_matrix` and q'' = M^-1 f by `LUsolve`,
each n capped by a time limit (larger n are skipped once one n runs over it).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

from xla_flags import set_cpu_flag  # noqa: E402

set_cpu_flag()  # before JAX starts: the flag jaxhaul's own programs carry

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import b1_planar_truck_sweep as b1  # noqa: E402  (timing helpers, the B1 road, XLA thread pinning)

CHAIN_N = (2, 5, 10, 20, 40, 69)
SYMPY_N = (2, 3, 5, 8)
MASS, STIFFNESS, DAMPING = 100.0, 1.0e4, 50.0  # [kg], [N/m], [N s/m] per body / element
BASE_AMPLITUDE, BASE_FREQUENCY = 0.01, 2.0  # [m], [Hz]
N_DESIGNS = 256
SOLVE_T1 = 1.0
RTOL, ATOL = 1e-6, 1e-8
CHECK_RTOL = 1e-10
TARGET_LOOP_S = 0.08  # each timed RHS loop runs about this long
DESCRIPTIONS = Path(__file__).resolve().parents[1] / "src/jaxhaul/presets/descriptions"
GENERAL_TRUCK = DESCRIPTIONS / "general_dump_truck.toml"
LOCO_SPEED = 5.0  # [m/s]
LOCO_SOLVE_T1 = 0.5  # [s]
# smooth track for the locomotive: (amplitude [m], wavelength [m]) of the lateral alignment and of
# the mean rail height, and of the cross level (left minus right rail, half of it on each rail)
TRACK_ALIGNMENT = ((2.0e-3, 12.0), (3.0e-4, 1.7))
TRACK_VERTICAL = ((1.5e-3, 8.0), (2.0e-4, 1.1))
TRACK_CROSS_LEVEL = ((1.0e-3, 10.0),)


# ---------------------------------------------------------------------------------------------
# numpy reference right-hand side of the chain
# ---------------------------------------------------------------------------------------------


def chain_params_np(n):
    """(m, k, c) of the n-body chain, shape (n,) each (slightly graded so no two are equal)."""
    grade = 1.0 + 0.01 * np.arange(n)
    return MASS * grade, STIFFNESS * grade[::-1], DAMPING * grade


def np_chain_rhs(t, x, m, k, c):
    n = m.shape[0]
    q, v = x[:n], x[n:]
    w = 2 * np.pi * BASE_FREQUENCY
    u, ud = BASE_AMPLITUDE * np.sin(w * t), BASE_AMPLITUDE * w * np.cos(w * t)
    # element forces: element i joins body i-1 (ground for i = 0) and body i
    f = k * (q - np.concatenate([[u], q[:-1]])) + c * (v - np.concatenate([[ud], v[:-1]]))
    net = -f
    net[:-1] += f[1:]
    return np.concatenate([v, net / m])


# ---------------------------------------------------------------------------------------------
# sympy derivation (run in a subprocess: `--sympy-worker n`)
# ---------------------------------------------------------------------------------------------


def sympy_derive(n, relative=False, emit=lambda d: None, simplify=True):
    """Derive q'' of the n-chain with sympy; times of each stage, and a check against numpy.

    `relative`: generalized coordinates r_i = q_i - q_{i-1} (r_1 = q_1 - u), so the mass matrix
    is dense (M_ij = sum of m_l for l >= max(i, j)), as in most vehicle models; in the absolute
    coordinates q_i it is diagonal and the explicit solve is trivial. `emit` gets the times so far
    after each stage (the parent reads the last one if the time limit kills the subprocess).
    """
    import sympy as sp
    from sympy.physics.mechanics import dynamicsymbols

    times = {}
    t0 = time.perf_counter()
    t = sp.Symbol("t")
    q = dynamicsymbols(f"q1:{n + 1}")
    qd = [sp.diff(qi, t) for qi in q]
    m = sp.symbols(f"m1:{n + 1}", positive=True)
    k = sp.symbols(f"k1:{n + 1}", positive=True)
    c = sp.symbols(f"c1:{n + 1}", positive=True)
    A, w = sp.symbols("A omega")
    u = A * sp.sin(w * t)
    prev = [u] + q[:-1]
    prev_d = [sp.diff(u, t)] + qd[:-1]
    if relative:  # q holds r_i; body positions are u + r_1 + ... + r_i
        pos = [u + sum(q[: i + 1]) for i in range(n)]
        vel = [sp.diff(p_, t) for p_ in pos]
        T = sum(m[i] * vel[i] ** 2 / 2 for i in range(n))
        V = sum(k[i] * q[i] ** 2 / 2 for i in range(n))
        D = sum(c[i] * qd[i] ** 2 / 2 for i in range(n))
    else:
        T = sum(m[i] * qd[i] ** 2 / 2 for i in range(n))
        V = sum(k[i] * (q[i] - prev[i]) ** 2 / 2 for i in range(n))
        D = sum(c[i] * (qd[i] - prev_d[i]) ** 2 / 2 for i in range(n))
    L = T - V
    eqs = [
        sp.diff(sp.diff(L, qd[i]), t) - sp.diff(L, q[i]) + sp.diff(D, qd[i]) for i in range(n)
    ]
    times["euler_lagrange_s"] = time.perf_counter() - t0
    emit(times)

    t1 = time.perf_counter()
    x = sp.symbols(f"x1:{n + 1}")
    v = sp.symbols(f"v1:{n + 1}")
    a = sp.symbols(f"a1:{n + 1}")
    subs = {sp.diff(qi, t, 2): ai for qi, ai in zip(q, a)}
    subs.update({qdi: vi for qdi, vi in zip(qd, v)})
    eqs = [sp.expand(e.subs(subs).subs(dict(zip(q, x)))) for e in eqs]
    M, f = sp.linear_eq_to_matrix(eqs, a)
    times["mass_matrix_s"] = time.perf_counter() - t1
    emit(times)

    t2 = time.perf_counter()
    qdd = M.LUsolve(f)
    times["lusolve_s"] = time.perf_counter() - t2
    emit(times)
    t4 = time.perf_counter()
    fn = sp.lambdify((t, x, v, m, k, c, A, w), list(qdd), "numpy")
    times["lambdify_s"] = time.perf_counter() - t4
    times["derivation_s"] = time.perf_counter() - t0  # to a callable, without simplify

    mn, kn, cn = chain_params_np(n)
    rng = np.random.default_rng(n)
    xs = rng.normal(scale=0.01, size=2 * n)
    tt = 0.3
    ref = np_chain_rhs(tt, xs, mn, kn, cn)[n:]
    if relative:  # the same state in relative coordinates; q'' -> r''
        w_ = 2 * np.pi * BASE_FREQUENCY
        u0 = BASE_AMPLITUDE * np.sin(w_ * tt)
        ud0 = BASE_AMPLITUDE * w_ * np.cos(w_ * tt)
        udd0 = -BASE_AMPLITUDE * w_**2 * np.sin(w_ * tt)
        qa, va = xs[:n], xs[n:]
        xs = np.concatenate([np.diff(qa, prepend=u0), np.diff(va, prepend=ud0)])
        ref = np.diff(ref, prepend=udd0)
    got = np.array(fn(tt, xs[:n], xs[n:], mn, kn, cn, BASE_AMPLITUDE, 2 * np.pi * BASE_FREQUENCY))
    times["rel_err_vs_numpy"] = float(np.linalg.norm(got - ref) / np.linalg.norm(ref))
    times["n_ops"] = int(sp.count_ops(qdd))
    emit(times)
    if not simplify:
        return times
    t3 = time.perf_counter()
    qdd = sp.simplify(qdd)
    times["simplify_s"] = time.perf_counter() - t3
    times["n_ops_simplified"] = int(sp.count_ops(qdd))
    times["total_s"] = time.perf_counter() - t0
    return times


def run_sympy(ns, limit_s, relative):
    results = {}
    skip_rest = False
    skip_simplify = False  # once simplify runs over the limit, larger n skip it
    for n in ns:
        if skip_rest:
            results[n] = dict(status=f"skipped (a smaller n took > {limit_s:.0f} s)")
            continue
        cmd = [sys.executable, str(Path(__file__).resolve()), "--sympy-worker", str(n)]
        if relative:
            cmd.append("--sympy-relative")
        if skip_simplify:
            cmd.append("--sympy-no-simplify")
        start = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=limit_s)
        except subprocess.TimeoutExpired as e:
            out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
            done = json.loads(out.strip().splitlines()[-1]) if out.strip() else {}
            stages = ("euler_lagrange_s", "mass_matrix_s", "lusolve_s", "lambdify_s", "simplify_s")
            names = ("Euler-Lagrange", "M, f", "LUsolve", "lambdify and check", "simplify")
            stage = next((nm for st, nm in zip(stages, names) if st not in done), "?")
            results[n] = dict(done, status=f"timed out (> {limit_s:.0f} s) in {stage}")
            print(f"sympy n={n} relative={relative}: {results[n]['status']}", file=sys.stderr)
            if stage == "simplify":
                skip_simplify = True
            else:
                skip_rest = True
            continue
        wall = time.perf_counter() - start
        if proc.returncode != 0:
            results[n] = dict(status="failed", stderr=proc.stderr[-2000:])
            continue
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        r.update(status="ok" if "simplify_s" in r else "ok, simplify skipped",
                 subprocess_wall_s=wall)  # fmt: skip
        results[n] = r
        print(f"sympy n={n} relative={relative}: {r['derivation_s']:.2f} + {r.get('simplify_s')} s (check {r['rel_err_vs_numpy']:.1e})",
              file=sys.stderr)  # fmt: skip
        if r["derivation_s"] > limit_s:
            skip_rest = True
    return results


# ---------------------------------------------------------------------------------------------
# JAX: the chain as a user's Lagrangian system, vehicles, and the measurements
# ---------------------------------------------------------------------------------------------


def build():
    import diffrax as dfx
    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import optimistix as optx

    import jaxhaul as jh

    omega = 2 * np.pi * BASE_FREQUENCY

    class Chain(jh.AbstractLagrangianSystem):
        """n bodies in a row on springs and dampers; body 1 is tied to a moving ground u(t)."""

        m: jax.Array
        k: jax.Array
        c: jax.Array

        @property
        def coordinate_names(self):
            return tuple(f"q{i + 1}" for i in range(self.m.shape[0]))

        def base(self, t):
            return BASE_AMPLITUDE * jnp.sin(omega * t), BASE_AMPLITUDE * omega * jnp.cos(omega * t)

        def kinetic_energy(self, t, q, qd):
            return 0.5 * jnp.sum(self.m * qd**2)

        def potential_energy(self, t, q):
            u, _ = self.base(t)
            s = q - jnp.concatenate([jnp.reshape(u, (1,)), q[:-1]])
            return 0.5 * jnp.sum(self.k * s**2)

        def dissipation(self, t, q, qd):
            _, ud = self.base(t)
            sd = qd - jnp.concatenate([jnp.reshape(ud, (1,)), qd[:-1]])
            return 0.5 * jnp.sum(self.c * sd**2)

        def generalized_forces(self, t, q, qd):
            return jnp.zeros_like(q)

        def has_constant_mass_matrix(self):
            return True

    def hand_chain_rhs(p, t, x):
        """Hand-written vectorised JAX right-hand side of the chain (slices, one concatenate)."""
        m, k, c = p["m"], p["k"], p["c"]
        n = m.shape[0]
        q, v = x[:n], x[n:]
        u = BASE_AMPLITUDE * jnp.sin(omega * t)
        ud = BASE_AMPLITUDE * omega * jnp.cos(omega * t)
        f = k * (q - jnp.concatenate([u[None], q[:-1]])) + c * (
            v - jnp.concatenate([ud[None], v[:-1]])
        )
        net = jnp.concatenate([f[1:], jnp.zeros(1)]) - f
        return jnp.concatenate([v, net / m])

    road = jh.make_road(
        jh.SumProfile(
            tuple(jh.Harmonic(amp, lam) for amp, lam in b1.HARMONICS) + (jh.CosineBump(*b1.BUMP),)
        )
    )
    scenario = jh.Scenario(speed=10.0)

    def chain_case(n):
        m, k, c = chain_params_np(n)
        p = dict(m=jnp.asarray(m), k=jnp.asarray(k), c=jnp.asarray(c))
        side = int(np.sqrt(N_DESIGNS))
        ks, cs = np.meshgrid(np.geomspace(0.5, 2, side), np.geomspace(0.5, 2, side), indexing="ij")
        ks, cs = ks.ravel(), cs.ravel()
        pb = dict(
            m=jnp.broadcast_to(p["m"], (N_DESIGNS, n)),
            k=jnp.asarray(ks[:, None] * k[None]),
            c=jnp.asarray(cs[:, None] * c[None]),
        )
        x0 = jnp.zeros(2 * n)
        return dict(
            name=f"chain n={n}", n=n, params=p, batch=pb, x0=x0,
            make_system=lambda p: Chain(p["m"], p["k"], p["c"]), hand=hand_chain_rhs,
        )  # fmt: skip

    def vehicle_case(vehicle_cls, name=None, hold=()):
        """`hold`: coordinates without static stiffness, held at 0 for the equilibrium only."""
        vehicle = vehicle_cls()
        params, static = eqx.partition(vehicle, eqx.is_inexact_array)

        def make_system(p):
            return jh.ride_system(eqx.combine(p, static), road, scenario)

        factors = jnp.asarray(np.geomspace(0.9, 1.1, N_DESIGNS))
        pb = jax.tree.map(lambda leaf: factors.reshape((-1,) + (1,) * leaf.ndim) * leaf, params)
        if hold:  # as jh.initial_state (bilateral tires, then polished), on the held system
            def held(v):
                return jh.suspend(jh.ride_system(v, road, scenario), {n: 0.0 for n in hold})

            bilateral = dataclasses.replace(vehicle, tire_contact="bilateral")
            guess = jh.static_equilibrium(held(bilateral))
            eq = jh.static_equilibrium(held(vehicle), q_guess=guess.q)
            q = held(vehicle).full_coordinates(0.0, eq.q)
            x0, ok = jnp.concatenate([q, jnp.zeros_like(q)]), eq.result == optx.RESULTS.successful
        else:
            x0, ok = jh.initial_state(vehicle, road, scenario)
        assert bool(ok), f"{vehicle_cls.__name__}: no equilibrium"
        n = make_system(params).n_dof
        return dict(
            name=name or f"{vehicle_cls.__name__} (ride_system)", n=n, params=params, batch=pb,
            x0=x0,
            make_system=make_system, hand=None,
        )  # fmt: skip

    from jaxhaul._general.locomotive import mine_locomotive_description
    from jaxhaul._general.rail_vehicle import described_rail_vehicle
    from jaxhaul._general.road_vehicle import described_vehicle
    from jaxhaul._mechanics.suspend import SuspendedSystem
    from jaxhaul._rail.track import AbstractTrack

    def harmonics(x, terms):
        return sum(a * jnp.sin(2 * np.pi * x / lam) for a, lam in terms)

    class HarmonicTrack(AbstractTrack):
        """Smooth track irregularities (sums of sines over distance), for the locomotive."""

        def alignment(self, x):
            return harmonics(x, TRACK_ALIGNMENT)

        def rail_heights(self, x):
            mean, cross = harmonics(x, TRACK_VERTICAL), harmonics(x, TRACK_CROSS_LEVEL)
            return jnp.stack([mean + cross / 2, mean - cross / 2], axis=-1)

    def loco_case(part):
        """The described mine locomotive: `part` in ("vertical", "lateral", "full")."""
        loco = described_rail_vehicle(mine_locomotive_description())(
            speed=LOCO_SPEED, track=HarmonicTrack()
        )
        names = loco.coordinate_names
        free = dict(
            vertical=lambda n: n.endswith(("_z", "_pitch")),
            lateral=lambda n: n.endswith(("_y", "_roll", "_yaw")),
            full=lambda n: True,
        )[part]
        held = {n: 0.0 for n in names if not free(n)}
        system = jh.suspend(loco, held) if held else loco
        params, static = eqx.partition(system, eqx.is_inexact_array)

        def make_system(p):
            return eqx.combine(p, static)

        def rates(s):
            v = s.system if isinstance(s, SuspendedSystem) else s
            return v.k_pz, v.k_sz

        side = int(np.sqrt(N_DESIGNS))
        fp, fs = np.meshgrid(np.geomspace(0.5, 2, side), np.geomspace(0.5, 2, side), indexing="ij")
        pb = jax.tree.map(lambda leaf: jnp.broadcast_to(leaf, (N_DESIGNS,) + leaf.shape), params)
        k_pz, k_sz = rates(params)
        grid = (jnp.asarray(fp.ravel()) * k_pz, jnp.asarray(fs.ravel()) * k_sz)
        pb = eqx.tree_at(rates, pb, grid)
        n = system.n_dof
        label = dict(vertical="vertical (z, pitch)", lateral="lateral (y, roll, yaw)",
                     full="full")[part]  # fmt: skip
        return dict(
            name=f"described locomotive, {label}", n=n, params=params, batch=pb,
            x0=jnp.zeros(2 * n), make_system=make_system, hand=None,
            solve_t1=LOCO_SOLVE_T1, solve_repeats=1,
        )  # fmt: skip

    def described_cases(parts=("vertical", "lateral", "full")):
        truck = described_vehicle(GENERAL_TRUCK, class_name="GeneralDumpTruck")
        # no lateral or yaw stiffness to the ground: held for the equilibrium solve only
        yield vehicle_case(truck, "general dump truck (described, ride_system)",
                           hold=("Y", "chi", "Y1", "Y2"))
        for part in parts:
            yield loco_case(part)

    def rhs_loop(eval_all):
        """jit of n_eval evaluations in a fori_loop (n_eval traced: no recompile per length)."""

        def body(_, carry):
            t, xs = carry
            return t + 1e-4, xs + 1e-9 * eval_all(t, xs)  # keeps every evaluation live

        def run(t0, xs, n_eval):
            return jax.lax.fori_loop(0, n_eval, body, (t0, xs))[1]

        return jax.jit(run)

    def time_loop(fn, t0, xs, repeats):
        """Per-evaluation time: calibrate the loop length to ~TARGET_LOOP_S, median of repeats."""
        compile_s, _ = b1.timed(lambda: fn(t0, xs, jnp.asarray(1)), jax.block_until_ready)
        n_eval = 16
        while True:
            dt, _ = b1.timed(lambda: fn(t0, xs, jnp.asarray(n_eval)), jax.block_until_ready)
            if dt > TARGET_LOOP_S / 4 or n_eval >= 1 << 20:
                break
            n_eval *= 4
        n_eval = max(16, int(n_eval * TARGET_LOOP_S / max(dt, 1e-9)))
        times = [
            b1.timed(lambda: fn(t0, xs, jnp.asarray(n_eval)), jax.block_until_ready)[0]
            for _ in range(repeats)
        ]
        return dict(
            per_eval_s=statistics.median(times) / n_eval, n_eval=n_eval, times_s=times,
            first_call_s=compile_s,
        )  # fmt: skip

    def lower_compile(fn, *args):
        start = time.perf_counter()
        lowered = jax.jit(fn).lower(*args)
        t_lower = time.perf_counter() - start
        compiled = lowered.compile()
        t_compile = time.perf_counter() - start - t_lower
        return compiled, t_lower, t_compile

    def measure(case, repeats, check):
        make_system, p, pb, x0 = case["make_system"], case["params"], case["batch"], case["x0"]
        n = case["n"]
        out = dict(name=case["name"], n_dof=n)
        rng = np.random.default_rng(n)
        t_check = jnp.asarray(0.3)

        # 1. compile of jit(normal_form(system)) evaluated once (M formed and inverted inside)
        def field_once(p, t, x):
            return jh.normal_form(make_system(p))(t, x)

        x_rand = x0 + jnp.asarray(rng.normal(scale=1e-2, size=x0.shape))
        compiled, t_lower, t_comp = lower_compile(field_once, p, t_check, x_rand)
        out["field_lower_s"], out["field_compile_s"] = t_lower, t_comp
        if check is None:
            assert np.all(np.isfinite(np.asarray(compiled(p, t_check, x_rand)))), case["name"]
        else:
            got = np.asarray(compiled(p, t_check, x_rand))
            ref = check(float(t_check), np.asarray(x_rand))
            err = float(np.linalg.norm(got - ref) / np.linalg.norm(ref))
            out["rel_err_vs_numpy"] = err
            assert err <= CHECK_RTOL, f"{case['name']}: RHS off numpy by {err:.1e}"

        # 2. compile (and run) of a short diffeqsolve
        t1 = case.get("solve_t1", SOLVE_T1)
        out["solve_t1"] = t1

        def solve(p, x0):
            field = jh.normal_form(make_system(p))
            sol = dfx.diffeqsolve(
                dfx.ODETerm(lambda t, x, args: field(t, x)), dfx.Tsit5(), t0=0.0, t1=t1,
                dt0=None, y0=x0, saveat=dfx.SaveAt(t1=True),
                stepsize_controller=dfx.PIDController(rtol=RTOL, atol=ATOL),
                max_steps=100_000, throw=False,
            )  # fmt: skip
            return sol.ys[-1], sol.stats["num_accepted_steps"], sol.result == dfx.RESULTS.successful

        compiled_solve, s_lower, s_comp = lower_compile(solve, p, x0)
        out["solve_lower_s"], out["solve_compile_s"] = s_lower, s_comp
        y1, steps, ok = jax.block_until_ready(compiled_solve(p, x0))
        assert bool(ok), f"{case['name']}: solve failed"
        out["solve_steps"] = int(steps)
        runs = [b1.timed(lambda: compiled_solve(p, x0), jax.block_until_ready)[0]
                for _ in range(case.get("solve_repeats", repeats))]  # fmt: skip
        out["solve_run_s"] = statistics.median(runs)

        # 3. RHS evaluation time: M^-1 formed once per design (as normal_form does), outside
        inv_one = jax.jit(lambda p: jh.normal_form(make_system(p)).inverse_mass)
        inv_batch = jax.jit(jax.vmap(lambda p: jh.normal_form(make_system(p)).inverse_mass))
        minv, minv_b = inv_one(p), inv_batch(pb)

        def eval_one(p, minv, t, x):
            return jh.mechanics.NormalForm(make_system(p), minv)(t, x)

        single = rhs_loop(lambda t, x: eval_one(p, minv, t, x))
        batched = rhs_loop(
            lambda t, xs: jax.vmap(eval_one)(pb, minv_b, t, xs)
        )  # each design at its own t
        xs = jnp.broadcast_to(x_rand, (N_DESIGNS,) + x_rand.shape)
        ts = jnp.linspace(0.0, SOLVE_T1, N_DESIGNS)
        out["rhs_single"] = time_loop(single, t_check, x_rand, repeats)
        out["rhs_batch"] = time_loop(batched, ts, xs, repeats)
        if case["hand"] is not None:
            hand = case["hand"]
            h_single = rhs_loop(lambda t, x: hand(p, t, x))
            h_batched = rhs_loop(lambda t, xs: jax.vmap(hand)(pb, t, xs))
            got = np.asarray(jax.jit(hand)(p, t_check, x_rand))
            ref = check(float(t_check), np.asarray(x_rand))
            out["hand_rel_err_vs_numpy"] = float(np.linalg.norm(got - ref) / np.linalg.norm(ref))
            out["hand_rhs_single"] = time_loop(h_single, t_check, x_rand, repeats)
            out["hand_rhs_batch"] = time_loop(h_batched, ts, xs, repeats)
        return out

    return dict(
        chain_case=chain_case, vehicle_case=vehicle_case, measure=measure,
        vehicles=(jh.QuarterCar, jh.PlanarDumpTruck, jh.SpatialDumpTruck), jax=jax,
        described_cases=described_cases,
    )  # fmt: skip


def us(x):
    return f"{x * 1e6:.3f}" if x < 1e-5 else f"{x * 1e6:.2f}" if x < 1e-4 else f"{x * 1e6:.1f}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("benchmarks/out"))
    ap.add_argument("--repeats", type=int, default=5, help="timed repeats (medians reported)")
    ap.add_argument("--chain-n", default=",".join(map(str, CHAIN_N)))
    ap.add_argument("--sympy-n", default=",".join(map(str, SYMPY_N)))
    ap.add_argument("--sympy-limit", type=float, default=60.0, help="seconds per sympy attempt")
    ap.add_argument("--skip-sympy", action="store_true")
    ap.add_argument("--skip-vehicles", action="store_true")
    ap.add_argument("--only-described", action="store_true",
                    help="only the generalised-description rows (and SpatialDumpTruck beside "
                         "them); writes b2_described.{md,json}")
    ap.add_argument("--skip-described", action="store_true",
                    help="leave out the generalised-description rows")
    ap.add_argument("--loco-parts", default="vertical,lateral,full",
                    help="which locomotive systems to measure")
    ap.add_argument("--jax-threads", choices=("1", "all"), default="1",
                    help="XLA CPU pool: 1 thread (default, as B1) or XLA's default")
    ap.add_argument("--sympy-worker", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--sympy-relative", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--sympy-no-simplify", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.sympy_worker is not None:
        def emit(d):
            print(json.dumps(d), flush=True)

        emit(sympy_derive(args.sympy_worker, args.sympy_relative, emit,
                          not args.sympy_no_simplify))  # fmt: skip
        return 0

    if args.only_described and args.skip_described:
        ap.error("--only-described and --skip-described exclude each other")
    if args.only_described:
        args.skip_sympy, args.chain_n = True, ""
    t_script = time.perf_counter()
    load_start = os.getloadavg()
    # sympy first: its subprocesses then do not compete with XLA compiles
    sympy_ns = [int(s) for s in args.sympy_n.split(",") if s]
    sym = {}
    if not args.skip_sympy:
        sym["absolute coordinates q_i (diagonal M)"] = run_sympy(sympy_ns, args.sympy_limit, False)
        sym["relative coordinates r_i (dense M)"] = run_sympy(sympy_ns, args.sympy_limit, True)

    jax_pool = b1.limit_xla_threads() if args.jax_threads == "1" else "XLA default (all cores)"
    xla_flags = os.environ.get("XLA_FLAGS", "")
    J = build()
    results = []
    for n in [int(s) for s in args.chain_n.split(",") if s]:
        case = J["chain_case"](n)
        m, k, c = chain_params_np(n)
        r = J["measure"](case, args.repeats, lambda t, x: np_chain_rhs(t, x, m, k, c))
        r["kind"] = "chain"
        results.append(r)
        print(f"{r['name']}: field compile {r['field_lower_s'] + r['field_compile_s']:.2f} s, "
              f"solve compile {r['solve_lower_s'] + r['solve_compile_s']:.2f} s, rhs "
              f"{us(r['rhs_single']['per_eval_s'])} us, check {r['rel_err_vs_numpy']:.1e}",
              file=sys.stderr)  # fmt: skip
    vehicles = () if args.skip_vehicles else J["vehicles"]
    if args.only_described:  # the hand-written spatial truck beside the described one
        vehicles = tuple(v for v in J["vehicles"] if v.__name__ == "SpatialDumpTruck")
    for cls in vehicles:
        r = J["measure"](J["vehicle_case"](cls), args.repeats, None)
        r["kind"] = "vehicle"
        results.append(r)
        print(f"{r['name']}: done", file=sys.stderr)
    if not args.skip_described:
        parts = tuple(s for s in args.loco_parts.split(",") if s)
        for case in J["described_cases"](parts):
            print(f"{case['name']} ({case['n']} dof): measuring", file=sys.stderr)
            r = J["measure"](case, args.repeats, None)
            r["kind"] = "described"
            results.append(r)
            print(f"{r['name']}: field compile {r['field_lower_s'] + r['field_compile_s']:.2f} s, "
                  f"solve compile {r['solve_lower_s'] + r['solve_compile_s']:.2f} s, rhs "
                  f"{us(r['rhs_single']['per_eval_s'])} us", file=sys.stderr)  # fmt: skip

    # --- report -----------------------------------------------------------------------------------
    lines = [f"## B2 degrees of freedom: medians of {args.repeats} repeats", ""]
    lines.append(
        "| system | dof | compile jit(normal_form) [s] | compile diffeqsolve [s] "
        f"| solve run [ms] (steps; t1 = {SOLVE_T1:g} s unless noted) | RHS single [us] "
        "| RHS x256, per design [us] "
        "| hand-written JAX single / x256 [us] | autodiff / hand (single, x256) |"
    )
    lines.append("|---|---|---|---|---|---|---|---|---|")
    for r in results:
        hand = "-"
        ratio = "-"
        if "hand_rhs_single" in r:
            hs, hb = r["hand_rhs_single"]["per_eval_s"], r["hand_rhs_batch"]["per_eval_s"]
            hand = f"{us(hs)} / {us(hb / N_DESIGNS)}"
            ratio = (f"{r['rhs_single']['per_eval_s'] / hs:.2f}x, "
                     f"{r['rhs_batch']['per_eval_s'] / hb:.2f}x")  # fmt: skip
        lines.append(
            f"| {r['name']} | {r['n_dof']} | {r['field_lower_s'] + r['field_compile_s']:.2f} "
            f"| {r['solve_lower_s'] + r['solve_compile_s']:.2f} "
            f"| {r['solve_run_s'] * 1e3:.2f} ({r['solve_steps']}"
            + ("" if r["solve_t1"] == SOLVE_T1 else f"; t1 = {r['solve_t1']:g} s") + ") "
            f"| {us(r['rhs_single']['per_eval_s'])} "
            f"| {us(r['rhs_batch']['per_eval_s'] / N_DESIGNS)} | {hand} | {ratio} |"
        )
    lines.append("")
    described = [r for r in results if r["kind"] == "described"]
    if described:
        split = ", ".join(f"{r['name']}: {r['field_lower_s']:.2f} + {r['field_compile_s']:.2f} s"
                          for r in described)  # fmt: skip
        lines.append(
            "Described vehicles: compile of jit(normal_form), trace and lowering + XLA compile: "
            f"{split}. Locomotive: {LOCO_SPEED:g} m/s on a harmonic track (alignment "
            f"{TRACK_ALIGNMENT}, rail height {TRACK_VERTICAL}, cross level {TRACK_CROSS_LEVEL}, "
            f"(amplitude [m], wavelength [m])); x256: k_pz, k_sz over a 16 x 16 grid; its solve "
            "runs from x = 0 and is timed once. The general dump truck's designs scale every "
            "parameter, as for the hand-written vehicles."
        )
        lines.append("")
    chains = [r for r in results if r["kind"] == "chain"]
    if chains:
        errs = ", ".join(f"n={r['n_dof']}: {r['rel_err_vs_numpy']:.0e}" for r in chains)
        lines.append(f"Checks, jaxhaul chain RHS vs hand-written numpy at a random state "
                     f"(relative 2-norm, limit {CHECK_RTOL:g}): {errs}.")  # fmt: skip
        lines.append("")
    if sym:
        lines.append(
            "sympy (symbolic m_i, k_i, c_i, A, omega; direct Euler-Lagrange equations, M and f by "
            "`linear_eq_to_matrix`, q'' = M^-1 f by `LUsolve`, `lambdify` to numpy and a check "
            "against the numpy RHS, then `simplify` of q'' as a last, separate stage; "
            "a subprocess per n, time limit "
            f"{args.sympy_limit:.0f} s):"
        )
        lines.append("")
        lines.append("| coordinates | n | Euler-Lagrange [s] | M, f [s] | LUsolve [s] "
                     "| lambdify [s] | derivation total [s] | ops in q'' | vs numpy "
                     "| simplify [s] (ops after) |")  # fmt: skip
        lines.append("|---|---|---|---|---|---|---|---|---|---|")
        keys = ("euler_lagrange_s", "mass_matrix_s", "lusolve_s", "lambdify_s", "derivation_s")
        for variant, rows in sym.items():
            for n, s in rows.items():
                cells = [f"{s[k]:.3f}" if k in s else "-" for k in keys]
                ops = str(s.get("n_ops", "-"))
                err = f"{s['rel_err_vs_numpy']:.0e}" if "rel_err_vs_numpy" in s else "-"
                if "simplify_s" in s:
                    simp = f"{s['simplify_s']:.2f} ({s['n_ops_simplified']})"
                else:
                    simp = s.get("status", "-")
                lines.append(f"| {variant} | {n} | " + " | ".join(cells)
                             + f" | {ops} | {err} | {simp} |")  # fmt: skip
        lines.append("")
    lines.append(
        "Notes: compile = `jax.jit(...).lower(...)` + `.compile()`. RHS times: evaluations in a "
        "`fori_loop` inside one jit (no dispatch), loop length calibrated to about "
        f"{TARGET_LOOP_S * 1e3:.0f} ms, M^-1 formed once per design outside the loop (as "
        f"`normal_form` does); the x{N_DESIGNS} column is per design-evaluation, each design at "
        "its own t. jaxhaul's energy derivatives use forward mode up to 16 dof and reverse mode "
        f"above. Solve: Tsit5, PIDController rtol {RTOL:g} atol {ATOL:g}, t in [0, {SOLVE_T1:g}] "
        f"s, from rest (chain) or the static equilibrium (vehicles). XLA CPU pool: {jax_pool}; "
        f"XLA_FLAGS: {xla_flags or '(none)'}. Machine: "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, 1-min load "
        f"average {load_start[0]:.1f} at the start, {os.getloadavg()[0]:.1f} at the end."
    )
    table = "\n".join(lines)
    print(table)

    import diffrax
    import equinox
    import jaxlib
    import sympy

    import jaxhaul as jh

    jax = J["jax"]
    args.out.mkdir(parents=True, exist_ok=True)
    stem = "b2_described" if args.only_described else "b2"
    (args.out / f"{stem}.md").write_text(table + "\n")
    raw = dict(
        benchmark="B2",
        repeats=args.repeats,
        n_designs=N_DESIGNS,
        chain=dict(mass=MASS, stiffness=STIFFNESS, damping=DAMPING, grade="1 + 0.01 i",
                   base_amplitude=BASE_AMPLITUDE, base_frequency_hz=BASE_FREQUENCY),  # fmt: skip
        results=results,
        sympy=sym,
        sympy_limit_s=args.sympy_limit,
        xla_cpu_pool=jax_pool,
        xla_flags=xla_flags,
        load_average_start=load_start,
        load_average_end=os.getloadavg(),
        versions=dict(python=sys.version.split()[0], jax=jax.__version__,
                      jaxlib=jaxlib.__version__, diffrax=diffrax.__version__,
                      equinox=equinox.__version__, sympy=sympy.__version__,
                      numpy=np.__version__, jaxhaul=jh.__version__),  # fmt: skip
        machine=dict(platform=platform.platform(), processor=platform.processor(),
                     cpus=os.cpu_count()),  # fmt: skip
        total_script_s=time.perf_counter() - t_script,
    )
    (args.out / f"{stem}.json").write_text(json.dumps(raw, indent=2, default=float) + "\n")
    print(f"\nwrote {args.out / (stem + '.md')} and {args.out / (stem + '.json')} "
          f"({raw['total_script_s']:.0f} s total)", file=sys.stderr)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
