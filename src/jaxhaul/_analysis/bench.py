"""The seed-002 bench stand: separation of a quarter car's wheel from a vibrating support.

The support under the tire moves h(t) = A sin(2π f t). It is a harmonic road of wavelength
`SUPPORT_WAVELENGTH` passed at speed f·λ, so the bench runs on the ride machinery unchanged
(unilateral tire, lift-off, static equilibrium at the start). Each frequency is simulated from
rest in static equilibrium for a settling time, then measured over whole periods.

Per frequency (after transients): the minimum tire force over the static force, the fraction of
time without contact force, the same by the seed's criterion (wheel centre to support distance
above the static one, δ < 0), body acceleration and displacement amplitudes, and the traces of
the seed's Figures 3-4. The lowest frequency at which separation starts is found by root finding
on the margin m(f) = min over the window of the linear tire force k_t δ + c_t δ̇ over the static
force: 1 − |F_dyn|/F_static while the wheel stays in contact, negative once it would pull.
"""

import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, Int

from .._compile import filter_jit
from .._custom_types import ScalarLike
from .._mechanics.virtual_work import deflection_rate
from .._simulate.integrate import integrate
from .._simulate.ride import _solution, _start
from .._simulate.settings import Scenario, SolverSettings
from .._vehicle.quarter_bench import bench_speed, bench_support
from .._vehicle.quarter_car import QuarterCar
from .linearize import linearize_ride

BENCH_SETTINGS = SolverSettings(contact_events=True)  # steps end at every landing and lift-off
SETTLE_DECAY = 1e-6  # transients settle to this fraction of their start before measuring
MIN_SETTLE_PERIODS = 3


class BenchRun(eqx.Module):
    """One frequency on the bench, over the measured window (after transients).

    **Attributes:**

    - `frequency` [Hz]; `ts` [s]: the window's sample times.
    - `tire_force` [N], `wheel_support_distance` [m] (R − R0 = −δ, > 0 when separated),
      `body_acc` [m/s²], `body_disp` [m] (about its mean): the traces of the seed's Figures 3-4.
    - `min_force_ratio`: minimum tire force / static tire force (0 when the wheel separates).
    - `force_margin`: minimum of the linear tire force k_t δ + c_t δ̇ / static force (negative
      when the tire would pull: the root of this in f is the separation onset).
    - `separated_fraction`: fraction of the window without contact force.
    - `separated_fraction_r0`: the same by the seed's criterion R > R0 (δ < 0).
    - `body_acc_amplitude` [m/s²], `body_disp_amplitude` [m]: half the peak-to-peak values.
    - `static_tire_force` [N]; `status`: 0 ok (see `jaxhaul.status_reason`).
    - `q`, `qd`: the window's coordinates [m] and rates [m/s], (n_time, n_dof);
      `num_steps`: accepted steps, settling and window together (for error bounds: each step
      meets the tolerance, `settings.rtol` |x| + `settings.atol` per component).
    """

    frequency: Float[Array, ""]
    ts: Float[Array, " n_time"]
    tire_force: Float[Array, " n_time"]
    wheel_support_distance: Float[Array, " n_time"]
    body_acc: Float[Array, " n_time"]
    body_disp: Float[Array, " n_time"]
    min_force_ratio: Float[Array, ""]
    force_margin: Float[Array, ""]
    separated_fraction: Float[Array, ""]
    separated_fraction_r0: Float[Array, ""]
    body_acc_amplitude: Float[Array, ""]
    body_disp_amplitude: Float[Array, ""]
    static_tire_force: Float[Array, ""]
    status: Int[Array, ""]
    q: Float[Array, "n_time n_dof"]
    qd: Float[Array, "n_time n_dof"]
    num_steps: Int[Array, ""]


def bench_settle_time(car: QuarterCar) -> float:
    """Settling time [s] before measuring: the slowest linear mode decays to `SETTLE_DECAY`.

    From the eigenvalues of the linearized car (bilateral tire) on a flat support: the slowest
    decay rate σ = min |Re λ| gives t = ln(1/SETTLE_DECAY) / σ. An adaptive damper and dry
    friction are taken at their softest (the damper at c_s, no friction): linearized about
    u = 1/2 or through tanh' (0) they would promise a decay the soft phases do not give.
    """
    if getattr(car, "damper_law", "passive") != "passive" or float(getattr(car, "friction", 0)):
        car = dataclasses.replace(car, damper_law="passive", friction=0.0)
    lin = linearize_ride(car, bench_support(0.0), Scenario(speed=0.0))
    n = lin.M.shape[0]
    minv = np.linalg.inv(np.asarray(lin.M))
    state = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-minv @ np.asarray(lin.K), -minv @ np.asarray(lin.C)]])  # fmt: skip
    sigma = float(np.min(np.abs(np.linalg.eigvals(state).real)))
    if not sigma > 0:
        raise ValueError("the car has an undamped mode (c_s = c_t = 0?): transients never settle "
                         "on the bench; give it damping")  # fmt: skip
    return math.log(1.0 / SETTLE_DECAY) / sigma


