"""The `jaxhaul` command line: parse, validate, delegate."""

import argparse
import contextlib
import importlib.metadata
import os
import sys

from .bench import add_bench_parser
from .bound import add_bound_parser
from .calibrate import add_calibrate_parser
from .lipschitz import add_lipschitz_parser
from .listing import cmd_list
from .modes import cmd_modes
from .ramp import add_ramp_parser
from .simulate import cmd_simulate
from .stability import add_stability_parser
from .stop import add_stop_parser
from .sweep import add_sweep_parser
from .traction import add_traction_parser
from .tune import add_tune_parser
from .turn import add_turn_parser



def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="jaxhaul", description="Differentiable, batched vehicle dynamics in JAX."
    )
    parser.add_argument("--version", action="version",
                        version=f"jaxhaul {importlib.metadata.version('jaxhaul')}")  # fmt: skip
    sub = parser.add_subparsers(dest="command", required=True)
    listing = sub.add_parser("list", help="the vehicles and presets")
    listing.add_argument("--json", action="store_true",
                         help="one JSON object: every model with its commands and parameters "
                              "(unit, description, default)")  # fmt: skip
    listing.set_defaults(func=cmd_list)
    sim = sub.add_parser("simulate", help="one run (or a batch) from a TOML config")
    sim.add_argument("config", help="CONFIG.toml")
    sim.add_argument("--out", required=True, help="RESULT.nc (netCDF, xarray Dataset)")
    sim.add_argument("--plot", metavar="DIR", help="write time-history plots to DIR")
    sim.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sim.set_defaults(func=cmd_simulate)
    modes = sub.add_parser("modes", help="natural frequencies, damping and mode labels")
    modes.add_argument("config", help="CONFIG.toml")
    modes.add_argument("--json", action="store_true", help="print the contract's JSON object")
    modes.add_argument("--out", metavar="RESULT.json|RESULT.nc",
                       help="also write the results: JSON, or netCDF (.nc) over mode")
    modes.set_defaults(func=cmd_modes)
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
    parser = build_parser()
    args = parser.parse_args(argv)
    process = argv is None if process is None else process
    from .._analysis.loads import EquilibriumError
    from .._config import ConfigError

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
