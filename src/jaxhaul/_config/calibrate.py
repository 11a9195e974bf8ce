"""`jaxhaul calibrate CONFIG.toml DATA.csv [--json] [--plot DIR]`: fit vehicle parameters to
measured time series (docs/calibration.md).

```toml
[vehicle]
model = "quarter-car"            # its parameters: the fixed values and the default start
[road]
type = "bump"
height = 0.05
length = 1.0
position = 2.0
[scenario]
speed = 10.0
duration = 1.5                   # must cover the data's last time (+ time_shift)
save_every = 0.005               # finer than the data: the model is interpolated onto it
[calibrate]
params = ["c_s", "k_s"]          # vehicle parameters; "time_shift" adds a clock offset [s]
initial = { c_s = 1000.0 }       # start values (default: the [vehicle] values, time_shift 0)
outputs = ["qdd:z_s"]            # CSV columns used (default: all but time)
noise = { "qdd:z_s" = 0.2 }      # σ per column (default: the column's standard deviation)
# max_steps = 64                 # Levenberg-Marquardt steps
```

DATA.csv: a header row with a `time` column [s] (strictly increasing) and output columns named
`q:<coord>`, `qd:<coord>`, `qdd:<coord>`, `tire_force:<tire>`, `suspension_compression:<name>`
or `body_acc`.
"""

import csv
import dataclasses
from pathlib import Path

import numpy as np

from . import (
    check_keys, table_number, ConfigError, read_toml, single_ride_run,
)  # fmt: skip
from .._models import parameter_defaults
from .._analysis.calibrate import CalibrationProblem, output_names, TIME_SHIFT

CALIBRATE_KEYS = ("params", "initial", "outputs", "noise", "max_steps")


@dataclasses.dataclass
class CalibrateConfig:
    """A parsed calibrate config: the model, what to fit, and the data."""

    model: str
    vehicle: object
    road: object
    scenario: object
    settings: object
    params: list
    initial: dict
    outputs: list
    noise: dict
    max_steps: int
    times: np.ndarray
    data: np.ndarray  # (n_time, n_outputs)


def read_data_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Column name -> values of a CSV with a header row; ConfigError naming what is wrong."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"data file not found: {path}")
    with path.open(newline="") as f:
        rows = [row for row in csv.reader(f) if row and any(c.strip() for c in row)]
    if len(rows) < 2:
        raise ConfigError(f"{path}: needs a header row and at least one data row")
    header = [h.strip() for h in rows[0]]
    if len(set(header)) != len(header):
        raise ConfigError(f"{path}: duplicate column names in {header}")
    columns = {h: [] for h in header}
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ConfigError(f"{path} line {n}: {len(row)} fields, the header has {len(header)}")
        for h, cell in zip(header, row):
            try:
                columns[h].append(float(cell))
            except ValueError:
                raise ConfigError(f"{path} line {n}, column {h!r}: not a number: {cell!r}") from None
    out = {h: np.array(v) for h, v in columns.items()}
    for h, v in out.items():
        if not np.all(np.isfinite(v)):
            raise ConfigError(f"{path}: column {h!r} has non-finite values (drop those rows)")
    return out


def parse_calibrate_config(raw: dict, columns: dict, base_dir: Path = Path("."),
                           data_name: str = "data") -> CalibrateConfig:  # fmt: skip
    """Validate the config dict (the [calibrate] table and the run tables) against the data."""
    where = "calibrate"
    table, run = single_ride_run(raw, where, base_dir, required='params = ["c_s", ...]',
                                 designs="fits one design (give single values; the start "
                                         "values go in [calibrate] initial)")  # fmt: skip
    check_keys(table, CALIBRATE_KEYS, where)
    allowed = list(parameter_defaults(type(run.vehicle))) + [TIME_SHIFT]
    params = table.get("params")
    if not isinstance(params, list) or not params or not all(isinstance(p, str) for p in params):
        raise ConfigError(f'[calibrate] params must be a non-empty list of names, e.g. ["c_s"]; got {params!r}')
    check_keys({p: None for p in params}, allowed, "calibrate.params")
    if len(set(params)) != len(params):
        raise ConfigError(f"[calibrate] params lists a name twice: {params}")
    initial = table.get("initial", {})
    check_keys(initial, params, "calibrate.initial")
    initial = {k: table_number(initial, k, "calibrate.initial") for k in initial}
    if "time" not in columns:
        raise ConfigError(f"{data_name}: no 'time' column (header: {', '.join(columns)})")
    times = columns["time"]
    if len(times) < 2 or not np.all(np.diff(times) > 0):
        i = int(np.argmax(np.diff(times) <= 0)) + 2 if len(times) > 1 else 1
        raise ConfigError(f"{data_name}: column 'time' must be strictly increasing "
                          f"(fails at data row {i})")  # fmt: skip
    available = [c for c in columns if c != "time"]
    outputs = table.get("outputs", available)
    if not isinstance(outputs, list) or not outputs or not all(isinstance(o, str) for o in outputs):
        raise ConfigError(f"[calibrate] outputs must be a non-empty list of column names; got {outputs!r}")
    known = output_names(run.vehicle)
    for o in outputs:
        if o not in columns:
            raise ConfigError(f"[calibrate] outputs: column {o!r} missing in {data_name} "
                              f"(columns: {', '.join(available)})")  # fmt: skip
        if o not in known:
            raise ConfigError(f"[calibrate] outputs: {o!r} is not an output of {run.model} "
                              f"(known: {', '.join(known)})")  # fmt: skip
    noise = table.get("noise", {})
    check_keys(noise, outputs, "calibrate.noise")
    noise = {k: table_number(noise, k, "calibrate.noise", positive=True) for k in noise}
    max_steps = table.get("max_steps", 64)
    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
        raise ConfigError(f"[calibrate] max_steps must be an integer >= 1; got {max_steps!r}")
    for name, value in initial.items():
        if name in run.vehicle.positive_parameters() and value <= 0:
            raise ConfigError(f"[calibrate.initial] {name} must be > 0; got {value!r}")
    duration = float(run.scenario.save_times()[-1])
    if times[0] < 0 or times[-1] > duration + 1e-9:
        raise ConfigError(f"{data_name}: times [{times[0]:g}, {times[-1]:g}] s lie outside the "
                          f"simulated [0, {duration:g}] s: set [scenario] duration >= "
                          f"{times[-1]:g}")  # fmt: skip
    return CalibrateConfig(
        model=run.model, vehicle=run.vehicle, road=run.road, scenario=run.scenario,
        settings=run.settings, params=list(params), initial=initial, outputs=list(outputs),
        noise=noise, max_steps=max_steps, times=times,
        data=np.stack([columns[o] for o in outputs], axis=1),
    )  # fmt: skip


def load_calibrate_config(config_path, data_path) -> CalibrateConfig:
    return parse_calibrate_config(read_toml(config_path), read_data_csv(data_path),
                                  Path(config_path).parent, str(data_path))  # fmt: skip


def run_calibrate_config(config: CalibrateConfig):
    problem = CalibrationProblem(config.vehicle, config.road, config.scenario, config.settings,
                                 params=config.params, outputs=config.outputs,
                                 max_steps=config.max_steps)  # fmt: skip
    return problem.fit(config.times, config.data, noise=config.noise, initial=config.initial)
