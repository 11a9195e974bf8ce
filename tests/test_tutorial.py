"""docs/your_own_vehicle.md runs as written, as a new user would run it: in an empty directory,
file blocks written, Python blocks executed in order, console commands run and checked (marked
slow); in the default run, its blocks and cheap commands (test_the_tutorial_blocks_and_commands)."""

import contextlib
import io
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
TUTORIAL = ROOT / "docs" / "your_own_vehicle.md"
FENCE = re.compile(r"```(\w+)\n(.*?)```", re.S)


def _blocks():
    return [(kind, text) for kind, text in FENCE.findall(TUTORIAL.read_text())]


# `jaxhaul` commands run in this process through the console script's entry point,
# `jaxhaul._cli.main(argv)`: the same command lines, in the tutorial's directory with it on
# sys.path (what cwd= and PYTHONPATH give a process), stdout captured and checked the same way.
# That saves the new process's import of jax and reuses what the Python blocks compiled. These
# stay new processes (`python -m jaxhaul ...`, the console script as a user runs it): in its
# own process the CLI's programs enter the persistent compilation cache (`_cli_runtime`), which
# makes a repeated tune or calibrate about twice as fast as in-process. The user's pytest run
# stays a process of its own (in-process it saved about 5 s of 75).
SUBPROCESS_COMMANDS = {"jaxhaul tune", "jaxhaul calibrate"}


def _run(command: str, cwd: Path) -> str:
    program, *args = command.split()
    if program == "jaxhaul" and " ".join(command.split()[:2]) not in SUBPROCESS_COMMANDS:
        return _run_in_process(command, cwd)
    argv = [sys.executable, "-m", program, *args]
    env = {**os.environ, "PYTHONPATH": str(cwd)}
    out = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=600, env=env)
    assert out.returncode == 0, f"$ {command}\n{out.stdout}\n{out.stderr}"
    return out.stdout


def _run_in_process(command: str, cwd: Path) -> str:
    _, *args = command.split()
    assert Path.cwd() == cwd and str(cwd) in sys.path  # what PYTHONPATH and cwd= give a process
    stdout, stderr = io.StringIO(), io.StringIO()
    from jaxhaul._cli import main

    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(args)
    assert code == 0, f"$ {command}\n{stdout.getvalue()}\n{stderr.getvalue()}"
    return stdout.getvalue()


@pytest.fixture
def _forget_tutorial_modules(tmp_path):
    """Modules imported from the tutorial's directory (my_vehicles, trailer_truck, the user's
    test file) leave sys.modules with it, so later tests import their own."""
    yield
    root = str(tmp_path)
    for name, module in list(sys.modules.items()):
        if str(getattr(module, "__file__", None) or "").startswith(root):
            del sys.modules[name]


def _empty_directory(tmp_path, monkeypatch):
    # the trailer-truck block runs from a checkout's root: give it the example's module
    (tmp_path / "experiments" / "trailer_truck").mkdir(parents=True)
    shutil.copy(ROOT / "experiments" / "trailer_truck" / "trailer_truck.py",
                tmp_path / "experiments" / "trailer_truck")  # fmt: skip
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))


def _check_sympy_and_constraints(printed: str):
    assert "seated quarter car: equations match sympy" in printed
    assert "trailer truck: equations match sympy" in printed
    # step 7: the constrained trailer truck, z_t eliminated, the same modes, the lever rule
    assert "linearized in: ('z', 'theta', 'theta_t', 'z_1', 'z_2', 'z_3')" in printed
    hitched = re.search(r"hitched frequencies \[Hz\]: (.*)", printed)[1]
    assert hitched == re.search(r"plain frequencies \[Hz\]: +(.*)", printed)[1], printed
    assert "hitch force [N]: -72107.72" in printed


def _check_modes(modes: str):
    assert "wheel hop" in modes and "4118.79" in modes  # (80 + 300 + 40) kg x g, as the text says


