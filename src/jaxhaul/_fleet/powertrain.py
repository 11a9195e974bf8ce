"""Longitudinal powertrain of an underground machine and its power-limited ramp speed (seed 003;
models-underground.md, Powertrain; docs/underground_powertrain.md).

The seed's traction equation

    F_x = T_e N_tf eta_tf / r - {(I_e + I_t) N_tf^2 + I_d N_f^2 + I_w} a_x / r^2

is the Euler-Lagrange equation of one coordinate `q = (x,)` [m] along the road when the engine,
transmission, driveshaft and wheels turn with the machine without wheel slip: `omega_w = x' / r`,
`omega_d = N_f omega_w` (driveshaft), `omega_e = N_t N_f omega_w = N_tf omega_w` (engine and
transmission input). `LongitudinalPowertrain` states only

    T  = 1/2 m x'^2 + 1/2 (I_e + I_t) (N_tf x'/r)^2 + 1/2 I_d (N_f x'/r)^2 + 1/2 I_w (x'/r)^2
    Pi = m g sin(theta) x
    D  = 0
    Q  = u T_e(omega_e) N_tf eta / r - f_r m g cos(theta) - 1/2 rho C_d A x'^2     (x' > 0),

and the autodiff mass matrix is `m + m_r` with the seed's equivalent mass `m_r` (`equivalent_mass`).

The rules that give the engine curve, the gears and the inertias from a fleet preset (gross power,
mass, top speed) are `engine_curve`, `gear_ratios` and `rotating_inertias` (the rolling radius
and wheel inertia are the preset's `R_w`, `I_w`: `derived.wheel_radius`, `wheel_inertia`), each
stated once in its docstring; their constants are `POWERTRAIN_ASSUMPTIONS`, each with its reason.
`powertrain_parameters` applies them with overrides, `drivetrain` builds the `Drivetrain`, and
`ramp_speed_model` finds the steady full-throttle speed up a grade in the best gear.
"""

import math
from collections.abc import Mapping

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

RPM = 2.0 * math.pi / 60.0  # rad/s per rpm (exact)
AIR_DENSITY = 1.2  # kg/m^3, mine air near 20 C at about sea level (drag is off by default)

# name -> (default, reason). All are overridable (`powertrain_parameters(..., overrides)`).
POWERTRAIN_ASSUMPTIONS: dict[str, tuple[float, str]] = {
    "rated_speed_rpm": (2100.0, "rated (governed full-load) speed of the turbocharged diesels of "
                        "underground loaders and trucks, about 1800 to 2300 rpm in makers' data"),
    "torque_rise": (0.30, "peak torque 30 % over the torque at rated speed: off-highway diesels "
                    "are built for lugging, with torque rises of about 25 to 40 %"),
    "peak_torque_speed_fraction": (0.60, "peak torque at 60 % of rated speed (about 1300 rpm of "
                                   "2100), typical of such engines"),
    "governor_droop": (0.05, "full-load torque falls linearly from rated speed to zero at high "
                       "idle, 5 % above rated (the governor's droop)"),
    "first_gear_grade": (0.25, "first gear at peak torque climbs a 1 in 4 grade loaded (with the "
                         "rolling resistance): the gradeability quoted for these machines, "
                         "above the 1 in 7 design ramp"),
    "engine_inertia_per_kw": (0.01, "engine (crank, flywheel) inertia 0.01 kg m^2 per kW of "
                              "gross power: about 1.7 kg m^2 at 170 kW, 5 kg m^2 at 500 kW"),
    "transmission_inertia_fraction": (0.5, "transmission (converter, input gears) inertia at "
                                      "engine speed, half the engine's"),
    "driveshaft_inertia_fraction": (0.1, "driveshafts and axle input at driveshaft speed, a tenth "
                                    "of the engine's"),
}
DERIVED_POWERTRAIN = ("r", "I_e", "I_t", "I_d", "I_w", "efficiency", "n_gears", "final_drive",
                      "gear_ratios")  # fmt: skip
