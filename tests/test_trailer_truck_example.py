"""The user-vehicle example (experiments/trailer_truck): a config names it by import path, and
`modes`, `simulate` and `sweep` run it; its static axle loads against the lever rule."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from jaxhaul._cli import main

EXAMPLE = Path(__file__).parents[1] / "experiments" / "trailer_truck"
G = 9.80665


@pytest.fixture()
def example(tmp_path):
    for name in ("trailer_truck.py", "trailer_truck.toml"):
        shutil.copy(EXAMPLE / name, tmp_path / name)
    return tmp_path


def test_static_axle_loads_follow_the_lever_rule(example, capsys):
    import sys

    sys.path.insert(0, str(example))
    try:
        from trailer_truck import TrailerTruck
    finally:
        sys.path.remove(str(example))
    truck = TrailerTruck(m_t=25000.0)
    p = {n: float(getattr(truck, n)) for n in ("m", "m_t", "L1", "L2", "e", "a", "b", "m_u1",
                                               "m_u2", "m_u3")}  # fmt: skip
    hitch = p["m_t"] * G * (p["b"] - p["a"]) / p["b"]  # the trailer's load on the fifth wheel
    front = (p["m"] * G * p["L2"] + hitch * (p["L2"] - p["e"])) / (p["L1"] + p["L2"])
    rear = p["m"] * G + hitch - front
    trailer = p["m_t"] * G * p["a"] / p["b"]
    expected = np.array([front + p["m_u1"] * G, rear + p["m_u2"] * G, trailer + p["m_u3"] * G])
    assert main(["modes", str(example / "trailer_truck.toml"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    loads = [report["static_tire_forces"][k] for k in ("front", "rear", "trailer")]
    # small-angle kinematics: statics are linear, so the lever rule is exact to rounding
    np.testing.assert_allclose(loads, expected, rtol=1e-9)
    assert len(report["frequencies_hz"]) == 6 and 0.8 < report["frequencies_hz"][0] < 2.0


def test_simulate_and_sweep_the_example_from_its_config(example):
    config = str(example / "trailer_truck.toml")
    assert main(["simulate", config, "--out", str(example / "run.nc")]) == 0
    ds = xr.open_dataset(example / "run.nc")
    assert list(ds["tire"].values) == ["front", "rear", "trailer"]
    assert int(ds["status"]) == 0 and float(ds["body_acc_peak"]) > 0.5
    assert main(["sweep", config, "--out", str(example / "sweep.nc"), "--quiet"]) == 0
    sweep = xr.open_dataset(example / "sweep.nc")
    assert sweep.sizes["design"] == 9 and np.all(sweep["status"].values == 0)