# The default run's sibling of the end-to-end test (marked slow: it tunes, calibrates and runs
# the user's pytest file in processes of their own): every file block written and every Python
# block compiled as the tutorial gives them; executed as written, the blocks that need no solve
# through time (the sympy checks of step 5, the constrained modes of step 7) and step 2 up to its
# gradient; `jaxhaul modes` and `jaxhaul lipschitz` in-process with their printed numbers checked
# (`simulate` and `sweep` of the same vehicle by import path: test_user_vehicle.py); the tune and
# calibrate configs read with the user's class (the commands themselves, in-process, on the
# quarter car: test_tune.py, test_calibrate.py); the user's test file imported with the plugin's
# fixtures and its first check run. Gradients through the solver: test_batch_grad.py and others.
FAST_PYTHON = ("import dataclasses", "import sys")  # steps 5 and 7: executed whole
STEP2_CUT = "# a gradient through the solver"  # step 2 runs up to here; the rest is compiled


def test_the_tutorial_blocks_and_commands(tmp_path, monkeypatch, capsys, _forget_tutorial_modules):
    _empty_directory(tmp_path, monkeypatch)
    namespace: dict = {}
    commands = []
    executed = 0
    for kind, text in _blocks():
        first = text.splitlines()[0]
        if first.startswith("# file: "):
            (tmp_path / first.removeprefix("# file: ").strip()).write_text(text)
            if kind == "python":
                compile(text, first, "exec")
        elif kind == "python":
            code = compile(text, str(TUTORIAL), "exec")  # every block compiles
            if first.startswith(FAST_PYTHON):
                exec(code, namespace)
                executed += 1
            elif STEP2_CUT in text:
                exec(compile(text.split(STEP2_CUT)[0], str(TUTORIAL), "exec"), namespace)
                executed += 1
        elif kind == "console":
            commands += [line[2:] for line in text.splitlines() if line.startswith("$ ")]
    assert executed == 4, executed  # step 2, the two sympy checks, step 7
    printed = capsys.readouterr().out
    _check_sympy_and_constraints(printed)
    assert "batch status: [0, 0, 0]" in printed
    assert "frequencies [Hz]: [1.026, 1.92, 11.81]" in printed  # as step 3's text says
    # the console commands the tutorial gives, and those run here in-process
    assert [c.split()[1] for c in commands if c.startswith("jaxhaul")] == [
        "modes", "simulate", "sweep", "lipschitz", "tune", "calibrate"]  # fmt: skip
    outputs = {" ".join(c.split()[:2]): _run(c, tmp_path) for c in commands
               if c.split()[:2] in (["jaxhaul", "modes"], ["jaxhaul", "lipschitz"])}  # fmt: skip
    _check_modes(outputs["jaxhaul modes"])
    _check_lipschitz(tmp_path)
    # the tune and calibrate configs name the user's class by import path
    from jaxhaul._config.calibrate import load_calibrate_config
    from jaxhaul._config.tune import load_tune_config

    tune = load_tune_config(tmp_path / "tune.toml")
    assert type(tune.problem.vehicle).__name__ == "SeatedQuarterCar"
    assert tune.problem.members == {"m_p": [60.0, 110.0]} and tune.iterations == 10
    ts = [0.01 * i for i in range(151)]  # the calibration block's CSV layout, 100 Hz over 1.5 s
    (tmp_path / "seat_data.csv").write_text("time,qdd:z_p\n" + "".join(f"{t},0.0\n" for t in ts))
    fit = load_calibrate_config(tmp_path / "calibrate.toml", tmp_path / "seat_data.csv")
    assert type(fit.vehicle).__name__ == "SeatedQuarterCar" and fit.params == ["k_p", "c_p"]
    # the user's test file: the plugin gives its fixtures and marker, its first check passes
    import pytest_jaxhaul

    assert hasattr(pytest_jaxhaul, "float64") and hasattr(pytest_jaxhaul, "prng_key")
    user = __import__("test_my_vehicle")
    assert user.test_a_softer_seat_isolates_better.pytestmark[0].name == "slow_numerical"
    user.test_static_tire_force_is_the_weight(None)


