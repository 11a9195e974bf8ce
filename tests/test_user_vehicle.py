"""A user's own vehicle, named by import path in a config: simulate, modes and sweep."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import jaxhaul as jh
from jaxhaul._cli import main

MODULE = Path(__file__).parent / "data" / "seat_car_vehicle.py"
CONFIG = """
[vehicle]
model = "seat_car_vehicle:SeatedQuarterCar"
[road]
type = "bump"
height = 0.05
length = 1.0
position = 2.0
[scenario]
speed = 10.0
duration = 1.5
save_every = 0.005
[sweep]
plan = "grid"
[sweep.params]
k_p = { scale = [0.5, 2.0], points = 3 }
"""
MASSES = (80.0, 300.0, 40.0)  # seat, body, wheel: the module's defaults
K = (8.0e3, 2.0e4, 2.0e5)  # seat, suspension, tire


@pytest.fixture()
def project(tmp_path):
    """A user's folder: their vehicle module beside their config."""
    shutil.copy(MODULE, tmp_path / MODULE.name)
    (tmp_path / "seat.toml").write_text(CONFIG)
    return tmp_path


def test_modes_of_a_users_vehicle_match_the_closed_form(project, capsys):
    assert main(["modes", str(project / "seat.toml"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    # the chain seat-body-wheel on springs: undamped frequencies from eig(M^-1 K)
    kp, ks, kt = K
    stiffness = np.array([[kp, -kp, 0], [-kp, kp + ks, -ks], [0, -ks, ks + kt]])
    omega2 = np.linalg.eigvals(np.linalg.solve(np.diag(MASSES), stiffness))
    expected = np.sort(np.sqrt(omega2.real)) / (2 * np.pi)
    np.testing.assert_allclose(report["frequencies_hz"], expected, rtol=1e-9)  # eig rounding
    weight = sum(MASSES) * float(jh.GRAVITY)
    assert report["static_tire_forces"]["tire"] == pytest.approx(weight, rel=1e-10)
    # equilibrium: each spring carries the weight above it
    eq = report["equilibrium"]
    assert eq["z_u"] == pytest.approx(-weight / kt, rel=1e-9)
    assert eq["z_s"] - eq["z_u"] == pytest.approx(-(MASSES[0] + MASSES[1]) * float(jh.GRAVITY) / ks,
                                                  rel=1e-9)  # fmt: skip


def test_simulate_and_sweep_run_a_users_vehicle(project):
    assert main(["simulate", str(project / "seat.toml"), "--out", str(project / "run.nc")]) == 0
    ds = xr.open_dataset(project / "run.nc")
    assert list(ds["coordinate"].values) == ["z_p", "z_s", "z_u"]
    assert list(ds["suspension"].values) == ["seat", "suspension"]
    assert ds.attrs["model_name"] == "seat_car_vehicle:SeatedQuarterCar"
    assert float(ds["body_acc_peak"]) > 0.5  # the bump is felt
    assert main(["sweep", str(project / "seat.toml"), "--out", str(project / "sweep.nc"),
                 "--quiet"]) == 0  # fmt: skip
    sweep = xr.open_dataset(project / "sweep.nc")
    assert sweep.sizes["design"] == 3 and np.all(sweep["status"].values == 0)
    np.testing.assert_allclose(sweep["k_p"].values, [4e3, 1e4, 1.6e4])  # linear spacing


def test_a_bad_import_path_is_a_clear_config_error(project):
    base = {"road": {"type": "flat"}}
    with pytest.raises(jh.ConfigError, match="cannot import 'no_such_module'"):
        jh.parse_config({**base, "vehicle": {"model": "no_such_module:Car"}}, project)
    with pytest.raises(jh.ConfigError, match="is not a jaxhaul vehicle class"):
        jh.parse_config({**base, "vehicle": {"model": "json:JSONDecoder"}}, project)
    with pytest.raises(jh.ConfigError, match="or an import path"):
        jh.parse_config({**base, "vehicle": {"model": "seat-car"}}, project)


def test_lipschitz_terms_of_a_users_vehicle_from_its_element_map(project):
    import sys

    sys.path.insert(0, str(project))
    try:
        from seat_car_vehicle import SeatedQuarterCar
    finally:
        sys.path.remove(str(project))
    road = jh.make_road(jh.FlatProfile())
    result = jh.lipschitz_constants(SeatedQuarterCar(tire_contact="bilateral"), road,
                                    jh.Scenario(speed=0.0, duration=1.0), samples=64,
                                    ascent_steps=5)  # fmt: skip
    terms = result.report()["terms"]
    assert set(terms) >= set(SeatedQuarterCar.force_elements)
    assert sum(terms.values()) == pytest.approx(1.0, abs=1e-12)  # shares of one sum
    assert max(terms, key=terms.get) == "tire spring"  # k_t/m_u dominates ||dF/dx||
