"""Straight-line stopping of an underground machine (seed 003; models-underground.md).

The machine is a one-coordinate Lagrangian system, `q = (x,)` [m] along the road (positive in the
direction of travel), moving forward (`x' > 0`) until it stops:

    T = 1/2 (m + m_r) x'^2            (m_r: the rotating inertias' equivalent mass; 0 if unknown)
    Pi = m g sin(theta) x              (theta = atan(grade), grade > 0 uphill in the travel sense)
    D = 0
    Q = -(f_r m g cos(theta) + F_b(t))           for x' > 0,

with `F_b(t) = 0` during the dead time `t < delay` (system and operator response) and, after it,
either the friction limit of braking on every axle, `F_b = mu (N_f + N_r) = mu m g cos(theta)`
(each axle at `mu N_axle`; the load transfer moves load between the axles but not their sum), or
a prescribed brake deceleration, `F_b = (m + m_r) d_brake` (what the brakes alone would give on the
level without rolling resistance; grade and rolling resistance add to it). The Euler-Lagrange
equations are formed by autodiff (`jaxhaul._mechanics`), never written here.

The stop is integrated with diffrax in one solve of two phases on fixed intervals, so that every
parameter (speed, delay, grade, friction) enters smoothly and `jax.grad` through the solver is
exact: the dead time in scaled time `u = t / delay` in [0, 1], and the braking phase with the
speed as the independent variable, `v = v_1 (2 - u)`, `u` in [1, 2]: `dt/du = -v_1 / a`,
`dx/du = -v_1 v / a` with `a = x''` from the Euler-Lagrange equations. The run ends exactly at
`v = 0` with no event location and no root finder, and the stop time and distance are the
integrated `t` and `x`. The method needs the braking deceleration to stay positive down to rest
(checked; a run-away is flagged, as is a machine that stops on an upgrade during the dead time).
Axle loads during braking come from the moment balance about the rear contact (the seed's
equation, with the 1/L the seed drops); they are reported, and a rear axle that unloads is
flagged (the machine would pitch over; not modelled further).
"""

import math

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._compile import jit
from .._mechanics.euler_lagrange import accelerations, inverse_mass_matrix
from .._mechanics.system import AbstractLagrangianSystem
from .._simulate.integrate import solve_end_state
from .derived import G

# Status codes of a stop (per member).
STOP_OK = 0
STOP_RUNAWAY = 1  # braking (plus rolling resistance) cannot hold the machine on the downgrade
STOP_BEFORE_BRAKES = 2  # the machine stopped on the upgrade during the dead time
STOP_REAR_UNLOADED = 3  # the load transfer lifts the rear axle (pitch-over; not modelled)
STOP_FAILED = 4  # the solver did not finish
STOP_REASONS = {
    STOP_OK: "",
    STOP_RUNAWAY: "no stop: the braking and rolling-resistance forces do not exceed the downhill "
    "grade force",
    STOP_BEFORE_BRAKES: "stopped on the upgrade during the dead time, before the brakes acted",
    STOP_REAR_UNLOADED: "the load transfer under braking lifts the rear axle (N_r < 0)",
    STOP_FAILED: "the ODE solver did not finish",
}


def _f(x):
    return jnp.asarray(x, dtype=float)


