"""Sweeps: plans give the stated designs, results equal single runs, failures are data, resume."""

import json
import types

import numpy as np
import pytest
import xarray as xr
from scipy.stats import qmc

import jaxhaul as jh
from jaxhaul._analysis.metrics import METRIC_UNITS, ride_metrics
from jaxhaul._sweep import chunks, storage
from jaxhaul._sweep import run as sweep_run
from jaxhaul._cli import main as jaxhaul_main
from jaxhaul._sweep.config import parse_sweep_config
from jaxhaul._sweep.run import run_sweep, sweep_designs

from .helpers import cf_label_problems
from .helpers_batchsweep import run_bounds, sensitivities

# One family shape for the solving tests (parameters k_s, c_s, k_t; chunks of 4; q and
# tire_force saved; the same scenario and solver), so they share one compiled chunk function.
BASE = {
    "vehicle": {"preset": "passenger-car-corner"},
    # 8 cm at 10 m/s: the wheel lifts off for the softer designs, so liftoff_time is exercised
    "road": {"type": "bump", "height": 0.08, "length": 1.0, "position": 2.0},
    "scenario": {"speed": 10.0, "duration": 0.5, "save_every": 0.01},
    # max_steps 2000: ample for these designs (dtmax = 0.01 s), too few for k_t = 2e11 N/m
    "solver": {"max_steps": 2000},
}
GRID = {
    "plan": "grid",
    "save_histories": True,
    "params": {
        "k_s": {"range": [1.0e4, 4.0e4], "points": 2},
        "c_s": {"scale": [0.5, 2.0], "spacing": "log", "points": 2},
        "k_t": {"range": [1.5e5, 2.5e5], "points": 2},
    },
}
CONTRACT_METRICS = ("body_acc_rms", "body_acc_peak", "tire_force_min", "tire_force_max",
                    "liftoff_time", "suspension_travel_max", "energy_dissipated")  # fmt: skip


def _config(sweep, **tables):
    raw = json.loads(json.dumps(BASE)) | {"sweep": sweep}
    for table, values in tables.items():
        raw.setdefault(table, {}).update(values)
    return raw


def _plan(sweep, **tables):
    return parse_sweep_config(_config(sweep, **tables)).designs


# --- plans -----------------------------------------------------------------------------------


def test_grid_values_are_exact_in_c_order():
    designs = _plan({"plan": "grid", "params": {
        "k_s": {"range": [1.0e4, 4.0e4], "points": 4},
        "c_s": {"range": [800.0, 2400.0], "points": 3},
    }})  # fmt: skip
    assert list(designs) == ["k_s", "c_s"]
    np.testing.assert_array_equal(designs["k_s"], np.repeat(np.linspace(1.0e4, 4.0e4, 4), 3))
    np.testing.assert_array_equal(designs["c_s"], np.tile(np.linspace(800.0, 2400.0, 3), 4))


def test_grid_log_spacing_has_constant_ratio_and_exact_ends():
    designs = _plan({"plan": "grid", "params": {
        "k_s": {"range": [1.0e3, 1.0e5], "spacing": "log", "points": 5},
    }})  # fmt: skip
    k = designs["k_s"]
    assert k[0] == 1.0e3 and k[-1] == 1.0e5
    # 1e-12: rounding of np.geomspace and of the products (a few ulps)
    np.testing.assert_allclose(k, [1e3, 1e3 * 10**0.5, 1e4, 1e4 * 10**0.5, 1e5], rtol=1e-12)


def test_scale_multiplies_the_base_value_and_equals_the_matching_range():
    scaled = _plan({"plan": "grid", "params": {"k_s": {"scale": [0.5, 2.0], "points": 4}}},
                   vehicle={"preset": "passenger-car-corner", "params": {"k_s": 3.0e4}})
    ranged = _plan({"plan": "grid", "params": {"k_s": {"range": [1.5e4, 6.0e4], "points": 4}}})
    # 1e-15: one rounding of the product base * factor
    np.testing.assert_allclose(scaled["k_s"], ranged["k_s"], rtol=1e-15)
    np.testing.assert_array_equal(scaled["k_s"], 3.0e4 * np.linspace(0.5, 2.0, 4))


