"""Each command as a user runs it: the installed `jaxhaul` console script, in a process of its
own, on a shipped example config. One end-to-end run per command; the numbers are checked
in-process (`jaxhaul._cli.main`) by each command's own tests. `list` and `simulate` run this way
in test_config_cli.py, `bench` in test_bench.py."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(sys.executable).parent / "jaxhaul"  # what installing the package puts there
CONFIGS = Path(__file__).parents[1] / "experiments" / "configs"


def _run(command: str, config: str):
    out = subprocess.run([str(SCRIPT), command, str(CONFIGS / config), "--json"],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    return out.returncode, out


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