class LongitudinalMachine(AbstractLagrangianSystem):
    """A machine moving forward along a straight graded road, braked after a dead time.

    Coordinates `q = (x,)` [m] along the road. Forces oppose forward motion and are valid for
    `x' > 0` only; the stop analysis ends the run at `x' = 0`.

    **Attributes:**

    - `m` [kg]: mass; `m_r` [kg]: equivalent mass of the rotating inertias (0 if unknown).
    - `grade` [-]: rise over run in the direction of travel (negative downhill).
    - `rolling_resistance` [-]: `R_x = f_r m g cos(theta)`.
    - `brake_force` [N]: total brake force at the road once the brakes act.
    - `delay` [s]: dead time before the brakes act.
    """

    m: Float[Array, ""] = eqx.field(converter=_f)
    m_r: Float[Array, ""] = eqx.field(converter=_f)
    grade: Float[Array, ""] = eqx.field(converter=_f)
    rolling_resistance: Float[Array, ""] = eqx.field(converter=_f)
    brake_force: Float[Array, ""] = eqx.field(converter=_f)
    delay: Float[Array, ""] = eqx.field(converter=_f)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return ("x",)

    @property
    def theta(self):
        return jnp.arctan(self.grade)

    def kinetic_energy(self, t, q, qd):
        return 0.5 * (self.m + self.m_r) * qd[0] ** 2

    def potential_energy(self, t, q):
        return self.m * G * jnp.sin(self.theta) * q[0]

    def dissipation(self, t, q, qd):
        return jnp.zeros((), dtype=qd.dtype)

    def generalized_forces(self, t, q, qd):
        normal = self.m * G * jnp.cos(self.theta)
        braking = jnp.where(t >= self.delay, self.brake_force, 0.0)
        return jnp.stack([-(self.rolling_resistance * normal + braking)])

    def has_constant_mass_matrix(self) -> bool:
        return True


def friction_brake_force(m, grade, mu):
    """Friction-limited brake force on every axle [N]: `mu (N_f + N_r) = mu m g cos(theta)`."""
    return mu * m * G * jnp.cos(jnp.arctan(grade))


def split_brake_force(m, m_r, grade, rolling_resistance, mu, split_front, L, a, h_cg):
    """Largest total brake force [N] with a fixed brake split, before either axle locks.

    The brakes put `split_front` of the force on the front axle. With the deceleration it
    causes, `a_x = -(F_b + m g (f_r cos(theta) + sin(theta))) / (m + m_r)`, the load transfer
    (`axle_loads_braking`) gives `N_f = C_f + k F_b`, `N_r = C_r - k F_b` with
    `k = m h_cg / (L (m + m_r))`, and the friction limits `split F_b <= mu N_f`,
    `(1 - split) F_b <= mu N_r` give
    `F_b = min(mu C_f / (split - mu k), mu C_r / (1 - split + mu k))` (the first bound only
    where `split > mu k`: else the front axle cannot lock). At the ideal split (the braking
    axle loads' shares) both axles lock together and `F_b` is the all-wheel friction limit
    `friction_brake_force`; any other split brakes less."""
    theta = jnp.arctan(grade)
    k = m * h_cg / (L * (m + m_r))
    resist = m * G * (rolling_resistance * jnp.cos(theta) + jnp.sin(theta))
    c_f = (m * G * jnp.cos(theta) * (L - a) - m * G * jnp.sin(theta) * h_cg) / L + k * resist
    c_r = m * G * jnp.cos(theta) - c_f
    front_gap = split_front - mu * k
    front = jnp.where(front_gap > 0.0, mu * c_f / jnp.where(front_gap > 0.0, front_gap, 1.0),
                      jnp.inf)  # fmt: skip
    rear = mu * c_r / (1.0 - split_front + mu * k)
    return jnp.minimum(front, rear)


def axle_loads_braking(m, grade, a_x, L, a, h_cg):
    """Axle loads `(N_f, N_r)` [N] at forward acceleration `a_x` [m/s^2] (negative braking) on
    `grade`, by moments about the rear contact: `N_f L = m g cos(theta) (L - a) - m g sin(theta)
    h_cg - m a_x h_cg` (`a`: CoG to front axle; the seed's balance with its 1/L restored; the
    rotating parts' inertia moments and drag are left out), `N_r = m g cos(theta) - N_f`."""
    theta = jnp.arctan(grade)
    n_f = (m * G * jnp.cos(theta) * (L - a) - m * G * jnp.sin(theta) * h_cg - m * a_x * h_cg) / L
    return n_f, m * G * jnp.cos(theta) - n_f


_RTOL, _ATOL = 1e-10, 1e-12
METHOD = "tsit5"
MAX_STEPS = 64  # constant forces take a handful of steps (Tsit5 is exact on their quadratics)


