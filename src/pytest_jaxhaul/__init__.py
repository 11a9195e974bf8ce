"""jaxhaul's pytest plugin (`pytest_jaxhaul`, registered through the `pytest11` entry point; a
module of its own, so pytest can load it before jaxhaul is imported): fixtures and a marker
for users' numerical checks (docs/testing.md).

Fixtures:

- `float64`: 64-bit floats on for the test (jaxhaul turns them on at import; this fixture
  checks and restores the setting, for tests that must not depend on import order).
- `prng_key`: a JAX PRNG key, reproducible per test and different between tests: seeded from
  the test's node id and `--jaxhaul-seed` (default 0).
- `reference_data`: `reference_data("name.csv")` loads a file of reference values from the test
  file's `data/` folder (or from the ini option `jaxhaul_reference_dir`, relative to the
  rootdir). CSV: a dict of numpy columns by header name; .npy/.npz: numpy; .json: the object;
  .nc: an xarray Dataset. A missing file fails the test with the paths searched.

Marker: `@pytest.mark.slow_numerical` for long convergence or dense-sample checks. They run
by default and are skipped with `--skip-slow-numerical` (or select them with
`-m slow_numerical`).

jax and jaxhaul are imported only by the fixtures that need them, so the plugin costs nothing
in test runs that do not use it.
"""

import json
import zlib
from pathlib import Path

import pytest

SLOW_MARKER = "slow_numerical"


def pytest_addoption(parser):
    group = parser.getgroup("jaxhaul")
    group.addoption("--jaxhaul-seed", type=int, default=0,
                    help="base seed of the prng_key fixture (default 0)")  # fmt: skip
    group.addoption("--skip-slow-numerical", action="store_true",
                    help=f"skip tests marked {SLOW_MARKER}")  # fmt: skip
    parser.addini("jaxhaul_reference_dir",
                  "folder of reference data for the reference_data fixture (default: data/ "
                  "beside each test file)")  # fmt: skip


def pytest_configure(config):
    config.addinivalue_line("markers", f"{SLOW_MARKER}: a long numerical check (convergence, "
                            "dense samples); skipped with --skip-slow-numerical")  # fmt: skip


def pytest_collection_modifyitems(config, items):
    if not config.getoption("--skip-slow-numerical"):
        return
    skip = pytest.mark.skip(reason=f"{SLOW_MARKER}: skipped by --skip-slow-numerical")
    for item in items:
        if SLOW_MARKER in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def float64():
    """64-bit floats on for the test; the previous setting is restored afterwards."""
    import jax

    previous = jax.config.jax_enable_x64
    jax.config.update("jax_enable_x64", True)
    yield
    jax.config.update("jax_enable_x64", previous)


@pytest.fixture
def prng_key(request):
    """A JAX PRNG key from the test's node id and --jaxhaul-seed (same key on every run)."""
    import jax

    seed = request.config.getoption("--jaxhaul-seed")
    return jax.random.fold_in(jax.random.key(seed), zlib.crc32(request.node.nodeid.encode()))


def _reference_dirs(request) -> list[Path]:
    configured = request.config.getini("jaxhaul_reference_dir")
    dirs = [Path(request.config.rootpath) / configured] if configured else []
    return dirs + [Path(request.node.path).parent / "data"]


def _load(path: Path):
    suffix = path.suffix.lower()
    if suffix == ".csv":
        import numpy as np

        table = np.genfromtxt(path, delimiter=",", names=True, dtype=float, encoding="utf-8")
        return {name: np.atleast_1d(table[name]) for name in table.dtype.names}
    if suffix in (".npy", ".npz"):
        import numpy as np

        data = np.load(path)
        return dict(data) if suffix == ".npz" else data
    if suffix == ".json":
        return json.loads(path.read_text())
    if suffix == ".nc":
        import xarray as xr

        return xr.load_dataset(path)
    raise ValueError(f"reference_data: unknown file type {path.suffix!r} ({path}); use .csv, "
                     ".npy, .npz, .json or .nc")  # fmt: skip


@pytest.fixture
def reference_data(request):
    """`reference_data(name)`: the reference file `name`, loaded (see the module docstring)."""

    def load(name: str):
        searched = [d / name for d in _reference_dirs(request)]
        for path in searched:
            if path.is_file():
                return _load(path)
        pytest.fail(f"reference_data: {name!r} not found; searched "
                    f"{', '.join(str(p) for p in searched)}")  # fmt: skip

    return load
