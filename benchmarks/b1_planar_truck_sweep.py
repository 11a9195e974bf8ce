#!/usr/bin/env python
"""Benchmark B1 (spec/benchmarks.md): planar dump truck ride sweep over 1024 suspension designs.

Run from the repository root:

    .venv/bin/python benchmarks/b1_planar_truck_sweep.py \
        [--designs 1024] [--repeats 3] [--out benchmarks/out]

Implementations, all in this one process, timings interleaved repeat by repeat:

- jaxhaul: `eqx.filter_jit(eqx.filter_vmap(one_design))` over a batch of `jh.PlanarDumpTruck`s
  built by `eqx.filter_vmap` over a constructor; equations of motion formed by autodiff from
  T, Pi, D (`jh.normal_form`), diffrax Tsit5 + PIDController. A second jaxhaul row builds the
  RideSystem with `longitudinal_free=False` (as `jh.ride_system` does for a prescribed X).
- hand-written JAX: a vectorised right-hand side (slices of q and q', one concatenate), same
  diffrax settings, `jax.jit(jax.vmap(...))`.
- numba: `@njit(parallel=True)` Dormand-Prince 5(4) with `prange` over designs, run on 2 threads
  and on 1 thread; save times by the method's own 4th-order continuous extension (dense output).
- scipy: numpy right-hand side, `scipy.integrate.solve_ivp(method="RK45", t_eval=...)` in a
  Python loop, timed on a subset of designs and extrapolated to the whole sweep.

Every implementation integrates the same problem: gravity included, started at rest at the
static equilibrium at t = 0 (jaxhaul: `jh.static_equilibrium`; the baselines: the linear solve
of their own right-hand side). Every output is taken relative to each run's own start (the final
state minus the initial state, tire compression change from t = 0), so it is independent of the
gravity convention; the reference is computed both with and without gravity to show that.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from xla_flags import NO_YNN_REDUCE, set_cpu_flag

# ---------------------------------------------------------------------------------------------
# The problem (spec/benchmarks.md, B1)
# ---------------------------------------------------------------------------------------------

PARAMS = dict(
    m_B=8.0e4, J_YB=4.0e5, m1=4.0e3, m2=8.0e3, a=2.0, b=2.5,
    c_s1=1.2e6, c_s2=2.4e6, mu_s1=6.0e4, mu_s2=1.2e5,
    c_w1=4.0e6, c_w2=8.0e6, mu_w1=1.0e4, mu_w2=2.0e4,
)  # fmt: skip
SPEED = 10.0  # [m/s]
HARMONICS = ((0.02, 7.0), (0.01, 2.3))  # (amplitude [m], wavelength [m])
BUMP = (0.2, 2.0, 30.0)  # (bump height [m], length [m], start [m]): 0.1 (1 - cos) on [30, 32]
T0, T1, N_SAVE = 0.0, 10.0, 1001
RTOL, ATOL = 1e-6, 1e-8  # working tolerances of every implementation
REF_RTOL = REF_ATOL = 1e-12  # tight reference (diffrax Dopri8, hand-written RHS)
AGREEMENT = 1e-4  # spec: every implementation agrees with the reference to 1e-4 relative
MAX_STEPS = 16_384  # diffrax step limit for the working runs (mean use is ~1.5k)
REF_MAX_STEPS = 1_000_000
DT0 = None  # diffrax initial step: None = Hairer's selection, the same for every JAX variant
DTMAX = None  # no step-size cap, for every JAX variant
FACTORS = np.geomspace(0.5, 2.0, 32)  # design grid axis (spec)

TS_NP = np.linspace(T0, T1, N_SAVE)


def design_grid(n_designs: int):
    """Scale factors (stiffness, damping) per design: the 32 x 32 geomspace grid (row-major)."""
    side = max(1, math.ceil(math.sqrt(n_designs)))
    axis = FACTORS if side == 32 else np.geomspace(0.5, 2.0, side)
    c_scale, mu_scale = np.meshgrid(axis, axis, indexing="ij")
    return c_scale.ravel()[:n_designs].copy(), mu_scale.ravel()[:n_designs].copy()


def design_arrays(c_scale, mu_scale):
    """Per-design (c_s1, c_s2) and (mu_s1, mu_s2), shape (B, 2)."""
    cs = np.stack([PARAMS["c_s1"] * c_scale, PARAMS["c_s2"] * c_scale], axis=1)
    mus = np.stack([PARAMS["mu_s1"] * mu_scale, PARAMS["mu_s2"] * mu_scale], axis=1)
    return cs, mus


def spread(n_total: int, n_pick: int) -> np.ndarray:
    return np.unique(np.round(np.linspace(0, n_total - 1, min(n_pick, n_total))).astype(int))


# ---------------------------------------------------------------------------------------------
# numpy right-hand side (scipy baseline, equilibria for numba), "typical engineer" style
# ---------------------------------------------------------------------------------------------


def np_road(x):
    """h(x) and dh/dx of the B1 road (works on scalars and arrays)."""
    h = 0.0
    dh = 0.0
    for amp, lam in HARMONICS:
        w = 2 * np.pi / lam
        h = h + amp * np.sin(w * x)
        dh = dh + amp * w * np.cos(w * x)
    height, length, start = BUMP
    u = (x - start) / length
    inside = (u >= 0) & (u <= 1)
    h = h + np.where(inside, 0.5 * height * (1 - np.cos(2 * np.pi * u)), 0.0)
    dh = dh + np.where(inside, 0.5 * height * 2 * np.pi / length * np.sin(2 * np.pi * u), 0.0)
    return h, dh


def np_rhs(t, x, cs1, cs2, mus1, mus2, g):
    """x' for x = (Z, phi, Z1, Z2, and rates); x may be (8,) or (8, n_time)."""
    p = PARAMS
    a, b = p["a"], p["b"]
    Z, phi, Z1, Z2, Zd, phid, Z1d, Z2d = x
    s1 = Z1 - (Z + a * phi)
    s2 = Z2 - (Z - b * phi)
    F1 = cs1 * s1 + mus1 * (Z1d - (Zd + a * phid))
    F2 = cs2 * s2 + mus2 * (Z2d - (Zd - b * phid))
    X = SPEED * t
    h1, dh1 = np_road(X + a)
    h2, dh2 = np_road(X - b)
    W1 = p["c_w1"] * (h1 - Z1) + p["mu_w1"] * (SPEED * dh1 - Z1d)
    W2 = p["c_w2"] * (h2 - Z2) + p["mu_w2"] * (SPEED * dh2 - Z2d)
    return np.array([
        Zd, phid, Z1d, Z2d,
        (F1 + F2) / p["m_B"] - g,
        (a * F1 - b * F2) / p["J_YB"],
        (W1 - F1) / p["m1"] - g,
        (W2 - F2) / p["m2"] - g,
    ])  # fmt: skip