def stop_one(m, m_r, grade, rolling_resistance, speed, delay, brake_force, L, a, h_cg):
    """One stop; scalars in, a dict of scalars out (see `stop_batch`).

    One diffrax solve over `u` in [0, 2] with a step boundary at `u = 1` (`jump_ts`): the dead
    time on [0, 1] (`t = u delay`) and the braking phase on [1, 2] with the speed as the
    independent variable (`v = w (2 - u)`, `w` the speed when the brakes act, carried as a state
    that follows `v` during the dead time and is constant after).
    """
    system = LongitudinalMachine(m, m_r, grade, rolling_resistance, brake_force, delay)
    speed = _f(speed)
    # M is constant: inverted once (its SPD check is m + m_r > 0, checked by the callers).
    inverse_mass = inverse_mass_matrix(system, 0.0, jnp.zeros(1), check=False)

    def qdd(t, x, v):
        return accelerations(system, t, jnp.stack([x]), jnp.stack([v]), inverse_mass)[0]

    def field(u, y):
        t, x, v, w = y[0], y[1], y[2], y[3]
        # dead time: brakes off (evaluated at t = -1 < delay, so the switch never leaks in)
        acc_dead = qdd(-1.0, x, v)
        dead = delay * jnp.stack([1.0, v, acc_dead, acc_dead, v])
        acc = qdd(jnp.maximum(t, delay), x, v)
        acc = jnp.where(acc < 0.0, acc, -1.0)  # a run-away or early stop is flagged below
        brake = jnp.stack([-w / acc, -w * v / acc, -w, 0.0, 0.0])
        return jnp.where(u < 1.0, dead, brake)

    # State (t, x, v, w, x_1): x_1 follows x during the dead time and is constant after.
    y0 = jnp.stack([jnp.zeros(()), jnp.zeros(()), speed, speed, jnp.zeros(())])
    y1, result = solve_end_state(field, 0.0, 2.0, y0, rtol=_RTOL, atol=_ATOL, max_steps=MAX_STEPS,
                                 method=METHOD, jump_ts=jnp.array([1.0]), checkpoints=MAX_STEPS)
    ok = result == dfx.RESULTS.successful
    t_stop, x_stop, _, v1, x1 = (y1[i] for i in range(5))
    a_dead = qdd(-1.0, x1, v1)
    a_brake = qdd(delay, x1, v1)
    a_end = qdd(t_stop, x_stop, 0.0)
    stopped_early = v1 <= 0.0
    runaway = (a_brake >= 0.0) | (a_end >= 0.0)
    bad = stopped_early | runaway | ~ok
    n_f, n_r = axle_loads_braking(m, grade, a_brake, L, a, h_cg)
    status = jnp.select(
        [~ok, stopped_early, runaway, n_r < 0.0],
        [STOP_FAILED, STOP_BEFORE_BRAKES, STOP_RUNAWAY, STOP_REAR_UNLOADED], STOP_OK,
    )  # fmt: skip
    nan = jnp.nan
    t_brake = t_stop - delay
    return {
        "distance_m": jnp.where(bad, nan, x_stop),
        "time_s": jnp.where(bad, nan, t_stop),
        "dead_travel_m": x1,
        "braking_distance_m": jnp.where(bad, nan, x_stop - x1),
        "braking_time_s": jnp.where(bad, nan, t_brake),
        "speed_at_brakes_m_s": v1,
        "mean_deceleration": jnp.where(bad, nan, v1 / t_brake),
        "mean_deceleration_overall": jnp.where(bad, nan, speed / t_stop),
        "peak_deceleration": jnp.maximum(jnp.maximum(-a_dead, -a_brake), -a_end),
        "axle_load_front_N": n_f,
        "axle_load_rear_N": n_r,
        "status": status.astype(jnp.int32),
    }


STOP_INPUTS = ("m", "m_r", "grade", "rolling_resistance", "speed", "delay", "brake_force", "L",
               "a", "h_cg")  # fmt: skip


@jit
def _stop_batch(inputs):
    return jax.vmap(lambda d: stop_one(**d))(inputs)