POWERTRAIN_UNITS = {
    "rated_speed_rpm": "rpm", "torque_rise": "1", "peak_torque_speed_fraction": "1",
    "governor_droop": "1", "n_gears": "1", "first_gear_grade": "rise over run",
    "engine_inertia_per_kw": "kg m^2/kW", "transmission_inertia_fraction": "1",
    "driveshaft_inertia_fraction": "1", "r": "m", "I_e": "kg m^2", "I_t": "kg m^2", "I_d": "kg m^2",
    "I_w": "kg m^2", "efficiency": "1", "final_drive": "1", "gear_ratios": "1",
    "gross_power": "W", "rated_torque": "N m", "peak_torque": "N m",
}  # fmt: skip


def _f(x):
    return jnp.asarray(x, dtype=float)


# --- engine ------------------------------------------------------------------------------------


class EngineCurve(eqx.Module):
    """Full-load torque of a diesel engine, `T_e(omega)` [N m] at engine speed `omega` [rad/s].

    The rule (stated once): with `w = omega / omega_r` and `w_p` the peak-torque speed fraction,

    - `w <= w_p`: peak torque `T_p = (1 + rise) T_r`, `T_r = P / omega_r` (below the peak-torque
      speed the torque converter or clutch slip holds the engine at its peak torque: an
      idealisation that gives the machine its peak tractive force from standstill);
    - `w_p <= w <= 1`: the cubic Hermite curve from `(w_p, T_p)` with zero slope to `(1, T_r)`
      with slope `dT/dw = -T_r`, which makes the power `T omega` stationary at rated speed, so the
      gross power `P` is the maximum power and is reached at rated speed;
    - `w >= 1`: the governed cut-off, a linear fall to zero at high idle `w = 1 + droop`.

    The curve decreases on `[w_p, 1]` when `rise >= (1 - w_p) / 3` and its power stays at or
    below `P` for the defaults and the checked range (`check_engine_curve`).
    """

    power: Float[Array, ""] = eqx.field(converter=_f)
    omega_rated: Float[Array, ""] = eqx.field(converter=_f)
    torque_rise: Float[Array, ""] = eqx.field(converter=_f)
    peak_speed_fraction: Float[Array, ""] = eqx.field(converter=_f)
    governor_droop: Float[Array, ""] = eqx.field(converter=_f)

    @property
    def rated_torque(self):
        return self.power / self.omega_rated

    @property
    def peak_torque(self):
        return (1.0 + self.torque_rise) * self.rated_torque

    @property
    def peak_torque_speed(self):
        return self.peak_speed_fraction * self.omega_rated

    def __call__(self, omega) -> Array:
        w = jnp.asarray(omega, dtype=float) / self.omega_rated
        wp = self.peak_speed_fraction
        s = jnp.clip((w - wp) / (1.0 - wp), 0.0, 1.0)
        t_r, t_p = self.rated_torque, self.peak_torque
        slope = -t_r * (1.0 - wp)  # dT/ds at s = 1
        hermite = ((2 * s**3 - 3 * s**2 + 1) * t_p + (3 * s**2 - 2 * s**3) * t_r
                   + (s**3 - s**2) * slope)  # fmt: skip
        governor = jnp.clip(1.0 - (w - 1.0) / self.governor_droop, 0.0, 1.0)
        return hermite * governor


def engine_curve(power, rated_speed_rpm, torque_rise, peak_torque_speed_fraction,
                 governor_droop) -> EngineCurve:  # fmt: skip
    """The `EngineCurve` of gross power `power` [W] at `rated_speed_rpm`, after the checks of
    `check_engine_curve` (concrete values only)."""
    curve = EngineCurve(power, rated_speed_rpm * RPM, torque_rise, peak_torque_speed_fraction,
                        governor_droop)  # fmt: skip
    check_engine_curve(curve)
    return curve


@jit
def _power_grid(curve: EngineCurve):
    """Power [W] on 2001 engine speeds from 0 to high idle (one compiled program)."""
    omega = jnp.linspace(0.0, 1.0 + curve.governor_droop, 2001) * curve.omega_rated
    return curve(omega) * omega