@filter_jit
def bench_run(
    car: QuarterCar,
    amplitude,
    frequency,
    settle: ScalarLike,
    periods: int = 5,
    samples_per_period: int = 200,
    settings: SolverSettings = BENCH_SETTINGS,
) -> BenchRun:
    """Simulate `car` on the bench at `frequency` [Hz] with support amplitude `amplitude` [m].

    The run starts at rest in static equilibrium, settles for max(`settle` s, 3 periods) with the
    step size set by the error control alone, and is measured over `periods` whole periods at
    `samples_per_period` samples each with the step size capped at the sample interval, so a
    short return onto the support is not stepped over. With `settings.contact_events` (the
    default) steps also end at each landing and lift-off, and gradients through separation are
    right. jit-, vmap- (over frequencies) and grad-safe.
    """
    frequency = jnp.asarray(frequency, dtype=float)
    road = bench_support(amplitude)
    scenario = Scenario(speed=bench_speed(frequency))
    period = 1.0 / frequency
    t_settle = jnp.maximum(settle, MIN_SETTLE_PERIODS * period)
    n = periods * samples_per_period + 1
    ts = t_settle + jnp.linspace(0.0, periods, n) * period
    system, field, x0, eq_ok = _start(car, road, scenario, False)
    # one solve from t = 0: settling with the step size set by the error control alone (a cap
    # at the sample interval would cost ~1e5 steps at 20 Hz over 30 s), then measuring with
    # the steps capped at the sample interval (`integrate`'s t0)
    traj = integrate(system, ts, x0, settings, throw=False, t0=jnp.zeros(()))
    xs = jnp.concatenate([traj.q, traj.qd], axis=1)
    sol = _solution(system, field, ts, xs, traj.result, traj.num_steps, eq_ok)
    # the static load, from the equilibrium on the support at rest (the start x0 also carries
    # the tire damper's force of the support moving at t = 0)
    rest_system, _, x_rest, _ = _start(car, road, Scenario(speed=0.0), False)
    static = (car.tire_rates() * rest_system.tire_compression(0.0, x_rest[: system.n_dof]))[0]
    delta, rate = jax.vmap(lambda t, q, qd: deflection_rate(system.tire_compression, t, q, qd))(
        ts, traj.q, traj.qd
    )
    linear_force = car.tire_rates()[0] * delta[:, 0] + car.tire_damping()[0] * rate[:, 0]
    force = sol.tire_force[:, 0]
    z, zdd = sol.q[:, 0], sol.qdd[:, 0]

    def half_range(x):
        return 0.5 * (jnp.max(x) - jnp.min(x))

    window = slice(0, n - 1)  # whole periods: the last sample repeats the first phase
    return BenchRun(
        frequency=frequency,
        ts=ts,
        tire_force=force,
        wheel_support_distance=-delta[:, 0],
        body_acc=zdd,
        body_disp=z - jnp.mean(z[window]),
        min_force_ratio=jnp.min(force) / static,
        force_margin=jnp.min(linear_force) / static,
        separated_fraction=jnp.mean((force[window] <= 0.0).astype(float)),
        separated_fraction_r0=jnp.mean((delta[window, 0] < 0.0).astype(float)),
        body_acc_amplitude=half_range(zdd),
        body_disp_amplitude=half_range(z),
        static_tire_force=static,
        status=sol.status,
        q=sol.q,
        qd=sol.qd,
        num_steps=sol.num_steps,
    )


