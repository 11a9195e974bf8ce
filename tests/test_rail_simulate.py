"""Rail time runs (`jaxhaul simulate` with a rail model): a described wheelset over a tabulated
track, against an exact (matrix-exponential) solution of the same linear equations on the same
tabulated track; batches; files.

The runs share two compiled programs (module fixtures): one single-design solve (reused by the
CLI run, which has the same samples and [solver]) and one vmapped batch."""

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from scipy.linalg import expm

import jaxhaul as jh
from jaxhaul._cli import main
from jaxhaul._config.rail import run_rail_simulation

from .helpers import cf_label_problems, compiles

WHEELSET = Path(jh.__file__).parent / "presets" / "descriptions" / "restrained_wheelset.toml"
SPEED, DURATION, SAMPLES = 20.0, 0.5, 51
RTOL, ATOL = 1e-8, 1e-11
ALIGN_AMPLITUDE, ALIGN_WAVELENGTH = 0.002, 8.0  # [m]
N_STATE = 4  # (y, psi, y', psi')


def _track(path: Path) -> Path:
    s = np.arange(0.0, 40.0, 0.05)
    y = ALIGN_AMPLITUDE * np.sin(2 * np.pi * s / ALIGN_WAVELENGTH)
    track = jh.rail.TabulatedTrack(s, 0.001 * np.sin(2 * np.pi * s / 5.0), np.zeros_like(s), y)
    header = "alignment 2 mm at 8 m; left rail 1 mm at 5 m"
    return jh.rail.write_track_csv(path, track, header=header)


def _config(tmp_path: Path, **extra) -> dict:
    track = _track(tmp_path / "track.csv")
    raw = {"vehicle": {"model": str(WHEELSET)},
           "track": {"file": str(track)},
           "scenario": {"speed": SPEED, "duration": DURATION, "samples": SAMPLES,
                        "initial": {"y": 0.001}},
           "solver": {"rtol": RTOL, "atol": ATOL}}  # fmt: skip
    raw.update(extra)
    return raw


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("rail")


@pytest.fixture(scope="module")
def single(folder):
    return run_rail_simulation(_config(folder))


@pytest.fixture(scope="module")
def batch(folder):
    return run_rail_simulation(_config(folder, sweep={"params": {"k_y": {"values": [3.0e5,
                                                                                    5.0e5]}}}))


def _reference(ts, track: jh.rail.TabulatedTrack, k_y=5.0e5):
    """The wheelset equations written by hand, with the track's alignment y_t as jaxhaul sees
    it (the CSV's table, linearly interpolated in s = V t):
    m y'' + 2 f22 (y' - y_t')/V - 2 f22 psi + k_y y = 0 (linear creep on y - y_t for the lateral
    creepage; the rolling-radius difference uses y_rel = y - y_t),
    I psi'' + 2 f11 l0^2 psi'/V + 2 f11 l0 gamma (y - y_t)/r0 + k_psi psi = 0.
    Between two table points y_t is linear in t and y_t' constant, so the equations are linear
    with the augmented state (y, psi, y', psi', y_t, 1) and each interval is stepped exactly by
    a matrix exponential (scipy.linalg.expm): rounding only, ~1e-14 of the motion."""
    w = jh.rail.Wheelset()
    m, I, r0, l0, g = float(w.m), float(w.I), float(w.r0), float(w.l0), float(w.gamma)
    f11, f22, k_psi = float(w.f11), float(w.f22), float(w.k_psi)
    s_tab, y_tab = np.asarray(track.s), np.asarray(track.y)
    knots = s_tab / SPEED
    times = np.union1d(knots[knots < ts[-1]], ts)
    x = np.array([0.001, 0.0, 0.0, 0.0, float(np.interp(0.0, s_tab, y_tab)), 1.0])
    out = {0.0: x[:2]}
    for a, b in zip(times[:-1], times[1:], strict=True):
        k = np.searchsorted(knots, a, side="right") - 1  # the table interval holding [a, b]
        slope = SPEED * (y_tab[k + 1] - y_tab[k]) / (s_tab[k + 1] - s_tab[k])  # y_t' [m/s]
        A = np.zeros((6, 6))
        A[0, 2] = A[1, 3] = 1.0
        A[2, :] = [-k_y / m, 2 * f22 / m, -2 * f22 / (SPEED * m), 0, 0,
                   2 * f22 * slope / (SPEED * m)]  # fmt: skip
        A[3, :] = [-2 * f11 * l0 * g / (r0 * I), -k_psi / I, 0, -2 * f11 * l0**2 / (SPEED * I),
                   2 * f11 * l0 * g / (r0 * I), 0]  # fmt: skip
        A[4, 5] = slope
        x = expm(A * (b - a)) @ x
        out[b] = x[:2]
    return np.array([out[t] for t in ts])


