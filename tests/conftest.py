import jax
import jax.random as jr
import pytest

import jaxhaul  # noqa: F401  (sets float64)

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")


@pytest.fixture
def getkey():
    keys = iter(jr.split(jr.PRNGKey(5678), 1000))
    return lambda: next(keys)
