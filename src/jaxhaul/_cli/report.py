"""How commands print and write their reports: the JSON object, a table, a results file."""

import contextlib
import json
import sys
import time
from pathlib import Path


def emit_report(report: dict, args, suffix: str, table, dataset=None) -> Path:
    """Write `report` to the results file (`args.out`, default CONFIG`suffix` beside the config:
    JSON; RESULT.nc: netCDF, `dataset(report)`) and print it: the JSON object with `--json`,
    else `table(report)` and the file's path."""
    out = Path(args.out) if args.out else Path(args.config).with_suffix(suffix)
    write_results(report, out, dataset)
    if args.json:
        print(json.dumps(report))
    else:
        print(table(report))
        print(f"wrote {out}")
    return out


def study_dataset(command: str, model: str):
    """The netCDF form of a study's report (`tune`, `calibrate`, `bound`, `lipschitz`,
    `modes`, `bench`), for `write_results`: the vehicle class of `model` gives the units."""

    def dataset(report: dict):
        from .._models import resolve_model
        from .._simulate.study_dataset import STUDY_DATASETS

        return STUDY_DATASETS[command](report, resolve_model(model))

    return dataset


def write_results(report: dict, out: Path, dataset) -> None:
    """`report` to `out`: netCDF (`dataset(report)`, an xarray Dataset) for a `.nc` name, else
    JSON."""
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix == ".nc":
        from .._simulate.dataset import write_dataset

        write_dataset(dataset(report), out)
    else:
        out.write_text(json.dumps(report, indent=1))


@contextlib.contextmanager
def stage(command: str, what: str, quiet: bool = False):
    """Say on stderr what a command is doing and, when it is done, how long it took (long work
    is never silent; stdout keeps the report). `quiet`: nothing."""
    if not quiet:
        print(f"{command}: {what} (the first run compiles) ...", file=sys.stderr, flush=True)
    start = time.perf_counter()
    yield
    if not quiet:
        print(f"{command}: done in {time.perf_counter() - start:.1f} s", file=sys.stderr)


def single_member(report: dict) -> dict:
    """A one-member report with scalars instead of one-element lists."""
    return {k: (v[0] if isinstance(v, list) and len(v) == 1 else
                single_member(v) if isinstance(v, dict) and k == "members" else v)
            for k, v in report.items()}  # fmt: skip


def emit_family_report(args, report: dict, n_members: int, table, plot) -> None:
    """The family commands' output: the JSON object (`--json`; one member: scalars) or
    `table(report)`, the results file (`--out`: RESULT.nc, netCDF with the family as a dim,
    `family_dataset`; else JSON), and the figures (`--plot DIR`, `plot(report, DIR)` returning
    the paths written)."""
    shown = single_member(report) if n_members == 1 else report
    print(json.dumps(shown) if args.json else table(report))
    if args.out:
        from .._simulate.report_dataset import family_dataset

        write_results(shown, Path(args.out), lambda _: family_dataset(report))
    if args.plot:
        paths = plot(report, Path(args.plot))
        print(f"wrote {len(paths)} plots to {args.plot}", file=sys.stderr)


def add_family_parser(subparsers, name: str, func, *, help: str, config: str, plot: str):
    """The parser of a family command: `jaxhaul NAME CONFIG.toml [--json] [--out RESULT.json|nc]
    [--plot DIR]` (`config`, `plot`: what the config holds and what the figures show)."""
    parser = subparsers.add_parser(name, help=help)
    parser.add_argument("config", help=f"CONFIG.toml ({config})")
    parser.add_argument("--json", action="store_true", help="print the contract's JSON object")
    parser.add_argument("--out", metavar="RESULT.json|RESULT.nc",
                        help="also write the results: JSON, or netCDF (.nc) with the family "
                             "as a dim")  # fmt: skip
    parser.add_argument("--plot", metavar="DIR", help=plot)
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    parser.set_defaults(func=func)
    return parser
