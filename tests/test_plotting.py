"""jaxhaul.plotting: the seed-000 figure set is written as readable PNGs."""

import struct
import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import jaxhaul as jh
from jaxhaul import plotting

from .helpers import compiles

ROOT = Path(__file__).resolve().parents[1]
QUARTER_CAR = ROOT / "experiments" / "configs" / "quarter_car_bump.toml"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _quarter_car_raw(**params):
    raw = tomllib.loads(QUARTER_CAR.read_text())
    raw["scenario"].update(duration=1.0, save_every=0.005)
    raw["road"].update(height=0.2, position=2.0)  # a tall bump early: the wheel lifts off
    raw["vehicle"]["params"] = params
    return raw


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path.name} is not a PNG"
    return struct.unpack(">II", data[16:24])


def _check_pngs(paths, out_dir, expected):
    assert [p.name for p in paths] == [f"{n}.png" for n in expected]
    assert sorted(p.name for p in Path(out_dir).iterdir()) == sorted(f"{n}.png" for n in expected)
    for p in paths:
        assert p.stat().st_size > 10_000, f"{p.name} is (nearly) empty"
        width, height = _png_size(p)
        assert 1000 <= width <= 1400, (p.name, width)  # 9 or 11 in at dpi 120
        assert 300 < height < 2000, (p.name, height)


@pytest.fixture(scope="module")
def quarter_car_ds():
    ds = jh.run_config(jh.parse_config(_quarter_car_raw(), base_dir=QUARTER_CAR.parent))
    assert int(ds.status) == 0
    return ds


def test_a_config_run_again_compiles_nothing(quarter_car_ds):
    # the run and its metrics are module-level programs: the same config reuses them
    with compiles() as compiled:
        again = jh.run_config(jh.parse_config(_quarter_car_raw(), base_dir=QUARTER_CAR.parent))
    assert sum(compiled.values()) == 0, compiled
    xr.testing.assert_identical(again, quarter_car_ds)


def test_plot_run_quarter_car(quarter_car_ds, tmp_path):
    ds = quarter_car_ds
    assert (ds.tire_in_contact == 0).any(), "the test bump should lift the wheel off"
    paths = plotting.plot_run(ds, tmp_path / "plots")
    _check_pngs(paths, tmp_path / "plots", ["body_heave", "body_acceleration",
                                           "axle_vertical_acceleration", "tire_forces",
                                           "power_dissipated"])  # fmt: skip
    fig = plotting.make_figures(ds)["tire_forces"]
    (ax,) = [a for a in fig.axes if a.get_visible()]
    assert ax.patches, "lift-off is not shaded"
    assert "lift-off" in " ".join(t.get_text() for t in ax.get_legend().get_texts())
    assert ax.get_xlabel() == "time [s]" and "[kN]" in ax.get_ylabel()
    # the energy in the power plot's legend is the run's metric, as the summary prints it
    ax = plotting.plot_power(ds)
    label = " ".join(t.get_text() for t in ax.get_legend().get_texts())
    assert f"energy {float(ds.energy_dissipated) / 1e3:.4g} kJ" in label


def test_plot_run_after_netcdf_round_trip(quarter_car_ds, tmp_path):
    path = tmp_path / "qc.nc"
    jh.write_dataset(quarter_car_ds, path)
    with xr.open_dataset(path) as ds:
        paths = plotting.plot_run(ds.load(), tmp_path / "plots")
    assert len(paths) == 5 and all(p.stat().st_size > 10_000 for p in paths)


def test_plot_run_batched(tmp_path):
    raw = _quarter_car_raw(c_s=[800.0, 1500.0, 3000.0])
    ds = jh.run_config(jh.parse_config(raw, base_dir=QUARTER_CAR.parent))
    assert ds.sizes["design"] == 3
    paths = plotting.plot_run(ds, tmp_path)
    assert len(paths) == 5
    for p in paths:
        assert p.stat().st_size > 10_000
    ax = plotting.plot_body_acceleration(ds)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["c_s=800", "c_s=1500", "c_s=3000"]
    # more designs than max_designs: a subset, evenly spaced, is drawn
    ax = plotting.plot_power(ds, max_designs=2)
    assert len(ax.get_lines()) == 2 and "2 of 3 designs" in ax.get_title()


def _fake_spatial(drive="torque", n=201):
    """A Dataset with the spatial truck's layout (no simulation): names and shapes only."""
    names = ["X", "Z", "phi", "psi", "Z1", "Z2", "phi1", "phi2"]
    units = ["m", "m", "rad", "rad", "m", "m", "rad", "rad"]
    tires = ["FL", "FR", "RL", "RR"]
    t = np.linspace(0.0, 2.0, n)
    wave = np.sin(2 * np.pi * t)[:, None] * np.linspace(0.01, 0.08, len(names))
    force = 2e5 + 2.5e5 * np.sin(2 * np.pi * t)[:, None] * np.ones(len(tires))
    force = np.maximum(force, 0.0)
    tv = ("time", "tire")
    ds = xr.Dataset(
        {
            "q": (("time", "coordinate"), wave), "qd": (("time", "coordinate"), wave),
            "qdd": (("time", "coordinate"), wave), "tire_force": (tv, force),
            "tire_in_contact": (tv, (force > 0).astype(np.int8)),
            "road_height": (tv, np.where(np.arange(4) % 2 == 0, 0.01 * np.sin(9 * t)[:, None], 0)),
            "suspension_compression": (("time", "suspension"), 0.01 * wave[:, :4]),
            "power_dissipated": ("time", 1e3 * wave[:, 0] ** 2),
            "body_acc": ("time", wave[:, 1]), "status": ((), 0), "reason": ((), ""),
            "num_steps": ((), 10),
        },
        coords={"time": t, "coordinate": names, "coordinate_unit": ("coordinate", units),
                "coordinate_rate_unit": ("coordinate", [f"{u}/s" for u in units]),
                "coordinate_acc_unit": ("coordinate", [f"{u}/s^2" for u in units]),
                "tire": tires, "suspension": tires},
        attrs={"model_name": "spatial-dump-truck", "drive": drive},
    )  # fmt: skip
    return ds


