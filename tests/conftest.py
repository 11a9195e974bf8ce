import os
import shutil
import tempfile

import jax
import jax.random as jr
import pytest

import jaxhaul  # noqa: F401  (sets float64)

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")

_CACHE_ENV = "JAXHAUL_CACHE_DIR"


def pytest_configure(config):
    """The CLI's persistent compilation cache (`jaxhaul._cli`) goes to a fresh folder per run,
    shared by the xdist workers (they inherit the controller's environment): every run starts
    cold, as on a fresh clone, and the suite never writes into the user's ~/.cache."""
    if _CACHE_ENV not in os.environ and not hasattr(config, "workerinput"):
        config._jaxhaul_cache = tempfile.mkdtemp(prefix="jaxhaul-test-cache-")
        os.environ[_CACHE_ENV] = config._jaxhaul_cache


def pytest_unconfigure(config):
    cache = getattr(config, "_jaxhaul_cache", None)
    if cache:
        shutil.rmtree(cache, ignore_errors=True)
        os.environ.pop(_CACHE_ENV, None)


@pytest.fixture
def getkey():
    keys = iter(jr.split(jr.PRNGKey(5678), 1000))
    return lambda: next(keys)