def np_equilibrium(cs1, cs2, mus1, mus2, g):
    """q with q'' = 0 at t = 0, q' = 0 (the right-hand side is affine in q: one linear solve)."""
    zero = np.zeros(8)
    acc0 = np_rhs(0.0, zero, cs1, cs2, mus1, mus2, g)[4:]
    A = np.empty((4, 4))
    for j in range(4):
        e = zero.copy()
        e[j] = 1.0
        A[:, j] = np_rhs(0.0, e, cs1, cs2, mus1, mus2, g)[4:] - acc0
    return np.linalg.solve(A, -acc0)


def run_scipy(cs, mus, g, indices):
    """solve_ivp RK45 loop over `indices`; returns outputs (rows in `indices` order)."""
    from scipy.integrate import solve_ivp

    n = len(indices)
    out = dict(
        final_dev=np.empty((n, 8)), acc_rms=np.empty(n), front_dc_max=np.empty(n),
        nfev=np.empty(n), ok=np.empty(n, dtype=bool),
    )  # fmt: skip
    a = PARAMS["a"]
    for k, i in enumerate(indices):
        pars = (cs[i, 0], cs[i, 1], mus[i, 0], mus[i, 1], g)
        x0 = np.concatenate([np_equilibrium(*pars), np.zeros(4)])
        sol = solve_ivp(
            np_rhs, (T0, T1), x0, method="RK45", t_eval=TS_NP, rtol=RTOL, atol=ATOL, args=pars
        )
        y = sol.y  # (8, n_time)
        acc = np_rhs(sol.t, y, *pars)[4]
        delta = np_road(SPEED * sol.t + a)[0] - y[2]
        out["final_dev"][k] = y[:, -1] - x0
        out["acc_rms"][k] = np.sqrt(np.mean(acc**2))
        out["front_dc_max"][k] = np.max(np.abs(delta - delta[0]))
        out["nfev"][k] = sol.nfev
        out["ok"][k] = sol.success
    return out


# ---------------------------------------------------------------------------------------------
# numba Dormand-Prince 5(4), prange over designs
# ---------------------------------------------------------------------------------------------


