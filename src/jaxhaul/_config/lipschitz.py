"""`jaxhaul lipschitz CONFIG.toml [--json] [--out RESULT.json] [--plot DIR]`: Lipschitz
constants of the normal form over a box (interface contract; docs/lipschitz.md).

```toml
[vehicle]
model = "quarter-car"
[road]
type = "flat"
[scenario]
duration = 2.0                   # t is sampled in [0, duration]
[lipschitz]
samples = 2048                   # uniform samples of the box
state_box = { z_u = [-0.1, 0.05], z_s_dot = [-2.0, 2.0] }   # others: default box (stated)
param_box = { k_s = [1.5e4, 3.0e4], c_s = [1000.0, 3000.0] }
# ascent_steps = 200             # projected adam steps from the best samples
# seed = 0
# bootstrap = 200                # refits for the extreme-value upper estimate
```
"""

import dataclasses
from pathlib import Path

from . import check_keys, table_integer, ConfigError, parse_config, read_toml
from .._models import parameter_defaults, STRUCTURAL_FIELDS
from .ride import check_model_runs

LIPSCHITZ_KEYS = ("samples", "state_box", "param_box", "ascent_steps", "seed", "bootstrap")


@dataclasses.dataclass
class LipschitzConfig:
    """A parsed lipschitz config: the run config's vehicle, road and scenario and the box."""

    model: str
    vehicle: object
    road: object
    scenario: object
    state_box: dict
    param_box: dict
    samples: int
    ascent_steps: int
    seed: int
    bootstrap: int


def _interval(value, where, name):
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(b, int | float) and not isinstance(b, bool) for b in value)):
        raise ConfigError(f"[{where}] {name} must be [lo, hi] (two numbers); got {value!r}")
    lo, hi = float(value[0]), float(value[1])
    if not lo < hi:
        raise ConfigError(f"[{where}] {name} must satisfy lo < hi; got [{lo:g}, {hi:g}]")
    return lo, hi


def parse_lipschitz_config(raw: dict, base_dir: Path = Path(".")) -> LipschitzConfig:
    """Validate a lipschitz config dict (see the module docstring)."""
    from .._simulate.ride import ride_system

    run = parse_config(raw, base_dir)
    if run.n_designs is not None:
        raise ConfigError("[vehicle.params] lists several designs; `jaxhaul lipschitz` takes one "
                          "design and a [lipschitz] param_box (give single values)")  # fmt: skip
    check_model_runs(run.model, "lipschitz")
    table = raw.get("lipschitz", {})
    check_keys(table, LIPSCHITZ_KEYS, "lipschitz")
    names = ride_system(run.vehicle, run.road, run.scenario).coordinate_names
    allowed = list(names) + [f"{n}_dot" for n in names]
    state_box = {}
    sb = table.get("state_box", {})
    check_keys(sb, allowed, "lipschitz.state_box")
    for name, value in sb.items():
        state_box[name] = _interval(value, "lipschitz.state_box", name)
    params = [k for k in parameter_defaults(type(run.vehicle)) if k not in STRUCTURAL_FIELDS]
    pb = table.get("param_box", {})
    check_keys(pb, params, "lipschitz.param_box")
    param_box = {k: _interval(v, "lipschitz.param_box", k) for k, v in pb.items()}
    return LipschitzConfig(
        model=run.model, vehicle=run.vehicle, road=run.road, scenario=run.scenario,
        state_box=state_box, param_box=param_box,
        samples=table_integer(table, "samples", "lipschitz", 2048, 1),
        ascent_steps=table_integer(table, "ascent_steps", "lipschitz", 200, 0),
        seed=table_integer(table, "seed", "lipschitz", 0, 0),
        bootstrap=table_integer(table, "bootstrap", "lipschitz", 200, 1),
    )  # fmt: skip


def load_lipschitz_config(path: str | Path) -> LipschitzConfig:
    return parse_lipschitz_config(read_toml(path), base_dir=Path(path).parent)


def run_lipschitz_config(config: LipschitzConfig):
    import jax

    from .._analysis.lipschitz import lipschitz_constants

    return lipschitz_constants(
        config.vehicle, config.road, config.scenario, config.state_box, config.param_box,
        samples=config.samples, key=jax.random.PRNGKey(config.seed),
        ascent_steps=config.ascent_steps, bootstrap=config.bootstrap,
    )  # fmt: skip
