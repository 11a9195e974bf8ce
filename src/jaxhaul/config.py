"""The config stage: TOML tables to objects, one loader per command (`load_*_config` reads a
file, `parse_*_config` a dict), the runs they drive (`run_*`), and the checks every table uses,
each raising `ConfigError` with the table, the key and the fix (docs/guide.md)."""

from ._config.base import (
    check_keys as check_keys,
    ConfigError as ConfigError,
    read_toml as read_toml,
    table_choice as table_choice,
    table_integer as table_integer,
    table_number as table_number,
    table_text as table_text,
)
from ._config.bench import (
    BenchConfig as BenchConfig,
    load_bench_config as load_bench_config,
    parse_bench_config as parse_bench_config,
    run_bench_config as run_bench_config,
)
from ._config.bound import (
    BoundConfig as BoundConfig,
    load_bound_config as load_bound_config,
    parse_bound_config as parse_bound_config,
    run_bound_config as run_bound_config,
)
from ._config.calibrate import (
    CalibrateConfig as CalibrateConfig,
    load_calibrate_config as load_calibrate_config,
    parse_calibrate_config as parse_calibrate_config,
    read_data_csv as read_data_csv,
    run_calibrate_config as run_calibrate_config,
)
from ._config.catalog import model_catalog as model_catalog
from ._config.lipschitz import (
    LipschitzConfig as LipschitzConfig,
    load_lipschitz_config as load_lipschitz_config,
    parse_lipschitz_config as parse_lipschitz_config,
    run_lipschitz_config as run_lipschitz_config,
)
from ._config.rail import run_rail_simulation as run_rail_simulation
from ._config.ramp import (
    load_ramp_config as load_ramp_config,
    parse_ramp_config as parse_ramp_config,
    RampConfig as RampConfig,
    run_ramp_config as run_ramp_config,
)
from ._config.ride import (
    build_road as build_road,
    build_scenario as build_scenario,
    build_solver as build_solver,
    build_vehicle as build_vehicle,
    load_config as load_config,
    parse_config as parse_config,
    RunConfig as RunConfig,
)
from ._config.run_ride import run_config as run_config
from ._config.stability import (
    parse_stability_config as parse_stability_config,
    run_stability as run_stability,
)
from ._config.stop import (
    load_stop_config as load_stop_config,
    parse_stop_config as parse_stop_config,
    run_stop_config as run_stop_config,
    StopConfig as StopConfig,
)
from ._config.traction import (
    parse_traction_config as parse_traction_config,
    run_traction as run_traction,
)
from ._config.tune import (
    load_tune_config as load_tune_config,
    parse_tune_config as parse_tune_config,
    run_tune_config as run_tune_config,
    tune_response_runs as tune_response_runs,
    TuneConfig as TuneConfig,
)
from ._config.turn import (
    load_turn_config as load_turn_config,
    parse_turn_config as parse_turn_config,
    run_turn_config as run_turn_config,
    TurnConfig as TurnConfig,
)
from ._sweep.config import (
    load_sweep as load_sweep,
    parse_sweep_config as parse_sweep_config,
    SweepConfig as SweepConfig,
)