@pytest.mark.slow
def test_the_tutorial_runs_from_an_empty_directory(tmp_path, monkeypatch, capsys,
                                                 _forget_tutorial_modules):
    _empty_directory(tmp_path, monkeypatch)
    namespace: dict = {}
    outputs = {}  # "jaxhaul modes", "pytest -q", ... -> stdout
    for kind, text in _blocks():
        first = text.splitlines()[0]
        if first.startswith("# file: "):
            (tmp_path / first.removeprefix("# file: ").strip()).write_text(text)
        elif kind == "python":
            exec(compile(text, str(TUTORIAL), "exec"), namespace)
        elif kind == "console":
            for line in text.splitlines():
                if line.startswith("$ "):
                    outputs[" ".join(line[2:].split()[:2])] = _run(line[2:], tmp_path)
    printed = capsys.readouterr().out
    _check_sympy_and_constraints(printed)
    assert "batch status: [0, 0, 0]" in printed
    _check_modes(outputs["jaxhaul modes"])
    assert (tmp_path / "seat.nc").exists() and (tmp_path / "seat_sweep.nc").exists()
    _check_lipschitz(tmp_path)
    _check_tune_calibrate(outputs, tmp_path)
    assert re.search(r"\b4 passed\b", outputs["pytest -q"]), outputs["pytest -q"]


def _check_lipschitz(cwd: Path):
    lipschitz = json.loads((cwd / "seat.lipschitz.json").read_text())
    terms = lipschitz["terms"]  # from the class's force_elements map
    assert set(terms) == {"kinematics and inertia", "seat spring", "seat damper",
                          "suspension spring", "suspension damper", "tire spring"}, terms
    assert max(terms, key=terms.get) == "tire spring" and abs(terms["tire spring"] - 0.824) < 5e-3
    assert abs(lipschitz["state"]["lower"] - 5523.51) < 0.5, lipschitz["state"]


def _check_tune_calibrate(outputs: dict, cwd: Path):
    tune = json.loads((cwd / "tune.tune.json").read_text())
    assert tune["baseline"]["design"] == {"c_s": 1500.0}
    assert tune["improvement"] > 0.02 and 1500.0 < tune["tuned"]["design"]["c_s"] < 5000.0, tune
    assert "improvement" in outputs["jaxhaul tune"]
    fit = outputs["jaxhaul calibrate"]  # rows: name, initial, estimate, std error
    assert "not converged" not in fit, fit
    for name, truth in (("k_p", 1.2e4), ("c_p", 600.0)):  # the values the data were made with
        row = re.search(rf"^\s+{name}\s+\S+\s+(\S+)\s+(\S+)", fit, re.M)
        estimate, std = float(row[1]), float(row[2])
        assert abs(estimate - truth) < 3 * std, (name, fit)


def test_the_sympy_check_of_the_tutorial_fails_for_a_wrong_lagrangian():
    import sympy as sp

    import jaxhaul as jh
    from jaxhaul.testing import assert_equations_match_sympy

    # the tutorial's vehicle, with the seat spring doubled in the sympy V only
    sys.path.insert(0, str(ROOT / "tests" / "data"))
    try:
        from seat_car_vehicle import SeatedQuarterCar
    finally:
        sys.path.pop(0)
    zp, zs, zu, vp, vs, vu = sp.symbols("z_p z_s z_u v_p v_s v_u")
    car = SeatedQuarterCar(tire_contact="bilateral")
    g = float(jh.GRAVITY)
    T = (80.0 * vp**2 + 300.0 * vs**2 + 40.0 * vu**2) / 2
    V = (g * (80.0 * zp + 300.0 * zs + 40.0 * zu)
         + (2 * 8.0e3 * (zs - zp) ** 2 + 2.0e4 * (zu - zs) ** 2 + 2.0e5 * zu**2) / 2)  # fmt: skip
    D = (400.0 * (vs - vp) ** 2 + 1.5e3 * (vu - vs) ** 2) / 2
    system = jh.ride_system(car, jh.make_road(jh.FlatProfile()), jh.Scenario(speed=0.0))
    import pytest

    with pytest.raises(AssertionError, match=r"q̈\[z_p\] differs from the sympy"):
        assert_equations_match_sympy(system, T, V, D, [zp, zs, zu], [vp, vs, vu])
