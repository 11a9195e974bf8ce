"""A sweep killed with SIGKILL after its first chunk resumes to the file of an uninterrupted run.

Two real processes (each imports jax and compiles): marked slow, run by `make test-all`. Its fast
sibling in `make test` is test_file_resumes_without_recomputing_and_equals_an_uninterrupted_run
in tests/test_sweep.py: the same sweep code interrupted right after its first chunk reached the
disk, resumed to the identical file, only the missing chunk solved. What only this test sees:
a hard kill mid-sweep (the file is replaced atomically, never half written) and the CLI's
resume message."""

import os
import signal
import subprocess
import sys
import time

import netCDF4
import numpy as np
import pytest
import xarray as xr

from jaxhaul._sweep.run import run_sweep

CONFIG = """
[vehicle]
preset = "passenger-car-corner"
[road]
type = "bump"
height = 0.08
length = 1.0
position = 2.0
[scenario]
speed = 10.0
duration = 1.0
save_every = 0.01
[solver]                 # tight tolerances: each chunk takes long enough (~50 ms) to be
rtol = 1e-10             # killed in the middle of the sweep (7 chunks after the first)
atol = 1e-12
[sweep]
plan = "sobol"
samples = 32
seed = 3
save_histories = ["q", "suspension_compression"]
[sweep.params]
k_s = { range = [1.0e4, 4.0e4] }
c_s = { scale = [0.5, 2.0], spacing = "log" }
"""
CHUNK = 4
N = 32  # 8 chunks: the real processes are what is checked, the sweep is small


def _done(path) -> int:
    try:
        with netCDF4.Dataset(path) as nc:
            return int(np.sum(np.asarray(nc.variables["status"][:]) != -1))
    except (OSError, KeyError):  # not created yet (the replace is atomic: never half a file)
        return 0


def _sweep(config, out, env, *extra):
    cmd = [sys.executable, "-m", "jaxhaul", "sweep", str(config), "--out", str(out),
           "--chunk-size", str(CHUNK), *extra]  # fmt: skip
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)  # fmt: skip


@pytest.mark.slow
def test_sigkill_after_the_first_chunk_then_resume_gives_the_uninterrupted_file(tmp_path):
    config = tmp_path / "sweep.toml"
    config.write_text(CONFIG)
    out = tmp_path / "result.nc"
    env = dict(os.environ, JAXHAUL_CACHE_DIR=str(tmp_path / "cache"))
    first = _sweep(config, out, env, "--quiet")
    deadline = time.monotonic() + 300  # the child compiles first: slow beside other tests
    while _done(out) < CHUNK:  # poll until the first chunk is on disk
        assert first.poll() is None, first.communicate()
        assert time.monotonic() < deadline, "no chunk written in 300 s"
        time.sleep(0.002)
    first.send_signal(signal.SIGKILL)
    first.wait()
    assert first.returncode == -signal.SIGKILL
    killed_at = _done(out)
    assert CHUNK <= killed_at < N and killed_at % CHUNK == 0  # whole chunks only, not finished

    second = _sweep(config, out, env)
    stdout, stderr = second.communicate(timeout=300)  # it compiles again: slow beside other tests
    assert second.returncode == 0, stderr
    assert f"resuming {out}: {killed_at}/{N} designs done" in stderr
    assert f"{N}/{N}" in stderr and f"wrote {out}: quarter-car, {N} designs" in stdout
    assert not (tmp_path / ".result.nc.partial").exists()

    reference = run_sweep(config, chunk_size=CHUNK, progress=False)  # uninterrupted, in memory
    resumed = xr.load_dataset(out)
    assert list(resumed.status.values) == [0] * N
    assert resumed.identical(reference)  # every variable, coordinate and attribute
    for name in reference.variables:
        np.testing.assert_array_equal(resumed[name].values, reference[name].values, err_msg=name)
    assert resumed.attrs == reference.attrs