@pytest.mark.parametrize("spacing", ["linear", "log"])
def test_lhs_puts_one_sample_in_each_stratum(spacing):
    n = 16
    designs = _plan({"plan": "lhs", "samples": n, "seed": 7, "params": {
        "k_s": {"range": [1.0e4, 4.0e4], "spacing": spacing},
        "c_s": {"scale": [0.5, 2.0], "spacing": spacing},
    }})  # fmt: skip
    for name, (lo, hi) in {"k_s": (1.0e4, 4.0e4), "c_s": (750.0, 3000.0)}.items():
        v = designs[name]
        assert v.shape == (n,) and np.all((v >= lo) & (v <= hi))
        if spacing == "log":
            u = (np.log(v) - np.log(lo)) / (np.log(hi) - np.log(lo))
        else:
            u = (v - lo) / (hi - lo)
        np.testing.assert_array_equal(np.sort(np.floor(u * n)), np.arange(n))


def test_sobol_is_scipys_scrambled_sequence_and_reproducible_with_its_seed():
    sweep = {"plan": "sobol", "samples": 32, "seed": 11, "params": {
        "k_s": {"range": [1.0e4, 4.0e4]},
        "c_s": {"range": [500.0, 3000.0], "spacing": "log"},
    }}  # fmt: skip
    a, b = _plan(sweep), _plan(sweep)
    np.testing.assert_array_equal(a["k_s"], b["k_s"])
    np.testing.assert_array_equal(a["c_s"], b["c_s"])
    u = qmc.Sobol(2, scramble=True, rng=11).random_base2(5)
    # 1e-14: the same points, mapped by the same formulas (last-digit rounding only)
    np.testing.assert_allclose(a["k_s"], 1.0e4 + u[:, 0] * 3.0e4, rtol=1e-14)
    np.testing.assert_allclose(a["c_s"], np.exp(np.log(500.0) + u[:, 1] * np.log(6.0)), rtol=1e-14)
    other = _plan(sweep | {"seed": 12})
    assert not np.any(other["k_s"] == a["k_s"])


@pytest.mark.parametrize(
    "sweep, message",
    [
        ({"plan": "grid", "params": {"k_ss": {"range": [1.0, 2.0], "points": 2}}},
         r"unknown parameter 'k_ss' \(did you mean 'k_s'\?\)"),
        ({"plan": "grid", "params": {"k_s": {"range": [2.0, 1.0], "points": 2}}},
         r"\[sweep.params.k_s\] range = \[lo, hi\] needs lo < hi"),
        ({"plan": "grid", "params": {"k_s": {"range": [0.0, 1.0], "spacing": "log", "points": 2}}},
         r"\[sweep.params.k_s\] spacing = \"log\" needs range lo > 0"),
        ({"plan": "grid", "params": {"k_s": {"range": [1.0, 2.0]}}},
         r"\[sweep.params.k_s\] plan = \"grid\" needs points"),
        ({"plan": "grid", "params": {"k_s": {"range": [1.0, 2.0], "points": 1}}},
         r"\[sweep.params.k_s\] points must be >= 2"),
        ({"plan": "lhs", "samples": 8, "params": {"k_s": {"range": [1.0, 2.0], "points": 3}}},
         r"points is for plan = \"grid\""),
        ({"plan": "grid", "samples": 8, "params": {"k_s": {"range": [1.0, 2.0], "points": 3}}},
         r"\[sweep\] samples is for plan = \"lhs\" or \"sobol\""),
        ({"plan": "lhs", "params": {"k_s": {"range": [1.0, 2.0]}}}, r"needs samples = N"),
        ({"plan": "sobol", "samples": 100, "params": {"k_s": {"range": [1.0, 2.0]}}},
         r"power of 2 .* got 100: use 64 or 128"),
        ({"plan": "halton", "params": {}}, r"\[sweep\] plan must be one of"),
        ({"params": {"k_s": {"range": [1.0, 2.0]}}}, r"\[sweep\] plan is required"),
        ({"plan": "grid", "params": {}}, r"\[sweep.params\] needs at least one parameter"),
        ({"plan": "grid", "params": {"k_s": {"range": [1.0, 2.0], "scale": [1, 2], "points": 2}}},
         r"needs exactly one of range"),
        ({"plan": "grid", "params": {"k_s": {"range": [1.0, "x"], "points": 2}}},
         r"range must hold two finite numbers"),
        ({"plan": "grid", "params": {"c_t": {"scale": [0.5, 2.0], "points": 2}}},
         r"scale multiplies the base value of c_t, which is 0"),
        ({"plan": "grid", "params": {"k_s": {"range": [1.0, 2.0], "points": 2, "step": 1}}},
         r"\[sweep.params.k_s\] unknown key 'step'"),
        ({"plan": "grid", "sample": 3, "params": {}}, r"\[sweep\] unknown key 'sample'"),
        ({"plan": "grid", "save_histories": ["q", "x"], "params": {
            "k_s": {"range": [1.0, 2.0], "points": 2}}}, r"save_histories: unknown variable 'x'"),
    ],
)  # fmt: skip
def test_sweep_config_errors_name_the_field(sweep, message):
    with pytest.raises(jh.ConfigError, match=message):
        parse_sweep_config(_config(sweep))


