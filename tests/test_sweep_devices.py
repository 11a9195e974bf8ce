"""A sweep split over 2 local devices (forced host devices) gives the single-device results."""

import json
import os
import subprocess
import sys
import numpy as np

import jaxhaul as jh

# The split over devices is what is checked; the sweep is small: the shipped example's family
# (passenger-car corner over a 5 cm bump, c_s log-spaced, k_s on a grid) on 3 x 2 designs over
# 0.5 s, one chunk of 6 rows (3 per device).
CONFIG = """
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
[sweep]
plan = "grid"
[sweep.params]
c_s = { scale = [0.5, 2.0], spacing = "log", points = 3 }
k_s = { range = [1.2e4, 3.6e4], points = 2 }
"""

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


def test_two_forced_host_devices_give_the_single_device_sweep(tmp_path):
    config = tmp_path / "sweep.toml"
    config.write_text(CONFIG)
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    result = subprocess.run([sys.executable, "-c", SCRIPT, str(config)], env=env,
                            capture_output=True, text=True, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr
    two = json.loads(result.stdout.strip().splitlines()[-1])
    assert two["devices"] == 2 and two["row_devices"] == 2  # the rows really are split
    one = jh.run_sweep(jh.load_sweep(config), None, chunk_size=6, progress=False)
    assert two["status"] == one.status.values.tolist() == [0] * 6
    # designs do not interact and each device runs the same program on its rows: bit-identical
    np.testing.assert_array_equal(two["body_acc_rms"], one.body_acc_rms.values)
    np.testing.assert_array_equal(two["energy"], one.energy_dissipated.values)
