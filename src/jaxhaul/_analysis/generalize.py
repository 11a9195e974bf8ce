"""From sampled designs to the whole box: a bound on a metric from its Lipschitz constant in p.

For a metric m(p) with Lipschitz constant L in the box's scaled coordinates
p̃ = (p − lo)/(hi − lo) (each parameter over its range, 2-norm), every design p satisfies

    max_i [m(p_i) − L ‖p̃ − p̃_i‖]  ≤  m(p)  ≤  min_i [m(p_i) + L ‖p̃ − p̃_i‖]

from the N computed designs p_i. L is estimated from the gradients through the solver at the
designs (their largest norm, times `safety`): an estimate, not a proof. A metric that jumps
(a count of lift-offs, say) has no such constant, and the check against an independent dense
sample shows the bound failing. The box-wide statement is the largest upper bound over a dense
set of box points (≤ max_i m_i + L r, r the covering radius of the designs). `adapt_designs` adds
the box point where the bound is loosest until the gap meets a tolerance or the budget runs out.
"""

import dataclasses
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from .._compile import jit
from .gradient import value_and_grad


@dataclasses.dataclass
class MetricBound:
    """The bound on a metric over a box, from `designs` (n, n_p) in SI.

    - `values`, `gradient_norms`: m and ‖∂m/∂p̃‖ at the designs (gradients in scaled
      coordinates: units of m per box width).
    - `lipschitz`: the constant used (max gradient norm × safety), `safety`.
    - `covering_radius`: max over the dense points of the distance to the nearest design (scaled).
    - `upper`, `lower`: the bound's extremes over the dense points (the box-wide statement).
    - `gap`: max over the dense points of upper − lower there.
    - `consistent`: the designs respect the constant among themselves,
      |m_i − m_j| ≤ L ‖p̃_i − p̃_j‖; False refutes L from the computed data alone (a metric
      that jumps, or a gradient that does not see its variation).
    """

    designs: np.ndarray
    values: np.ndarray
    gradient_norms: np.ndarray
    lipschitz: float
    safety: float
    covering_radius: float
    upper: float
    lower: float
    gap: float
    consistent: bool = True

    def report(self) -> dict:
        return {"designs": int(len(self.designs)), "lipschitz": self.lipschitz,
                "safety": self.safety, "covering_radius": self.covering_radius,
                "upper": self.upper, "lower": self.lower, "gap": self.gap,
                "sampled_max": float(np.max(self.values)),
                "sampled_min": float(np.min(self.values)),
                "consistent": self.consistent}  # fmt: skip


def _scaled(p, lo, hi):
    return (np.asarray(p) - lo) / (hi - lo)


def local_bounds(bound: MetricBound, points, lo, hi):
    """(lower, upper) of the metric at `points` (n, n_p) in SI from the designs' bound."""
    x = _scaled(points, lo, hi)[:, None, :]
    d = np.linalg.norm(x - _scaled(bound.designs, lo, hi)[None, :, :], axis=-1)
    reach = bound.lipschitz * d
    return np.max(bound.values - reach, axis=1), np.min(bound.values + reach, axis=1)


def evaluate_designs(metric: Callable, designs, *, forward: bool = False):
    """(values, gradients) of `metric` at `designs` (n, n_p): one vmapped `jax.value_and_grad`
    through the solver. `forward`: by forward mode instead (the metric's runs must then use
    `adjoint = "forward"`), the cheaper one for a few parameters (`gradient.py`)."""
    batched = jit(jax.vmap(value_and_grad(metric, forward=forward)))  # one program
    values, grads = batched(jnp.asarray(designs, dtype=float))
    return np.asarray(values), np.asarray(grads)


def designs_evaluator(metric: Callable, chunk: int, *, forward: bool = False) -> Callable:
    """`points (n, n_p) -> (values, gradients)` compiled once: the points go through a jitted
    vmapped `jax.value_and_grad` (`forward`: as in `evaluate_designs`) in chunks of `chunk`, the
    last one padded by repeating its final point. Designs added one at a time (`adapt_designs`)
    and check points then reuse the one compilation instead of compiling per batch size."""
    batched = jit(jax.vmap(value_and_grad(metric, forward=forward)))

    def evaluate(points):
        points = np.asarray(points, dtype=float)
        values, grads = [], []
        for i in range(0, len(points), chunk):
            part = points[i : i + chunk]
            n = len(part)
            part = np.vstack([part, np.repeat(part[-1:], chunk - n, axis=0)])
            v, g = batched(jnp.asarray(part))
            values.append(np.asarray(v)[:n])
            grads.append(np.asarray(g)[:n])
        return np.concatenate(values), np.concatenate(grads)

    return evaluate