def test_a_sweep_needs_single_base_values_and_a_sweep_table():
    raw = _config(GRID, vehicle={"params": {"k_s": [1.0e4, 2.0e4]}})
    with pytest.raises(jh.ConfigError, match=r"single values; k_s listed: move them"):
        parse_sweep_config(raw)
    with pytest.raises(jh.ConfigError, match=r"needs a \[sweep\] table"):
        parse_sweep_config(json.loads(json.dumps(BASE)))


# --- results ---------------------------------------------------------------------------------


@pytest.mark.parametrize("batch_steps", ["independent", "shared"])
def test_sweep_equals_single_runs_with_units_and_coordinates(batch_steps):
    raw = _config(GRID)
    raw["solver"]["batch_steps"] = batch_steps
    config = parse_sweep_config(raw)
    ds = run_sweep(config, chunk_size=4, progress=False)
    assert ds.sizes["design"] == 8 and ds["q"].dims == ("design", "time", "coordinate")
    assert ds["tire_force"].shape == (8, 51, 1) and list(ds.coordinate.values) == ["z_s", "z_u"]
    np.testing.assert_array_equal(ds["k_s"].values, config.designs["k_s"])
    assert set(CONTRACT_METRICS) <= set(ds.data_vars)
    for name in METRIC_UNITS:
        assert ds[name].attrs["units"] == METRIC_UNITS[name]
    # every variable and coordinate labelled, the swept parameters with their units
    assert cf_label_problems(ds) == []
    assert (ds["k_s"].attrs["units"], ds["c_s"].attrs["units"]) == ("N/m", "N s/m")
    assert list(ds.status.values) == [0] * 8 and list(ds.reason.values) == [""] * 8
    assert float(ds.liftoff_time.max()) > 0  # the family includes lift-off
    run = config.run
    rtol, atol = run.settings.rtol, run.settings.atol
    for i in range(8):
        params = {k: float(ds[k][i]) for k in ("k_s", "c_s", "k_t")}
        car = jh.QuarterCar(**{**jh.parameter_defaults(jh.QuarterCar), **params})
        single = jh.simulate_ride(car, run.road, run.scenario, run.settings)
        metrics = ride_metrics(single, car)
        # Independent steps: vmap fuses ops differently, which can flip a step accept/reject
        # decision; shared steps: other steps altogether. Either way the sweep and the single
        # run are two solutions of one ride, each within its global-error bound N sqrt(n)
        # (atol + rtol max|y|) (helpers_batchsweep; shared steps: the RMS norm runs over the
        # whole chunk, n = 4 x 4 states). Their sum bounds |δq|, |δq̇|; q̈ and the tire force
        # through the field's sensitivity.
        in_sweep = types.SimpleNamespace(q=single.q, qd=single.qd, num_steps=ds.num_steps[i])
        n_sweep = 4 * (4 if batch_steps == "shared" else 1)
        dq, dv = (a + b for a, b in zip(run_bounds(single, 4, rtol, atol),
                                        run_bounds(in_sweep, n_sweep, rtol, atol)))  # fmt: skip
        sens = sensitivities(car, run.road, run.scenario)
        dqdd = sens["qdd"][0] * dq + sens["qdd"][1] * dv
        dforce = sens["tire_force"][0] * dq + sens["tire_force"][1] * dv
        force = np.asarray(single.tire_force)
        dt = float(run.scenario.save_every)
        speed = np.abs(np.diff(np.asarray(single.qd), axis=1)).max()  # |ż_u − ż_s|
        allowed = {
            # rms and peak are 1-Lipschitz in the max norm of the signal
            "body_acc_rms": dqdd, "body_acc_peak": dqdd,
            "tire_force_min": dforce, "tire_force_max": dforce,
            # trapezoid of the indicator F <= 0: a sample can flip only where |F| <= δF,
            # each flip moves the integral by at most dt
            "liftoff_time": dt * np.sum((force > 0) & (force <= dforce)),
            # |s − s(0)|, s = z_u − z_s: 2 δq for s, 2 δq for s(0)
            "suspension_travel_max": 4 * dq,
            # Simpson (weights >= 0, summing to T) of c_s (Δv)², δΔv <= 2 δq̇
            "energy_dissipated": float(car.c_s) * run.scenario.duration
                                 * (2 * speed * 2 * dv + (2 * dv) ** 2),
        }  # fmt: skip
        for name in CONTRACT_METRICS:
            diff = abs(float(ds[name].values[i]) - float(metrics[name]))
            assert diff <= allowed[name], f"design {i} {name}: {diff:.3e} > {allowed[name]:.3e}"
        assert np.abs(ds["q"].values[i] - np.asarray(single.q)).max() <= dq