def check_engine_curve(curve: EngineCurve) -> None:
    """ValueError unless `0 < w_p < 1`, `droop > 0`, the torque decreases from the peak to rated
    speed (`rise >= (1 - w_p) / 3`) and the power stays at or below the gross power on a fine
    grid from 0 to high idle (so the rule-based ramp speed bounds the model's)."""
    wp, rise = float(curve.peak_speed_fraction), float(curve.torque_rise)
    if not (0.0 < wp < 1.0 and float(curve.governor_droop) > 0.0 and float(curve.power) > 0.0
            and float(curve.omega_rated) > 0.0):  # fmt: skip
        raise ValueError(f"engine curve: need power > 0, rated speed > 0, 0 < "
                         f"peak_torque_speed_fraction < 1, governor_droop > 0; got {curve}")
    if rise < (1.0 - wp) / 3.0 - 1e-12:
        raise ValueError(f"engine curve: torque_rise {rise} < (1 - peak_torque_speed_fraction) "
                         f"/ 3 = {(1 - wp) / 3:.4g}: the torque would rise above the peak")
    power = np.asarray(_power_grid(curve))
    if power.max() > float(curve.power) * (1.0 + 1e-12):
        raise ValueError(f"engine curve: power exceeds the gross power by "
                         f"{power.max() / float(curve.power) - 1:.3g} (lower torque_rise or "
                         f"peak_torque_speed_fraction)")  # fmt: skip


# --- the rules of the drivetrain -----------------------------------------------------------------


def rotating_inertias(power: float, per_kw: float, transmission_fraction: float,
                      driveshaft_fraction: float) -> tuple[float, float, float]:  # fmt: skip
    """(I_e, I_t, I_d) [kg m^2]: `I_e = per_kw P / 1 kW` (engine), `I_t =
    transmission_fraction I_e` (at engine speed), `I_d = driveshaft_fraction I_e` (at driveshaft
    speed). The wheels' `I_w` (all wheels, at wheel speed) is twice the preset's per-axle
    `I_w` (`derived.wheel_inertia`)."""
    i_e = per_kw * power / 1e3
    return i_e, transmission_fraction * i_e, driveshaft_fraction * i_e


def gear_ratios(omega_rated: float, r: float, max_speed: float, peak_torque: float,
                efficiency: float, m_loaded: float, rolling_resistance: float,
                first_gear_grade: float, peak_speed_fraction: float,
                n_gears: int | None = None) -> tuple[list[float], float]:  # fmt: skip
    """(transmission ratios `N_t` first to top, final drive `N_f`).

    - Top gear reaches the preset's `max_speed` at rated engine speed: overall `N_top = omega_r r
      / v_max`; the top gear is direct (`N_t = 1`), so `N_f = N_top`.
    - First gear climbs `first_gear_grade` loaded at peak torque: `T_p N_1 eta / r = m g
      (sin(theta_1) + f_r cos(theta_1))`; `N_1 = max(N_1, N_top)`.
    - The gears between are a geometric progression (the classic rule: each upshift at rated
      speed drops the engine to the same speed, `omega_r / step`).
    - The number of gears (unless given): the fewest for which that upshift lands the engine at or
      above its peak-torque speed (`step <= 1 / w_p`), so that full-load operation has no gap
      between gears: `n = 1 + ceil(ln(N_1 / N_top) / ln(1 / w_p))`.
    - One gear (`N_1 = N_top`, or `n_gears = 1`): the top-speed rule alone (its gradeability then
      follows from it).
    """
    n_top = omega_rated * r / max_speed
    theta = math.atan(first_gear_grade)
    resistance = m_loaded * G * (math.sin(theta) + rolling_resistance * math.cos(theta))
    n_first = max(resistance * r / (peak_torque * efficiency), n_top)
    span = n_first / n_top
    if n_gears is None:
        n_gears = gear_count(span, peak_speed_fraction)
    if n_gears == 1:
        return [1.0], n_top
    return [span ** ((n_gears - 1 - k) / (n_gears - 1)) for k in range(n_gears)], n_top


