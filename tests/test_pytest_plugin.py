"""The pytest plugin (`pytest_jaxhaul`, entry point `pytest11`) in a user's temporary project."""

import re

import numpy as np

pytest_plugins = ["pytester"]


def test_fixtures_work_in_a_users_project(pytester):
    pytester.mkdir("data")
    (pytester.path / "data" / "reference.csv").write_text("t,z\n0.0,1.0\n0.5,2.5\n")
    np.save(pytester.path / "data" / "ref.npy", np.arange(3.0))
    pytester.makepyfile(test_user="""
        import jax
        import jax.numpy as jnp
        import numpy as np
        import pytest

        def test_float64(float64):
            assert jnp.zeros(1).dtype == jnp.float64

        def test_prng_key_is_a_key(prng_key):
            assert jax.random.normal(prng_key, (3,)).shape == (3,)

        def test_reference_data(reference_data):
            table = reference_data("reference.csv")
            np.testing.assert_array_equal(table["t"], [0.0, 0.5])
            np.testing.assert_array_equal(table["z"], [1.0, 2.5])
            np.testing.assert_array_equal(reference_data("ref.npy"), [0.0, 1.0, 2.0])

        def test_missing_reference_fails_clearly(reference_data):
            reference_data("nope.csv")

        @pytest.mark.slow_numerical
        def test_slow():
            pass
    """)
    result = pytester.runpytest_subprocess("-q")
    result.assert_outcomes(passed=4, failed=1)
    result.stdout.fnmatch_lines(["*reference_data: 'nope.csv' not found; searched *data*nope.csv*"])
    skipped = pytester.runpytest_subprocess("-q", "--skip-slow-numerical", "-k", "slow")
    skipped.assert_outcomes(skipped=1)
    # the marker is registered: --strict-markers does not reject it
    strict = pytester.runpytest_subprocess("-q", "--strict-markers", "-k", "slow")
    strict.assert_outcomes(passed=1)


def test_prng_keys_differ_between_tests_and_follow_the_seed(pytester):
    pytester.makepyfile(test_keys="""
        import jax
        import numpy as np

        def test_a(prng_key):
            print("KEY a", np.asarray(jax.random.key_data(prng_key)).tolist())

        def test_b(prng_key):
            print("KEY b", np.asarray(jax.random.key_data(prng_key)).tolist())
    """)

    def keys(*args):
        out = "\n".join(pytester.runpytest_subprocess("-q", "-s", *args).stdout.lines)
        return dict(re.findall(r"KEY (\w) (\[[^]]*\])", out))

    first, again, other_seed = keys(), keys(), keys("--jaxhaul-seed", "7")
    assert first == again and first["a"] != first["b"]
    assert other_seed["a"] != first["a"]