def stop_batch(**inputs) -> dict:
    """Stops of a batch of members in one compiled call; each input a scalar or an array of the
    members (broadcast together). The batch is padded to a power of two (at least 8) with copies
    of the first member, so families of similar size share one compiled program. Inputs: `m`,
    `m_r` [kg], `grade` [-], `rolling_resistance` [-],
    `speed` [m/s], `delay` [s], `brake_force` [N], and for the axle loads `L`, `a` (CoG to front
    axle), `h_cg` [m].

    **Returns:** arrays over the members: `distance_m`, `time_s` (from the start of the dead time
    to the stop), `dead_travel_m`, `braking_distance_m`, `braking_time_s`, `speed_at_brakes_m_s`,
    `mean_deceleration` (over the braking phase, speed at the brakes / braking time),
    `mean_deceleration_overall` (initial speed / stop time), `peak_deceleration` [m/s^2],
    `axle_load_front_N`, `axle_load_rear_N` (while braking) and `status` (`STOP_REASONS`).
    """
    missing = [k for k in STOP_INPUTS if k not in inputs]
    unknown = [k for k in inputs if k not in STOP_INPUTS]
    if missing or unknown:
        raise TypeError(f"stop_batch: missing {missing}, unknown {unknown}")
    arrays = jnp.broadcast_arrays(*(jnp.asarray(inputs[k], dtype=float) for k in STOP_INPUTS))
    shape = arrays[0].shape
    n = math.prod(shape)
    padded = max(8, 1 << (n - 1).bit_length())  # batch sizes 8, 16, 32, ...: fewer compiles
    flat = {k: jnp.concatenate([x.reshape(-1), jnp.full(padded - n, x.reshape(-1)[0])])
            for k, x in zip(STOP_INPUTS, arrays, strict=True)}  # fmt: skip
    out = _stop_batch(flat)
    return {k: v[:n].reshape(shape) for k, v in out.items()}


def closed_form_stop(m, m_r, grade, rolling_resistance, speed, delay, brake_force):
    """The same stop in closed form (constant forces): an independent reference for the tests.
    (distance, time, dead travel)."""
    theta = math.atan(grade)
    m_eq = m + m_r
    a_dead = -m * G * (rolling_resistance * math.cos(theta) + math.sin(theta)) / m_eq
    a_brake = a_dead - brake_force / m_eq
    v1 = speed + a_dead * delay
    dead = speed * delay + 0.5 * a_dead * delay**2
    return dead + v1**2 / (-2.0 * a_brake), delay + v1 / -a_brake, dead


# --- US service-brake maximum stopping distance, 30 CFR 57.14101 Table M-1 -------------------

MPH = 0.44704  # m/s per mph (exact)
FT = 0.3048  # m per ft (exact)
MSHA_DECELERATION_FT_S2 = 9.66
MSHA_OPERATOR_RESPONSE_S = 1.0
MSHA_FT_S_PER_MPH = 1.47  # the table's speed conversion (ft/s per mph, rounded; exact 1.4667)
MSHA_SPEEDS_MPH = tuple(range(10, 21))
# Gross vehicle weight classes [lb] (upper bounds; a weight on a bound belongs to the lower
# class) and their system response times [s].
MSHA_CLASS_UPPER_LB = (36_000, 70_000, 140_000, 250_000, 400_000, math.inf)
MSHA_CLASS_LABELS = ("0-36,000", "36,000-70,000", "70,000-140,000", "140,000-250,000",
                     "250,000-400,000", "over 400,000")  # fmt: skip
MSHA_SYSTEM_RESPONSE_S = (0.5, 1.0, 1.5, 2.0, 2.25, 2.5)
# Table M-1 as printed [ft]: rows = weight classes, columns = 10..20 mph. (The printed first
# column reads "70,000-14,0000" for 70,000-140,000.)
MSHA_TABLE_M1_PRINTED_FT = (
    (34, 38, 43, 48, 53, 59, 64, 70, 76, 83, 89),
    (41, 46, 52, 58, 62, 70, 76, 83, 90, 97, 104),
    (48, 54, 61, 67, 74, 81, 88, 95, 103, 111, 119),
    (56, 62, 69, 77, 84, 92, 100, 108, 116, 125, 133),
    (59, 66, 74, 81, 89, 97, 105, 114, 123, 132, 141),
    (63, 71, 78, 86, 94, 103, 111, 120, 129, 139, 148),
)
# The one printed cell the rule does not give: 36,000-70,000 lb at 14 mph is printed 62 ft; the
# rule gives 63.08 -> 63 ft, and the printed row (41, 46, 52, 58, 62, 70) steps 4 then 8 ft where
# its neighbours step 6 and 6: a misprint.
MSHA_TABLE_M1_MISPRINTS = {(1, 14): (62, 63)}


