"""Design tables from a SweepSpec: full grid, Latin hypercube or scrambled Sobol (scipy.stats.qmc).

Each parameter maps the unit interval u in [0, 1] onto its bounds: linearly, lo + u (hi - lo),
or through log space, exp(log lo + u (log hi - log lo)). A `scale` parameter's bounds are
factors, so its values are the base value times the mapped factors. A grid takes `points`
values per parameter (np.linspace / np.geomspace, so both ends are exact) and their full
product, the last parameter varying fastest (C order); LHS and Sobol draw `samples` points in
the unit cube from `seed`.
"""

import dataclasses

import numpy as np


ROAD_VARIANT = "road_variant"  # a design table column: index into [sweep.road] variants


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """One swept parameter: `kind` "range" ([lo, hi] absolute) or "scale" (factors on the base
    value), `spacing` "linear" or "log", `points` (grid plans only)."""

    name: str
    kind: str
    lo: float
    hi: float
    spacing: str = "linear"
    points: int | None = None


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A [sweep] table, parsed (`jaxhaul._sweep.config`): the plan, its parameters (in table
    order) and what to save."""

    plan: str
    params: tuple[ParamSpec, ...]
    samples: int | None = None
    seed: int | None = None
    save_histories: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        """Plain values, for the result file's identity and attributes."""
        return dataclasses.asdict(self)


def map_unit(u: np.ndarray, lo: float, hi: float, spacing: str) -> np.ndarray:
    """Unit-interval samples onto [lo, hi], linearly or through log space."""
    if spacing == "log":
        return np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo)))
    return lo + u * (hi - lo)


def grid_axis(p: ParamSpec) -> np.ndarray:
    """The `points` values of one grid parameter, before scaling (ends exact)."""
    assert p.points is not None
    if p.spacing == "log":
        return np.geomspace(p.lo, p.hi, p.points)
    return np.linspace(p.lo, p.hi, p.points)


def _engine(cls, d: int, seed: int, **kwargs):
    try:
        return cls(d, rng=seed, **kwargs)
    except TypeError:  # scipy < 1.15 names it `seed`
        return cls(d, seed=seed, **kwargs)


def unit_samples(spec: SweepSpec) -> np.ndarray:
    """(samples, n_params) points in the unit cube for an "lhs" or "sobol" plan."""
    d = len(spec.params)
    assert spec.samples is not None and spec.seed is not None
    from scipy.stats import qmc  # here, not at import: scipy.stats costs 0.5 s

    if spec.plan == "lhs":
        return _engine(qmc.LatinHypercube, d, spec.seed).random(spec.samples)
    if spec.plan == "sobol":
        m = spec.samples.bit_length() - 1
        return _engine(qmc.Sobol, d, spec.seed, scramble=True).random_base2(m)
    raise ValueError(f"no unit samples for plan {spec.plan!r}")


def plan_designs(spec: SweepSpec, base: dict[str, float]) -> dict[str, np.ndarray]:
    """Parameter name -> value per design (float64, shape (n_designs,)), in [sweep.params] order."""
    if spec.plan == "grid":
        mesh = np.meshgrid(*[grid_axis(p) for p in spec.params], indexing="ij")
        columns = [m.ravel() for m in mesh]
    else:
        u = unit_samples(spec)
        columns = [map_unit(u[:, j], p.lo, p.hi, p.spacing) for j, p in enumerate(spec.params)]
    designs = {}
    for p, column in zip(spec.params, columns):
        values = column * base[p.name] if p.kind == "scale" else column
        designs[p.name] = np.ascontiguousarray(values, dtype=np.float64)
    return designs