def metric_bound(
    metric: Callable | None,
    designs,
    lo,
    hi,
    *,
    dense: int = 4096,
    seed: int = 0,
    safety: float = 1.0,
    evaluated=None,
) -> MetricBound:
    """Bound `metric` (a jax function of the parameter vector p, SI) over the box [lo, hi].

    `designs` (n, n_p): the computed designs; `evaluated`: their (values, gradients) if already
    known (`evaluate_designs`). `dense` random box points (fixed `seed`) give the covering radius
    and the box-wide extremes of the bound.
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    designs = np.asarray(designs, dtype=float)
    values, grads = evaluate_designs(metric, designs) if evaluated is None else evaluated
    norms = np.linalg.norm(grads * (hi - lo), axis=-1)  # ∂m/∂p̃ = ∂m/∂p (hi − lo)
    lipschitz = safety * float(np.max(norms))
    points = lo + (hi - lo) * np.random.default_rng(seed).uniform(size=(dense, lo.size))
    bound = MetricBound(designs, values, norms, lipschitz, safety, 0.0, 0.0, 0.0, 0.0)
    low, up = local_bounds(bound, points, lo, hi)
    d = np.linalg.norm(_scaled(points, lo, hi)[:, None] - _scaled(designs, lo, hi)[None], axis=-1)
    bound.covering_radius = float(np.max(np.min(d, axis=1)))
    bound.upper, bound.lower, bound.gap = float(up.max()), float(low.min()), float((up - low).max())
    x = _scaled(designs, lo, hi)
    pair = np.linalg.norm(x[:, None] - x[None], axis=-1)
    spread = np.abs(values[:, None] - values[None])
    bound.consistent = bool(np.all(spread <= lipschitz * pair + 1e-12 * np.max(np.abs(values))))
    return bound


def check_bound(bound: MetricBound, metric: Callable, points, lo, hi, *, evaluate=None) -> dict:
    """The bound against the metric computed at independent `points` (n, n_p): the number of
    points outside [lower, upper] there, and the worst excess (> 0: the bound fails).
    `evaluate`: a `designs_evaluator` to reuse (its values only); default one vmap of `metric`."""
    if evaluate is not None:
        values = evaluate(points)[0]
    else:
        values = np.asarray(jax.vmap(metric)(jnp.asarray(points, dtype=float)))
    low, up = local_bounds(bound, np.asarray(points, dtype=float), lo, hi)
    excess = np.maximum(values - up, low - values)
    return {"points": int(len(values)), "violations": int(np.sum(excess > 0)),
            "worst_excess": float(np.max(excess)), "holds": bool(np.all(excess <= 0)),
            "values": values}  # fmt: skip


def adapt_designs(metric, designs, lo, hi, *, tolerance: float, budget: int, dense=4096,
                  seed=0, safety=1.0, evaluate=None):  # fmt: skip
    """Add, one at a time, the dense box point where upper − lower is largest, until the gap is
    at most `tolerance` or `budget` designs were added. Returns (bound, history of gaps).
    `evaluate`: a `designs_evaluator` (default: one with chunks of min(n, 8) designs)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    points = lo + (hi - lo) * np.random.default_rng(seed + 1).uniform(size=(dense, lo.size))
    designs = np.asarray(designs, dtype=float)
    if evaluate is None:
        evaluate = designs_evaluator(metric, min(len(designs), 8))
    values, grads = evaluate(designs)
    bound = metric_bound(None, designs, lo, hi, dense=dense, seed=seed, safety=safety,
                         evaluated=(values, grads))  # fmt: skip
    history = [bound.gap]
    for _ in range(budget):
        if bound.gap <= tolerance:
            break
        low, up = local_bounds(bound, points, lo, hi)
        new = points[np.argmax(up - low)][None]
        v, g = evaluate(new)
        designs, values, grads = np.vstack([designs, new]), np.concatenate([values, v]), np.vstack([grads, g])
        bound = metric_bound(None, designs, lo, hi, dense=dense, seed=seed, safety=safety,
                             evaluated=(values, grads))  # fmt: skip
        history.append(bound.gap)
    return bound, history


def gronwall_factor(lipschitz_x: float, t: float) -> float:
    """(exp(L_x t) − 1)/L_x [s]: ‖x(t; p) − x(t; p0)‖ ≤ L_p ‖p − p0‖ × this. It is vacuous
    (useless as a bound) once L_x t is more than a few units: for a tire spring's
    L_x ~ 5e3 1/s, a millisecond already multiplies by e⁵."""
    if lipschitz_x * t > 700:
        return float("inf")
    return float(np.expm1(lipschitz_x * t) / lipschitz_x)