def _family():
    k_s = np.array([1.0e4, 1.5e4, 2.0e4, 2.5e4, 3.0e4, 3.5e4, 4.0e4, 2.2e4, 1.8e4, 2.8e4])
    c_s = np.linspace(600.0, 3000.0, 10)
    k_t = np.full(10, 2.0e5)
    return {"k_s": k_s, "c_s": c_s, "k_t": k_t}


def test_bad_designs_are_flagged_and_the_good_ones_bit_identical():
    config = jh.parse_config(json.loads(json.dumps(BASE)))
    designs = _family()
    bad = {1: ("k_s", -5.0e3), 4: ("k_t", 0.0), 5: ("c_s", np.nan), 8: ("k_t", 2.0e11)}
    for i, (name, value) in bad.items():
        designs[name] = designs[name].copy()
        designs[name][i] = value
    ds = sweep_designs(config, designs, save_histories=True, chunk_size=4, progress=False)
    good = [i for i in range(10) if i not in bad]
    alone = sweep_designs(config, {k: v[good] for k, v in designs.items()}, save_histories=True,
                          chunk_size=4, progress=False)  # fmt: skip
    assert list(ds.status.values) == [0, 30, 0, 0, 30, 30, 0, 0, 1, 0]
    reasons = ds.reason.values
    assert reasons[1] == "invalid parameters: k_s = -5000 (must be >= 0)"
    assert reasons[4] == "invalid parameters: k_t = 0 (must be > 0)"
    assert reasons[5] == "invalid parameters: c_s = nan (must be finite)"
    assert reasons[8].startswith("solver: max steps reached")  # 2e11 N/m: too stiff for 2000
    assert all(r == "" for r in reasons[good])
    for name in ("body_acc_rms", "liftoff_time"):
        assert np.all(np.isnan(ds[name].values[list(bad)]))  # failed designs: no metrics
    assert np.all(np.isnan(ds["q"].values[[1, 4, 5]]))  # invalid designs were not simulated
    assert list(ds.num_steps.values[[1, 4, 5]]) == [0, 0, 0]
    for name in ds.data_vars:  # the checksum is the chunk's, which the bad designs share
        if name == "checksum":
            continue
        ours = ds[name].values if ds[name].ndim == 0 else ds[name].values[good]  # the base design
        np.testing.assert_array_equal(ours, alone[name].values, err_msg=name)