def msha_weight_class(gross_weight_lb: int | float) -> int:
    """Index of the Table M-1 weight class of a gross vehicle weight [lb]."""
    if not gross_weight_lb > 0:
        raise ValueError(f"gross vehicle weight must be > 0 lb; got {gross_weight_lb!r}")
    return next(i for i, upper in enumerate(MSHA_CLASS_UPPER_LB) if gross_weight_lb <= upper)


def msha_rule_distance_ft(weight_class: int, speed_mph: int | float) -> float:
    """The table's rule, unrounded [ft]: speed `v = 1.47 mph` ft/s, travel at `v` during the
    class's system response time plus 1 s operator response, then `v^2 / (2 x 9.66 ft/s^2)`."""
    v = MSHA_FT_S_PER_MPH * speed_mph
    response = MSHA_SYSTEM_RESPONSE_S[weight_class] + MSHA_OPERATOR_RESPONSE_S
    return v * response + v * v / (2.0 * MSHA_DECELERATION_FT_S2)


def msha_rule_table_ft() -> tuple[tuple[int, ...], ...]:
    """Table M-1 regenerated from its rule: the unrounded distance cut to 0.1 ft, then rounded up
    to the next whole foot (the rounding that reproduces every printed cell but the misprint;
    plain rounding up of the exact value misses 6 cells, and the exact 22/15 ft/s per mph 15)."""
    return tuple(
        tuple(math.ceil(math.floor(msha_rule_distance_ft(k, mph) * 10.0 + 1e-9) / 10.0)
              for mph in MSHA_SPEEDS_MPH)
        for k in range(len(MSHA_CLASS_UPPER_LB))
    )  # fmt: skip


def msha_limit_m(gross_mass_kg: int | float, speed_m_s: int | float) -> tuple[float, int, bool]:
    """(maximum stopping distance [m], weight class, printed): the printed Table M-1 value for
    a speed on its whole-mph columns (10-20 mph), else the rule's unrounded value (`printed`
    False: outside or between the printed columns)."""
    k = msha_weight_class(gross_mass_kg / 0.45359237)
    mph = speed_m_s / MPH
    nearest = round(mph)
    if abs(mph - nearest) < 1e-9 and nearest in MSHA_SPEEDS_MPH:
        return MSHA_TABLE_M1_PRINTED_FT[k][nearest - 10] * FT, k, True
    return msha_rule_distance_ft(k, mph) * FT, k, False


def msha_response_time_s(gross_mass_kg: int | float) -> float:
    """The table's total dead time for a weight class [s]: system response + 1 s operator."""
    k = msha_weight_class(gross_mass_kg / 0.45359237)
    return MSHA_SYSTEM_RESPONSE_S[k] + MSHA_OPERATOR_RESPONSE_S


# --- time to close a gap (proximity detection) -------------------------------------------------


def gap_margin(distance_m, detection_distance_m):
    """Margin [m] left between the stopped machine and a person detected at
    `detection_distance_m` when the dead time starts: `detection - stopping distance` (> 0: the
    machine stops short; NaN where it does not stop)."""
    return jnp.asarray(detection_distance_m) - jnp.asarray(distance_m)


def time_to_close(speed, grade, rolling_resistance, m, m_r, gap_m):
    """Time [s] for the unbraked machine (rolling resistance and grade only) to close a gap
    [m] from `speed` (NaN if it stops short): the time-to-contact a proximity system has."""
    theta = np.arctan(grade)
    a = -np.asarray(m) * G * (rolling_resistance * np.cos(theta) + np.sin(theta)) / (
        np.asarray(m) + np.asarray(m_r))
    disc = np.asarray(speed) ** 2 + 2.0 * a * np.asarray(gap_m)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(np.abs(a) < 1e-12, np.asarray(gap_m) / np.asarray(speed),
                     (-np.asarray(speed) + np.sqrt(disc)) / np.where(a == 0, 1.0, a))
    return np.where(disc < 0.0, np.nan, t)
