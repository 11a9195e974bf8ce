"""`jaxhaul tune`: arguments, table and output (the study: `jaxhaul._config.tune`)."""

import sys
from pathlib import Path

from .._config.tune import load_tune_config, run_tune_config, tune_response_runs
from .report import emit_report


def format_tune_table(report: dict) -> str:
    obj = report["objective"]
    b, t = report["baseline"], report["tuned"]
    fmt = lambda v: "n/a" if v is None else f"{v:.6g}"  # noqa: E731
    lines = [f"tuning {', '.join(report['params'])}: {report['aggregate']} {obj} over "
             f"{len(b['members'])} member(s), best at iteration {report['best_iteration']}", ""]
    lines.append(f"  {'':10s} {'objective':>12s}  feasible  design")
    for name, side in (("baseline", b), ("tuned", t)):
        design = ", ".join(f"{k}={v:.6g}" for k, v in side["design"].items())
        lines.append(f"  {name:10s} {fmt(side['objective']):>12s}  {str(side['feasible']):8s}  {design}")
    if report["improvement"] is not None:
        lines.append(f"  improvement {100 * report['improvement']:.2f} %")
    if report["held_out"]:
        hb, ht = report["held_out"]["baseline"], report["held_out"]["tuned"]
        lines += ["", f"held out ({len(hb['members'])} member(s)): baseline {fmt(hb['objective'])}"
                      f" -> tuned {fmt(ht['objective'])} (feasible: {hb['feasible']} -> "
                      f"{ht['feasible']})"]  # fmt: skip
    return "\n".join(lines)


def cmd_tune(args) -> int:
    config = load_tune_config(args.config)
    result = run_tune_config(config)
    report = result.report()
    emit_report(report, args, ".tune.json", format_tune_table)
    if args.plot:
        from ..plotting import plot_tune, plot_tune_response

        paths = plot_tune(report, Path(args.plot))
        paths.append(plot_tune_response(tune_response_runs(config.problem, report), Path(args.plot)))
        print(f"wrote {len(paths)} plots to {args.plot}", file=sys.stderr if args.json else sys.stdout)
    if report["tuned"]["objective"] is None:
        return 3
    return 0


def add_tune_parser(subparsers):
    parser = subparsers.add_parser(
        "tune", help="gradient-based tuning of design parameters over a family of members"
    )
    parser.add_argument("config", help="CONFIG.toml with a [tune] table")
    parser.add_argument("--json", action="store_true", help="print the results JSON object")
    parser.add_argument("--out", metavar="RESULT.json",
                        help="results file (default: CONFIG.tune.json beside the config)")  # fmt: skip
    parser.add_argument("--plot", metavar="DIR", help="write the history and per-member plots")
    parser.set_defaults(func=cmd_tune)
    return parser
