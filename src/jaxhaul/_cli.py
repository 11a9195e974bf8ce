"""The `jaxhaul` command line: parse, validate, delegate."""

import argparse
import contextlib
import importlib.metadata
import json
import os
import sys
from pathlib import Path

from ._analysis.bench_cli import add_bench_parser
from ._analysis.bound_cli import add_bound_parser
from ._analysis.calibrate_cli import add_calibrate_parser
from ._analysis.lipschitz_cli import add_lipschitz_parser
from ._analysis.tune_cli import add_tune_parser
from ._fleet.stop_cli import add_stop_parser
from ._fleet.ramp_cli import add_ramp_parser
from ._fleet.turn_cli import add_turn_parser
from ._rail.stability_cli import add_stability_parser
from ._rail.traction_cli import add_traction_parser
from ._sweep.cli import add_sweep_parser


def _cmd_list(args) -> int:
    from ._models import MODELS, parameter_defaults
    from .presets import load_preset, preset_names

    print("Models (parameter defaults in SI; see docs/models.md):")
    for name, cls in MODELS.items():
        v = cls()
        print(f"\n  {name}  ({cls.__name__})")
        print(f"    coordinates: {', '.join(v.coordinate_names)}")
        print(f"    tires:       {', '.join(v.tire_names)}")
        params = ", ".join(f"{k}={val:g}" for k, val in parameter_defaults(cls).items())
        print(f"    parameters:  {params}")
    from ._config import ROAD_TYPES

    print("\nRoad types ([road] type; grade = rise over run, track = both | left | right):")
    for name, text in ROAD_TYPES.items():
        print(f"  {name:10s} {text}")
    print("\nPresets:")
    for name in preset_names():
        preset = load_preset(name)
        print(f"  {name:28s} {preset['model']:20s} {preset.get('description', '')}")
    from ._fleet import fleet_listing
    from ._fleet.turn_cli import fleet_model_listing

    print("\nUnderground fleet presets (seed 003 Tables 1-7 in SI; operating weight, gross power, "
          "weight basis assumed, flags; derived values: docs/underground_fleet.md):")  # fmt: skip
    print("\n".join(fleet_listing()))
    print("\nUnderground models (jaxhaul turn, with [vehicle] model or a preset; "
          "docs/underground_handling.md):")  # fmt: skip
    for line in fleet_model_listing():
        print(line)
    from ._rail.rail_models import RAIL_MODELS, model_parameters, rail_model_class
    from ._rail.traction_cli import TRACTION_MODELS

    print("\nRail models (jaxhaul stability and simulate; docs/rail.md, "
          "docs/general_vehicle.md):")  # fmt: skip
    for name, text in RAIL_MODELS.items():
        cls = rail_model_class(name)
        v = cls()
        params = ", ".join(f"{k}={float(getattr(v, k)):g}" for k in model_parameters(cls))
        names = v.coordinate_names
        shown = ", ".join(names) if len(names) <= 12 else f"{', '.join(names[:8])}, ... " \
            f"({len(names)} in all)"  # fmt: skip
        print(f"\n  {name}  ({cls.__name__}): {text}\n    coordinates: {shown}"
              f"\n    parameters:  {params}")
    print("\nTraction models (jaxhaul traction; docs/rail_traction.md): "
          + ", ".join(TRACTION_MODELS))
    return 0


def _cmd_simulate(args) -> int:
    from ._config import load_config, read_toml
    from ._rail.simulate_cli import is_rail_config
    from ._run import run_config
    from ._simulate.dataset import write_dataset

    if is_rail_config(read_toml(args.config)):
        return _cmd_simulate_rail(args)
    config = load_config(args.config)
    if "sweep" in config.raw:
        print("note: the config has a [sweep] table; `jaxhaul simulate` runs the base design "
              "only (use `jaxhaul sweep` for the family)", file=sys.stderr)  # fmt: skip
    ds = run_config(config)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_dataset(ds, out)
    failed = int((ds.status != 0).sum())
    n = 1 if config.n_designs is None else config.n_designs
    print(f"wrote {out}: {config.model}, {n} design(s), {ds.sizes['time']} samples, "
          f"{failed} failed")  # fmt: skip
    print(_metric_summary(ds))
    if failed and config.n_designs is None:
        print(f"run failed: {ds.reason.item()}", file=sys.stderr)
    if args.plot:
        from . import plotting

        paths = plotting.plot_run(ds, Path(args.plot))
        print(f"wrote {len(paths)} plots to {args.plot}")
    return 0 if failed == 0 else 3


