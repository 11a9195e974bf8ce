"""Gradient-based suspension tuning over a family of scenarios and vehicle variants (optax).

Design variables are float parameters of a ride vehicle (e.g. `c_s`, `k_s`), each mapped from
an unconstrained value `u` to `[lo, hi]` by a logistic map (`to_design`): linear in the value,
or in its logarithm (`log=True`, for parameters spanning decades). The family is a grid of
members (scenario `speed`, vehicle parameters such as a payload `m_s`) times a list of roads;
every member is simulated (`jax.vmap` over the grid, one road at a time) and its ride metrics
taken (`ride_metrics`). The loss is

    J(u) = A(metric over members) / A(baseline) + penalty * sum_c mean_members(relu(v_c)^2)

with A the aggregate (`"mean"`, `"worst"` = the smooth max τ·log mean exp(m/τ), or `"cvar"` =
the mean of the worst `cvar_fraction` of the members) and v_c each constraint's violation
relative to its limit. Adam (optax) on `u`; the best iterate by J is kept. See docs/tuning.md.
"""

import dataclasses
import itertools
import math
from collections.abc import Mapping, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from .._compile import jit
from .._simulate.ride import simulate_ride
from .._simulate.settings import Scenario, SolverSettings
from .gradient import settings_for_gradient, uses_forward_mode, value_and_grad
from .metrics import check_differentiable_metric, ride_metrics

AGGREGATES = ("mean", "worst", "cvar")

# constraint name -> its sense: "min" (metric >= limit) or "max" (metric <= limit)
CONSTRAINTS = {
    "tire_force_ratio_min": "min",  # no wheel separation, with a margin: min F/F_static >= margin
    "suspension_travel_max": "max",  # travel limit [m]
    "dynamic_load_coefficient": "max",  # dynamic tire load sigma(F)/F_static [-]
}


# ----------------------------------------------------------------------------------------------
# reparameterization


def to_design(u, lo, hi, log=False):
    """The design value in (lo, hi) of the unconstrained `u`: lo + (hi − lo)·σ(u), or with
    `log` exp(log lo + (log hi − log lo)·σ(u)) (needs lo > 0). Differentiable, any real `u`."""
    s = jax.nn.sigmoid(u)
    if log:
        x = jnp.exp(math.log(lo) + (math.log(hi) - math.log(lo)) * s)
    else:
        x = lo + (hi - lo) * s
    return jnp.clip(x, lo, hi)  # exp(log hi) may round one ulp past hi


def to_unconstrained(x, lo, hi, log=False, eps=1e-6):
    """Inverse of `to_design`; `x` is clipped into the open interval first (by `eps` of its width)."""
    if log:
        s = (np.log(x) - math.log(lo)) / (math.log(hi) - math.log(lo))
    else:
        s = (np.asarray(x, float) - lo) / (hi - lo)
    s = np.clip(s, eps, 1 - eps)
    return np.log(s) - np.log1p(-s)


# ----------------------------------------------------------------------------------------------
# aggregates and penalties


def aggregate(values, how="mean", *, cvar_fraction=0.25, temperature=None):
    """Aggregate the members' metric values (1-D).

    - `"mean"`.
    - `"cvar"`: the mean of the worst (largest) `cvar_fraction` of the members, with the boundary
      member weighted fractionally (continuous, piecewise linear in the values).
    - `"worst"`: smooth max τ·log(mean exp(m/τ)), between mean and max, within τ·log(n) of
      max; `temperature` τ in the metric's units (required).
    """
    values = jnp.asarray(values)
    n = values.shape[0]
    if how == "mean":
        return jnp.mean(values)
    if how == "cvar":
        k = cvar_fraction * n
        ordered = jnp.sort(values)[::-1]
        weights = jnp.clip(k - jnp.arange(n), 0.0, 1.0) / k
        return jnp.sum(weights * ordered)
    if how == "worst":
        if temperature is None or not temperature > 0:
            raise ValueError(f"aggregate 'worst' needs a temperature > 0; got {temperature!r}")
        return temperature * (jax.nn.logsumexp(values / temperature) - math.log(n))
    raise ValueError(f"aggregate must be one of {AGGREGATES}; got {how!r}")


def constraint_violations(metrics: Mapping, constraints: Mapping) -> dict:
    """Per constraint, the members' violation relative to the limit (≤ 0: satisfied)."""
    out = {}
    for name, limit in constraints.items():
        scale = abs(limit) if limit != 0 else 1.0
        if CONSTRAINTS[name] == "min":
            out[name] = (limit - metrics[name]) / scale
        else:
            out[name] = (metrics[name] - limit) / scale
    return out


