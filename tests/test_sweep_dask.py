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

CONFIG = Path(__file__).resolve().parents[1] / "experiments" / "configs" / "quarter_car_sweep.toml"


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:  # fmt: skip
        with distributed.Client(cluster) as client:
            yield client


def test_dask_cluster_sweep_equals_the_local_sweep(client, tmp_path):
    config = jh.load_sweep(CONFIG)
    local = jh.run_sweep(config, None, chunk_size=16, progress=False)
    with jh.run_sweep(config, tmp_path / "dask.nc", chunk_size=16, progress=False,
                      client=client) as remote:  # fmt: skip
        remote = remote.load()
    assert remote.sizes["design"] == 64 and int((remote.status != 0).sum()) == 0
    # same program on every worker, designs independent: bit-identical to the local run
    for name in ("body_acc_rms", "tire_force_min", "energy_dissipated", "num_steps"):
        np.testing.assert_array_equal(remote[name].values, local[name].values, err_msg=name)


def test_a_killed_worker_loses_no_chunk(client, tmp_path):
    config = jh.load_sweep(CONFIG)
    pids = client.run(os.getpid)  # worker address -> process id
    result = {}

    def sweep():
        result["ds"] = jh.run_sweep(config, tmp_path / "killed.nc", chunk_size=4,
                                    progress=False, client=client).load()  # fmt: skip

    thread = threading.Thread(target=sweep)
    thread.start()
    time.sleep(1.0)  # tasks are on the workers (compiling or solving)
    assert thread.is_alive()  # the kill lands mid-sweep
    os.kill(next(iter(pids.values())), signal.SIGKILL)
    thread.join(timeout=240)
    assert not thread.is_alive()
    assert set(client.run(os.getpid).values()) != set(pids.values())  # a worker was replaced
    local = jh.run_sweep(config, None, chunk_size=4, progress=False)
    ds = result["ds"]
    assert int((ds.status != 0).sum()) == 0  # every design done
    np.testing.assert_array_equal(ds.body_acc_rms.values, local.body_acc_rms.values)


def test_cli_sweep_on_a_scheduler(client, tmp_path):
    from jaxhaul._cli import main

    out = tmp_path / "cli.nc"
    assert main(["sweep", str(CONFIG), "--out", str(out), "--quiet", "--chunk-size", "32",
                 "--scheduler", client.scheduler.address]) == 0  # fmt: skip
    local = jh.run_sweep(jh.load_sweep(CONFIG), None, chunk_size=32, progress=False)
    with jh.run_sweep(jh.load_sweep(CONFIG), out, chunk_size=32, progress=False) as done:
        np.testing.assert_array_equal(done.body_acc_rms.values, local.body_acc_rms.values)