def gear_count(span: float, peak_speed_fraction: float) -> int:
    """The fewest gears covering the ratio span `N_1 / N_top` with steps `<= 1 / w_p`."""
    if span <= 1.0 + 1e-12:
        return 1
    return 1 + math.ceil(math.log(span) / math.log(1.0 / peak_speed_fraction) - 1e-9)


class Drivetrain(eqx.Module):
    """An engine, its gears and the rotating inertias of a machine: every field a design
    parameter (SI). Stacked drivetrains (leading batch axis) feed `ramp_speed_model`."""

    engine: EngineCurve
    gear_ratios: Float[Array, " n_gears"] = eqx.field(converter=_f)  # N_t, first to top
    final_drive: Float[Array, ""] = eqx.field(converter=_f)  # N_f
    efficiency: Float[Array, ""] = eqx.field(converter=_f)  # eta_tf, engine to wheels
    I_e: Float[Array, ""] = eqx.field(converter=_f)  # engine [kg m^2]
    I_t: Float[Array, ""] = eqx.field(converter=_f)  # transmission, at engine speed
    I_d: Float[Array, ""] = eqx.field(converter=_f)  # driveshaft, at driveshaft speed
    I_w: Float[Array, ""] = eqx.field(converter=_f)  # wheels and axle shafts, at wheel speed
    r: Float[Array, ""] = eqx.field(converter=_f)  # rolling radius [m]

    @property
    def n_gears(self) -> int:
        return self.gear_ratios.shape[-1]

    def gear_top_speeds(self):
        """Road speed at rated engine speed in each gear [m/s]."""
        return self.engine.omega_rated * self.r / (self.gear_ratios * self.final_drive)


def _number(key, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"powertrain override {key!r} must be a finite number; got {value!r}")
    return float(value)