def constraint_penalty(metrics: Mapping, constraints: Mapping):
    """sum over constraints of mean over members of relu(relative violation)²."""
    total = 0.0
    for v in constraint_violations(metrics, constraints).values():
        total = total + jnp.mean(jax.nn.relu(v) ** 2)
    return total


# ----------------------------------------------------------------------------------------------
# the family


def member_grid(members: Mapping[str, Sequence[float]]) -> dict[str, np.ndarray]:
    """The Cartesian product of the members' values: name -> array (n_members,) (dict order)."""
    if not members:
        return {}
    names = list(members)
    rows = list(itertools.product(*(list(np.atleast_1d(members[k])) for k in names)))
    return {k: np.array([float(r[i]) for r in rows]) for i, k in enumerate(names)}


def _n_members(grid) -> int:
    return len(next(iter(grid.values()))) if grid else 1


def family_metrics(vehicle, roads, scenario, settings, design: Mapping, grid: Mapping):
    """Ride metrics of every member: dict name -> array (n_roads · n_members,), road-major.

    `design`: parameter -> scalar (traced ok), shared by all members; `grid`: member key
    (`"speed"` or a vehicle parameter) -> array (n_members,). Failed runs (status ≠ 0) give NaN.
    """
    grid = {k: jnp.asarray(v) for k, v in grid.items()}

    def one(road, member):
        values = {k: v for k, v in member.items() if k not in ("speed", "design")}
        v = dataclasses.replace(vehicle, **member["design"], **values)
        sc = dataclasses.replace(scenario, speed=member["speed"]) if "speed" in member else scenario
        sol = simulate_ride(v, road, sc, settings, throw=False)
        m = {k: jnp.asarray(x, float) for k, x in ride_metrics(sol, v).items()}
        ok = sol.status == 0
        return {k: jnp.where(ok, x, jnp.nan) for k, x in m.items()} | {"status": sol.status}

    # The shared design is broadcast over the members: vmapping a grad whose equilibrium solve
    # (optimistix, implicit adjoint) mixes batched and unbatched inputs fails to transpose.
    n = _n_members(grid)
    grid = grid | {"design": {k: jnp.broadcast_to(jnp.asarray(x, float), (n,))
                              for k, x in design.items()}}  # fmt: skip
    parts = [jax.vmap(lambda m, r=road: one(r, m))(grid) for road in roads]
    return {k: jnp.concatenate([p[k] for p in parts]) for k in parts[0]}


# ----------------------------------------------------------------------------------------------
# the problem


