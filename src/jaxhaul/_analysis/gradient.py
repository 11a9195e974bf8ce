"""Value and gradient of a scalar function of a few design parameters, in the cheaper mode.

Reverse mode through a run (diffrax's checkpointed adjoint) costs a few forward runs whatever the
number of parameters; forward mode costs about one run plus one tangent per parameter and
compiles a smaller program. For the quarter car's 2-parameter Jacobian forward mode traces and
compiles in 11 s instead of 18 s and runs in 6.7 ms instead of 16.0 ms (benchmarks/README.md,
B6), so the analyses that differentiate a handful of design parameters (`tune`, `jaxhaul
bound`) use it up to `FORWARD_MODE_MAX_PARAMS` of them. Both modes differentiate the same
discrete solution.
"""

import dataclasses
from collections.abc import Callable

import jax

from .._simulate.settings import SolverSettings

# B6, quarter car: a run 3.0 ms, its reverse-mode gradient 15.4-16.0 ms whatever the number of
# parameters, forward mode 6.7 ms for 2 (one tangent ~1.9 ms): forward mode is the cheaper one
# up to about (16.0 - 3.0) / 1.9 = 7 parameters
FORWARD_MODE_MAX_PARAMS = 6


def uses_forward_mode(n_params: int, settings: SolverSettings | None = None) -> bool:
    """Whether a gradient with respect to `n_params` parameters is taken by forward mode: for a
    few parameters, or always where the user's `settings` ask for it (`adjoint = "forward"`,
    with which reverse mode cannot differentiate a run)."""
    return n_params <= FORWARD_MODE_MAX_PARAMS or (settings is not None
                                                  and settings.adjoint == "forward")  # fmt: skip


def settings_for_gradient(settings: SolverSettings, n_params: int) -> SolverSettings:
    """`settings` with the adjoint that `value_and_grad` needs for `n_params` parameters."""
    if uses_forward_mode(n_params, settings) and settings.adjoint != "forward":
        return dataclasses.replace(settings, adjoint="forward")
    return settings


def value_and_grad(fn: Callable, *, forward: bool, has_aux: bool = False) -> Callable:
    """`jax.value_and_grad(fn, has_aux=has_aux)` with respect to `fn`'s first argument, a vector;
    by forward mode (`jax.jacfwd`, one tangent per component) where `forward`, and then every
    run inside `fn` must use forward-mode settings (`settings_for_gradient`)."""
    if not forward:
        return jax.value_and_grad(fn, has_aux=has_aux)

    def primal_and_value(x, *args):
        out = fn(x, *args)
        value, aux = out if has_aux else (out, None)
        return value, (value, aux)

    def by_forward_mode(x, *args):
        grad, (value, aux) = jax.jacfwd(primal_and_value, has_aux=True)(x, *args)
        return ((value, aux) if has_aux else value), grad

    return by_forward_mode