def _solver_bound(ds, scale):
    """Global error bound of an adaptive run [m]: diffrax accepts a step when the RMS over the
    N_STATE components of (local error / (atol + rtol |x_i|)) is <= 1, so each component's local
    error is <= sqrt(N_STATE) (atol + rtol scale); the wheelset is damped at this speed (its
    critical speed is ~60 m/s for k_y = 3e5-5e5 N/m, critical_speed_closed_form, three times the
    run's 20 m/s), so it does not amplify errors and the local errors at most add up over the
    accepted steps."""
    steps = int(np.max(ds.num_steps.values))
    return steps * np.sqrt(N_STATE) * (ATOL + RTOL * scale)


def _scale(ds):
    """The largest state component of the run: |y|, |psi| and the velocities [SI]."""
    return float(max(np.abs(ds.q.values).max(), np.abs(ds.qd.values).max()))


def test_wheelset_over_a_track_matches_an_exact_solution(folder, single):
    ds = single
    assert int(ds.status) == 0
    ts = ds.time.values
    track = jh.rail.read_track_csv(folder / "track.csv")  # the table the run read (9 digits)
    expected = _reference(ts, track)
    # the reference is exact to rounding; the run's error is bounded by its tolerances
    # (_solver_bound: accepted steps x sqrt(4) x (atol + rtol max|x|))
    np.testing.assert_allclose(ds.q.values, expected, rtol=0, atol=_solver_bound(ds, _scale(ds)))
    assert float(np.abs(ds.q.sel(coordinate="y")).max()) > 1e-3  # the track moves it
    # the vertical contact follows the left rail's 1 mm wave: N = N0 + k_v z_L (z held), z_L the
    # same table interpolated: rounding only, a few eps of N ~ 1e6 N (~1e-9 N) plus the position
    # s = V t rounded at eps 10 m ~ 2e-15 m times k_v dz/ds ~ 1e9 x 1.3e-3 (~3e-9 N): 1e-6 N
    load = ds.normal_load_n.sel(wheelset="wheelset")
    z_left = np.interp(SPEED * ts, np.asarray(track.s), np.asarray(track.z_left))
    np.testing.assert_allclose(load.sel(side="left"), 6.13e3 + 1e9 * z_left, rtol=0, atol=1e-6)
    # rounding of the same sum (N0 + k_v 0): 1e-12
    np.testing.assert_allclose(load.sel(side="right"), 6.13e3, rtol=1e-12)


def test_rail_batch_equals_single_runs(folder, single, batch):
    assert batch.sizes["design"] == 2 and list(batch.k_y.values) == [3.0e5, 5.0e5]
    assert np.all(batch.status.values == 0)
    track = jh.rail.read_track_csv(folder / "track.csv")
    bound = _solver_bound(batch, _scale(batch))
    for i, k_y in enumerate((3.0e5, 5.0e5)):
        # each design against the exact solution, within its solver bound (_solver_bound)
        expected = _reference(batch.time.values, track, k_y=k_y)
        np.testing.assert_allclose(batch.q.isel(design=i).values, expected, rtol=0, atol=bound)
    # the batch's design 1 is the single run's design (independent steps under vmap: round-off
    # may flip step decisions): each is within its solver bound of the exact solution, so the
    # two are within the sum of the bounds
    np.testing.assert_allclose(batch.q.isel(design=1).values, single.q.values, rtol=0,
                               atol=bound + _solver_bound(single, _scale(single)))  # fmt: skip
    # the designs differ: k_y matters beyond the bound
    gap = np.abs(batch.q.isel(design=0).values - batch.q.isel(design=1).values).max()
    assert gap > 10 * bound


def test_cli_writes_netcdf_and_plots(single, tmp_path, capsys, monkeypatch):
    # in process, with the samples and [solver] of the single-run fixture: the same program,
    # reused from memory (the persistent compilation cache off: switching it on for the call
    # changes JAX's configuration and so the in-memory cache key)
    monkeypatch.setenv("JAXHAUL_CACHE_DIR", "")
    config = tmp_path / "run.toml"
    _track(tmp_path / "track.csv")
    config.write_text(f"""
[vehicle]
model = "{WHEELSET}"
[track]
file = "track.csv"
[scenario]
speed = {SPEED}
duration = {DURATION}
samples = {SAMPLES}
initial = {{ y = 0.001 }}
[solver]
rtol = {RTOL}
atol = {ATOL}
""")
    out = tmp_path / "run.nc"
    with compiles() as compiled:
        assert main(["simulate", str(config), "--out", str(out), "--plot",
                     str(tmp_path / "p")]) == 0  # fmt: skip
    # the model read again from its file is the same class, so the run is the fixture's program
    assert compiled["jit(_run)"] == 0, compiled
    assert "1 design(s), 51 samples, 0 failed" in capsys.readouterr().out
    ds = xr.open_dataset(out)
    assert set(ds.coordinate.values) == {"y", "psi"}
    assert ds.creep_force_y_n.dims == ("time", "wheelset", "side")
    assert cf_label_problems(ds) == []  # units a CF reader parses, long names, Conventions
    assert (tmp_path / "p" / "rail_run.png").stat().st_size > 10_000
    json.dumps(ds.attrs)  # plain attributes


