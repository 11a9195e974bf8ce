"""The family commands' reports as netCDF (`--out RESULT.nc`): the family is a dim, every
variable and coordinate has units (UDUNITS strings that cf_xarray parses) and a long_name, and
the numbers are the JSON report's, exactly (the file is written from the same report). The
studies' files (tune, calibrate, bound, lipschitz) are checked in their commands' tests."""

import json

import numpy as np
import pytest
import xarray as xr

from jaxhaul._cli import main
from jaxhaul._simulate.report_dataset import family_dataset

from .helpers import cf_label_problems

STOP = """
[vehicle]
presets = ["lhd/cat-cl215", "haul-truck/cat-ad30"]
load = ["loaded", "empty"]
[scenario]
speed = [3.0, 5.0]
[road]
grade = [0.0, -0.1]
[brake]
delay = 1.5
mu = 0.5
"""


def _both(command, config, tmp_path, capsys):
    """The JSON report and the netCDF file of one command line."""
    assert main([command, str(config), "--out", str(tmp_path / "r.json")]) in (0, 3)
    assert main([command, str(config), "--out", str(tmp_path / "r.nc"), "--quiet"]) in (0, 3)
    err = capsys.readouterr().err  # progress on stderr: the first run's lines, none when quiet
    assert err.count(f"{command}: ") == 2 and "done in" in err, err
    return json.loads((tmp_path / "r.json").read_text()), xr.open_dataset(tmp_path / "r.nc")


def _labelled(ds):
    return cf_label_problems(ds)


def test_a_stop_family_as_netcdf_is_its_json_report(tmp_path, capsys):
    config = tmp_path / "stop.toml"
    config.write_text(STOP)
    report, ds = _both("stop", config, tmp_path, capsys)
    with ds:
        assert ds.sizes["member"] == 16 == len(report["status"])  # 2 x 2 x 2 x 2
        assert ds.attrs["Conventions"] == "CF-1.10" and _labelled(ds) == []
        assert list(ds.preset.values) == report["members"]["preset"]
        assert list(ds["load"].values) == report["members"]["load"]
        distance = np.array([np.nan if d is None else d for d in report["distance_m"]])
        np.testing.assert_array_equal(ds.distance_m.values, distance)  # the same floats
        assert ds.distance_m.attrs["units"] == "m" and ds.speed.attrs["units"] == "m s-1"
        assert list(ds.status.values) == report["status"]
        assert list(ds.reason.values) == [r or "" for r in report["reason"]]
        within = [-1 if w is None else int(w) for w in report["msha_within_limit"]]
        assert list(ds.msha_within_limit.values) == within


def test_a_traction_run_over_speeds_has_speed_as_its_dim(tmp_path, capsys):
    from pathlib import Path

    config = Path(__file__).parents[1] / "experiments" / "configs" / "traction_mine_locomotive.toml"
    report, ds = _both("traction", config, tmp_path, capsys)
    with ds:
        assert _labelled(ds) == []
        np.testing.assert_array_equal(ds.speed.values, report["speeds_m_s"])
        np.testing.assert_array_equal(ds.tractive_force_n.values, report["tractive_force_n"])
        assert ds.tractive_force_n.dims == ("speed",)
        assert ds.tractive_force_n.attrs["units"] == "N"
        assert float(ds.critical_speed_m_s) == report["critical_speed_m_s"]
        assert ds.braking__braking_distance_m.attrs["units"] == "m"


def test_no_value_is_written_without_its_unit():
    report = {"members": {"preset": ["a"], "speed": [1.0]}, "status": [0],
              "distance_m": [2.0], "mystery": [3.0], "units": {}}  # fmt: skip
    with pytest.raises(ValueError, match="'mystery'"):
        family_dataset(report)
    # a member's design parameter is never read by its name's suffix (c_s is a damping)
    report = {"members": {"c_s": [1000.0]}, "status": [0], "units": {}}
    with pytest.raises(ValueError, match="'c_s'"):
        family_dataset(report)
    report["units"]["c_s"] = "N s/m"
    assert family_dataset(report).c_s.attrs["units"] == "N s/m"
    # a result no member has (a characteristic speed: every member understeers the other way)
    # is NaN with its unit, not a flag
    report = {"members": {"preset": ["a", "b"]}, "status": [0, 0],
              "characteristic_speed_m_s": [None, None], "stops_short": [None, None]}
    ds = family_dataset(report)
    speed = ds.characteristic_speed_m_s
    assert speed.dtype == float and np.isnan(speed).all()
    assert speed.attrs["units"] == "m s-1"
    assert ds.stops_short.attrs["units"] == "1"  # no unit to tell, no value to mislabel


def test_a_study_writes_no_parameter_without_its_unit():
    # a calibrated parameter whose class states no unit (a user's vehicle without a
    # `parameter_info` table) is refused by name, never written unitless
    from jaxhaul._simulate.study_dataset import calibrate_dataset

    class Bare:
        parameter_info = {}

    one = {"p": 1.0}
    report = {"params": ["p"], "outputs": [], "initial": one, "estimates": one,
              "std_errors": one, "correlation": [[1.0]], "log_space": {"p": False},
              "noise": {}, "noise_source": {}, "rms_residual": {}, "condition_number": 1.0,
              "cost": 0.0, "residual_variance": 0.0, "n_residuals": 1, "converged": True,
              "num_steps": 1, "status": 0, "stationarity": 0.0, "warnings": []}  # fmt: skip
    with pytest.raises(ValueError, match="parameter 'p': Bare.parameter_info states no unit"):
        calibrate_dataset(report, Bare)
    Bare.parameter_info = {"p": ("N/m", "a stiffness")}
    ds = calibrate_dataset(report, Bare)
    assert cf_label_problems(ds) == [] and ds.estimate__p.attrs["units"] == "N/m"