def test_figure_set_follows_the_coordinates(tmp_path):
    full = [
        "body_heave", "body_angles", "body_acceleration", "longitudinal_acceleration",
        "body_angular_acceleration", "axle_angular_acceleration", "axle_vertical_acceleration",
        "tire_forces", "power_dissipated",
    ]  # fmt: skip
    _check_pngs(plotting.plot_run(_fake_spatial("torque"), tmp_path / "a"), tmp_path / "a", full)
    speed = [n for n in full if n != "longitudinal_acceleration"]
    assert plotting.available_figures(_fake_spatial("speed")) == speed
    fig = plotting.make_figures(_fake_spatial("speed"))["tire_forces"]
    assert len([a for a in fig.axes if a.get_visible()]) == 4


def test_plot_coordinates_returns_the_axes(quarter_car_ds):
    ax = plotting.plot_coordinates(quarter_car_ds, ["z_s", "z_u"], kind="qd")
    assert len(ax.get_lines()) == 2 and "[m/s]" in ax.get_ylabel()
    with pytest.raises(ValueError, match="not in the dataset"):
        plotting.plot_coordinates(quarter_car_ds, ["phi"])


def test_plot_tune_labels_held_out_members_that_lack_a_grid_key(tmp_path):
    # a held-out family names only some of the grid's keys (here speed, not m_s)
    row = lambda value, **keys: {"body_acc_rms": value, "status": 0, **keys}  # noqa: E731
    members = [row(1.0, speed=10.0, m_s=300.0), row(1.2, speed=15.0, m_s=300.0)]
    report = {
        "objective": "body_acc_rms", "aggregate": "mean", "constraints": {},
        "objective_history": [1.1, 1.0, None], "loss_history": [1.0, 0.9, 0.95],
        "penalty_history": [0.0, 0.0, 0.0], "best_iteration": 1,
        "baseline": {"members": members}, "tuned": {"members": members},
        "held_out": {"baseline": {"members": [row(1.5, speed=20.0)]},
                     "tuned": {"members": [row(1.4, speed=20.0)]}},
    }  # fmt: skip
    paths = plotting.plot_tune(report, tmp_path)
    assert [p.name for p in paths] == ["tune_history.png", "tune_members.png"]
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in paths)
    held = report["held_out"]["baseline"]["members"][0]
    assert plotting.member_label(held, ["speed", "m_s"]) == "speed 20"
    # with the keys' units (the CLI passes them from the model's parameter table)
    assert plotting.member_label(row(1.0, speed=8.0, m_s=250.0), ["speed", "m_s"],
                                 {"speed": "m/s", "m_s": "kg"}) == "speed 8 m/s, m_s 250 kg"


def test_a_one_speed_stop_figure_draws_the_m1_limit():
    # a hand-made one-member report: the rule's curve must span speeds around the member's, and
    # its limit is marked at the member's speed (the figure once drew the rule as a point)
    from jaxhaul._fleet.stopping import MSHA_CLASS_LABELS
    from jaxhaul.plotting._fleet import stop_figure

    report = {"members": {"preset": ["lhd/x"], "load": ["loaded"], "speed": [4.4704],
                          "grade": [0.0], "delay": [2.0]},
              "distance_m": [9.0], "msha_limit_m": [12.5],
              "msha_weight_class": [f"{MSHA_CLASS_LABELS[2]} lb"]}  # fmt: skip
    (ax,) = stop_figure(report, [0]).axes
    lines = {line.get_label(): line for line in ax.get_lines()}
    rule = next(line for label, line in lines.items() if "M-1 rule" in label)
    assert np.ptp(rule.get_xdata()) > 4.0  # 0.5 to 1.5 times the speed
    marker = lines["M-1 limit at the members' speeds"]
    assert list(marker.get_xdata()) == [4.4704] and list(marker.get_ydata()) == [12.5]


def test_frequency_responses_of_many_designs_are_told_apart():
    # 3 responses x 4 tires: 12 curves, each its own (colour, line style), the legend beside
    # the axes (the figure once cycled 10 colours over 12 curves with the legend over them)
    import types

    f = np.geomspace(0.5, 20.0, 30)
    responses = {f"design {k}": types.SimpleNamespace(
        frequencies_hz=f, dynamic_tire_load=np.ones((30, 4)) * (k + 1),
        tire_names=("FL", "FR", "RL", "RR")) for k in range(3)}  # fmt: skip
    ax = plotting.plot_frequency_responses(responses, "dynamic_tire_load")
    styles = {(line.get_color(), line.get_linestyle()) for line in ax.get_lines()}
    assert len(ax.get_lines()) == 12 == len(styles)
    anchor = ax.get_legend().get_bbox_to_anchor().transformed(ax.transAxes.inverted())
    assert anchor.x0 > 1.0  # right of the axes
