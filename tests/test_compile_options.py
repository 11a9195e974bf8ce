"""The library's XLA options travel with its programs, not the process (`jaxhaul._compile`):
a top-level program is compiled without YNNPACK reduce fusions (the same program the process-wide
flag `--xla_cpu_experimental_ynn_fusion_type=-reduce` gave), a nested call (inside a user's jit,
grad or vmap) runs the plain program, and the values are the same either way."""

import os

import jax
import jax.numpy as jnp
import jaxlib
import numpy as np

import jaxhaul as jh
from jaxhaul import _compile


def _reduction(x):
    return jnp.sum(jnp.sin(x) * x, axis=1)


X = jnp.linspace(0.0, 1.0, 1024 * 8).reshape(1024, 8)
# two programs may sum the 8 terms in another order: rounding only, at most 8 eps of the summed
# magnitudes (each of the 7 additions rounds once, plus the products)
ROUNDING = 8 * np.finfo(float).eps * np.sum(np.abs(np.sin(X) * X), axis=1)


def test_the_options_are_set_exactly_where_they_apply():
    flags = os.environ.get("XLA_FLAGS", "")
    applies = (os.environ.get("JAXHAUL_XLA_DEFAULTS") != "1"
               and jaxlib.__version__.startswith("0.10.")
               and "xla_cpu_experimental_ynn_fusion_type" not in flags)  # fmt: skip
    assert bool(jh.COMPILER_OPTIONS) == applies
    assert jh.COMPILER_OPTIONS is _compile.COMPILER_OPTIONS


def test_a_top_level_program_has_no_ynn_reduce_fusion_and_the_same_values():
    if not jh.COMPILER_OPTIONS:  # the rule above says why; nothing is wrapped then
        assert _compile.jit(_reduction).__class__ is jax.jit(_reduction).__class__
        return
    plain = jax.jit(_reduction).lower(X).compile().as_text()
    ours = _compile.jit(_reduction).lower(X).compile().as_text()
    # the premise: XLA's defaults on jaxlib 0.10 give this reduction to YNNPACK
    assert "__ynn_fusion" in plain
    assert "__ynn_fusion" not in ours
    assert np.all(np.abs(_compile.jit(_reduction)(X) - jax.jit(_reduction)(X)) <= ROUNDING)


def test_nested_calls_take_the_plain_program():
    ours = _compile.filter_jit(_reduction)
    expected = np.asarray(jax.jit(_reduction)(X))
    # compiler options are refused on a jit staged inside another trace: these would raise
    np.testing.assert_array_equal(jax.jit(lambda x: ours(x))(X), expected)
    g = jax.grad(lambda x: jnp.sum(ours(x)))(X)
    np.testing.assert_array_equal(g, jax.grad(lambda x: jnp.sum(_reduction(x)))(X))
    assert np.all(np.abs(jax.vmap(ours)(X[None])[0] - expected) <= ROUNDING)


def test_an_equinox_jit_with_the_options_shares_its_trace_with_nested_calls():
    traces = []

    def counted(x):
        traces.append(1)
        return _reduction(x)

    ours = _compile.filter_jit(counted)
    ours(X)
    jax.jit(lambda x: ours(x))(X)
    jax.grad(lambda x: jnp.sum(ours(x)))(X)
    assert len(traces) == 1  # one trace, whichever program runs it
    if jh.COMPILER_OPTIONS:
        assert "__ynn_fusion" not in ours.lower(X).lowered.compile().as_text()
