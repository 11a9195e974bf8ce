"""Config validation (errors name the field and the fix) and the CLI's result files."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import jaxhaul as jh
from jaxhaul._cli import main

from .helpers import cf_label_problems

QUARTER = {
    "vehicle": {"preset": "passenger-car-corner"},
    "road": {"type": "bump", "height": 0.05, "length": 1.0, "position": 2.0},
    "scenario": {"speed": 10.0, "duration": 0.5, "save_every": 0.01},
}


def _with(base, table, **values):
    config = json.loads(json.dumps(base))
    config.setdefault(table, {}).update(values)
    return config


@pytest.mark.parametrize(
    "table, values, message",
    [
        ("vehicle", {"params": {"m_s": -3.0}}, r"\[vehicle.params\] m_s must be > 0"),
        ("vehicle", {"params": {"m_s": 0.0}}, r"\[vehicle.params\] m_s must be > 0"),
        ("vehicle", {"params": {"k_s": -1.0}}, r"\[vehicle.params\] k_s must be >= 0"),
        ("vehicle", {"params": 3}, r"\[vehicle.params\] must be a table"),
        ("vehicle", {"params": {"k_ss": 1.0}}, r"unknown key 'k_ss' \(did you mean 'k_s'\?\)"),
        ("vehicle", {"params": {"c_s": "soft"}}, r"c_s must be a number"),
        ("vehicle", {"model": "tractor"}, r"preset 'passenger-car-corner' is a 'quarter-car'"),
        ("vehicle", {"tire_contact": "sticky"}, r"tire_contact must be one of"),
        ("vehicle", {"params": {"alpha": 0.07}}, r"set \[road\] grade"),
        ("vehicle", {"params": {"m_s": [300.0, 350.0], "k_s": [1.0]}}, r"equal lengths"),
        ("road", {"type": "potholes"}, r"\[road\] type must be one of"),
        ("road", {"length": -1.0}, r"\[road\] length must be > 0"),
        ("road", {"track": "middle"}, r"\[road\] track must be one of"),
        ("road", {"grade": 7.0}, r"\[road\] grade .* over 100 %: did you mean 0.07\?"),
        ("scenario", {"save_every": 2.0}, r"save_every .* must not exceed duration"),
        ("scenario", {"drive": "torque"}, r"needs a vehicle with a longitudinal coordinate X"),
        ("scenario", {"spead": 3.0}, r"unknown key 'spead' \(did you mean 'speed'\?\)"),
        ("solver", {"method": "rk99"}, r"\[solver\] method must be one of"),
    ],
)
def test_config_errors_name_the_field(table, values, message, tmp_path, capsys):
    config = _with(QUARTER, table, **values)
    with pytest.raises(jh.ConfigError, match=message):
        jh.parse_config(config)
    # the same through the CLI entry point: one line on stderr, exit code 2, no traceback
    assert main(["simulate", _write(tmp_path, config), "--out", str(tmp_path / "x.nc")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("config error: ") and "Traceback" not in err
    assert re.search(message, err)


def test_unknown_preset_and_missing_vehicle():
    with pytest.raises(jh.ConfigError, match="known presets: adaptive-car, passenger-car-corner"):
        jh.parse_config({"vehicle": {"preset": "nope"}})
    with pytest.raises(jh.ConfigError, match=r"\[vehicle\] table is required"):
        jh.parse_config({"road": {"type": "flat"}})


def test_preset_values_and_overrides():
    config = jh.parse_config(_with(QUARTER, "vehicle", params={"k_s": 2.5e4}))
    assert float(config.vehicle.k_s) == 2.5e4 and float(config.vehicle.m_s) == 300.0
    assert config.n_designs is None


def _write(tmp_path, config: dict) -> str:
    lines = []

    def emit(prefix, table):
        scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
        if prefix:
            lines.append(f"[{prefix}]")
        for k, v in scalars.items():
            lines.append(f"{k} = {json.dumps(v)}")
        for k, v in table.items():
            if isinstance(v, dict):
                emit(f"{prefix}.{k}" if prefix else k, v)

    emit("", config)
    path = tmp_path / "config.toml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


@pytest.fixture(scope="module")
def direct():
    """The CLI's run of QUARTER with a 15 cm bump, called directly (CLI runs use throw=False)."""
    return jh.simulate_ride(jh.QuarterCar(), jh.make_road(jh.CosineBump(0.15, 1.0, 2.0)),
                            jh.Scenario(speed=10.0, duration=0.5, save_every=0.01),
                            throw=False)  # fmt: skip


