"""TOML configs into objects, one module per table or command (interface contract).

`base`: the error, the TOML reader and the checks of a table's keys and values, which every
config module uses; `ride`: the run tables ([vehicle], [road], [scenario], [solver]);
`family`: the lists and grids of the family commands; one module per command's table
(`stop`, `turn`, `ramp`, `bench`, `bound`, `calibrate`, `lipschitz`, `tune`, `traction`,
`stability`, `rail`), each parsing its table and running its
study (`run_X_config`), and `runs` for scripts. The command line (`jaxhaul._cli`) prints and
writes what these return; nothing here imports it.
"""

from .base import (
    ConfigError, check_keys, check_toml_integers, contract_names, read_toml, table_choice,
    table_integer, table_number, table_text,
)  # fmt: skip
from .ride import (
    MAX_SAVES, ROAD_TYPES, RunConfig, build_profile, build_road, build_scenario, build_solver,
    build_vehicle, is_two_track, load_config, parse_config, single_ride_run, vehicle_parameters,
)  # fmt: skip