def _metric_summary(ds) -> str:
    """The run's ride metrics, one per line with its unit (a batch: the range over its designs
    that ran); what a quick look needs without opening the file."""
    import numpy as np

    from ._analysis.metrics import METRIC_UNITS

    ok = ds.status.values.reshape(-1) == 0
    lines = ["ride metrics" + ("" if "design" not in ds.dims else
                               f" (range over the {int(ok.sum())} designs that ran)") + ":"]
    for name, unit in METRIC_UNITS.items():
        if name not in ds or set(ds[name].dims) - {"design"}:
            continue  # absent, or per tire / per element: in the file
        values = np.asarray(ds[name].values, dtype=float).reshape(-1)[ok]
        values = values[np.isfinite(values)]
        if values.size == 0:
            text = "-"
        elif values.size == 1 or values.min() == values.max():
            text = f"{values[0]:.6g}"
        else:
            text = f"{values.min():.6g} .. {values.max():.6g}"
        lines.append(f"  {name:28s} {text} {'' if unit == '1' else unit}".rstrip())
    return "\n".join(lines)


def _cmd_simulate_rail(args) -> int:
    from ._rail.simulate_cli import run_rail_simulation
    from ._simulate.dataset import write_dataset

    ds = run_rail_simulation(args.config)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_dataset(ds, out)
    failed = int((ds.status != 0).sum())
    n = ds.sizes.get("design", 1)
    print(f"wrote {out}: {ds.attrs['model']} ({ds.attrs['submodel']}, {ds.sizes['coordinate']} "
          f"coordinates), {n} design(s), {ds.sizes['time']} samples, {failed} failed")
    if failed and "design" not in ds.dims:
        print(f"run failed: {ds.reason.item()}", file=sys.stderr)
    if args.plot:
        from .plotting import plot_rail_run

        paths = plot_rail_run(ds, Path(args.plot))
        print(f"wrote {len(paths)} plots to {args.plot}")
    return 0 if failed == 0 else 3


def _cmd_modes(args) -> int:
    from ._analysis.modes import format_modes_table, ride_modes
    from ._config import ConfigError, load_config
    from ._models import CAR_MODELS

    config = load_config(args.config)
    if config.n_designs is not None:
        raise ConfigError(
            "[vehicle.params] lists several designs; `jaxhaul modes` analyses one design "
            "(give single values, or use `jaxhaul sweep`)"
        )
    if config.model in CAR_MODELS:
        raise ConfigError(
            f"[vehicle] model {config.model!r}: `jaxhaul modes` linearizes ride models; the "
            f"car's constrained linearization is not built yet (simulate and sweep run it)"
        )
    result = ride_modes(config.vehicle, config.road, config.scenario)
    if args.json:
        print(json.dumps(result.report()))
        for note in result.equilibrium.notes:
            print(f"note: {note}", file=sys.stderr)
    else:
        print(format_modes_table(result.report(), result.equilibrium.notes,
                                 result.coordinate_units))  # fmt: skip
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="jaxhaul", description="Differentiable, batched vehicle dynamics in JAX."
    )
    parser.add_argument("--version", action="version",
                        version=f"jaxhaul {importlib.metadata.version('jaxhaul')}")  # fmt: skip
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="the vehicles and presets").set_defaults(func=_cmd_list)
    sim = sub.add_parser("simulate", help="one run (or a batch) from a TOML config")
    sim.add_argument("config", help="CONFIG.toml")
    sim.add_argument("--out", required=True, help="RESULT.nc (netCDF, xarray Dataset)")
    sim.add_argument("--plot", metavar="DIR", help="write time-history plots to DIR")
    sim.set_defaults(func=_cmd_simulate)
    modes = sub.add_parser("modes", help="natural frequencies, damping and mode labels")
    modes.add_argument("config", help="CONFIG.toml")
    modes.add_argument("--json", action="store_true", help="print the contract's JSON object")
    modes.set_defaults(func=_cmd_modes)
    add_sweep_parser(sub)
    add_bench_parser(sub)
    add_lipschitz_parser(sub)
    add_bound_parser(sub)
    add_tune_parser(sub)
    add_calibrate_parser(sub)
    add_stop_parser(sub)
    add_turn_parser(sub)
    add_ramp_parser(sub)
    add_stability_parser(sub)
    add_traction_parser(sub)
    return parser


