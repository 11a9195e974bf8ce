"""Braking distance of a mine train: a locomotive and its trailing wagons on a grade, against the
former Soviet mining rule (models-rail.md: about 40 m with goods and 20 m with people, on the
steepest grade of the route).

Sign convention (as `jaxhaul._fleet.stopping`): `grade` is rise over run in the direction of
travel, so a train running downhill has `grade < 0`; `theta = atan(grade)`. With the train mass
`M = m_l + m_t` (locomotive, trailing), the equivalent mass `k M` (`k` >= 1, the rotating-mass
factor: wheelsets, gears and armatures), the specific running resistance `w0` [N/N] and the
braked weight `m_b = m_l + f m_t` (all locomotive axles braked; a fraction `f` of the trailing
mass on braked wagons), the deceleration at speed `v` is

    d(v) = [mu_b(v) m_b g cos(theta) + M g (w0 cos(theta) + sin(theta))] / (k M)

(`mu_b`: the braking adhesion law, each braked wheel at its adhesion limit:
`_fleet.stopping.friction_brake_force`). The brakes act
after a dead time `t_r` (driver reaction and brake build-up: a linear build-up over `t_b`
counts about as a dead time of `t_b / 2`), during which only the grade and the resistance act,
`d_0 = M g (w0 cos(theta) + sin(theta)) / (k M)`:

    speed at the brakes   v_1 = v_0 - d_0 t_r
    reaction distance     s_r = v_0 t_r - d_0 t_r^2 / 2
    braked distance       s_b = integral_0^{v_1} v / d(v) dv     (= v_1^2 / (2 d) for constant mu)
    braking distance      s = s_r + s_b  (compared with the rule's limit).

`s_b` is Gauss-Legendre quadrature (`N_QUAD` nodes on [0, v_1]), exact to rounding for a
constant law (the integrand is linear in v) and to about 1e-15 relative for Curtius-Kniffler
(smooth on the interval). A train that stops on an upgrade within the dead time
(`v_1 <= 0`) has `s = v_0^2 / (2 d_0)`, `s_b = 0`. A train whose deceleration is not positive
somewhere in [0, v_1] cannot stop (a run-away on the downgrade): flagged by `can_stop = False`
with NaN distances, never an error.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .._compile import filter_jit
from .._fleet.derived import G
from .._fleet.stopping import friction_brake_force
from .adhesion import AbstractAdhesion

# Former Soviet mining safety rules [m] (models-rail.md): braking distance on the steepest grade.
BRAKING_LIMITS_M = {"goods": 40.0, "people": 20.0}
N_QUAD = 32
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(N_QUAD)


def _f(x):
    return jnp.asarray(x, dtype=float)


class TrainBraking(eqx.Module):
    """A mine train's braking design (module docstring for the equations and signs).

    **Attributes:**

    - `locomotive_mass` [kg]: all of it braked (mine locomotives: every axle driven and braked).
    - `trailing_mass` [kg]: the wagons and their load.
    - `braked_trailing_fraction` [-]: share of `trailing_mass` on braked wagons (0: none).
    - `braking_adhesion`: adhesion law of the braked wheels.
    - `grade` [-]: rise over run in the direction of travel (negative downhill).
    - `rolling_resistance` [N/N]: specific running resistance of the train `w0`.
    - `rotating_mass_factor` [-]: equivalent over actual mass, `k = 1 + gamma` (>= 1).
    - `reaction_time` [s]: dead time before the brakes act.
    """

    locomotive_mass: Float[Array, ""] = eqx.field(converter=_f)
    trailing_mass: Float[Array, ""] = eqx.field(converter=_f)
    braked_trailing_fraction: Float[Array, ""] = eqx.field(converter=_f)
    braking_adhesion: AbstractAdhesion
    grade: Float[Array, ""] = eqx.field(converter=_f)
    rolling_resistance: Float[Array, ""] = eqx.field(converter=_f)
    rotating_mass_factor: Float[Array, ""] = eqx.field(converter=_f)
    reaction_time: Float[Array, ""] = eqx.field(converter=_f)


def _resist_deceleration(train: TrainBraking):
    theta = jnp.arctan(train.grade)
    return G * (train.rolling_resistance * jnp.cos(theta) + jnp.sin(theta)) / \
        train.rotating_mass_factor  # fmt: skip


def braking_deceleration(train: TrainBraking,
                         speed: Float[ArrayLike, "*s"]) -> Float[Array, "*s"]:  # fmt: skip
    """`d(v)` [m/s^2] (> 0 slows the train) with the brakes applied, at speed `speed` [m/s]."""
    total = train.locomotive_mass + train.trailing_mass
    braked = train.locomotive_mass + train.braked_trailing_fraction * train.trailing_mass
    mu = train.braking_adhesion.coefficient(speed)
    brake = friction_brake_force(braked, train.grade, mu)
    return brake / (train.rotating_mass_factor * total) + _resist_deceleration(train)


@filter_jit
def braking_distance(train: TrainBraking, speed: Float[ArrayLike, ""]) -> dict:
    """The stop from `speed` [m/s]: `braking_distance_m` (reaction plus braked),
    `reaction_distance_m`, `braked_distance_m`, `speed_at_brakes_m_s`,
    `deceleration_at_brakes_m_s2`, `min_deceleration_m_s2` (over the nodes and both ends) and
    `can_stop` (bool; False: NaN distances)."""
    v0 = _f(speed)
    d0 = _resist_deceleration(train)
    t_r = train.reaction_time
    v1 = v0 - d0 * t_r
    early = v1 <= 0.0  # stopped on an upgrade before the brakes acted (then d0 > 0)
    v1c = jnp.maximum(v1, 0.0)
    nodes = 0.5 * v1c * (_NODES + 1.0)
    d_nodes = braking_deceleration(train, nodes)
    d_ends = braking_deceleration(train, jnp.stack([jnp.zeros(()), v1c]))
    d_min = jnp.minimum(jnp.min(d_nodes), jnp.min(d_ends))
    can_stop = early | (d_min > 0.0)
    safe = jnp.where(d_nodes > 0.0, d_nodes, 1.0)
    braked = jnp.where(early, 0.0, 0.5 * v1c * jnp.sum(_WEIGHTS * nodes / safe))
    d0_safe = jnp.where(early, d0, 1.0)
    reaction = jnp.where(early, v0 * v0 / (2.0 * d0_safe), v0 * t_r - 0.5 * d0 * t_r * t_r)
    nan = jnp.nan
    return {
        "braking_distance_m": jnp.where(can_stop, reaction + braked, nan),
        "reaction_distance_m": reaction,
        "braked_distance_m": jnp.where(can_stop, braked, nan),
        "speed_at_brakes_m_s": v1c,
        "deceleration_at_brakes_m_s2": d_ends[1],
        "min_deceleration_m_s2": d_min,
        "can_stop": can_stop,
    }


def braking_check(train: TrainBraking, speed: float, cargo: str) -> dict:
    """`braking_distance` as floats with the rule's limit for `cargo` ("goods" or "people"):
    adds `braking_limit_m`, `within_limit` (False also when the train cannot stop), `cargo`
    and `reason` (why not within the limit; "" if within)."""
    if cargo not in BRAKING_LIMITS_M:
        raise ValueError(f"cargo must be one of {list(BRAKING_LIMITS_M)}; got {cargo!r}")
    out = {k: (bool(v) if k == "can_stop" else float(v))
           for k, v in braking_distance(train, speed).items()}  # fmt: skip
    limit = BRAKING_LIMITS_M[cargo]
    within = out["can_stop"] and out["braking_distance_m"] <= limit
    out.update(speed_m_s=float(speed), cargo=cargo, braking_limit_m=limit, within_limit=within)
    out["reason"] = ("" if within else
                     "cannot stop: the deceleration is not positive (run-away on the downgrade)"
                     if not out["can_stop"] else
                     f"braking distance {out['braking_distance_m']:.2f} m exceeds the "
                     f"{limit:g} m limit with {cargo}")  # fmt: skip
    return out
