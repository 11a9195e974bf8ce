"""TOML configs into objects, one module per table or command (interface contract).

`ride`: the run tables ([vehicle], [road], [scenario], [solver]) and the validation helpers
every other config module uses; `family`: the lists and grids of the family commands; one
module per command's table (`stop`, `turn`, `ramp`, `bench`, `bound`, `calibrate`,
`lipschitz`, `tune`, `traction`, `stability`, `rail`), each parsing its table and running its
study (`run_X_config`), and `runs` for scripts. The command line (`jaxhaul._cli`) prints and
writes what these return; nothing here imports it.
"""

from .ride import (
    MAX_SAVES, ROAD_TYPES, ConfigError, RunConfig, _check_keys, _choice, _integer, _number,
    _text, build_profile, build_road, build_scenario, build_solver, build_vehicle,
    check_toml_integers, load_config, parse_config, read_toml, single_ride_run,
    vehicle_parameters,
)  # fmt: skip
