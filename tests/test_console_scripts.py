"""Each command as a user runs it: the installed `jaxhaul` console script, in a process of its
own, on a shipped example config or a small one written here (the families of the in-process
tests, cut to a few designs, samples and iterations: a fresh process compiles every program).
One end-to-end run per command; the numbers are checked in-process (`jaxhaul._cli.main`) by
each command's own tests. `list` and `simulate` run this way in test_config_cli.py, `bench` in
test_bench.py."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(sys.executable).parent / "jaxhaul"  # what installing the package puts there
CONFIGS = Path(__file__).parents[1] / "experiments" / "configs"


def _run(command: str, config, *extra: str):
    out = subprocess.run([str(SCRIPT), command, str(CONFIGS / config), *extra, "--json"],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    return out.returncode, out


# a quarter car over a 2 cm bump, 0.5 s: the small model under the small studies below (its
# tire bilateral: nothing switches, so no contact events, and the programs compile ~30 % faster;
# what is tested here is the command, not the contact)
QUARTER_CAR = """
[vehicle]
model = "quarter-car"
tire_contact = "bilateral"
[road]
type = "bump"
height = 0.02
length = 1.0
position = 2.0
[scenario]
speed = 10.0
duration = 0.5
save_every = 0.01
"""
SMALL = {
    "sweep": QUARTER_CAR + """
[sweep]
plan = "grid"
[sweep.params]
c_s = { range = [1000.0, 2000.0], points = 2 }
""",
    "lipschitz": QUARTER_CAR + """
[lipschitz]
samples = 16
ascent_steps = 1
bootstrap = 2
param_box = { c_s = [1000.0, 2000.0] }
""",
    "bound": QUARTER_CAR + """
[bound]
metric = "body_acc_rms"
param_box = { c_s = [1000.0, 3000.0] }
designs = 2
budget = 0
check = 2
dense = 16
""",
    "tune": QUARTER_CAR + """
[tune]
params = { c_s = [300.0, 5000.0] }
members = { speed = [10.0] }
iterations = 1
""",
    "calibrate": QUARTER_CAR + """
[calibrate]
params = ["c_s"]
initial = { c_s = 1200.0 }
outputs = ["q:z_s"]
""",
}


@pytest.mark.parametrize("command, key", [
    ("lipschitz", "norm"), ("bound", "statement"), ("tune", "tuned"), ("calibrate", "estimates"),
])  # fmt: skip
def test_console_script_runs_the_study(command, key, tmp_path):
    config = tmp_path / f"{command}.toml"
    config.write_text(SMALL[command])
    extra = []
    if command == "calibrate":  # a measured record: the body's heave, a 1 cm decaying wave
        t = [0.01 * i for i in range(51)]
        rows = "".join(f"{x:.2f},{0.01 * math.exp(-4 * x) * math.sin(20 * x):.9g}\n" for x in t)
        (tmp_path / "data.csv").write_text("time,q:z_s\n" + rows)
        extra = [str(tmp_path / "data.csv")]
    code, out = _run(command, config, *extra)
    assert code == 0, out.stderr
    assert key in json.loads(out.stdout)


def test_console_script_runs_a_sweep(tmp_path):
    import xarray as xr

    config = tmp_path / "sweep.toml"
    config.write_text(SMALL["sweep"])
    result = tmp_path / "sweep.nc"
    out = subprocess.run([str(SCRIPT), "sweep", str(config), "--out", str(result), "--quiet"],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    with xr.open_dataset(result) as ds:
        assert ds.sizes["design"] == 2 and (ds.status.values == 0).all()
        assert list(ds.c_s.values) == [1000.0, 2000.0]


@pytest.mark.parametrize("command, config, key", [
    ("modes", "quarter_car_bump.toml", "frequencies_hz"),
    ("turn", "fleet_turn_shuttle.toml", "front_axle_radius_m"),
    ("stability", "loco_stability_lateral.toml", "speeds_m_s"),
    ("traction", "traction_mine_locomotive.toml", "critical_speed_m_s"),
])  # fmt: skip
def test_console_script_runs_the_command(command, config, key):
    code, out = _run(command, config)
    assert code == 0, out.stderr
    assert key in json.loads(out.stdout)


@pytest.mark.parametrize("command, config", [
    ("stop", "fleet_stop.toml"),  # designs that stop on the upgrade before the brakes act
    ("ramp", "fleet_ramp_all.toml"),  # members that fail on the steepest ramps
])  # fmt: skip
def test_console_script_flags_failed_designs_with_exit_status_3(command, config):
    # the example families include designs that fail their rule: each flagged with its reason,
    # the others reported, and the process exits with status 3 (README)
    code, out = _run(command, config)
    assert code == 3, out.stderr
    report = json.loads(out.stdout)
    failed = [i for i, s in enumerate(report["status"]) if s != 0]
    assert 0 < len(failed) < len(report["status"])
    assert all(report["reason"][i] for i in failed)
