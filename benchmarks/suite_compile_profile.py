"""Where the test suite's time goes: JAX tracing, lowering and XLA compilation per test.

A pytest plugin and its summary. Run the suite with it (from the repository root):

    PYTHONPATH=benchmarks .venv/bin/python -m pytest -p suite_compile_profile -n 2 \
        --dist loadfile -q -m "not slow"
    .venv/bin/python benchmarks/suite_compile_profile.py

Each pytest process (every xdist worker) writes `benchmarks/out/suite_profile_<worker>.json`:
per test (setup and call), its wall time [s] and the durations [s] and counts of JAX's
monitoring events (`/jax/core/compile/jaxpr_trace_duration`, `jaxpr_to_mlir_module_duration`,
`backend_compile_duration`), and per jitted function (JAX's `fun_name`, e.g. `simulate_ride`)
the same durations and counts over the whole process. The summary prints the totals, the files
and the functions that cost most.
"""

import collections
import json
import os
import sys
import time
from pathlib import Path

OUT = Path(__file__).resolve().parent / "out"
EVENTS = {
    "trace": "/jax/core/compile/jaxpr_trace_duration",
    "lower": "/jax/core/compile/jaxpr_to_mlir_module_duration",
    "compile": "/jax/core/compile/backend_compile_duration",
}

_durations = collections.Counter()
_counts = collections.Counter()
_rows = []
_by_function = collections.defaultdict(collections.Counter)
_compiled_now = []  # (jitted function, compile [s]) in the current test


def _listener(event, duration, fun_name=None, **_):
    _durations[event] += duration
    _counts[event] += 1
    if fun_name is not None:
        _by_function[str(fun_name)].update({event: duration, "n " + event: 1})
        if event == EVENTS["compile"]:
            _compiled_now.append((str(fun_name), duration))


def pytest_configure(config):
    import jax.monitoring

    if not hasattr(config, "workerinput"):  # the controller: a fresh set of files per run
        for old in [*OUT.glob("suite_profile_*.json"), *OUT.glob("suite_functions_*.json")]:
            old.unlink()
    jax.monitoring.register_event_duration_secs_listener(_listener)


def _measured(nodeid):
    import pytest

    @pytest.hookimpl(hookwrapper=True)
    def wrapper(item, *args):
        before, counted = dict(_durations), dict(_counts)
        _compiled_now.clear()
        start = time.perf_counter()
        yield
        row = {"id": item.nodeid + nodeid, "wall": time.perf_counter() - start,
               "compiled": [c for c in _compiled_now if c[1] > 0.5]}  # the sizeable ones
        for name, event in EVENTS.items():
            row[name] = _durations[event] - before.get(event, 0.0)
            row["n_" + name] = _counts[event] - counted.get(event, 0)
        _rows.append(row)

    return wrapper


pytest_runtest_setup = _measured("[setup]")
pytest_runtest_call = _measured("")


def pytest_sessionfinish(session):
    OUT.mkdir(exist_ok=True)
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    (OUT / f"suite_profile_{worker}.json").write_text(json.dumps(_rows))
    (OUT / f"suite_functions_{worker}.json").write_text(json.dumps(_by_function))


def summarise(folder: Path = OUT, top: int = 25) -> None:
    """Print the suite's totals and the `top` files by wall time, from the workers' files."""
    rows = [r for f in sorted(folder.glob("suite_profile_*.json")) for r in json.loads(f.read_text())]
    if not rows:
        sys.exit(f"no suite_profile_*.json in {folder}: run the suite with -p suite_compile_profile")
    keys = ("wall", *EVENTS)
    total = {k: sum(r[k] for r in rows) for k in keys}
    print("test time [s]: " + ", ".join(f"{k} {total[k]:.1f}" for k in keys)
          + f"; XLA compiles {sum(r['n_compile'] for r in rows)}")  # fmt: skip
    files = collections.defaultdict(collections.Counter)
    for r in rows:
        files[r["id"].split("::")[0]].update({k: r[k] for k in (*keys, "n_compile")})
    print(f"{'wall':>8} {'trace':>7} {'lower':>7} {'compile':>8} {'n':>5}  file")
    for name, c in sorted(files.items(), key=lambda kv: -kv[1]["wall"])[:top]:
        print(f"{c['wall']:8.1f} {c['trace']:7.1f} {c['lower']:7.1f} {c['compile']:8.1f} "
              f"{c['n_compile']:5d}  {name}")  # fmt: skip
    functions = collections.defaultdict(collections.Counter)
    for f in sorted(folder.glob("suite_functions_*.json")):
        for name, c in json.loads(f.read_text()).items():
            functions[name].update(c)
    if functions:
        trace, compile_ = EVENTS["trace"], EVENTS["compile"]
        print(f"\n{'compile':>8} {'n':>5} {'trace':>7} {'n':>5}  jitted function")
        for name, c in sorted(functions.items(), key=lambda kv: -kv[1][compile_])[:top]:
            print(f"{c[compile_]:8.1f} {c['n ' + compile_]:5d} {c[trace]:7.1f} "
                  f"{c['n ' + trace]:5d}  {name}")  # fmt: skip


if __name__ == "__main__":
    summarise()
