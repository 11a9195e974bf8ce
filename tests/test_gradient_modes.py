"""The analyses' value-and-gradient in either mode (jaxhaul._analysis.gradient)."""

import jax.numpy as jnp
import numpy as np

import jaxhaul as jh
from jaxhaul._analysis.gradient import (
    FORWARD_MODE_MAX_PARAMS, settings_for_gradient, uses_forward_mode, value_and_grad,
)  # fmt: skip


def _f(x, scale):
    return scale * jnp.sum(jnp.sin(x) * x**2), {"x": x}


def test_both_modes_give_the_closed_form_value_gradient_and_aux():
    x = jnp.array([0.3, -1.2, 2.5])
    terms = np.abs(np.cos(x) * x**2) + np.abs(2 * x * np.sin(x))
    exact = 2.0 * (np.cos(x) * x**2 + 2 * x * np.sin(x))
    for forward in (False, True):
        (value, aux), grad = value_and_grad(_f, forward=forward, has_aux=True)(x, 2.0)
        # each component is a handful of float64 operations in either mode: 16 eps of the size
        # of its terms (times the factor 2) bounds their rounding
        allowed = 2 * 16 * 2.2e-16 * terms.max()
        np.testing.assert_allclose(np.asarray(grad), exact, rtol=0, atol=allowed)
        # the value: the same float64 operations in the same order, run op by op both ways
        np.testing.assert_allclose(float(value), float(_f(x, 2.0)[0]), rtol=0, atol=0)
        np.testing.assert_array_equal(np.asarray(aux["x"]), np.asarray(x))
    value, grad = value_and_grad(lambda x: _f(x, 1.0)[0], forward=True)(x)
    assert grad.shape == x.shape and float(value) == float(_f(x, 1.0)[0])


def test_forward_mode_for_a_few_parameters_and_its_settings():
    assert uses_forward_mode(1) and uses_forward_mode(FORWARD_MODE_MAX_PARAMS)
    assert not uses_forward_mode(FORWARD_MODE_MAX_PARAMS + 1)
    settings = jh.SolverSettings(rtol=1e-7)  # not a tolerance here: a value the copy must keep
    assert settings_for_gradient(settings, 2) == jh.SolverSettings(rtol=1e-7, adjoint="forward")
    assert settings_for_gradient(settings, FORWARD_MODE_MAX_PARAMS + 1) is settings
    # many parameters, but the user asked for forward mode: reverse mode could not differentiate
    forward = jh.SolverSettings(adjoint="forward")
    assert uses_forward_mode(FORWARD_MODE_MAX_PARAMS + 1, forward)
    assert settings_for_gradient(forward, FORWARD_MODE_MAX_PARAMS + 1) is forward