@dataclasses.dataclass
class BenchResult:
    """A frequency sweep on the bench: `runs` batched over `frequencies` [Hz], `onset_hz` the
    lowest frequency at which the wheel separates (None if none in the range), `settle` [s]."""

    frequencies: np.ndarray
    runs: BenchRun
    onset_hz: float | None
    settle: float
    amplitude: float
    notes: list[str]

    def report(self) -> dict:
        """The interface contract's JSON object (plus the R > R0 fraction and the margin); the
        outputs of a frequency whose run failed (`status` != 0) are null."""
        r = self.runs
        failed = np.asarray(r.status) != 0

        def values(x):  # a failed frequency's outputs are not results: null
            return [None if bad else float(v) for v, bad in zip(np.asarray(x), failed)]

        return {
            "frequencies_hz": [float(f) for f in self.frequencies],
            "min_force_ratio": values(r.min_force_ratio),
            "separated_fraction": values(r.separated_fraction),
            "body_acc_amplitude": values(r.body_acc_amplitude),
            "body_disp_amplitude": values(r.body_disp_amplitude),
            "onset_hz": self.onset_hz,
            "separated_fraction_r0": values(r.separated_fraction_r0),
            "force_margin": values(r.force_margin),
            "status": [int(s) for s in np.asarray(r.status)],
            "static_tire_force": float(np.asarray(r.static_tire_force)[0]),
            "amplitude_m": self.amplitude,
            "settle_s": self.settle,
        }


@filter_jit
def _bench_batch(car, amplitude, frequencies, settle, periods, samples, settings):
    """`bench_run` vmapped over `frequencies`: one compilation per car structure and shapes
    (the amplitude and settling time are traced, so a new design or amplitude reuses it)."""
    return jax.vmap(lambda f: bench_run(car, amplitude, f, settle, periods, samples, settings))(
        frequencies
    )


def _sweep_fn(car, amplitude, settle, periods, samples, settings):
    amplitude, settle = jnp.asarray(amplitude, dtype=float), jnp.asarray(settle, dtype=float)
    return lambda fs: _bench_batch(car, amplitude, fs, settle, periods, samples, settings)


def bench_sweep(
    car: QuarterCar,
    amplitude: float,
    frequencies,
    *,
    settle: float | None = None,
    periods: int = 5,
    samples_per_period: int = 200,
    settings: SolverSettings = BENCH_SETTINGS,
    onset_rtol: float = 1e-6,
) -> BenchResult:
    """Run the bench at every frequency (one batched call) and find the separation onset.

    The onset is bracketed by the first sign change of `force_margin` on the grid and refined by
    evaluating the same number of points inside the bracket (the same compiled call) until the
    bracket is below `onset_rtol` relative or stops shrinking.
    """
    frequencies = np.asarray(frequencies, dtype=float)
    if frequencies.ndim != 1 or frequencies.size < 2 or np.any(np.diff(frequencies) <= 0):
        raise ValueError("bench frequencies must be increasing, at least 2")
    settle = bench_settle_time(car) if settle is None else float(settle)
    run = _sweep_fn(car, amplitude, settle, periods, samples_per_period, settings)
    runs = run(jnp.asarray(frequencies))
    margins = np.asarray(runs.force_margin)
    notes = []
    failed = np.asarray(runs.status) != 0
    if failed.any():
        notes.append(f"{int(failed.sum())} frequencies failed (status); they are left out of "
                     "the onset search")  # fmt: skip
    margins = np.where(failed, np.nan, margins)
    below = np.flatnonzero(margins <= 0.0)
    onset = None
    if below.size:
        i = int(below[0])
        if i == 0:
            onset = float(frequencies[0])
            notes.append(f"the wheel already separates at the lowest frequency, "
                         f"{frequencies[0]:g} Hz: the onset is at or below it")  # fmt: skip
        else:
            onset = _refine_onset(run, float(frequencies[i - 1]), float(frequencies[i]),
                                  float(margins[i - 1]), float(margins[i]), frequencies.size,
                                  onset_rtol)  # fmt: skip
    return BenchResult(frequencies, runs, onset, settle, float(amplitude), notes)


def _refine_onset(run, lo, hi, m_lo, m_hi, n: int, rtol: float) -> float:
    """Shrink [lo, hi] (margin > 0 at lo, <= 0 at hi) by evaluating n points inside it, then
    interpolate the smooth margin linearly in the last bracket."""
    for _ in range(8):
        if n < 3 or hi - lo <= rtol * hi:
            break
        fs = np.linspace(lo, hi, n)
        m = np.asarray(run(jnp.asarray(fs)).force_margin)
        inside = np.flatnonzero(m <= 0.0)
        j = int(inside[0]) if inside.size else n - 1
        if j == 0:  # a rounding-level change at the bracket's end: keep the bracket
            break
        lo, hi, m_lo, m_hi = float(fs[j - 1]), float(fs[j]), float(m[j - 1]), float(m[j])
    if m_lo > 0.0 >= m_hi:
        return lo + (hi - lo) * m_lo / (m_lo - m_hi)
    return hi
