"""`jaxhaul calibrate`: arguments, table and output (the study: `jaxhaul._config.calibrate`)."""

import math
import sys

from .._config.calibrate import load_calibrate_config, run_calibrate_config
from .report import emit_report, stage, study_dataset


def format_calibrate_table(report: dict) -> str:
    lines = [f"calibration: {len(report['params'])} parameter(s) from "
             f"{', '.join(report['outputs'])} ({report['n_residuals']} residuals)", "",
             f"  {'parameter':14s} {'initial':>13s} {'estimate':>13s} {'std error':>11s}"]  # fmt: skip

    def f(v, w):
        return f"{'n/a':>{w}s}" if v is None else f"{v:{w}.6g}"

    for p in report["params"]:
        space = " (log)" if report["log_space"][p] else ""
        lines.append(f"  {p:14s} {f(report['initial'][p], 13)} {f(report['estimates'][p], 13)} "
                     f"{f(report['std_errors'][p], 11)}{space}")  # fmt: skip
    if len(report["params"]) > 1:
        lines += ["", "correlation:"]
        for p, row in zip(report["params"], report["correlation"]):
            lines.append(f"  {p:14s} " + " ".join(f(v, 8) for v in row))
    lines += ["", f"cond(scaled JᵀJ) {f(report['condition_number'], 0)}   cost {f(report['cost'], 0)}"
              f"   s² {f(report['residual_variance'], 0)}   LM steps {report['num_steps']}"
              f"{'' if report['converged'] else ' (not converged)'}",
              f"optimality max |cos(residuals, J column)| {f(report['stationarity'], 0)} "
              f"(0 at a least-squares optimum)"]  # fmt: skip
    lines += [f"rms residual {o}: {f(v, 0)} (σ {f(report['noise'][o], 0)}, "
              f"{report['noise_source'][o]})" for o, v in report["rms_residual"].items()]  # fmt: skip
    return "\n".join(lines)


def cmd_calibrate(args) -> int:
    config = load_calibrate_config(args.config, args.data)
    what = (f"fitting {', '.join(config.params)} to {config.data.size} samples "
            f"(Levenberg-Marquardt, at most {config.max_steps} steps)")
    with stage("calibrate", what, args.quiet):
        result = run_calibrate_config(config)
    report = result.report()
    emit_report(report, args, ".calibrate.json", format_calibrate_table,
                dataset=study_dataset("calibrate", config.model))
    for w in result.warnings:
        print(f"warning: {w}", file=sys.stderr)
    if args.plot:
        from ..plotting import plot_calibration

        from .._analysis.calibrate import TIME_SHIFT, output_unit
        from .._models import described

        cls = type(config.vehicle)
        units = {o: output_unit(cls, o) for o in config.outputs}
        units |= {p: "s" if p == TIME_SHIFT else described(cls, p)["unit"]
                  for p in config.params}  # fmt: skip
        paths = plot_calibration(result, args.plot, units)
        print(f"wrote {len(paths)} plots to {args.plot}", file=sys.stderr if args.json else sys.stdout)
    return 0 if result.status == 0 and math.isfinite(report["cost"] or math.nan) else 3


def add_calibrate_parser(subparsers):
    parser = subparsers.add_parser(
        "calibrate", help="fit vehicle parameters to measured time series (least squares)"
    )
    parser.add_argument("config", help="CONFIG.toml with a [calibrate] table")
    parser.add_argument("data", help="DATA.csv: a time column [s] and output columns")
    parser.add_argument("--json", action="store_true", help="print the results as one JSON object")
    parser.add_argument("--out", metavar="RESULT.json|RESULT.nc",
                        help="JSON (default CONFIG.calibrate.json) or netCDF (.nc)")
    parser.add_argument("--plot", metavar="DIR", help="write fit and residual plots to DIR")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    parser.set_defaults(func=cmd_calibrate)
    return parser