def test_sweep_runs_a_rail_family_as_the_batch(folder, batch, tmp_path, capsys, monkeypatch):
    # `jaxhaul sweep` on a rail config with [sweep.params]: the batch fixture's family, through
    # the same compiled program, so the file holds the fixture's numbers exactly
    monkeypatch.setenv("JAXHAUL_CACHE_DIR", "")
    raw = _config(folder, sweep={"params": {"k_y": {"values": [3.0e5, 5.0e5]}}})
    lines = [f"[{table}]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in raw[table].items()
                                      if not isinstance(v, dict))
             for table in ("vehicle", "track", "scenario", "solver")]  # fmt: skip
    lines.append("[scenario.initial]\ny = 0.001\n"
                 "[sweep.params]\nk_y = { values = [3.0e5, 5.0e5] }\n")
    config = tmp_path / "family.toml"
    config.write_text("".join(lines))
    out = tmp_path / "family.nc"
    with compiles() as compiled:
        assert main(["sweep", str(config), "--out", str(out)]) == 0
    assert compiled["jit(_run)"] == 0, compiled
    assert "2 designs, 0 failed" in capsys.readouterr().out
    with xr.open_dataset(out) as ds:
        np.testing.assert_array_equal(ds.q.values, batch.q.values)
        assert list(ds.k_y.values) == [3.0e5, 5.0e5]
        # every variable labelled but the swept k_y, whose unit the test's description file
        # does not state (no unit is guessed)
        assert cf_label_problems(ds) == ["k_y: no units"]
    # without a family, or with the chunked sweep's options: exit 2, naming the fix
    single_config = tmp_path / "single.toml"
    single_config.write_text("".join(lines[:4]) + "[scenario.initial]\ny = 0.001\n")
    assert main(["sweep", str(single_config), "--out", str(out)]) == 2
    assert "[sweep] table missing" in capsys.readouterr().err
    assert main(["sweep", str(config), "--out", str(out), "--chunk-size", "1"]) == 2
    assert "--chunk-size is not available for rail families" in capsys.readouterr().err


def test_rail_config_errors_name_the_field(tmp_path):
    from jaxhaul._config import ConfigError

    with pytest.raises(ConfigError, match=r"\[scenario\] initial: \['z'\] are not coordinates"):
        run_rail_simulation(_config(tmp_path, scenario={"speed": 5.0, "initial": {"z": 0.1}}))
    with pytest.raises(ConfigError, match="vehicle.params"):
        run_rail_simulation(_config(tmp_path, vehicle={"model": str(WHEELSET),
                                                       "params": {"k_zz": 1.0}}))
    with pytest.raises(ConfigError, match="submodel 'vertical' of 'wheelset' keeps no coord"):
        run_rail_simulation(_config(tmp_path, vehicle={"model": "wheelset",
                                                       "submodel": "vertical"}))
    with pytest.raises(ConfigError, match=r"\[track\] file: track irregularity file not found"):
        run_rail_simulation(dict(_config(tmp_path), track={"file": "missing.csv"}))


def test_track_files_csv_and_xlsx_read_the_same(tmp_path):
    openpyxl = pytest.importorskip("openpyxl")
    csv = _track(tmp_path / "t.csv")
    a = jh.rail.read_track_csv(csv)
    book = openpyxl.Workbook()
    sheet = book.active
    sheet.append(["s [m]", "z_left [m]", "z_right [m]", "y [m]"])
    for row in zip(*(np.asarray(v) for v in (a.s, a.z_left, a.z_right, a.y)), strict=True):
        sheet.append([float(v) for v in row])
    book.save(tmp_path / "t.xlsx")
    b = jh.rail.read_track_csv(tmp_path / "t.xlsx")
    for name in ("s", "z_left", "z_right", "y"):
        # the XLSX holds the values read from the CSV as doubles: equal up to float conversion
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-15, atol=0)
    x = np.array([0.3, 7.77, 39.9])
    np.testing.assert_allclose(b.rail_heights(x), a.rail_heights(x), rtol=1e-15, atol=0)
    (tmp_path / "bad.csv").write_text("s,zl,zr,y\n0,0,0,0\n1,0,0\n")
    with pytest.raises(ValueError, match="line 3: needs 4 columns"):
        jh.rail.read_track_csv(tmp_path / "bad.csv")
