"""Explicit Runge-Kutta steps with the stages written out, as diffrax solvers.

diffrax's general Runge-Kutta step runs its Butcher tableau through PyTree machinery (a loop over
stages, tableau rows as arrays, every product formed even where a coefficient is 0). For the small
right-hand sides of ride models that machinery costs several times the arithmetic
(spec/benchmarks.md). `FusedERK` takes the tableau and dense output of a diffrax solver and
writes each stage out at trace time as plain array expressions, skipping zero coefficients and
reusing the last stage as the next step's first (FSAL), so XLA sees one straight-line step.

It is an ordinary diffrax `AbstractAdaptiveSolver`: step-size controllers, `SaveAt`, the
method's own dense output and the adjoints work as with the solver it mirrors, and it gives the
same steps to rounding.
"""

from collections.abc import Callable
from typing import Any, ClassVar

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np


def _combine(y0, h, coeffs, fs):
    """y0 + h Σ coeffs[i] fs[i] over the non-zero coefficients."""
    acc = None
    for c, f in zip(coeffs, fs):
        if c != 0.0:
            term = float(c) * f
            acc = term if acc is None else acc + term
    if acc is None:
        return y0
    return acc * h if y0 is None else y0 + h * acc


class FusedERK(dfx.AbstractAdaptiveSolver):
    """An FSAL explicit Runge-Kutta method of diffrax (`Tsit5`, `Dopri5`) with its stages fused.

    Use `FusedERK.of("tsit5")` or `FusedERK.of("dopri5")`. The state must be one array (any shape,
    so a whole batch of designs can be one system).
    """

    method: str = "tsit5"

    term_structure: ClassVar = dfx.AbstractTerm
    _BASES: ClassVar[dict[str, Any]] = {"tsit5": dfx.Tsit5, "dopri5": dfx.Dopri5}

    def __check_init__(self):
        if self.method not in self._BASES:
            raise ValueError(f"FusedERK method must be one of {sorted(self._BASES)}; "
                             f"got {self.method!r}")  # fmt: skip

    @classmethod
    def of(cls, method: str) -> "FusedERK":
        return cls(method)

    @classmethod
    def supports(cls, method: str) -> bool:
        return method in cls._BASES

    @property
    def _base(self):
        return self._BASES[self.method]

    @property
    def interpolation_cls(self) -> Callable[..., dfx.AbstractLocalInterpolation]:  # type: ignore[override]
        return self._base.interpolation_cls

    def order(self, terms):
        return self._base().order(terms)

    def init(self, terms, t0, t1, y0, args):
        return terms.vf(t0, y0, args)  # FSAL: f(t0, y0)

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        tableau = self._base.tableau
        if made_jump is False:
            f0 = solver_state
        else:
            f0 = jax.lax.cond(
                made_jump, lambda: terms.vf(t0, y0, args), lambda: solver_state
            )  # after a jump the stored f(t0, y0) is stale
        h = t1 - t0
        # one trace of the vector field for all stages (jit caches it; XLA inlines the calls)
        vf = jax.jit(lambda t, y: terms.vf(t, y, args))
        fs = [f0]
        y_stage = y0
        for c, a in zip(tableau.c, tableau.a_lower):
            y_stage = _combine(y0, h, a, fs)
            fs.append(vf(t0 + float(c) * h, y_stage))
        assert np.allclose(tableau.a_lower[-1], tableau.b_sol[:-1])  # FSAL: last stage is y1
        y1 = y_stage
        y_error = _combine(None, h, tableau.b_error, fs)
        k = jnp.stack([f * h for f in fs])  # stage increments, as diffrax's dense output wants
        dense_info = dict(y0=y0, y1=y1, k=k)
        return y1, y_error, dense_info, fs[-1], dfx.RESULTS.successful

    def func(self, terms, t0, y0, args):
        return terms.vf(t0, y0, args)
