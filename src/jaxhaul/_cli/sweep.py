"""`jaxhaul sweep CONFIG.toml --out RESULT.nc [--quiet] [--chunk-size N] [--restart]`.

`add_sweep_parser(subparsers)` adds the command to the `jaxhaul` parser (`python -m jaxhaul sweep`
runs it without the console script).
Exit status: 0 when the sweep completed (failed designs are data, counted in the summary),
2 for a config error (including a config change against an existing --out), 130 if interrupted
(run the same command again to resume).
"""

import argparse
import sys
from collections import Counter
from pathlib import Path

from .._simulate.status import INVALID_PARAMETERS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("config", help="CONFIG.toml with a [sweep] table")
    parser.add_argument("--out", required=True, help="RESULT.nc (netCDF; resumed if it exists)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    parser.add_argument("--chunk-size", type=int, default=None, metavar="N",
                        help="designs per compiled batch (default: sized to memory)")  # fmt: skip
    parser.add_argument("--restart", action="store_true",
                        help="start over: overwrite --out even if it holds another sweep")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a Dask scheduler (tcp://host:8786): chunks run on its workers")


def add_sweep_parser(subparsers) -> argparse.ArgumentParser:
    """Add `sweep` to the `jaxhaul` subcommands (`subparsers` from `add_subparsers`)."""
    parser = subparsers.add_parser("sweep", help="a design family from a [sweep] table")
    add_arguments(parser)
    parser.set_defaults(func=cmd_sweep)
    return parser


def cmd_sweep(args) -> int:
    """Run the sweep of `args.config` into `args.out`, resuming it if the file exists."""
    from .._config import read_toml
    from .._config.rail import is_rail_config
    from .._sweep.config import load_sweep
    from .._sweep.run import run_sweep

    raw = read_toml(args.config)
    if is_rail_config(raw):
        return _rail_family(args, raw)
    config = load_sweep(args.config)
    client = None
    if args.scheduler:
        from distributed import Client

        client = Client(args.scheduler)
    try:
        ds = run_sweep(config, args.out, chunk_size=args.chunk_size, progress=not args.quiet,
                       restart=args.restart, client=client)  # fmt: skip
    finally:
        if client is not None:
            client.close()
    with ds:
        status = ds["status"].values
        reasons = ds["reason"].values
    if not args.quiet:
        failed = Counter(_kind(int(s), str(r)) for s, r in zip(status, reasons) if s != 0)
        print(f"wrote {args.out}: {config.run.model}, {len(status)} designs "
              f"({config.spec.plan}), {sum(failed.values())} failed")  # fmt: skip
        for why, count in failed.most_common():
            print(f"  {count} x {why}", file=sys.stderr)
    return 0


def _rail_family(args, raw: dict) -> int:
    """A rail family ([sweep.params] on a rail config): its designs in one vmapped batch, the
    file `jaxhaul simulate` writes for it (no chunks, resume or cluster yet)."""
    from .._config import ConfigError
    from .._config.rail import run_rail_simulation
    from .._simulate.dataset import write_dataset

    if "sweep" not in raw:
        raise ConfigError("[sweep] table missing: a rail family is a [sweep.params] table of "
                          "ranges, e.g. k_pz = { range = [0.6e6, 2.4e6], points = 3 }")  # fmt: skip
    for flag, given in (("--chunk-size", args.chunk_size is not None),
                        ("--restart", args.restart), ("--scheduler", args.scheduler)):
        if given:
            raise ConfigError(f"{flag} is not available for rail families yet: they run as one "
                              "batch; leave it out")  # fmt: skip
    ds = run_rail_simulation(args.config)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    write_dataset(ds, args.out)
    status, reasons = ds["status"].values, ds["reason"].values
    if not args.quiet:
        failed = Counter(f"status {int(s)}: {r}" for s, r in zip(status, reasons) if s != 0)
        print(f"wrote {args.out}: {ds.attrs['model']} ({ds.attrs['submodel']}), "
              f"{len(status)} designs, {sum(failed.values())} failed")  # fmt: skip
        for why, count in failed.most_common():
            print(f"  {count} x {why}", file=sys.stderr)
    return 0


def _kind(status: int, reason: str) -> str:
    if status == INVALID_PARAMETERS:
        return "invalid parameters (the reason of each design names them)"
    return f"status {status}: {reason}"