def powertrain_parameters(vehicle: Mapping, overrides: Mapping | None = None) -> dict:
    """The powertrain of a fleet preset (`fleet_vehicle(name)`) by the rules, with overrides.

    **Arguments:**

    - `vehicle`: a `fleet_vehicle` dict (uses `si.gross_power`, `derived.m_loaded`, `m_empty`,
      `max_speed`, `assumptions.drivetrain_efficiency`, `rolling_resistance`).
    - `overrides`: any key of `POWERTRAIN_ASSUMPTIONS` or of `DERIVED_POWERTRAIN` (`gear_ratios`
      a list of transmission ratios, first to top; the final drive then follows the top-gear
      rule from the last one unless `final_drive` is given too).

    **Returns:** `{"values", "provenance", "units"}`; values in SI except `rated_speed_rpm`.
    """
    overrides = dict(overrides or {})
    known = (*POWERTRAIN_ASSUMPTIONS, *DERIVED_POWERTRAIN)
    for key in overrides:
        if key not in known:
            raise ValueError(f"unknown powertrain override {key!r}; known: {', '.join(known)}")
    values = {k: default for k, (default, _) in POWERTRAIN_ASSUMPTIONS.items()}
    provenance = {k: "assumption" for k in values}
    for key, value in overrides.items():
        if key == "gear_ratios":
            if not isinstance(value, list | tuple) or not value:
                raise ValueError(f"powertrain override 'gear_ratios' must be a non-empty list; "
                                 f"got {value!r}")  # fmt: skip
            values[key] = [_number(key, v) for v in value]
            if any(v <= 0 for v in values[key]):
                raise ValueError(f"powertrain gear_ratios must be > 0; got {value!r}")
        else:
            values[key] = _number(key, value)
        provenance[key] = "override"
    n = None
    if "n_gears" in overrides:
        n = values["n_gears"]
        if n != int(n) or n < 1:
            raise ValueError(f"powertrain override 'n_gears' must be an integer >= 1; got {n!r}")
        n = values["n_gears"] = int(n)
        if "gear_ratios" in overrides and len(values["gear_ratios"]) != n:
            raise ValueError(f"powertrain n_gears = {n} but gear_ratios lists "
                             f"{len(values['gear_ratios'])}")  # fmt: skip
    si, d, asm = vehicle["si"], vehicle["derived"], vehicle["assumptions"]
    values["gross_power"] = power = float(si["gross_power"])
    provenance["gross_power"] = "table"

    def rule(key, fn, name):
        if key not in overrides:
            values[key], provenance[key] = fn(), name

    rule("efficiency", lambda: float(asm["drivetrain_efficiency"]), "drivetrain_efficiency")
    rule("r", lambda: float(d["R_w"]), "wheel_radius (preset)")
    inertias = rotating_inertias(power, values["engine_inertia_per_kw"],
                                 values["transmission_inertia_fraction"],
                                 values["driveshaft_inertia_fraction"])  # fmt: skip
    for key, value in zip(("I_e", "I_t", "I_d"), inertias, strict=True):
        rule(key, lambda value=value: value, "rotating_inertias")
    rule("I_w", lambda: 2.0 * float(d["I_w"]), "2 x wheel_inertia (preset, per axle)")
    curve = engine_curve(power, values["rated_speed_rpm"], values["torque_rise"],
                         values["peak_torque_speed_fraction"], values["governor_droop"])
    omega_r = values["rated_speed_rpm"] * RPM
    ratios, n_f = gear_ratios(omega_r, values["r"], d["max_speed"], float(curve.peak_torque),
                              values["efficiency"], d["m_loaded"], asm["rolling_resistance"],
                              values["first_gear_grade"],
                              values["peak_torque_speed_fraction"], n)  # fmt: skip
    if "gear_ratios" in overrides:
        ratios = values["gear_ratios"]
        n_f = omega_r * values["r"] / (d["max_speed"] * ratios[-1])
    rule("n_gears", lambda: len(ratios), "gear_count")
    rule("gear_ratios", lambda: ratios, "gear_ratios")
    rule("final_drive", lambda: n_f, "gear_ratios (top gear at max_speed)")
    values["rated_torque"] = float(curve.rated_torque)
    values["peak_torque"] = float(curve.peak_torque)
    provenance["rated_torque"] = provenance["peak_torque"] = "engine_curve"
    for key in ("r", "I_e", "I_t", "I_d", "I_w", "efficiency", "final_drive"):
        if not values[key] > 0 and not (key in ("I_t", "I_d") and values[key] == 0):
            raise ValueError(f"powertrain {key!r} = {values[key]!r} must be > 0")
    return {"values": values, "provenance": provenance, "units": POWERTRAIN_UNITS}


def drivetrain(vehicle: Mapping, overrides: Mapping | None = None) -> Drivetrain:
    """The `Drivetrain` of a fleet preset by `powertrain_parameters`."""
    v = powertrain_parameters(vehicle, overrides)["values"]  # checks the engine curve
    engine = EngineCurve(v["gross_power"], v["rated_speed_rpm"] * RPM, v["torque_rise"],
                         v["peak_torque_speed_fraction"], v["governor_droop"])
    return Drivetrain(engine, jnp.asarray(v["gear_ratios"], dtype=float), v["final_drive"],
                      v["efficiency"], v["I_e"], v["I_t"], v["I_d"], v["I_w"], v["r"])


def stack_drivetrains(drivetrains, n_gears: int | None = None) -> Drivetrain:
    """Drivetrains stacked on a leading batch axis, with `max(n_gears, most gears)` gears each:
    fewer are padded with copies of the top gear (a repeated gear changes no best-gear result;
    a fixed `n_gears` lets families share one compiled program)."""
    n = max(max(dt.n_gears for dt in drivetrains), n_gears or 1)
    padded = [eqx.tree_at(lambda d: d.gear_ratios, dt, jnp.concatenate(
        [dt.gear_ratios, jnp.full(n - dt.n_gears, dt.gear_ratios[-1])])) for dt in drivetrains]
    return jax.tree.map(lambda *x: jnp.stack(x), *padded)