@contextlib.contextmanager
def _cli_runtime(nan_checks: bool):
    """JAX's persistent compilation cache for CLI runs, restored afterwards (main() may be
    called in-process, as tests do).

    A second run of a config then skips XLA compilation. Location: $JAXHAUL_CACHE_DIR, default
    ~/.cache/jaxhaul/jax; JAXHAUL_CACHE_DIR="" turns it off. Programs with host callbacks never
    enter the cache, and equinox's runtime checks (diffrax's SaveAt checks) are callbacks: CLI
    runs use throw=False and report failures as data, so with `nan_checks` those checks return
    NaN instead (flagged as non-finite), unless EQX_ON_ERROR is set. Only for a whole process
    (the console script): equinox caches traces made in that mode, so an in-process call would
    leak it into later library calls.
    """
    import equinox._errors
    import jax

    cache = os.environ.get("JAXHAUL_CACHE_DIR", os.path.join("~", ".cache", "jaxhaul", "jax"))
    saved = (jax.config.jax_compilation_cache_dir,
             jax.config.jax_persistent_cache_min_compile_time_secs,
             equinox._errors.EQX_ON_ERROR)  # fmt: skip
    if cache:
        jax.config.update("jax_compilation_cache_dir", os.path.expanduser(cache))
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
        _reset_cache()  # importing jaxhaul compiled small ops, which fixed "no cache": re-decide
    if nan_checks and "EQX_ON_ERROR" not in os.environ:
        equinox._errors.EQX_ON_ERROR = "nan"
    try:
        yield
    finally:
        jax.config.update("jax_compilation_cache_dir", saved[0])
        jax.config.update("jax_persistent_cache_min_compile_time_secs", saved[1])
        equinox._errors.EQX_ON_ERROR = saved[2]
        if cache:
            _reset_cache()


def _reset_cache() -> None:
    try:
        from jax._src import compilation_cache

        compilation_cache.reset_cache()
    except (ImportError, AttributeError):  # a JAX without it: the cache may stay off
        pass


def main(argv: list[str] | None = None, *, process: bool | None = None) -> int:
    """Run a command; `argv` None: the process's own arguments (the console script).

    `process` (default: `argv is None`) says that this call owns the process, which lets the
    CLI switch equinox's runtime checks to NaN for the compilation cache (`_cli_runtime`).
    """
    args = build_parser().parse_args(argv)
    process = argv is None if process is None else process
    from ._analysis.loads import EquilibriumError
    from ._config import ConfigError

    try:
        with _cli_runtime(nan_checks=process):
            return args.func(args)
    except ConfigError as e:
        print(f"config error: {e}", file=sys.stderr)
        return 2
    except EquilibriumError as e:
        print(f"equilibrium error: {e}", file=sys.stderr)
        return 4
    except KeyboardInterrupt:
        resume = f"; run the same command to resume from {args.out}" if args.command == "sweep" else ""
        print(f"interrupted{resume}", file=sys.stderr)
        return 130
    except Exception as e:  # an unexpected failure: one line, the traceback on request
        if os.environ.get("JAXHAUL_DEBUG"):
            raise
        print(f"error: {type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}\n"
              "(set JAXHAUL_DEBUG=1 for the traceback)", file=sys.stderr)  # fmt: skip
        return 1


if __name__ == "__main__":
    sys.exit(main())