def test_cli_simulate_writes_the_contract_dataset(tmp_path, direct, capsys):
    config = _with(QUARTER, "road", height=0.15)  # big enough to lift the wheel off
    out = tmp_path / "run.nc"
    assert main(["simulate", _write(tmp_path, config), "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    # the summary printed: the file's metrics, to the 6 digits printed
    printed = capsys.readouterr().out
    assert f"  {'body_acc_rms':28s} {float(ds.body_acc_rms):.6g} m/s^2" in printed
    assert f"  {'liftoff_count':28s} {float(ds.liftoff_count):.6g}\n" in printed
    assert set(ds.q.dims) == {"time", "coordinate"} and list(ds.coordinate.values) == ["z_s", "z_u"]
    assert list(ds.tire.values) == ["tire"] and ds.tire_force.dims == ("time", "tire")
    # every variable and coordinate labelled (the contract's result files), CF conventions
    assert cf_label_problems(ds) == []
    assert ds.attrs["Conventions"] == "CF-1.10" and ds.body_acc_rms.attrs["units"] == "m/s^2"
    # the resolved design: every parameter of the config's vehicle, with its unit
    design = json.loads(ds.attrs["vehicle_parameters"])
    assert design == {k: float(v) for k, v in jh.parameter_defaults(jh.QuarterCar).items()} | {
        k: float(v) for k, v in config["vehicle"].get("params", {}).items()}
    assert json.loads(ds.attrs["vehicle_parameter_units"])["c_s"] == "N s/m"
    # and as variables, each in its unit
    for name, value in design.items():
        assert float(ds[f"parameter__{name}"]) == value
    assert ds.parameter__c_s.attrs["units"] == "N s/m" and ds.parameter__m_s.attrs["units"] == "kg"
    np.testing.assert_allclose(ds.time.values[[0, -1]], [0.0, 0.5], rtol=0, atol=1e-15)
    assert int(ds.status) == 0 and float(ds.tire_force.min()) == 0.0
    # the same solve at the same settings, written as float64: equal but for the rounding of
    # XLA's fusion of the two compiled programs (a few ulps per operation); 1e-12 is far below
    # what a different step sequence would give (the solver tolerance, 1e-8)
    np.testing.assert_allclose(ds.q.values, direct.q, rtol=1e-12)


def test_cli_batch_from_listed_parameters(tmp_path):
    config = _with(QUARTER, "vehicle", params={"c_s": [1000.0, 1500.0, 2500.0]})
    out = tmp_path / "batch.nc"
    assert main(["simulate", _write(tmp_path, config), "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    assert ds.q.dims == ("design", "time", "coordinate") and ds.sizes["design"] == 3
    np.testing.assert_array_equal(ds.c_s.values, [1000.0, 1500.0, 2500.0])
    assert ds.c_s.attrs["units"] == "N s/m"  # the parameter's unit (`jaxhaul list --json`)
    assert json.loads(ds.attrs["vehicle_parameters"])["c_s"] == [1000.0, 1500.0, 2500.0]
    # the listed parameter is a design coordinate; the others are scalar variables
    assert "parameter__c_s" not in ds.variables
    assert [float(ds.parameter__k_s)] * 3 == json.loads(ds.attrs["vehicle_parameters"])["k_s"]
    assert cf_label_problems(ds) == []
    assert list(ds.status.values) == [0, 0, 0]
    rms = np.sqrt((ds.body_acc**2).mean("time")).values
    assert len(set(np.round(rms, 6))) == 3  # the designs really differ


def test_cli_config_error_exit_code_and_message(tmp_path, capsys):
    path = _write(tmp_path, _with(QUARTER, "scenario", duration=-1.0))
    assert main(["simulate", path, "--out", str(tmp_path / "x.nc")]) == 2
    assert "config error: [scenario] duration must be > 0" in capsys.readouterr().err


def test_console_script_lists_models_and_presets():
    script = Path(sys.executable).parent / "jaxhaul"  # the installed console script
    result = subprocess.run([str(script), "list"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0
    for name in ("quarter-car", "planar-dump-truck", "spatial-dump-truck", "seed000-spatial-truck",
                 "iso8608", "harmonic"):
        assert name in result.stdout


@pytest.mark.parametrize("table, values, message", [
    ("vehicle", {"params": {"k_s": []}}, r"k_s is an empty list"),
    # an integer written out past a float's range (a float's is 1.8e308)
    ("vehicle", {"params": {"k_t": 10**400}}, r"k_t is beyond the range of a float"),
    ("scenario", {"duration": 1e7}, r"1e\+09 saved samples; a run keeps at most 1e\+06"),
    ("scenario", {"save_every": 1e-300}, r"saved samples; a run keeps at most"),
])  # fmt: skip
def test_inputs_that_would_crash_or_exhaust_memory_are_refused(table, values, message):
    with pytest.raises(jh.ConfigError, match=message):
        jh.parse_config(_with(QUARTER, table, **values))


def test_unreadable_files_are_refused_with_their_names(tmp_path):
    binary = tmp_path / "latin1.toml"
    binary.write_bytes("[vehicle]\nmodel = \"quarter-car\" # \xe9t\xe9\n".encode("latin-1"))
    with pytest.raises(jh.ConfigError, match=r"latin1.toml is not UTF-8 text \(byte 0xe9"):
        jh.load_config(binary)
    with pytest.raises(jh.ConfigError, match=r"is a folder, not a file"):
        jh.load_config(tmp_path)
    (tmp_path / "fake.xlsx").write_text("not a workbook")
    (tmp_path / "profile.csv").mkdir()
    for name, message in (("fake.xlsx", "not an XLSX workbook"), ("profile.csv", "is a folder")):
        raw = _with(QUARTER, "road", type="table", file=name)
        raw["road"] = {"type": "table", "file": name}
        with pytest.raises(jh.ConfigError, match=message):
            jh.parse_config(raw, base_dir=tmp_path)


def test_version_is_the_installed_packages(capsys):
    import importlib.metadata

    from jaxhaul._cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"jaxhaul {importlib.metadata.version('jaxhaul')}"
    assert importlib.metadata.version("jaxhaul") == jh.__version__  # pyproject and the package


def test_sum_road_parts_on_their_own_tracks():
    config = _with(QUARTER, "road", type="sum", grade=0.07, parts=[
        {"type": "harmonic", "amplitude": 0.01, "wavelength": 4.0},
        {"type": "bump", "height": 0.2, "length": 1.0, "position": 3.0, "track": "left"},
    ])  # fmt: skip
    config["road"] = {k: config["road"][k] for k in ("type", "grade", "parts")}
    road = jh.parse_config(config).road
    wave = float(jh.Harmonic(0.01, 4.0).height(3.5))
    np.testing.assert_allclose(road.height(3.5, 1), wave + 0.2, rtol=1e-14)
    np.testing.assert_allclose(road.height(3.5, -1), wave, rtol=1e-14)
    np.testing.assert_allclose(road.angle, np.arctan(0.07), rtol=1e-15)
    config["road"]["parts"][1]["track"] = "top"
    with pytest.raises(jh.ConfigError, match=r"\[road.parts\[1\]\] track must be one of"):
        jh.parse_config(config)


def test_cli_modes_json_is_the_contract_object(tmp_path, capsys):
    config = {"vehicle": {"model": "planar-dump-truck"}, "road": {"type": "flat", "grade": 0.07},
              "scenario": {"speed": 6.0}}  # fmt: skip
    out = tmp_path / "modes.nc"
    assert main(["modes", _write(tmp_path, config), "--json", "--out", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    # the netCDF form: the modes over a dim, the equilibrium per coordinate in its unit
    with xr.open_dataset(out) as ds:
        assert cf_label_problems(ds) == []
        np.testing.assert_array_equal(ds.frequency.values, report["frequencies_hz"])
        assert list(ds.label.values) == report["labels"]
        assert float(ds.equilibrium__phi) == report["equilibrium"]["phi"]
        assert ds.equilibrium__phi.attrs["units"] == "rad"
        assert float(ds.static_tire_force__front) == report["static_tire_forces"]["front"]
    assert set(report) == {"frequencies_hz", "damping_ratios", "labels", "equilibrium",
                           "static_tire_forces"}  # fmt: skip
    assert report["frequencies_hz"] == sorted(report["frequencies_hz"])
    assert len(report["frequencies_hz"]) == len(report["damping_ratios"]) == 4  # X left out
    assert list(report["equilibrium"]) == ["X", "Z", "phi", "Z1", "Z2"]
    assert list(report["static_tire_forces"]) == ["front", "rear"]
    g = jh.GRAVITY * np.cos(np.arctan(0.07))
    np.testing.assert_allclose(report["static_tire_forces"]["front"], g * (8e4 * 2.5 / 4.5 + 4e3),
                               rtol=1e-10)  # fmt: skip
    assert main(["modes", _write(tmp_path, config)]) == 0
    assert "frequency [Hz]" in capsys.readouterr().out


def test_cli_modes_refuses_a_batch(tmp_path, capsys):
    config = _with(QUARTER, "vehicle", params={"c_s": [1000.0, 2000.0]})
    assert main(["modes", _write(tmp_path, config)]) == 2
    assert "analyses one design" in capsys.readouterr().err


def test_cli_fills_the_persistent_compilation_cache(tmp_path):
    cache = tmp_path / "cache"
    env = dict(__import__("os").environ, JAXHAUL_CACHE_DIR=str(cache))
    path = _write(tmp_path, QUARTER)
    script = Path(sys.executable).parent / "jaxhaul"  # `jaxhaul simulate` as a user runs it
    result = subprocess.run([str(script), "simulate", path, "--out", str(tmp_path / "r.nc")],
                            env=env, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert any(p.name.startswith("jit_simulate_ride") for p in cache.iterdir())


def test_in_process_main_leaves_library_error_checks_raising(tmp_path, direct):
    """main() called in-process must not leave equinox's checks in NaN mode (traces are cached)."""
    from jaxhaul._analysis.metrics import ride_metrics

    assert main(["simulate", _write(tmp_path, QUARTER), "--out", str(tmp_path / "r.nc")]) == 0
    # a solution of the shapes main() just ran (0.5 s every 10 ms): a trace main() cached
    # would be reused here
    solution = direct
    uneven = jh.RideSolution(**{**{f: getattr(solution, f) for f in solution.__dataclass_fields__},
                                "ts": solution.ts.at[5].add(1e-3)})  # fmt: skip
    with pytest.raises(Exception, match="uniformly spaced save times"):
        ride_metrics(uneven, jh.QuarterCar())


def test_descriptive_aliases_name_the_same_parameters(tmp_path):
    # the confusable names (a truck's c_ is a stiffness, the quarter car's a damping) may be
    # written in words, in [vehicle.params] and [sweep.params]; results keep the contract names
    from jaxhaul._sweep.config import parse_sweep_config

    truck = {"vehicle": {"model": "planar-dump-truck",
                         "params": {"suspension_stiffness_front": 7.0e5, "mu_s2": 5.0e4}},
             "road": {"type": "flat"}, "scenario": {"speed": 5.0, "duration": 0.5}}  # fmt: skip
    vehicle = jh.parse_config(truck).vehicle
    assert (float(vehicle.c_s1), float(vehicle.mu_s2)) == (7.0e5, 5.0e4)
    both = _with(truck, "vehicle", params={"c_s1": 1.0, "suspension_stiffness_front": 2.0})
    with pytest.raises(jh.ConfigError, match=r"\[vehicle.params\] c_s1 is given twice "
                                             r"\(suspension_stiffness_front is its alias\)"):
        jh.parse_config(both)
    car = _with(QUARTER, "vehicle", params={"suspension_damping": 2500.0})
    assert float(jh.parse_config(car).vehicle.c_s) == 2500.0
    sweep = {**truck, "sweep": {"plan": "grid", "params": {
        "tire_damping_rear": {"range": [1.0e4, 2.0e4], "points": 2}}}}  # fmt: skip
    designs = parse_sweep_config(sweep).designs
    assert list(designs) == ["mu_w2"] and list(designs["mu_w2"]) == [1.0e4, 2.0e4]


def test_list_json_gives_every_model_with_its_commands_and_parameters(capsys):
    import json
    import re

    from jaxhaul._models import MODELS, parameter_defaults, REGISTRY

    assert main(["list", "--json"]) == 0
    catalog = json.loads(capsys.readouterr().out)
    # the catalog is the registry, entry by entry, with the commands each model runs
    assert [(m["name"], m["kind"], m["commands"]) for m in catalog["models"]] == [
        (m.name, m.kind, list(m.commands)) for m in REGISTRY]
    assert {m["kind"] for m in catalog["models"]} == {"ride", "bench", "car", "fleet", "rail",
                                                        "traction"}  # fmt: skip
    # SI: "1", or products of these (or 1, for a rate) over at most one of them
    base = r"(kg|m|s|N|W|rad)(\^\d)?"
    units = re.compile(rf"^(1|(1|{base}( {base})*)(/{base})?)$")
    for m in catalog["models"]:
        assert m["commands"], m["name"]
        if m["name"] in MODELS:  # the ride models, the bench and the car
            cls = MODELS[m["name"]]
            assert [p["name"] for p in m["parameters"]] == list(parameter_defaults(cls))
            for p in m["parameters"]:
                assert p["default"] == parameter_defaults(cls)[p["name"]]
        assert m["parameters"], m["name"]
        for p in m["parameters"]:  # every parameter described, in SI, with what it is
            assert units.match(p["unit"]) and p["description"], (m["name"], p)
            assert p["kind"], (m["name"], p)
    # the names that mean different things in different models say so, and have one alias
    by_name = {(m["name"], p["name"]): p for m in catalog["models"] for p in m["parameters"]}
    for model, name, kind, alias in (
            ("quarter-car", "c_s", "damping", "suspension_damping"),
            ("planar-dump-truck", "c_s1", "stiffness", "suspension_stiffness_front"),
            ("planar-dump-truck", "mu_s1", "damping", "suspension_damping_front"),
            ("spatial-dump-truck", "c_w2", "stiffness", "tire_stiffness_rear"),
            ("adaptive-car", "c_s1", "damping", "suspension_damping_front")):  # fmt: skip
        p = by_name[(model, name)]
        assert (p["kind"], p["alias"]) == (kind, alias), (model, name)
    assert "per axle" in by_name[("planar-dump-truck", "c_s1")]["description"]
    assert "per corner" in by_name[("spatial-dump-truck", "c_s1")]["description"]
    assert "per axle" in by_name[("adaptive-car", "k_s1")]["description"]
    assert {r for r in catalog["road_types"]} >= {"flat", "bump", "harmonic", "iso8608"}
    assert any(p["name"] == "seed000-spatial-truck" for p in catalog["presets"])


def test_the_registry_refuses_a_model_a_command_does_not_run():
    from jaxhaul._config.ride import check_model_runs
    from jaxhaul._models import check_command, REGISTRY

    for model in REGISTRY:  # every command an entry lists takes it
        for command in model.commands:
            check_command(model.name, command)
    refusal = (r"model 'adaptive-car': `jaxhaul modes` does not run it \(the constrained car is "
               r"not supported.*\); models it runs: \['quarter-car', 'planar-dump-truck', "
               r"'spatial-dump-truck', 'quarter-bench'\]")  # fmt: skip
    with pytest.raises(ValueError, match=refusal):
        check_command("adaptive-car", "modes")
    with pytest.raises(jh.ConfigError, match=r"\[vehicle\] model 'adaptive-car': `jaxhaul tune`"):
        check_model_runs("adaptive-car", "tune")
    check_command("mypackage.vehicles:Trailer", "modes")  # a user's model runs as a ride model