@dataclasses.dataclass
class TuneProblem:
    """A tuning problem (see the module docstring).

    - `vehicle`: the baseline design (its values of `params`, clipped into the bounds, start
      the search); `roads`: one Road or a list; `scenario`, `settings`.
    - `params`: name -> (lo, hi); `log`: names tuned on a log scale.
    - `objective`: a `ride_metrics` key; `aggregate`, `cvar_fraction`, `temperature` (of
      "worst", relative to the baseline's mean metric: τ = temperature · mean).
    - `members`, `held_out`: name -> values (grids; `"speed"` or vehicle parameters).
    - `constraints`: `CONSTRAINTS` name -> limit; `penalty`: its weight.
    """

    vehicle: object
    roads: object
    params: Mapping[str, tuple[float, float]]
    scenario: Scenario = Scenario()
    settings: SolverSettings = SolverSettings()
    log: Sequence[str] = ()
    objective: str = "iso2631_wk_rms"
    aggregate: str = "mean"
    cvar_fraction: float = 0.25
    temperature: float = 0.05
    members: Mapping[str, Sequence[float]] = dataclasses.field(default_factory=dict)
    held_out: Mapping[str, Sequence[float]] = dataclasses.field(default_factory=dict)
    constraints: Mapping[str, float] = dataclasses.field(default_factory=dict)
    penalty: float = 100.0

    def __post_init__(self):
        if not isinstance(self.roads, list | tuple):
            self.roads = [self.roads]
        self.roads = list(self.roads)
        if not self.params:
            raise ValueError("params: give at least one design parameter with (lo, hi) bounds")
        for name, (lo, hi) in self.params.items():
            if not lo < hi:
                raise ValueError(f"params.{name}: need lo < hi; got [{lo}, {hi}]")
            if name in self.log and not lo > 0:
                raise ValueError(f"params.{name}: log scale needs lo > 0; got {lo}")
            if name in self.members or name in self.held_out:
                raise ValueError(f"{name} is both a design parameter and a member variable")
        for name in self.log:
            if name not in self.params:
                raise ValueError(f"log: {name!r} is not one of params {list(self.params)}")
        if self.aggregate not in AGGREGATES:
            raise ValueError(f"aggregate must be one of {AGGREGATES}; got {self.aggregate!r}")
        if not 0 < self.cvar_fraction <= 1:
            raise ValueError(f"cvar_fraction must be in (0, 1]; got {self.cvar_fraction}")
        check_differentiable_metric(self.objective, "objective")
        for name in self.constraints:
            if name not in CONSTRAINTS:
                raise ValueError(f"constraints: {name!r} is not one of {list(CONSTRAINTS)}")

    # -- maps ----------------------------------------------------------------------------------

    def design(self, u) -> dict:
        """name -> design value of the unconstrained vector `u` (params order)."""
        return {k: to_design(u[i], lo, hi, k in self.log)
                for i, (k, (lo, hi)) in enumerate(self.params.items())}  # fmt: skip

    def unconstrained(self, design: Mapping) -> np.ndarray:
        return np.array([to_unconstrained(float(design[k]), lo, hi, k in self.log)
                         for k, (lo, hi) in self.params.items()])  # fmt: skip

    def baseline_design(self) -> dict:
        return {k: float(getattr(self.vehicle, k)) for k in self.params}

    def metrics(self, design: Mapping, grid: Mapping) -> dict:
        return family_metrics(self.vehicle, self.roads, self.scenario, self.settings, design, grid)

    def member_grid(self, *, held_out: bool = False) -> dict[str, np.ndarray]:
        """The members (or the held-out ones) as a grid: name -> values (n_members,)."""
        return member_grid(self.held_out if held_out else self.members)

    def aggregate_values(self, values, scale=1.0):
        """The members' values (1-D) aggregated as this problem does (`aggregate`,
        `cvar_fraction`; `temperature` times `scale`, the mean metric, for "worst")."""
        return aggregate(values, self.aggregate, cvar_fraction=self.cvar_fraction,
                         temperature=self.temperature * scale)  # fmt: skip

    def loss_fn(self, grid: Mapping):
        """(u, scale, tau_scale) -> (J(u), (metric aggregate, penalty, member metrics)); the
        baseline's aggregate `scale` and mean metric `tau_scale` are arguments (traced), so one
        compiled program evaluates the baseline and every iterate."""

        def loss(u, scale, tau_scale):
            m = self.metrics(self.design(u), grid)
            obj = self.aggregate_values(m[self.objective], tau_scale)
            pen = constraint_penalty(m, self.constraints)
            return obj / scale + self.penalty * pen, (obj, pen, m)

        return loss


@dataclasses.dataclass
class TuneResult:
    """What `tune` found: designs, per-member metrics before and after, the history."""

    problem: TuneProblem
    baseline: dict
    tuned: dict
    best_iteration: int
    history: dict  # loss, objective, penalty, and each param per iteration
    members: dict  # grid name -> values
    baseline_metrics: dict  # metric -> (n,) per member
    tuned_metrics: dict
    held_out_members: dict
    held_out_baseline: dict
    held_out_tuned: dict

    def report(self) -> dict:
        """A JSON-able summary (the CLI's results file)."""
        p = self.problem
        keys = [p.objective, *[c for c in p.constraints if c != p.objective]]

        def side(design, metrics, grid):
            if not metrics:
                return None
            agg = float(p.aggregate_values(jnp.asarray(metrics[p.objective]), self.tau_scale))
            viol = constraint_violations({k: np.asarray(metrics[k]) for k in p.constraints},
                                         p.constraints)  # fmt: skip
            return {
                "design": {k: float(v) for k, v in design.items()},
                "objective": _num(agg),
                "feasible": bool(all(np.all(np.asarray(v) <= 0) for v in viol.values())),
                "members": _member_rows(grid, metrics, keys, len(p.roads)),
            }

        base = side(self.baseline, self.baseline_metrics, self.members)
        tuned = side(self.tuned, self.tuned_metrics, self.members)
        improvement = None
        if base["objective"] and tuned["objective"] is not None:
            improvement = 1.0 - tuned["objective"] / base["objective"]
        held = None
        if self.held_out_baseline:
            held = {"baseline": side(self.baseline, self.held_out_baseline, self.held_out_members),
                    "tuned": side(self.tuned, self.held_out_tuned, self.held_out_members)}  # fmt: skip
        return {
            "objective": p.objective,
            "aggregate": p.aggregate,
            "temperature": self.tau_scale * p.temperature if p.aggregate == "worst" else None,
            "cvar_fraction": p.cvar_fraction if p.aggregate == "cvar" else None,
            "params": {k: {"lo": lo, "hi": hi, "log": k in p.log} for k, (lo, hi) in p.params.items()},
            "constraints": {k: {"limit": v, "sense": CONSTRAINTS[k]} for k, v in p.constraints.items()},
            "penalty": p.penalty,
            "best_iteration": self.best_iteration,
            "baseline": base,
            "tuned": tuned,
            "improvement": improvement,
            "objective_history": [_num(x) for x in self.history["objective"]],
            "loss_history": [_num(x) for x in self.history["loss"]],
            "penalty_history": [_num(x) for x in self.history["penalty"]],
            "param_history": {k: [_num(x) for x in self.history[k]] for k in p.params},
            "held_out": held,
        }  # fmt: skip

    tau_scale: float = 1.0  # the baseline's mean metric: τ = temperature · tau_scale


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _member_rows(grid, metrics, keys, n_roads):
    n = _n_members(grid)
    rows = []
    for r in range(n_roads):
        for i in range(n):
            j = r * n + i
            row = {k: float(v[i]) for k, v in grid.items()}
            if n_roads > 1:
                row["road"] = r
            row.update({k: _num(np.asarray(metrics[k])[j]) for k in keys})
            row["status"] = int(np.asarray(metrics["status"])[j])
            rows.append(row)
    return rows