def equivalent_mass(I_e, I_t, I_d, I_w, N_t, N_f, r):
    """The seed's equivalent mass of the rotating inertias [kg]:
    `m_r = {(I_e + I_t) N_tf^2 + I_d N_f^2 + I_w} / r^2`, `N_tf = N_t N_f`."""
    n_tf = N_t * N_f
    return ((I_e + I_t) * n_tf**2 + I_d * N_f**2 + I_w) / r**2


# --- the Lagrangian system -----------------------------------------------------------------------


class LongitudinalPowertrain(AbstractLagrangianSystem):
    """A machine driven in one gear along a straight graded road (module docstring).

    Coordinates `q = (x,)` [m]; the rotations of the engine (`N_t N_f x'/r`), driveshaft
    (`N_f x'/r`) and wheels (`x'/r`) follow from `x'` without slip. Rolling resistance and drag
    oppose forward motion (`x' > 0`). `throttle` in [0, 1] scales the full-load torque.
    """

    m: Float[Array, ""] = eqx.field(converter=_f)
    grade: Float[Array, ""] = eqx.field(converter=_f)  # rise over run, > 0 uphill
    rolling_resistance: Float[Array, ""] = eqx.field(converter=_f)
    N_t: Float[Array, ""] = eqx.field(converter=_f)  # transmission ratio of the engaged gear
    N_f: Float[Array, ""] = eqx.field(converter=_f)
    efficiency: Float[Array, ""] = eqx.field(converter=_f)
    I_e: Float[Array, ""] = eqx.field(converter=_f)
    I_t: Float[Array, ""] = eqx.field(converter=_f)
    I_d: Float[Array, ""] = eqx.field(converter=_f)
    I_w: Float[Array, ""] = eqx.field(converter=_f)
    r: Float[Array, ""] = eqx.field(converter=_f)
    engine: EngineCurve
    throttle: Float[Array, ""] = eqx.field(converter=_f, default=1.0)
    drag_area: Float[Array, ""] = eqx.field(converter=_f, default=0.0)  # C_d A [m^2]
    air_density: Float[Array, ""] = eqx.field(converter=_f, default=AIR_DENSITY)

    @classmethod
    def in_gear(cls, dt: Drivetrain, gear, m, grade, rolling_resistance, throttle=1.0,
                drag_area=0.0) -> "LongitudinalPowertrain":  # fmt: skip
        """The machine of drivetrain `dt` in gear `gear` (0-based index; may be traced)."""
        return cls(m, grade, rolling_resistance, dt.gear_ratios[gear], dt.final_drive,
                   dt.efficiency, dt.I_e, dt.I_t, dt.I_d, dt.I_w, dt.r, dt.engine, throttle,
                   drag_area)  # fmt: skip

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return ("x",)

    @property
    def theta(self):
        return jnp.arctan(self.grade)

    def engine_speed(self, qd):
        return self.N_t * self.N_f * qd[0] / self.r

    def kinetic_energy(self, t, q, qd):
        omega_w = qd[0] / self.r
        return 0.5 * (self.m * qd[0] ** 2 + (self.I_e + self.I_t) * (self.N_t * self.N_f *
                      omega_w) ** 2 + self.I_d * (self.N_f * omega_w) ** 2
                      + self.I_w * omega_w**2)  # fmt: skip

    def potential_energy(self, t, q):
        return self.m * G * jnp.sin(self.theta) * q[0]

    def dissipation(self, t, q, qd):
        return jnp.zeros((), dtype=qd.dtype)

    def traction(self, qd):
        """Tractive force at the road [N]: `u T_e(omega_e) N_tf eta / r`."""
        torque = self.throttle * self.engine(self.engine_speed(qd))
        return torque * self.N_t * self.N_f * self.efficiency / self.r

    def generalized_forces(self, t, q, qd):
        rolling = self.rolling_resistance * self.m * G * jnp.cos(self.theta)
        drag = 0.5 * self.air_density * self.drag_area * qd[0] ** 2
        return jnp.stack([self.traction(qd) - rolling - drag])

    def has_constant_mass_matrix(self) -> bool:
        return True


