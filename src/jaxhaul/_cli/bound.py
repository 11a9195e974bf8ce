"""`jaxhaul bound`: arguments, table and output (the study: `jaxhaul._config.bound`)."""

import sys
from pathlib import Path

from .._config.bound import load_bound_config, run_bound_config
from .report import emit_report, study_dataset


def format_bound_table(report: dict) -> str:
    lines = [report["statement"], ""]
    lines.append(f"  sampled at the designs: [{report['sampled_min']:.6g}, "
                 f"{report['sampled_max']:.6g}] {report['units']}; largest gap {report['gap']:.4g}")
    if report["adaptive"]:
        a = report["adaptive"]
        lines.append(f"  adaptive: {a['added']} design(s) added, gap "
                     + " -> ".join(f"{g:.4g}" for g in a["gap_history"]))
    c = report["check"]
    if c is not None:
        lines.append(f"  independent points: range [{c['min']:.6g}, {c['max']:.6g}], "
                     f"{c['violations']} outside the bound")
    return "\n".join(lines)


def cmd_bound(args) -> int:
    config = load_bound_config(args.config)
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        print("bound: the first designs compile the metric and its gradient", file=sys.stderr)
        bar = tqdm(total=config.designs + config.budget + config.check, unit="design",
                   desc="bound", file=sys.stderr)  # fmt: skip
    try:
        report = run_bound_config(config, progress=None if bar is None else bar.update)
    finally:
        if bar is not None:
            bar.close()
    emit_report(report, args, ".bound.json", format_bound_table,
                dataset=study_dataset("bound", config.model))
    if args.plot:
        from ..plotting import plot_bound

        paths = plot_bound(report, Path(args.plot))
        print(f"wrote {len(paths)} plot(s) to {args.plot}",
              file=sys.stderr if args.json else sys.stdout)  # fmt: skip
    return 0 if report["finite"] else 3


def add_bound_parser(subparsers):
    parser = subparsers.add_parser(
        "bound", help="bound a ride metric over a box of designs from N computed designs"
    )
    parser.add_argument("config", help="CONFIG.toml with a [bound] table")
    parser.add_argument("--json", action="store_true", help="print the results JSON object")
    parser.add_argument("--out", metavar="RESULT.json|RESULT.nc",
                        help="JSON (default CONFIG.bound.json) or netCDF (.nc)")
    parser.add_argument("--plot", metavar="DIR", help="write the check and adaptive-gap plots")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=cmd_bound)
    return parser
