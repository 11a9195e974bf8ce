"""The `jaxhaul` command from Python: `main(argv)` runs a command as the console script does
(returns its exit status), and the tables the commands print, each from its report dict."""

from ._analysis.modes import format_modes_table as format_modes_table
from ._cli.bench import format_bench_table as format_bench_table
from ._cli.bound import format_bound_table as format_bound_table
from ._cli.calibrate import format_calibrate_table as format_calibrate_table
from ._cli.lipschitz import format_lipschitz_table as format_lipschitz_table
from ._cli.main import main as main
from ._cli.ramp import format_ramp_table as format_ramp_table
from ._cli.stability import format_stability_table as format_stability_table
from ._cli.stop import format_stop_table as format_stop_table
from ._cli.traction import format_traction_table as format_traction_table
from ._cli.tune import format_tune_table as format_tune_table
from ._cli.turn import format_turn_table as format_turn_table