# --- steady speed up a ramp ----------------------------------------------------------------------

BISECTION_STEPS = 80  # halves [0, v_rated] 80 times: below float64 resolution of any speed


def _ramp_one(dt: Drivetrain, m, grade, rolling_resistance, drag_area, air_density) -> dict:
    theta = jnp.arctan(grade)
    grade_force = m * G * (jnp.sin(theta) + rolling_resistance * jnp.cos(theta))
    params = (dt, grade_force, 0.5 * air_density * drag_area)

    def excess(v, n_t, params):
        """Traction minus resistance at full throttle in the gear of ratio n_t [N]."""
        dt, grade_force, drag = params
        n = n_t * dt.final_drive
        traction = dt.engine(n * v / dt.r) * n * dt.efficiency / dt.r
        return traction - grade_force - drag * v**2

    def per_gear(n_t):
        v_top = dt.engine.omega_rated * dt.r / (n_t * dt.final_drive)
        governed = excess(v_top, n_t, params) >= 0.0  # the governor holds rated speed, part load
        feasible = excess(0.0, n_t, params) >= 0.0  # peak traction at standstill beats resistance
        fixed = jax.lax.stop_gradient((n_t, params))  # the bisection is not differentiated

        def step(_, bracket):
            lo, hi = bracket
            mid = 0.5 * (lo + hi)
            up = excess(mid, *fixed) >= 0.0
            return jnp.where(up, mid, lo), jnp.where(up, hi, mid)

        lo, hi = jax.lax.fori_loop(0, BISECTION_STEPS, step, (jnp.zeros(()),
                                                               jax.lax.stop_gradient(v_top)))
        root = 0.5 * (lo + hi)
        # One Newton step from the converged root: the same value (to rounding) and the
        # implicit-function derivative dv/dp = -(dg/dp) / (dg/dv) for jax.grad.
        slope = jax.grad(excess)(root, *fixed)
        newton = root - excess(root, n_t, params) / jnp.where(slope < 0.0, slope, -1.0)
        newton = jnp.where(slope < 0.0, newton, root)
        speed = jnp.where(governed, v_top, jnp.where(feasible, newton, 0.0))
        return speed, governed, feasible

    speeds, governed, feasible = jax.vmap(per_gear)(dt.gear_ratios)
    speeds_ok = jnp.where(feasible, speeds, -1.0)
    best = jnp.argmax(speeds_ok)
    can_climb = jnp.any(feasible)
    speed = speeds[best]
    omega = dt.gear_ratios[best] * dt.final_drive * speed / dt.r
    return {
        "speed": jnp.where(can_climb, speed, jnp.nan),
        "gear": jnp.where(can_climb, best, -1).astype(jnp.int32),
        "engine_speed": jnp.where(can_climb, omega, jnp.nan),
        "engine_power": jnp.where(can_climb, speed * (grade_force + 0.5 * air_density *
                                                      drag_area * speed**2) / dt.efficiency,
                                  jnp.nan),
        "governed": can_climb & governed[best],
        "can_climb": can_climb,
        "gear_speeds": jnp.where(feasible, speeds, jnp.nan),
    }


@jit
def _ramp_batch(dt, m, grade, rolling_resistance, drag_area, air_density):
    return jax.vmap(_ramp_one)(dt, m, grade, rolling_resistance, drag_area, air_density)


