"""A sweep split over 2 local devices (forced host devices) gives the single-device results."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

import jaxhaul as jh

CONFIG = Path(__file__).resolve().parents[1] / "experiments" / "configs" / "quarter_car_sweep.toml"

SCRIPT = """
import json, sys
import jax, numpy as np
import jaxhaul as jh
from jaxhaul._sweep.chunks import shard_rows
rows = shard_rows(np.zeros((6, 2)), jax.local_devices())
config = jh.load_sweep(sys.argv[1])
ds = jh.run_sweep(config, None, chunk_size=6, progress=False)
print(json.dumps({"devices": jax.local_device_count(),
                  "row_devices": len(rows.sharding.device_set),
                  "status": ds.status.values.tolist(),
                  "body_acc_rms": ds.body_acc_rms.values.tolist(),
                  "energy": ds.energy_dissipated.values.tolist()}))
"""


def test_two_forced_host_devices_give_the_single_device_sweep():
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    result = subprocess.run([sys.executable, "-c", SCRIPT, str(CONFIG)], env=env,
                            capture_output=True, text=True, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr
    two = json.loads(result.stdout.strip().splitlines()[-1])
    assert two["devices"] == 2 and two["row_devices"] == 2  # the rows really are split
    one = jh.run_sweep(jh.load_sweep(CONFIG), None, chunk_size=6, progress=False)
    assert two["status"] == one.status.values.tolist()
    # designs do not interact and each device runs the same program on its rows: bit-identical
    np.testing.assert_array_equal(two["body_acc_rms"], one.body_acc_rms.values)
    np.testing.assert_array_equal(two["energy"], one.energy_dissipated.values)