def test_non_finite_results_of_an_ok_solve_are_flagged(monkeypatch):
    real = chunks.solve_rows

    def poisoned(*args):
        status, steps, metrics, saved = real(*args)
        metrics = dict(metrics, body_acc_peak=metrics["body_acc_peak"].at[2].set(np.inf),
                       liftoff_onset=metrics["liftoff_onset"].at[1].set(np.nan))
        return status, steps, metrics, saved

    monkeypatch.setattr(chunks, "solve_rows", poisoned)
    config = jh.parse_config(json.loads(json.dumps(BASE)))
    designs = {k: v[:4] for k, v in _family().items()}
    ds = sweep_designs(config, designs, save_histories=True, chunk_size=4, progress=False)
    assert list(ds.status.values) == [0, 0, 21, 0]
    assert ds.reason.values[2] == jh.status_reason(21)
    assert np.isnan(ds.body_acc_rms.values[2]) and np.isfinite(ds.body_acc_rms.values[3])
    # a NaN lift-off onset is a design that stays on the ground: a result, not a failure
    assert np.isnan(ds.liftoff_onset.values[1]) and np.isfinite(ds.body_acc_rms.values[1])


ROADS = {
    "vehicle": {"model": "quarter-car", "tire_contact": "bilateral"},  # linear: see below
    "road": {"type": "iso8608", "class": "B", "seed": 3},
    "scenario": {"speed": 15.0, "duration": 1.0, "save_every": 0.01},
    "sweep": {"plan": "grid", "params": {"c_s": {"range": [1000.0, 3000.0], "points": 2}},
              "road": {"class": ["A", "C"], "seed": [1, 2]}},
}  # fmt: skip


def test_the_road_class_and_seed_are_swept_with_the_designs():
    config = parse_sweep_config(ROADS)
    ds = run_sweep(config, chunk_size=8, progress=False)
    # every design on every road: class outer, then seed, then the designs
    assert list(ds.road_class.values) == ["A"] * 4 + ["C"] * 4
    assert list(ds.road_seed.values) == [1, 1, 2, 2] * 2
    assert list(ds.c_s.values) == [1000.0, 3000.0] * 4
    assert cf_label_problems(ds) == [] and list(ds.status.values) == [0] * 8
    rms = ds.body_acc_rms.values
    # a linear car (bilateral tire) on class C (Gd(n0) 256e-6 m³) against A (16e-6): the same
    # phases, amplitudes 4x, so every response 4x. Each run's error: its accepted steps' local
    # errors added up, each at most sqrt(n) rtol relative to the response (n = 4 states; the
    # system is linear, so errors scale with the response as the road does), both runs of a pair
    steps = ds.num_steps.values
    allowed = (steps[:4] + steps[4:]) * np.sqrt(4) * config.run.settings.rtol
    assert np.all(np.abs(rms[4:] / (4.0 * rms[:4]) - 1.0) <= allowed)
    assert abs(rms[0] - rms[2]) > 0.01 * rms[0]  # another seed: another road
    # a design of the sweep is the single run on its own road (the gather picks the right one)
    raw = json.loads(json.dumps(ROADS))
    raw["road"] |= {"class": "C", "seed": 2}
    raw["vehicle"]["params"] = {"c_s": 3000.0}
    del raw["sweep"]
    alone = jh.run_config(jh.parse_config(raw))
    # two compiled programs (vmapped with a gather, and alone) of the same solve: XLA's other
    # fusion may flip a step decision, so the two may differ by both runs' error bounds (as
    # above); another seed or class differs by far more (the 1 % and 4x above)
    both = (steps[7] + int(alone.num_steps)) * np.sqrt(4) * config.run.settings.rtol
    assert abs(rms[7] / float(alone.body_acc_rms) - 1.0) <= both