def ramp_speed_model(dt: Drivetrain, m, grade, rolling_resistance, drag_area=0.0,
                     air_density=AIR_DENSITY) -> dict:  # fmt: skip
    """Steady full-throttle speed up a grade from the powertrain model, in the best gear.

    For each gear the speed where the full-load traction `T_e(N_tf v / r) N_tf eta / r` equals
    the resistance `m g (sin(theta) + f_r cos(theta)) + 1/2 rho C_d A v^2`, by bisection on
    `[0, v_top]` (traction falls and resistance rises with speed there, so the root is unique);
    where traction at rated engine speed still exceeds the resistance, the governor holds rated
    speed at part load (an isochronous governor: speed `v_top` of that gear). The best gear gives
    the highest speed. `jax.grad` gives the implicit-function derivative of the speed.

    **Arguments:** `dt` a `Drivetrain` (one, or stacked by `stack_drivetrains` with a leading
    member axis), `m` [kg], `grade` [-, rise over run], `rolling_resistance` [-], `drag_area`
    (`C_d A` [m^2], 0: off) and `air_density` [kg/m^3]: scalars or arrays over the members.

    **Returns:** a dict over the members: `speed` [m/s] (NaN: cannot climb), `gear` (0-based;
    -1: cannot climb), `engine_speed` [rad/s], `engine_power` [W] (gross, at that speed),
    `governed` (held at rated speed at part load, not power- or torque-limited), `can_climb`
    and `gear_speeds` [m/s] per gear (NaN where that gear cannot climb).
    """
    single = dt.gear_ratios.ndim == 1
    if single:
        dt = jax.tree.map(lambda x: x[None], dt)
    n = dt.gear_ratios.shape[0]
    args = [jnp.broadcast_to(jnp.asarray(a, dtype=float), (n,)) if jnp.ndim(a) == 0
            else jnp.asarray(a, dtype=float)
            for a in (m, grade, rolling_resistance, drag_area, air_density)]  # fmt: skip
    out = _ramp_batch(dt, *args)
    return jax.tree.map(lambda x: x[0], out) if single else out


# --- acceleration from rest ----------------------------------------------------------------------

ACCEL_MAX_STEPS = 256
_RTOL, _ATOL = 1e-10, 1e-12


def accelerate(dt: Drivetrain, m, grade, rolling_resistance, speed, drag_area=0.0) -> dict:
    """Time and distance to reach `speed` [m/s] from rest at full throttle on `grade`, shifting
    up at rated engine speed (gear k while `v < v_top,k`), from `LongitudinalPowertrain`'s
    Euler-Lagrange acceleration `a(v)` in the engaged gear.

    Integrated with diffrax with the speed as the independent variable, `dt/dv = 1 / a`,
    `dx/dv = v / a`, on `[0, speed]` with step boundaries at the shift speeds (`jump_ts`): the
    run ends exactly at `speed`, with no event location, and `jax.grad` through it is smooth.
    Needs `a > 0` up to `speed`: where `a <= 0` (a speed at or above the steady ramp speed) the
    field is NaN, the solve fails, and `reached` is False with NaN results. One member
    (scalars); `jax.vmap` for a family.

    **Returns:** `time_s`, `distance_m`, `reached`.
    """
    speed = _f(speed)
    v_tops = dt.gear_top_speeds()

    def acc(v):
        gear = jnp.minimum(jnp.sum(v >= v_tops[:-1]), dt.n_gears - 1)
        system = LongitudinalPowertrain.in_gear(dt, gear, m, grade, rolling_resistance,
                                                drag_area=drag_area)  # fmt: skip
        inverse_mass = inverse_mass_matrix(system, 0.0, jnp.zeros(1), check=False)  # M > 0
        return accelerations(system, 0.0, jnp.zeros(1), jnp.stack([v]), inverse_mass)[0]

    def field(v, y):
        a = acc(v)
        a = jnp.where(a > 0.0, a, jnp.nan)  # a <= 0: the speed is not reached; the solve fails
        return jnp.stack([1.0 / a, v / a])

    shifts = v_tops[:-1] if dt.n_gears > 1 else None
    (t, x), result = solve_end_state(field, 0.0, speed, jnp.zeros(2), rtol=_RTOL, atol=_ATOL,
                                     max_steps=ACCEL_MAX_STEPS, jump_ts=shifts,
                                     checkpoints=ACCEL_MAX_STEPS)  # fmt: skip
    reached = (result == dfx.RESULTS.successful) & jnp.isfinite(t) & jnp.isfinite(x)
    return {"time_s": jnp.where(reached, t, jnp.nan), "distance_m": jnp.where(reached, x, jnp.nan),
            "reached": reached}
