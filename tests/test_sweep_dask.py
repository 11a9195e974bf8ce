"""A sweep on a local Dask cluster of 2 worker processes gives the local results, and a worker
killed mid-sweep loses no chunk (Dask reschedules its tasks on a restarted worker)."""

import os
import signal
import threading
import time
from pathlib import Path

import distributed
import numpy as np
import pytest

import jaxhaul as jh

# The cluster (2 real worker processes) is what these tests check; the sweep inside is small:
# the shipped example's family (passenger-car corner over a 5 cm bump, c_s log-spaced and k_s
# on a grid, q and tire_force saved) on a 4 x 4 grid over 0.5 s instead of 8 x 8 over 2 s.
SMALL = """
[vehicle]
preset = "passenger-car-corner"
[road]
type = "bump"
height = 0.05
length = 1.0
position = 2.0
[scenario]
speed = 10.0
duration = 0.5
save_every = 0.01
[solver]
rtol = 1e-8
atol = 1e-9
[sweep]
plan = "grid"
save_histories = ["q", "tire_force"]
[sweep.params]
c_s = { scale = [0.5, 2.0], spacing = "log", points = 4 }
k_s = { range = [1.2e4, 3.6e4], points = 4 }
"""
N = 16
EXAMPLE = Path(__file__).resolve().parents[1] / "experiments" / "configs" / "quarter_car_sweep.toml"
CHUNK = 8  # the cluster and CLI tests: one compiled chunk shape, here and on the workers


def test_the_shipped_example_is_the_family_of_the_small_sweep(tmp_path):
    """The example the tests once ran: it still parses, 8 x 8 designs of the same family."""
    example = jh.load_sweep(EXAMPLE)
    (tmp_path / "small.toml").write_text(SMALL)
    small = jh.load_sweep(tmp_path / "small.toml")
    assert len(example.designs["c_s"]) == 64 and list(example.designs) == list(small.designs)
    for name in ("c_s", "k_s"):
        # the same ends, on 8 points instead of 4 (endpoints are exact in both grids)
        assert example.designs[name].min() == small.designs[name].min()
        assert example.designs[name].max() == small.designs[name].max()


@pytest.fixture(scope="module")
def config_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("dask") / "small_sweep.toml"
    path.write_text(SMALL)
    return path


@pytest.fixture(scope="module")
def local(config_path):
    """The local (no cluster) sweep, in memory, at chunk size CHUNK."""
    return jh.run_sweep(jh.load_sweep(config_path), None, chunk_size=CHUNK, progress=False)


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:  # fmt: skip
        with distributed.Client(cluster) as client:
            yield client


def test_dask_cluster_sweep_equals_the_local_sweep(client, config_path, local, tmp_path):
    config = jh.load_sweep(config_path)
    with jh.run_sweep(config, tmp_path / "dask.nc", chunk_size=CHUNK, progress=False,
                      client=client) as remote:  # fmt: skip
        remote = remote.load()
    assert remote.sizes["design"] == N and int((remote.status != 0).sum()) == 0
    # same program on every worker, designs independent: bit-identical to the local run
    for name in ("body_acc_rms", "tire_force_min", "energy_dissipated", "num_steps", "q"):
        np.testing.assert_array_equal(remote[name].values, local[name].values, err_msg=name)


def test_cli_sweep_on_a_scheduler(client, config_path, local, tmp_path):
    from jaxhaul._cli import main

    out = tmp_path / "cli.nc"
    assert main(["sweep", str(config_path), "--out", str(out), "--quiet", "--chunk-size",
                 str(CHUNK), "--scheduler", client.scheduler.address]) == 0  # fmt: skip
    with jh.run_sweep(jh.load_sweep(config_path), out, chunk_size=CHUNK, progress=False) as done:
        assert int((done.status != 0).sum()) == 0
        np.testing.assert_array_equal(done.body_acc_rms.values, local.body_acc_rms.values)


def test_a_killed_worker_loses_no_chunk(client, config_path, tmp_path):
    config = jh.load_sweep(config_path)
    pids = client.run(os.getpid)  # worker address -> process id
    result = {}

    def sweep():
        # chunks of 4 (a shape the workers have not compiled): 4 tasks, each worker's first one
        # compiles (seconds), so a worker that holds a task is killed before it finishes
        result["ds"] = jh.run_sweep(config, tmp_path / "killed.nc", chunk_size=4,
                                    progress=False, client=client).load()  # fmt: skip

    thread = threading.Thread(target=sweep)
    thread.start()
    deadline = time.monotonic() + 120
    while True:  # until a worker holds a sweep task (assigned to it, not finished)
        busy = [w for w, tasks in client.processing().items() if tasks and w in pids]
        if busy:
            break
        assert thread.is_alive() and time.monotonic() < deadline, "no task reached a worker"
        time.sleep(0.01)
    os.kill(pids[busy[0]], signal.SIGKILL)
    assert thread.is_alive()  # the kill landed mid-sweep
    thread.join(timeout=240)
    assert not thread.is_alive()
    assert set(client.run(os.getpid).values()) != set(pids.values())  # a worker was replaced
    local = jh.run_sweep(config, None, chunk_size=4, progress=False)
    ds = result["ds"]
    assert int((ds.status != 0).sum()) == 0  # every design done
    np.testing.assert_array_equal(ds.body_acc_rms.values, local.body_acc_rms.values)