@pytest.mark.parametrize("change, message", [
    ({"road": {"type": "bump"}}, r"\[sweep.road\] varies an ISO 8608 road"),
    ({"solver": {"batch_steps": "shared"}}, r"needs \[solver\] batch_steps = \"independent\""),
    ({"sweep": {"road": {"class": []}}}, r"\[sweep.road\] class must be a non-empty list"),
    ({"sweep": {"road": {"class": ["A", "Q"]}}}, r"\[sweep.road \(class 'Q', seed 3\)\]"),
    ({"sweep": {"road": {"seeds": [1]}}}, r"\[sweep.road\] unknown key 'seeds'"),
])  # fmt: skip
def test_road_sweep_errors_name_the_field(change, message):
    raw = json.loads(json.dumps(ROADS))
    for table, values in change.items():
        raw[table] = values if table == "road" else raw.get(table, {}) | values
    if "road" in change:
        raw["road"] = {"type": "bump", "height": 0.05, "length": 1.0, "position": 2.0}
    with pytest.raises(jh.ConfigError, match=message):
        parse_sweep_config(raw)


# --- files, resume, progress -----------------------------------------------------------------


def _count_solved_chunks(monkeypatch) -> list[int]:
    """The sizes of the chunks the sweep solves from now on (a list that fills as it runs)."""
    solved = []
    real_solve = sweep_run.solve_chunk

    def counting(base, names, values, *args):
        solved.append(len(values))
        return real_solve(base, names, values, *args)

    monkeypatch.setattr(sweep_run, "solve_chunk", counting)
    return solved


