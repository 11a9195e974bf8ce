"""Where a first gradient's time goes: trace and XLA compile of a quarter-car run's value and
jax.grad through the public path, against a hand-written diffrax quarter car.

jaxhaul: `jh.simulate_ride` of the default `jh.QuarterCar` over a 5 cm x 1 m cosine bump at
10 m/s, 1.5 s saved every 5 ms, default settings (Tsit5, rtol 1e-8, atol 1e-9, contact events
on), output sum(z_s²), differentiated in c_s. Hand-written: the same two-mass model written out
as a right-hand side (a one-sided linear tire, c_t = 0), Tsit5, PID rtol 1e-8 / atol 1e-10,
dtmax 5 ms, the same 301 save times and diffrax's RecursiveCheckpointAdjoint: what a user would
otherwise write. Then the Jacobian of the same run in (c_s, k_s) both ways: `jax.jacrev` (the
default adjoint) and `jax.jacfwd` with `SolverSettings(adjoint="forward")`. Each program is
lowered (trace) and compiled once, in this process; compile times vary by some tens of per cent
between runs on a shared 2-core machine.

    python benchmarks/b6_gradient_compile_time.py
"""

import time

from xla_flags import set_cpu_flag  # noqa: E402

set_cpu_flag()  # before JAX starts: the flag jaxhaul's own programs carry

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp

import jaxhaul as jh

ROAD = jh.make_road(jh.CosineBump(0.05, 1.0, 2.0))
SCENARIO = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)


def jaxhaul_run(c_s):
    car = eqx.tree_at(lambda v: v.c_s, jh.QuarterCar(), c_s)
    return jnp.sum(jh.simulate_ride(car, ROAD, SCENARIO).q[:, 0] ** 2)


def jaxhaul_two_parameters(p, adjoint):
    car = jh.QuarterCar(c_s=p[0], k_s=p[1])
    settings = jh.SolverSettings(adjoint=adjoint)
    return jnp.sum(jh.simulate_ride(car, ROAD, SCENARIO, settings).q[:, 0] ** 2)


def hand_written_run(c_s):
    m_s, m_u, k_s, k_t = 300.0, 40.0, 2.0e4, 2.0e5

    def road(t):
        x = 10.0 * t - 2.0
        return jnp.where((x > 0) & (x < 1.0), 0.025 * (1 - jnp.cos(2 * jnp.pi * x)), 0.0)

    def rhs(t, y, c):
        z_s, z_u, v_s, v_u = y
        f_s = k_s * (z_u - z_s) + c * (v_u - v_s)
        f_t = jnp.maximum(k_t * (road(t) - z_u), 0.0)
        return jnp.stack([v_s, v_u, f_s / m_s, (f_t - f_s) / m_u])

    ts = jnp.linspace(0.0, 1.5, 301)
    sol = dfx.diffeqsolve(dfx.ODETerm(rhs), dfx.Tsit5(), 0.0, 1.5, None, jnp.zeros(4), args=c_s,
                          saveat=dfx.SaveAt(ts=ts), max_steps=200_000,
                          stepsize_controller=dfx.PIDController(rtol=1e-8, atol=1e-10,
                                                                dtmax=0.005))  # fmt: skip
    return jnp.sum(sol.ys[:, 0] ** 2)


def _programs():
    """(name, function, argument) of every program timed."""
    c_s, p = jnp.asarray(1500.0), jnp.array([1500.0, 2.0e4])
    yield "jaxhaul value", jaxhaul_run, c_s
    yield "jaxhaul grad", jax.grad(jaxhaul_run), c_s
    yield "hand-written value", hand_written_run, c_s
    yield "hand-written grad", jax.grad(hand_written_run), c_s
    yield "jaxhaul (c_s, k_s) jacrev", jax.jacrev(lambda p: jaxhaul_two_parameters(p, "reverse")), p
    yield "jaxhaul (c_s, k_s) jacfwd", jax.jacfwd(lambda p: jaxhaul_two_parameters(p, "forward")), p


def main():
    print(f"{'program':<28} {'trace [s]':>10} {'compile [s]':>12} {'run [ms]':>9}")
    for name, fn, arg in _programs():
        t0 = time.perf_counter()
        lowered = jax.jit(fn).lower(arg)
        t1 = time.perf_counter()
        compiled = lowered.compile()
        t2 = time.perf_counter()
        jax.block_until_ready(compiled(arg))  # the first call (transfers, allocation)
        t3 = time.perf_counter()
        jax.block_until_ready(compiled(arg))
        t4 = time.perf_counter()
        print(f"{name:<28} {t1 - t0:10.2f} {t2 - t1:12.2f} {(t4 - t3) * 1e3:9.2f}", flush=True)


if __name__ == "__main__":
    main()
