"""The library's compiled programs: `jax.jit` and `eqx.filter_jit` with jaxhaul's XLA:CPU
options, set per program (`compiler_options`), never process-wide.

jaxlib 0.10's XLA:CPU hands the small reductions inside the forward-mode energy derivatives to
YNNPACK fusions, which made the autodiff right-hand side 2.6x slower on benchmark B1
(benchmarks/README.md, "XLA flags"). Every program the library compiles at its top level is
built without those reduce fusions (XLA's default set minus `LIBRARY_FUSION_TYPE_REDUCE`: the
same compiled program as `XLA_FLAGS=--xla_cpu_experimental_ynn_fusion_type=-reduce`). A user's
own `jax.jit` around jaxhaul calls gets the same with `compiler_options=jh.COMPILER_OPTIONS`.

None are set where they would not apply or were not asked for: on another jaxlib series (the
option's values are known for 0.10 only), when `XLA_FLAGS` already chooses the fusion types,
or with `JAXHAUL_XLA_DEFAULTS=1` in the environment (read at import).
"""

import copy
import functools
import os

import equinox as eqx
import jax
import jaxlib


def _compiler_options() -> dict[str, str]:
    if os.environ.get("JAXHAUL_XLA_DEFAULTS") == "1" or not jaxlib.__version__.startswith("0.10."):
        return {}
    if "xla_cpu_experimental_ynn_fusion_type" in os.environ.get("XLA_FLAGS", ""):
        return {}
    return {"xla_cpu_experimental_ynn_fusion_type": "LIBRARY_FUSION_TYPE_INDIVIDUAL_DOT"}


COMPILER_OPTIONS: dict[str, str] = _compiler_options()


try:  # JAX's own test of "tracing nothing now"; private, so guarded
    from jax._src.core import trace_state_clean as _trace_state_clean
except ImportError:  # another JAX: no options rather than a refused program
    _trace_state_clean = None


def _at_top_level() -> bool:
    """Whether JAX is tracing nothing now: `compiler_options` are refused on a jit staged inside
    another trace (jit, grad, checkpoint), so those calls take the plain program."""
    return _trace_state_clean is not None and _trace_state_clean()


class _TopLevelOptions:
    """A jitted function that carries the library's compiler options when called at JAX's top
    level, and is the plain jitted function inside other traces."""

    def __init__(self, fun, plain, optioned):
        self._plain, self._optioned = plain, optioned
        functools.update_wrapper(self, fun, updated=())

    def __call__(self, *args, **kwargs):
        return (self._optioned if _at_top_level() else self._plain)(*args, **kwargs)

    def __get__(self, instance, owner):  # as a method: bind like a function
        return self if instance is None else functools.partial(self, instance)

    def __getattr__(self, name):  # .lower, .trace, ...: the optioned program
        if name in ("_plain", "_optioned"):  # not set yet (copy, pickle)
            raise AttributeError(name)
        return getattr(self._optioned, name)


def _wrap(make, fun, kwargs):
    if not COMPILER_OPTIONS or "compiler_options" in kwargs:
        return make(fun, **kwargs)
    plain = make(fun, **kwargs)
    optioned = _sharing_trace(plain, kwargs) if make is eqx.filter_jit else None
    if optioned is None:  # jax.jit: the two share the trace of `fun` already
        optioned = make(fun, compiler_options=COMPILER_OPTIONS, **kwargs)
    return _TopLevelOptions(fun, plain, optioned)


def _sharing_trace(plain, kwargs):
    """`plain` (an `eqx.filter_jit`) with the options, its `jax.jit` over the same wrapped
    function, so that its top-level and nested calls share one trace (separate equinox jits
    would each trace `fun`); None for an equinox built otherwise than 0.13's."""
    if not eqx.__version__.startswith("0.13.") or not hasattr(plain, "_cached"):
        return None
    wrapped = getattr(plain._cached, "__wrapped__", None)
    if wrapped is None:
        return None
    optioned = copy.copy(plain)  # equinox 0.13: jax.jit(fun_wrapped, donate_argnums=0,
    object.__setattr__(optioned, "_cached", jax.jit(  # static_argnums=2, **jitkwargs)
        wrapped, donate_argnums=0, static_argnums=2, compiler_options=COMPILER_OPTIONS,
        **kwargs))  # fmt: skip
    return optioned


def jit(fun=None, /, **kwargs):
    """`jax.jit` with the library's compiler options at top level; `@jit` or `jit(f, ...)`."""
    if fun is None:
        return lambda f: _wrap(jax.jit, f, kwargs)
    return _wrap(jax.jit, fun, kwargs)


def filter_jit(fun=None, /, **kwargs):
    """`eqx.filter_jit` with the library's compiler options at top level; `@filter_jit` or
    `filter_jit(f)`."""
    if fun is None:
        return lambda f: _wrap(eqx.filter_jit, f, kwargs)
    return _wrap(eqx.filter_jit, fun, kwargs)