def tune(problem: TuneProblem, iterations: int = 100, learning_rate: float = 0.1,
         callback=None) -> TuneResult:  # fmt: skip
    """Minimise the problem's loss with Adam on the unconstrained variables.

    Evaluates `iterations + 1` designs (the baseline first), keeps the one with the lowest loss
    (objective incl. penalties); a non-finite loss or gradient (a failed run) skips that update.
    `callback(i, loss, design)` is called after each evaluation. Held-out members are simulated
    at the baseline and at the tuned design only.
    """
    import optax

    grid = member_grid(problem.members)
    base = problem.baseline_design()
    u = jnp.asarray(problem.unconstrained(base))
    base_clipped = {k: float(v) for k, v in problem.design(u).items()}
    n = len(problem.params)  # a few parameters: forward mode, the cheaper one (gradient.py)
    settings = settings_for_gradient(problem.settings, n)
    loss = dataclasses.replace(problem, settings=settings).loss_fn(grid)
    step = jit(value_and_grad(loss, forward=uses_forward_mode(n, problem.settings),
                                  has_aux=True))  # fmt: skip
    # the baseline's metrics from the same program (unit scales: only its metrics are used)
    (_, (_, _, base_metrics)), _ = step(u, 1.0, 1.0)
    base_values = np.asarray(base_metrics[problem.objective])
    mean0 = float(np.nanmean(base_values)) if np.isfinite(base_values).any() else 1.0
    tau_scale = abs(mean0) if mean0 else 1.0
    agg0 = float(problem.aggregate_values(jnp.asarray(base_values), tau_scale))
    scale = abs(agg0) if math.isfinite(agg0) and agg0 != 0 else 1.0

    opt = optax.adam(learning_rate)
    state = opt.init(u)
    history = {"loss": [], "objective": [], "penalty": [], **{k: [] for k in problem.params}}
    best = (math.inf, u, 0, None)
    for i in range(iterations + 1):
        (loss, (obj, pen, m)), g = step(u, scale, tau_scale)
        loss = float(loss)
        design = {k: float(v) for k, v in problem.design(u).items()}
        history["loss"].append(loss)
        history["objective"].append(float(obj))
        history["penalty"].append(float(pen))
        for k, v in design.items():
            history[k].append(v)
        if callback is not None:
            callback(i, loss, design)
        if math.isfinite(loss) and loss < best[0]:
            best = (loss, u, i, m)
        if i == iterations:
            break
        if not (math.isfinite(loss) and bool(jnp.all(jnp.isfinite(g)))):
            continue
        updates, state = opt.update(g, state, u)
        u = optax.apply_updates(u, updates)

    _, u_best, i_best, m_best = best
    tuned = {k: float(v) for k, v in problem.design(u_best).items()}
    if m_best is None:  # no finite iterate: report the baseline's metrics
        m_best = base_metrics
    held_grid = member_grid(problem.held_out)
    held_base = held_tuned = {}
    if held_grid:
        evaluate = jit(problem.metrics)
        held_base = _np(evaluate(base_clipped, held_grid))
        held_tuned = _np(evaluate(tuned, held_grid))
    return TuneResult(
        problem=problem, baseline=base_clipped, tuned=tuned, best_iteration=i_best,
        history=history, members=grid, baseline_metrics=_np(base_metrics),
        tuned_metrics=_np(m_best), held_out_members=held_grid, held_out_baseline=held_base,
        held_out_tuned=held_tuned, tau_scale=tau_scale,
    )  # fmt: skip


def _np(tree):
    return {k: np.asarray(v) for k, v in tree.items()}
