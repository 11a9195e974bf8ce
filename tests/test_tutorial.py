"""docs/your_own_vehicle.md runs as written, as a new user would run it: in an empty directory,
file blocks written, Python blocks executed in order, console commands run and checked."""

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


def test_the_tutorial_runs_from_an_empty_directory(tmp_path, monkeypatch, capsys,
                                                 _forget_tutorial_modules):
    # the trailer-truck block runs from a checkout's root: give it the example's module
    (tmp_path / "experiments" / "trailer_truck").mkdir(parents=True)
    shutil.copy(ROOT / "experiments" / "trailer_truck" / "trailer_truck.py",
                tmp_path / "experiments" / "trailer_truck")  # fmt: skip
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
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
    assert "seated quarter car: equations match sympy" in printed
    assert "trailer truck: equations match sympy" in printed
    assert "batch status: [0, 0, 0]" in printed
    # step 7: the constrained trailer truck, z_t eliminated, the same modes, the lever rule
    assert "linearized in: ('z', 'theta', 'theta_t', 'z_1', 'z_2', 'z_3')" in printed
    hitched = re.search(r"hitched frequencies \[Hz\]: (.*)", printed)[1]
    assert hitched == re.search(r"plain frequencies \[Hz\]: +(.*)", printed)[1], printed
    assert "hitch force [N]: -72107.72" in printed
    modes = outputs["jaxhaul modes"]
    assert "wheel hop" in modes and "4118.79" in modes  # (80 + 300 + 40) kg x g, as the text says
    assert (tmp_path / "seat.nc").exists() and (tmp_path / "seat_sweep.nc").exists()
    _check_lipschitz_tune_calibrate(outputs, tmp_path)
    assert re.search(r"\b4 passed\b", outputs["pytest -q"]), outputs["pytest -q"]


def _check_lipschitz_tune_calibrate(outputs: dict, cwd: Path):
    lipschitz = json.loads((cwd / "seat.lipschitz.json").read_text())
    terms = lipschitz["terms"]  # from the class's force_elements map
    assert set(terms) == {"kinematics and inertia", "seat spring", "seat damper",
                          "suspension spring", "suspension damper", "tire spring"}, terms
    assert max(terms, key=terms.get) == "tire spring" and abs(terms["tire spring"] - 0.824) < 5e-3
    assert abs(lipschitz["state"]["lower"] - 5523.51) < 0.5, lipschitz["state"]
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
