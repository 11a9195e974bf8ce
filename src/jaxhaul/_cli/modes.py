"""`jaxhaul modes CONFIG.toml [--json] [--out RESULT.json|nc]`: natural frequencies, damping
and mode labels."""

import json
import sys


def cmd_modes(args) -> int:
    from .._analysis.modes import format_modes_table, ride_modes
    from .._config import ConfigError, load_config
    from .._config.ride import check_model_runs

    config = load_config(args.config)
    if config.n_designs is not None:
        raise ConfigError(
            "[vehicle.params] lists several designs; `jaxhaul modes` analyses one design "
            "(give single values, or use `jaxhaul sweep`)"
        )
    check_model_runs(config.model, "modes")
    result = ride_modes(config.vehicle, config.road, config.scenario)
    if args.out:
        from pathlib import Path

        from .report import study_dataset, write_results

        write_results(result.report(), Path(args.out), study_dataset("modes", config.model))
    if args.json:
        print(json.dumps(result.report()))
        for note in result.equilibrium.notes:
            print(f"note: {note}", file=sys.stderr)
    else:
        print(format_modes_table(result.report(), result.equilibrium.notes,
                                 result.coordinate_units))  # fmt: skip
    return 0