def build_numba():
    """Compile-on-first-call numba kernel (compile time is measured as part of the first call)."""
    from numba import njit, prange

    p = PARAMS
    a, b, v = p["a"], p["b"], SPEED
    mB, J, m1, m2 = p["m_B"], p["J_YB"], p["m1"], p["m2"]
    cw1, cw2, muw1, muw2 = p["c_w1"], p["c_w2"], p["mu_w1"], p["mu_w2"]
    (A1, L1), (A2, L2) = HARMONICS
    w1, w2 = 2 * math.pi / L1, 2 * math.pi / L2
    BH, BL, BX = BUMP
    BW = 2 * math.pi / BL

    # Dormand-Prince 5(4) tableau; E = b - b_hat; P: 4th-order continuous extension (as scipy).
    C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
    AM = np.array([
        [0, 0, 0, 0, 0],
        [1 / 5, 0, 0, 0, 0],
        [3 / 40, 9 / 40, 0, 0, 0],
        [44 / 45, -56 / 15, 32 / 9, 0, 0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ])  # fmt: skip
    BB = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
    EE = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
    PP = np.array([
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ])  # fmt: skip

    @njit(cache=False)
    def road(x):
        h = A1 * math.sin(w1 * x) + A2 * math.sin(w2 * x)
        dh = A1 * w1 * math.cos(w1 * x) + A2 * w2 * math.cos(w2 * x)
        u = (x - BX) / BL
        if u >= 0.0 and u <= 1.0:
            h += 0.5 * BH * (1.0 - math.cos(2 * math.pi * u))
            dh += 0.5 * BH * BW * math.sin(2 * math.pi * u)
        return h, dh

    @njit(cache=False)
    def rhs(t, y, cs1, cs2, mus1, mus2, g, out):
        F1 = cs1 * (y[2] - y[0] - a * y[1]) + mus1 * (y[6] - y[4] - a * y[5])
        F2 = cs2 * (y[3] - y[0] + b * y[1]) + mus2 * (y[7] - y[4] + b * y[5])
        X = v * t
        h1, dh1 = road(X + a)
        h2, dh2 = road(X - b)
        W1 = cw1 * (h1 - y[2]) + muw1 * (v * dh1 - y[6])
        W2 = cw2 * (h2 - y[3]) + muw2 * (v * dh2 - y[7])
        out[0] = y[4]
        out[1] = y[5]
        out[2] = y[6]
        out[3] = y[7]
        out[4] = (F1 + F2) / mB - g
        out[5] = (a * F1 - b * F2) / J
        out[6] = (W1 - F1) / m1 - g
        out[7] = (W2 - F2) / m2 - g

    @njit(cache=False)
    def rms_scaled(x, y, ynew, rtol, atol):
        acc = 0.0
        for j in range(8):
            sc = atol + rtol * max(abs(y[j]), abs(ynew[j]))
            acc += (x[j] / sc) ** 2
        return math.sqrt(acc / 8)

    @njit(cache=False)
    def one(ts, y0, cs1, cs2, mus1, mus2, g, rtol, atol, final):
        n_save = ts.shape[0]
        t1 = ts[n_save - 1]
        K = np.empty((7, 8))
        y = y0.copy()
        ynew = np.empty(8)
        ystage = np.empty(8)
        err = np.empty(8)
        fs = np.empty(8)
        t = ts[0]
        rhs(t, y, cs1, cs2, mus1, mus2, g, K[0])
        # Initial step (Hairer, Norsett & Wanner II.4; as scipy and diffrax).
        d0 = 0.0
        d1 = 0.0
        for j in range(8):
            sc = atol + rtol * abs(y[j])
            d0 += (y[j] / sc) ** 2
            d1 += (K[0, j] / sc) ** 2
        d0 = math.sqrt(d0 / 8)
        d1 = math.sqrt(d1 / 8)
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        for j in range(8):
            ystage[j] = y[j] + h0 * K[0, j]
        rhs(t + h0, ystage, cs1, cs2, mus1, mus2, g, fs)
        d2 = 0.0
        for j in range(8):
            sc = atol + rtol * abs(y[j])
            d2 += ((fs[j] - K[0, j]) / sc) ** 2
        d2 = math.sqrt(d2 / 8) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** 0.2
        h = min(100 * h0, h1)
        # Outputs at the first save time.
        a0 = K[0, 4]
        sum_acc2 = a0 * a0
        delta0 = road(v * t + a)[0] - y[2]
        dcmax = 0.0
        k_save = 1
        n_acc = 0
        n_rej = 0
        last_rejected = False
        while t < t1:
            last = t + h >= t1
            if last:
                h = t1 - t
            for s in range(1, 6):
                for j in range(8):
                    acc = y[j]
                    for r in range(s):
                        acc += h * AM[s, r] * K[r, j]
                    ystage[j] = acc
                rhs(t + C[s] * h, ystage, cs1, cs2, mus1, mus2, g, K[s])
            for j in range(8):
                acc = y[j]
                for r in range(6):
                    acc += h * BB[r] * K[r, j]
                ynew[j] = acc
            tnew = t1 if last else t + h
            rhs(tnew, ynew, cs1, cs2, mus1, mus2, g, K[6])
            for j in range(8):
                acc = 0.0
                for r in range(7):
                    acc += EE[r] * K[r, j]
                err[j] = h * acc
            en = rms_scaled(err, y, ynew, rtol, atol)
            if en <= 1.0:
                # Save times in (t, tnew]: the 4th-order continuous extension.
                while k_save < n_save and ts[k_save] <= tnew:
                    ti = ts[k_save]
                    x = (ti - t) / h
                    for j in range(8):
                        acc = 0.0
                        for r in range(7):
                            qr = 0.0
                            xp = 1.0
                            for c in range(4):
                                xp *= x
                                qr += PP[r, c] * xp
                            acc += K[r, j] * qr
                        ystage[j] = y[j] + h * acc
                    if ti == tnew:
                        for j in range(8):
                            ystage[j] = ynew[j]
                    rhs(ti, ystage, cs1, cs2, mus1, mus2, g, fs)
                    sum_acc2 += fs[4] * fs[4]
                    dc = abs(road(v * ti + a)[0] - ystage[2] - delta0)
                    if dc > dcmax:
                        dcmax = dc
                    k_save += 1
                t = tnew
                for j in range(8):
                    y[j] = ynew[j]
                    K[0, j] = K[6, j]
                n_acc += 1
                factor = 10.0 if en == 0.0 else min(10.0, 0.9 * en**-0.2)
                if last_rejected:
                    factor = min(1.0, factor)
                h *= factor
                last_rejected = False
            else:
                h *= max(0.2, 0.9 * en**-0.2)
                n_rej += 1
                last_rejected = True
        for j in range(8):
            final[j] = y[j] - y0[j]
        return math.sqrt(sum_acc2 / n_save), dcmax, n_acc, n_rej

    @njit(parallel=True, cache=False)
    def sweep(ts, y0s, cs, mus, g, rtol, atol, final, acc_rms, dcmax, n_acc, n_rej):
        for i in prange(cs.shape[0]):
            r = one(ts, y0s[i], cs[i, 0], cs[i, 1], mus[i, 0], mus[i, 1], g, rtol, atol, final[i])
            acc_rms[i] = r[0]
            dcmax[i] = r[1]
            n_acc[i] = r[2]
            n_rej[i] = r[3]

    def run(y0s, cs, mus, g):
        B = cs.shape[0]
        out = dict(
            final_dev=np.empty((B, 8)), acc_rms=np.empty(B), front_dc_max=np.empty(B),
            steps=np.empty(B, dtype=np.int64), rejected=np.empty(B, dtype=np.int64),
        )  # fmt: skip
        sweep(TS_NP, y0s, cs, mus, g, RTOL, ATOL, out["final_dev"], out["acc_rms"],
              out["front_dc_max"], out["steps"], out["rejected"])  # fmt: skip
        out["ok"] = np.isfinite(out["acc_rms"])
        return out

    return run


# ---------------------------------------------------------------------------------------------
# JAX: jaxhaul (autodiff) and hand-written right-hand side, same diffrax settings
# ---------------------------------------------------------------------------------------------


def build_jax():
    import diffrax as dfx
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    import jaxhaul as jh

    assert jax.config.jax_enable_x64, "jaxhaul enables float64 on import"
    ts = jnp.asarray(TS_NP)
    road = jh.make_road(
        jh.SumProfile(
            tuple(jh.Harmonic(amp, lam) for amp, lam in HARMONICS) + (jh.CosineBump(*BUMP),)
        )
    )
    p = PARAMS

    def solve(field, x0, solver, rtol, atol, max_steps, args=None):
        return dfx.diffeqsolve(
            dfx.ODETerm(field), solver, t0=T0, t1=T1, dt0=DT0, y0=x0, args=args,
            saveat=dfx.SaveAt(ts=ts),
            stepsize_controller=dfx.PIDController(rtol=rtol, atol=atol, dtmax=DTMAX),
            max_steps=max_steps, throw=False,
        )  # fmt: skip

    def outputs(sol, x0, zdd, front_delta):
        ok = sol.result == dfx.RESULTS.successful
        return dict(
            final_dev=sol.ys[-1] - x0,
            acc_rms=jnp.sqrt(jnp.mean(zdd**2)),
            front_dc_max=jnp.max(jnp.abs(front_delta - front_delta[0])),
            steps=sol.stats["num_accepted_steps"],
            rejected=sol.stats["num_rejected_steps"],
            ok=ok,
        )

    # --- jaxhaul ------------------------------------------------------------------------------
    def make_truck(c_scale, mu_scale):
        return jh.PlanarDumpTruck(
            **{k: v for k, v in p.items() if k not in ("c_s1", "c_s2", "mu_s1", "mu_s2")},
            c_s1=p["c_s1"] * c_scale, c_s2=p["c_s2"] * c_scale,
            mu_s1=p["mu_s1"] * mu_scale, mu_s2=p["mu_s2"] * mu_scale,
            tire_contact="bilateral",
        )  # fmt: skip

    def system_of(truck):
        # as jh.ride_system builds it for a prescribed X: RideSystem(longitudinal_free=False) moves
        # the tires along x0 + speed t (the road is then a function of t alone) and skips the
        # drive/rolling/drag force on X, which the SuspendedSystem would discard anyway.
        full = jh.RideSystem(truck, road, x0=0.0, speed=SPEED, longitudinal_free=False)
        return jh.SuspendedSystem(full, ("X",), jnp.array([0.0]), jnp.array([SPEED]))

    def jaxhaul_one(truck, solver, rtol, atol, max_steps):
        system = system_of(truck)
        n = system.n_dof
        q_eq = jh.static_equilibrium(system).q
        x0 = jnp.concatenate([q_eq, jnp.zeros_like(q_eq)])
        field = jh.normal_form(system)
        sol = solve(field, x0, solver, rtol, atol, max_steps)
        zdd = jax.vmap(field)(ts, sol.ys)[:, n + system.coordinate_names.index("Z")]
        front = jax.vmap(
            lambda t, q: system.system.tire_compression(t, system.full_coordinates(t, q))[0]
        )(ts, sol.ys[:, :n])
        return outputs(sol, x0, zdd, front)

    def make_trucks(c_scale, mu_scale):
        return eqx.filter_vmap(make_truck)(jnp.asarray(c_scale), jnp.asarray(mu_scale))

    from jaxhaul._simulate.fused_rk import FusedERK
    from jaxhaul._simulate.integrate import integrate_shared
    from jaxhaul._vehicle.ride_system import on_road_input, road_input_at

    fused = FusedERK("tsit5")  # what jaxhaul integrates Tsit5 with (jaxhaul._simulate.integrate)
    jaxhaul_sweep = eqx.filter_jit(
        eqx.filter_vmap(lambda truck: jaxhaul_one(truck, fused, RTOL, ATOL, MAX_STEPS))
    )
    jaxhaul_sweep_generic = eqx.filter_jit(
        eqx.filter_vmap(lambda truck: jaxhaul_one(truck, dfx.Tsit5(), RTOL, ATOL, MAX_STEPS))
    )

    base_truck = make_truck(1.0, 1.0)

    def truck_of(scales):
        """A design from its (stiffness, damping) scale factors: only these vary in the batch,
        as in a jaxhaul sweep (jaxhaul._sweep.chunks), so everything else is shared."""
        c, mu = scales[0], scales[1]
        return dataclasses.replace(
            base_truck, c_s1=p["c_s1"] * c, c_s2=p["c_s2"] * c,
            mu_s1=p["mu_s1"] * mu, mu_s2=p["mu_s2"] * mu,
        )  # fmt: skip

    @jax.jit
    def jaxhaul_sweep_shared(scales):
        """The batch as one system: jh.integrate_shared (shared steps, worst-design error), the
        road under the tires evaluated once per stage for all designs (on_road_input)."""

        def setup(s):
            system = system_of(truck_of(s))
            q_eq = jh.static_equilibrium(system).q
            x0 = jnp.concatenate([q_eq, jnp.zeros_like(q_eq)])
            return x0, jh.normal_form(system).inverse_mass

        x0s, inverse_masses = jax.vmap(setup)(scales)

        def batch_field(t, xs_):
            inputs = jax.vmap(lambda s: road_input_at(system_of(truck_of(s)), t))(scales)

            def one(s, mi, x, u):
                return jh.mechanics.NormalForm(on_road_input(system_of(truck_of(s)), u), mi)(t, x)

            return jax.vmap(one)(scales, inverse_masses, xs_, inputs)

        settings = jh.SolverSettings(rtol=RTOL, atol=ATOL, max_steps=MAX_STEPS, dtmax=T1)
        traj = integrate_shared(batch_field, ts, x0s, settings)
        ys = jnp.concatenate([traj.q, traj.qd], axis=-1)  # (B, n_time, 8)

        def design_outputs(s, inverse_mass, x0, ys_):
            system = system_of(truck_of(s))
            field = jh.mechanics.NormalForm(system, inverse_mass)
            zdd = jax.vmap(field)(ts, ys_)[:, 4 + system.coordinate_names.index("Z")]
            front = jax.vmap(
                lambda t, q: system.system.tire_compression(t, system.full_coordinates(t, q))[0]
            )(ts, ys_[:, :4])
            ok = traj.result == dfx.RESULTS.successful
            return dict(
                final_dev=ys_[-1] - x0,
                acc_rms=jnp.sqrt(jnp.mean(zdd**2)),
                front_dc_max=jnp.max(jnp.abs(front - front[0])),
                steps=traj.num_steps, rejected=jnp.zeros((), int), ok=ok,
            )  # fmt: skip

        return jax.vmap(design_outputs)(scales, inverse_masses, x0s, ys)

    jaxhaul_tight = eqx.filter_jit(
        eqx.filter_vmap(
            lambda truck: jaxhaul_one(truck, dfx.Dopri8(), REF_RTOL, REF_ATOL, REF_MAX_STEPS)
        )
    )

    # --- hand-written vectorised right-hand side -----------------------------------------------
    lever = jnp.array([p["a"], -p["b"]])  # contact / corner offsets ahead of the body CoM
    # axle forces -> (heave force, pitch moment)
    body_map = jnp.array([[1.0, 1.0], [p["a"], -p["b"]]])
    body_inertia = jnp.array([p["m_B"], p["J_YB"]])
    wheel_mass = jnp.array([p["m1"], p["m2"]])
    cw = jnp.array([p["c_w1"], p["c_w2"]])
    muw = jnp.array([p["mu_w1"], p["mu_w2"]])
    body_gravity = jnp.array([1.0, 0.0])

    def road_h(x):
        h = jnp.zeros_like(x)
        dh = jnp.zeros_like(x)
        for amp, lam in HARMONICS:
            w = 2 * jnp.pi / lam
            h = h + amp * jnp.sin(w * x)
            dh = dh + amp * w * jnp.cos(w * x)
        height, length, start = BUMP
        u = (x - start) / length
        inside = (u >= 0) & (u <= 1)
        h = h + jnp.where(inside, 0.5 * height * (1 - jnp.cos(2 * jnp.pi * u)), 0.0)
        slope = 0.5 * height * 2 * jnp.pi / length * jnp.sin(2 * jnp.pi * u)
        dh = dh + jnp.where(inside, slope, 0.0)
        return h, dh

    def hand_rhs(t, x, args):
        cs, mus, g = args  # (2,), (2,), ()
        q, qd = x[:4], x[4:]
        s = q[2:] - (q[0] + lever * q[1])  # suspension compression, front and rear
        sd = qd[2:] - (qd[0] + lever * qd[1])
        fs = cs * s + mus * sd  # suspension force (up on the body, down on the axle)
        h, dh = road_h(SPEED * t + lever)
        fw = cw * (h - q[2:]) + muw * (SPEED * dh - qd[2:])  # tire force (up on the axle)
        body = (body_map @ fs) / body_inertia - g * body_gravity
        wheels = (fw - fs) / wheel_mass - g
        return jnp.concatenate([qd, body, wheels])

    def hand_equilibrium(args):
        zero = jnp.zeros(4)

        def acc(q):
            return hand_rhs(0.0, jnp.concatenate([q, zero]), args)[4:]

        return jnp.linalg.solve(jax.jacfwd(acc)(zero), -acc(zero))

    def hand_one(args, solver, rtol, atol, max_steps):
        q_eq = hand_equilibrium(args)
        x0 = jnp.concatenate([q_eq, jnp.zeros_like(q_eq)])
        sol = solve(hand_rhs, x0, solver, rtol, atol, max_steps, args)
        zdd = jax.vmap(lambda t, x: hand_rhs(t, x, args))(ts, sol.ys)[:, 4]
        front = road_h(SPEED * ts + p["a"])[0] - sol.ys[:, 2]
        return outputs(sol, x0, zdd, front)

    hand_sweep = jax.jit(jax.vmap(lambda args: hand_one(args, dfx.Tsit5(), RTOL, ATOL, MAX_STEPS)))

    @jax.jit
    def hand_sweep_shared(args):
        """The hand-written RHS in the same one-system formulation as jaxhaul's shared steps."""
        x0s = jax.vmap(lambda a: jnp.concatenate([hand_equilibrium(a), jnp.zeros(4)]))(args)

        def batch_field(t, xs_):
            return jax.vmap(hand_rhs, (None, 0, 0))(t, xs_, args)

        settings = jh.SolverSettings(rtol=RTOL, atol=ATOL, max_steps=MAX_STEPS, dtmax=T1)
        traj = integrate_shared(batch_field, ts, x0s, settings)
        ys = jnp.concatenate([traj.q, traj.qd], axis=-1)

        def design_outputs(a, x0, ys_):
            zdd = jax.vmap(lambda t, x: hand_rhs(t, x, a))(ts, ys_)[:, 4]
            front = road_h(SPEED * ts + p["a"])[0] - ys_[:, 2]
            return dict(
                final_dev=ys_[-1] - x0,
                acc_rms=jnp.sqrt(jnp.mean(zdd**2)),
                front_dc_max=jnp.max(jnp.abs(front - front[0])),
                steps=traj.num_steps, rejected=jnp.zeros((), int),
                ok=traj.result == dfx.RESULTS.successful,
            )  # fmt: skip

        return jax.vmap(design_outputs)(args, x0s, ys)
    hand_tight = jax.jit(
        jax.vmap(lambda args: hand_one(args, dfx.Dopri8(), REF_RTOL, REF_ATOL, REF_MAX_STEPS))
    )

    # --- one right-hand-side evaluation for the whole batch (formulation cost, no solver) --------
    N_EVAL = 200

    def field_loop(eval_one):
        # Each design has its own time, as inside vmap(diffeqsolve) (a shared t would let XLA
        # evaluate the road once for the whole batch).
        def body(_, carry):
            t, xs = carry
            dx = eval_one(t, xs)
            return t + 1e-4, xs + 1e-9 * dx  # keeps every evaluation live

        def run(xs):
            t0 = jnp.linspace(0.0, T1, xs.shape[0])
            return jax.lax.fori_loop(0, N_EVAL, body, (t0, xs))[1]

        return run

    @eqx.filter_jit
    def jaxhaul_fields(trucks):
        return eqx.filter_vmap(lambda tr: jh.normal_form(system_of(tr)))(trucks)

    def jaxhaul_rhs_bench(trucks, fields):
        # What normal_form precomputes (the mass matrix) is formed once per design, as in the
        # sweep; the system is rebuilt inside the evaluation so that the road stays a
        # compile-time constant as in `jaxhaul_one` (the vmapped field carries a batched road).
        def eval_one(tr, field, t, x):
            return eqx.tree_at(lambda f: f.system, field, system_of(tr))(t, x)

        def eval_all(t, xs_):
            return eqx.filter_vmap(eval_one)(trucks, fields, t, xs_)

        return eqx.filter_jit(field_loop(eval_all))

    def hand_rhs_bench(args):
        return jax.jit(field_loop(lambda t, xs_: jax.vmap(hand_rhs)(t, xs_, args)))

    return dict(
        make_trucks=make_trucks, jaxhaul_sweep=jaxhaul_sweep, jaxhaul_tight=jaxhaul_tight,
        jaxhaul_sweep_generic=jaxhaul_sweep_generic, jaxhaul_sweep_shared=jaxhaul_sweep_shared,
        hand_sweep=hand_sweep, hand_sweep_shared=hand_sweep_shared, hand_tight=hand_tight, jaxhaul_fields=jaxhaul_fields,
        jaxhaul_rhs_bench=jaxhaul_rhs_bench, hand_rhs_bench=hand_rhs_bench, n_eval=N_EVAL,
        block=jax.block_until_ready, jnp=jnp, jax=jax,
    )  # fmt: skip


# ---------------------------------------------------------------------------------------------
# Checks and reporting
# ---------------------------------------------------------------------------------------------


def to_numpy(out):
    return {k: np.asarray(v) for k, v in out.items()}


def take(out, idx):
    return {k: v[idx] for k, v in out.items()}


def rel_errors(out, ref):
    """Max over designs of the relative errors of the three outputs.

    final state: inf-norm of the error of (x(T) - x(0)), divided by the reference's inf-norm,
    separately for positions and velocities (they differ in units), the larger of the two.
    """
    dq = np.max(np.abs(out["final_dev"][:, :4] - ref["final_dev"][:, :4]), axis=1)
    dv = np.max(np.abs(out["final_dev"][:, 4:] - ref["final_dev"][:, 4:]), axis=1)
    nq = np.max(np.abs(ref["final_dev"][:, :4]), axis=1)
    nv = np.max(np.abs(ref["final_dev"][:, 4:]), axis=1)
    final = np.maximum(dq / nq, dv / nv)
    acc = np.abs(out["acc_rms"] - ref["acc_rms"]) / np.abs(ref["acc_rms"])
    dc = np.abs(out["front_dc_max"] - ref["front_dc_max"]) / np.abs(ref["front_dc_max"])
    return dict(
        acc_rms=float(np.max(acc)), final_state=float(np.max(final)), front_dc_max=float(np.max(dc))
    )


def timed(fn, block=None):
    start = time.perf_counter()
    out = fn()
    if block is not None:
        out = block(out)
    return time.perf_counter() - start, out


def fmt_s(x):
    return "-" if x is None else f"{x:.2f}"


def fmt_ms(x):
    return "-" if x is None else f"{x:.3f}"


def fmt_e(x):
    return "-" if x is None else f"{x:.1e}"


def limit_xla_threads():
    """Size XLA's CPU thread pool to one thread, then give the process its cores back.

    XLA:CPU sizes its intra-op pool from the CPU affinity when the client starts and runs
    independent kernels of one program concurrently on it. vmap(diffeqsolve) is a long
    sequence of microsecond kernels; on a shared 2-core machine handing them between threads
    made the jaxhaul sweep up to 5x slower and bimodal from run to run (the hand-written RHS
    1.4x), so by default JAX gets one thread. numba, started later, still gets every core.
    """
    if not hasattr(os, "sched_setaffinity"):
        return "XLA default (could not pin)"
    cpus = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {min(cpus)})
    import jax.numpy as jnp

    jnp.zeros(1).block_until_ready()  # starts the CPU client (and its pool) while pinned
    os.sched_setaffinity(0, cpus)
    return "1 thread (affinity pinned while the XLA client starts)"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=1024, help="designs in the sweep (32 x 32 grid)")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats (medians reported)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/out"))
    ap.add_argument("--scipy-designs", type=int, default=16, help="designs timed with scipy")
    ap.add_argument("--check-designs", type=int, default=8, help="designs checked vs reference")
    ap.add_argument("--skip-jaxhaul-tight", action="store_true",
                    help="skip the tight (Dopri8 1e-12) jaxhaul run (saves its compile)")
    ap.add_argument("--jax-threads", choices=("1", "all"), default="1",
                    help="size of XLA's CPU thread pool: 1 (default; see README) or all cores")
    ap.add_argument("--xla-defaults", action="store_true",
                    help=f"keep XLA's defaults (otherwise every program gets {NO_YNN_REDUCE})")
    args = ap.parse_args(argv)
    t_script = time.perf_counter()
    load_start = os.getloadavg()
    set_cpu_flag(args.xla_defaults)  # before JAX starts
    jax_pool = limit_xla_threads() if args.jax_threads == "1" else "XLA default (all cores)"
    xla_flags = os.environ.get("XLA_FLAGS", "")

    B = args.designs
    c_scale, mu_scale = design_grid(B)
    cs, mus = design_arrays(c_scale, mu_scale)
    scipy_idx = spread(B, args.scipy_designs)
    check_idx = scipy_idx[spread(len(scipy_idx), args.check_designs)]

    print(f"B1: {B} designs, {args.repeats} repeats; scipy subset {len(scipy_idx)}, "
          f"reference subset {len(check_idx)}", file=sys.stderr)  # fmt: skip

    J = build_jax()
    jnp, jax, block = J["jnp"], J["jax"], J["block"]
    import jaxhaul as jh

    g = float(jh.GRAVITY)  # the same constant in every implementation

    def hand_args(idx=None, gravity=g):
        sel = slice(None) if idx is None else idx
        n = cs[sel].shape[0]
        return (jnp.asarray(cs[sel]), jnp.asarray(mus[sel]), jnp.full(n, gravity))

    # --- tight references on the check designs (hand-written RHS, Dopri8 rtol = atol = 1e-12) ---
    t_ref, ref = timed(lambda: J["hand_tight"](hand_args(check_idx)), block)
    ref = to_numpy(ref)
    _, ref_nograv = timed(lambda: J["hand_tight"](hand_args(check_idx, 0.0)), block)
    ref_nograv = to_numpy(ref_nograv)
    assert ref["ok"].all() and ref_nograv["ok"].all(), "reference solve failed"
    conventions = rel_errors(ref, ref_nograv)
    print(f"reference: {t_ref:.1f} s; gravity vs gravity-free convention: {conventions}",
          file=sys.stderr)  # fmt: skip
    checks = {"reference, gravity-free vs with gravity": conventions}
    if not args.skip_jaxhaul_tight:
        trucks_check = J["make_trucks"](c_scale[check_idx], mu_scale[check_idx])
        _, jt = timed(lambda: J["jaxhaul_tight"](trucks_check), block)
        assert np.all(np.asarray(jt["ok"])), "tight jaxhaul solve failed"
        checks["jaxhaul equations (Dopri8 1e-12) vs hand-written reference"] = rel_errors(
            to_numpy(jt), ref
        )

    # --- first calls (compile + run), outputs checked before any timing --------------------------
    trucks = J["make_trucks"](c_scale, mu_scale)
    scales = jnp.stack([jnp.asarray(c_scale), jnp.asarray(mu_scale)], axis=1)
    impls = {}  # name -> dict(run=callable, block=..., designs=number per run, ...)
    y0s_np = np.stack([
        np_equilibrium(cs[i, 0], cs[i, 1], mus[i, 0], mus[i, 1], g) for i in range(B)
    ])  # fmt: skip
    y0s_np = np.concatenate([y0s_np, np.zeros_like(y0s_np)], axis=1)
    numba_run = build_numba()
    import numba

    hargs = hand_args()

    def numba_with(threads):
        def run():
            numba.set_num_threads(threads)
            return numba_run(y0s_np, cs, mus, g)

        return run

    impls["jaxhaul, steps per design (vmap(diffeqsolve), fused Tsit5)"] = dict(
        run=lambda: J["jaxhaul_sweep"](trucks), block=block, designs=B, kind="jax")
    impls["jaxhaul, shared steps (batch as one system, fused Tsit5)"] = dict(
        run=lambda: J["jaxhaul_sweep_shared"](scales), block=block, designs=B, kind="jax")
    impls["jaxhaul with diffrax's generic Tsit5 (vmap(diffeqsolve))"] = dict(
        run=lambda: J["jaxhaul_sweep_generic"](trucks), block=block, designs=B, kind="jax")
    impls["hand-written JAX RHS"] = dict(
        run=lambda: J["hand_sweep"](hargs), block=block, designs=B, kind="jax")
    impls["hand-written JAX RHS, shared steps (same one-system formulation)"] = dict(
        run=lambda: J["hand_sweep_shared"](hargs), block=block, designs=B, kind="jax")
    impls["numba DP5, 2 threads"] = dict(run=numba_with(2), block=None, designs=B, kind="numba")
    impls["numba DP5, 1 thread"] = dict(run=numba_with(1), block=None, designs=B, kind="numba")
    impls["scipy RK45 loop"] = dict(
        run=lambda: run_scipy(cs, mus, g, scipy_idx), block=None, designs=len(scipy_idx),
        kind="scipy")  # fmt: skip

    outs = {}
    for name, im in impls.items():
        t_first, out = timed(im["run"], im["block"])
        out = to_numpy(out)
        im["first"] = t_first
        outs[name] = out
        if im["kind"] == "scipy":
            sub = take(out, np.searchsorted(scipy_idx, check_idx))
        else:
            sub = take(out, check_idx)
        im["errors"] = rel_errors(sub, ref)
        im["all_ok"] = bool(np.all(out["ok"]))
        print(f"{name}: first call {t_first:.2f} s, errors {im['errors']}, ok {im['all_ok']}",
              file=sys.stderr)  # fmt: skip
    # whole-sweep agreement with the hand-written JAX run (all designs)
    hw = outs["hand-written JAX RHS"]
    for name, im in impls.items():
        o = outs[name]
        other = take(hw, scipy_idx) if im["kind"] == "scipy" else hw
        im["vs_hand_all"] = rel_errors(o, other)["acc_rms"]

    # --- timed repeats, interleaved --------------------------------------------------------------
    for im in impls.values():
        im["times"] = []
    for r in range(args.repeats):
        for name, im in impls.items():
            t_run, _ = timed(im["run"], im["block"])
            im["times"].append(t_run)
        print(f"repeat {r + 1}/{args.repeats} done", file=sys.stderr)

    # --- right-hand-side cost alone: one evaluation for all designs ------------------------------
    xs = jnp.asarray(y0s_np) + 1e-3
    rhs_jh = J["jaxhaul_rhs_bench"](trucks, J["jaxhaul_fields"](trucks))
    rhs_hw = J["hand_rhs_bench"](hargs)
    block(rhs_jh(xs))
    block(rhs_hw(xs))
    rhs_times = {"jaxhaul": [], "hand-written": []}
    for _ in range(max(3, args.repeats)):
        rhs_times["jaxhaul"].append(timed(lambda: rhs_jh(xs), block)[0])
        rhs_times["hand-written"].append(timed(lambda: rhs_hw(xs), block)[0])
    n_eval = J["n_eval"]
    rhs_us = {k: statistics.median(v) / (n_eval * B) * 1e6 for k, v in rhs_times.items()}

    # --- summary ---------------------------------------------------------------------------------
    hand_name = "hand-written JAX RHS"
    results = {}
    for name, im in impls.items():
        med = statistics.median(im["times"])
        per_design = med / im["designs"]
        o = outs[name]
        results[name] = dict(
            designs_timed=im["designs"],
            first_call_s=im["first"],
            compile_s=(im["first"] - med) if im["kind"] in ("jax", "numba") else None,
            run_times_s=im["times"],
            run_median_s=med,
            run_min_s=min(im["times"]),
            sweep_s=per_design * B,
            per_design_ms=per_design * 1e3,
            mean_accepted_steps=float(np.mean(o["steps"])) if "steps" in o else None,
            max_accepted_steps=int(np.max(o["steps"])) if "steps" in o else None,
            mean_rejected_steps=float(np.mean(o["rejected"])) if "rejected" in o else None,
            mean_nfev=float(np.mean(o["nfev"])) if "nfev" in o else None,
            errors_vs_reference=im["errors"],
            max_rel_diff_acc_rms_vs_hand_all_designs=im["vs_hand_all"],
            all_successful=im["all_ok"],
            passes=bool(im["all_ok"] and max(im["errors"].values()) <= AGREEMENT),
        )
    # numba's first call at 2 threads includes the compile; the 1-thread first call does not
    results["numba DP5, 1 thread"]["compile_s"] = None
    base = results[hand_name]["per_design_ms"]
    for r in results.values():
        r["ratio_vs_hand_jax"] = r["per_design_ms"] / base

    lines = []
    lines.append(f"## B1 planar truck ride sweep: {B} designs, medians of {args.repeats} repeats")
    lines.append("")
    lines.append(
        "| implementation | compile [s] | sweep run [s] | per design [ms] | vs hand-written JAX "
        "| accepted steps mean (max) | rejected mean | err acc RMS | err final state "
        "| err max front dδ | agrees 1e-4 |"
    )
    lines.append("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, r in results.items():
        label = name
        if impls[name]["kind"] == "scipy":
            n_timed = r["designs_timed"]
            label += f" ({n_timed} designs timed, sweep extrapolated x{B / n_timed:.0f})"
        if r["mean_accepted_steps"] is not None:
            steps = f"{r['mean_accepted_steps']:.0f} ({r['max_accepted_steps']})"
            rej = f"{r['mean_rejected_steps']:.0f}"
        else:
            steps = f"nfev {r['mean_nfev']:.0f}"
            rej = "-"
        e = r["errors_vs_reference"]
        agrees = "yes" if r["passes"] else "NO"
        lines.append(
            f"| {label} | {fmt_s(r['compile_s'])} | {r['sweep_s']:.2f} "
            f"| {fmt_ms(r['per_design_ms'])} | {r['ratio_vs_hand_jax']:.2f}x | {steps} | {rej} "
            f"| {fmt_e(e['acc_rms'])} | {fmt_e(e['final_state'])} | {fmt_e(e['front_dc_max'])} "
            f"| {agrees} |"
        )
    lines.append("")
    lines.append(
        f"Right-hand side alone (one evaluation of x' for all {B} designs, each at its own t, "
        f"jit(vmap), {n_eval} evaluations in a `fori_loop`): jaxhaul {rhs_us['jaxhaul']:.3f} us, "
        f"hand-written {rhs_us['hand-written']:.3f} us per design-evaluation "
        f"({rhs_us['jaxhaul'] / rhs_us['hand-written']:.2f}x)."
    )
    lines.append("")
    lines.append("Checks (max relative error over the reference designs):")
    for k, v in checks.items():
        lines.append(f"- {k}: acc RMS {v['acc_rms']:.1e}, final state {v['final_state']:.1e}, "
                     f"max front dδ {v['front_dc_max']:.1e}")  # fmt: skip
    lines.append("")
    lines.append(
        f"Notes: errors are against a diffrax Dopri8 rtol = atol = {REF_RTOL:g} reference with the "
        f"hand-written RHS on {len(check_idx)} designs (indices {check_idx.tolist()}); final "
        "state = x(10) - x(0), inf-norm relative error, positions and velocities separately "
        f"(larger shown). Working tolerances rtol {RTOL:g}, atol {ATOL:g}; JAX variants: Tsit5, "
        f"PIDController, dt0 = {DT0}, dtmax = {DTMAX}, max_steps {MAX_STEPS}, `SaveAt(ts)` with "
        f"{N_SAVE} times. numba: Dormand-Prince 5(4), I-controller (safety 0.9, factors 0.2-10), "
        "save times by its 4th-order continuous extension (scipy's RK45 dense output). "
        "compile = first call - median run. scipy steps: mean RHS evaluations (nfev). "
        "vmap(diffeqsolve) runs max(steps) iterations for the whole batch. "
        f"XLA CPU pool: {jax_pool}; XLA_FLAGS: {xla_flags or '(none)'}. "
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"1-min load average {load_start[0]:.1f} at the start, {os.getloadavg()[0]:.1f} at the end "
        "(other jobs share these cores: compare ratios within one run)."
    )
    table = "\n".join(lines)
    print(table)

    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "b1.md").write_text(table + "\n")
    import diffrax
    import equinox
    import scipy

    raw = dict(
        benchmark="B1",
        designs=B,
        repeats=args.repeats,
        xla_cpu_pool=jax_pool,
        xla_flags=xla_flags,
        load_average_start=load_start,
        load_average_end=os.getloadavg(),
        scipy_indices=scipy_idx.tolist(),
        check_indices=check_idx.tolist(),
        settings=dict(rtol=RTOL, atol=ATOL, ref_rtol=REF_RTOL, ref_atol=REF_ATOL, dt0=DT0,
                      dtmax=DTMAX, max_steps=MAX_STEPS, n_save=N_SAVE, t0=T0, t1=T1,
                      speed=SPEED, params=PARAMS, gravity=g),  # fmt: skip
        results=results,
        checks=checks,
        reference_time_s=t_ref,
        rhs_eval_us_per_design=rhs_us,
        rhs_eval_times_s=rhs_times,
        rhs_evals_per_call=n_eval,
        versions=dict(python=sys.version.split()[0], jax=jax.__version__,
                      diffrax=diffrax.__version__, equinox=equinox.__version__,
                      numba=numba.__version__, numpy=np.__version__, scipy=scipy.__version__,
                      jaxhaul=jh.__version__),  # fmt: skip
        machine=dict(platform=platform.platform(), processor=platform.processor(),
                     cpus=os.cpu_count()),  # fmt: skip
        total_script_s=time.perf_counter() - t_script,
    )
    (args.out / "b1.json").write_text(json.dumps(raw, indent=2) + "\n")
    print(f"\nwrote {args.out / 'b1.md'} and {args.out / 'b1.json'} "
          f"({raw['total_script_s']:.0f} s total)", file=sys.stderr)  # fmt: skip
    failed = [n for n, r in results.items() if not r["passes"]]
    if failed:
        print(f"WARNING: not within {AGREEMENT:g} of the reference: {failed}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