def test_file_resumes_without_recomputing_and_equals_an_uninterrupted_run(tmp_path, monkeypatch):
    config = parse_sweep_config(_config(GRID))
    reference = run_sweep(config, chunk_size=4, progress=False)  # in memory
    out = tmp_path / "sweep.nc"
    writes = []
    real_write = storage.FileStore.write

    def interrupted(self, start, chunk):
        real_write(self, start, chunk)
        writes.append(start)
        raise KeyboardInterrupt  # as if killed right after the first chunk reached the disk

    monkeypatch.setattr(storage.FileStore, "write", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(config, out, chunk_size=4, progress=False)
    monkeypatch.undo()
    with xr.open_dataset(out) as partial:
        assert list(partial.status.values) == [0] * 4 + [-1] * 4
        assert np.all(np.isnan(partial.body_acc_rms.values[4:]))
    solved = _count_solved_chunks(monkeypatch)
    with run_sweep(config, out, progress=False) as resumed:  # chunk size from the file
        assert solved == [4]  # only the missing chunk
        assert resumed.load().identical(reference)
    assert not (tmp_path / ".sweep.nc.partial").exists()
    with run_sweep(config, out, progress=False) as again:  # complete: nothing to do
        assert solved == [4] and again.load().identical(reference)


def test_a_damaged_file_is_not_trusted_on_resume(tmp_path, monkeypatch, capsys):
    # a complete file whose values changed on disk (one metric of design 5, in the second
    # chunk of 4): the status says done, the chunk's checksum says otherwise, so that chunk
    # alone is solved again and the file equals an untouched run
    import netCDF4

    config = parse_sweep_config(_config(GRID))
    out = tmp_path / "sweep.nc"
    with run_sweep(config, out, chunk_size=4, progress=False) as ds:
        reference = ds.load()
    assert len(set(reference.checksum.values[:4])) == 1  # one checksum per chunk
    with netCDF4.Dataset(out, "a") as nc:
        nc.variables["body_acc_rms"][5] = 123.0
    solved = _count_solved_chunks(monkeypatch)
    with run_sweep(config, out, progress=False) as resumed:
        assert solved == [4] and resumed.load().identical(reference)
    err = capsys.readouterr().err
    assert "4 design(s) in 1 chunk(s) (from design 4) no longer read back as written" in err
    # a file cut short cannot be read back whole: refused, never taken as complete
    data = out.read_bytes()
    out.write_bytes(data[: len(data) // 2])
    with pytest.raises(jh.ConfigError, match=r"sweep.nc (exists and is not a readable netCDF "
                                             r"file|cannot be read back whole).*--restart"):
        run_sweep(config, out, progress=False)


def test_config_change_against_a_file_is_refused_unless_restart(tmp_path):
    out = tmp_path / "sweep.nc"
    run_sweep(parse_sweep_config(_config(GRID)), out, chunk_size=4, progress=False).close()
    higher = parse_sweep_config(_config(GRID, road={"height": 0.09}))
    with pytest.raises(jh.ConfigError, match=r"different config \(changed: road, road_digest\);"
                                             r" pass --restart"):  # fmt: skip
        run_sweep(higher, out, progress=False)
    wider = json.loads(json.dumps(GRID))
    wider["params"]["k_s"]["range"] = [1.0e4, 5.0e4]
    with pytest.raises(jh.ConfigError, match=r"changed: sweep\)"):
        run_sweep(parse_sweep_config(_config(wider)), out, progress=False)
    with pytest.raises(jh.ConfigError, match=r"written with chunk size 4; resume it with"):
        run_sweep(parse_sweep_config(_config(GRID)), out, chunk_size=2, progress=False)
    with run_sweep(higher, out, chunk_size=4, progress=False, restart=True) as ds:
        assert json.loads(ds.attrs["sweep_config"])["road"]["height"] == 0.09
        assert list(ds.status.values) == [0] * 8
    (tmp_path / "other.nc").write_text("not netCDF")
    with pytest.raises(jh.ConfigError, match=r"not a readable netCDF file"):
        run_sweep(higher, tmp_path / "other.nc", progress=False)
    xr.Dataset({"q": ("time", np.zeros(3))}).to_netcdf(tmp_path / "run.nc", engine="netcdf4")
    with pytest.raises(jh.ConfigError, match=r"run.nc exists and is not a jaxhaul sweep result"):
        run_sweep(higher, tmp_path / "run.nc", progress=False)


def test_one_compilation_for_all_chunks_and_a_progress_bar(capsys):
    config = parse_sweep_config(_config(GRID | {"save_histories": False}))
    before = chunks.TRACES["solve_rows"]
    ds = run_sweep(config, chunk_size=3, progress=True)  # chunks of 3, 3, 2 (padded to 3)
    assert chunks.TRACES["solve_rows"] == before + 1
    assert ds.sizes["design"] == 8 and "q" not in ds and list(ds.status.values) == [0] * 8
    err = capsys.readouterr().err
    assert "8/8" in err and "design/s" in err
    run_sweep(config, chunk_size=3, progress=False)
    assert chunks.TRACES["solve_rows"] == before + 1 and capsys.readouterr().err == ""


def test_cli_writes_the_file_and_maps_config_errors_to_status_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[vehicle]\nmodel = "quarter-car"\n[sweep]\nplan = "grid"\n'
                   '[sweep.params]\nk_s = { range = [2.0, 1.0], points = 2 }\n')  # fmt: skip
    assert jaxhaul_main(["sweep", str(bad), "--out", str(tmp_path / "x.nc"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "config error: [sweep.params.k_s] range = [lo, hi] needs lo < hi" in err
    assert not (tmp_path / "x.nc").exists()


def test_default_chunk_size_is_sized_to_memory():
    assert sweep_run.default_chunk_size(101, 2, 1, 1) == sweep_run.MAX_CHUNK_SIZE
    # 10 s saved every 1 ms for the 8-dof truck: ~10^4 samples x 50 floats x 8 B x 4 = 16 MB
    size = sweep_run.default_chunk_size(10_001, 8, 4, 4)
    assert 1 <= size < sweep_run.MAX_CHUNK_SIZE
    assert size * 8 * 10_001 * (3 * 8 + 16 + 8 + 1) * 4 <= sweep_run.CHUNK_MEMORY_BYTES
