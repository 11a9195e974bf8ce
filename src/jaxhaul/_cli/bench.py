"""`jaxhaul bench`: arguments, table and output (the study: `jaxhaul._config.bench`)."""

import json
import sys
from pathlib import Path

from .._config.bench import load_bench_config, run_bench_config
from .._simulate.status import status_reason
from .report import study_dataset, write_results


def format_bench_table(report: dict) -> str:
    lines = [f"bench: support amplitude {report['amplitude_m'] * 1e3:g} mm, static tire force "
             f"{report['static_tire_force']:.1f} N, settled {report['settle_s']:.2f} s",
             "", "  f [Hz]   min F/F0   separated   R>R0   body acc amp [m/s2]   body disp amp [mm]"]  # fmt: skip
    for i, f in enumerate(report["frequencies_hz"]):
        if report["status"][i] != 0:
            lines.append(f"  {f:7.3f}   failed: {status_reason(report['status'][i])}")
            continue
        lines.append(
            f"  {f:7.3f}   {report['min_force_ratio'][i]:8.3f}   "
            f"{report['separated_fraction'][i]:9.3f}   {report['separated_fraction_r0'][i]:5.3f}   "
            f"{report['body_acc_amplitude'][i]:19.3f}   {report['body_disp_amplitude'][i] * 1e3:18.2f}"
        )
    onset = report["onset_hz"]
    lines += ["", "separation onset: " + ("none in the range" if onset is None
                                          else f"{onset:.4f} Hz")]  # fmt: skip
    return "\n".join(lines)


def cmd_bench(args) -> int:
    config = load_bench_config(args.config)
    result = run_bench_config(config)
    report = result.report()
    if args.json:
        print(json.dumps(report))
    else:
        print(format_bench_table(report))
    if args.out:
        write_results(report, Path(args.out), study_dataset("bench", "quarter-bench"))
    for note in result.notes:
        print(f"note: {note}", file=sys.stderr)
    if args.plot:
        from ..plotting import plot_bench

        paths = plot_bench(result, Path(args.plot))
        print(f"wrote {len(paths)} plots to {args.plot}", file=sys.stderr)
    return 0


def add_bench_parser(subparsers):
    parser = subparsers.add_parser(
        "bench", help="the seed-002 bench stand: wheel separation over a frequency sweep"
    )
    parser.add_argument("config", help="CONFIG.toml (model = \"quarter-bench\")")
    parser.add_argument("--json", action="store_true", help="print the contract's JSON object")
    parser.add_argument("--out", metavar="RESULT.json|RESULT.nc",
                        help="also write the results: JSON, or netCDF (.nc) over frequency")
    parser.add_argument("--plot", metavar="DIR", help="write the bench figures to DIR")
    parser.set_defaults(func=cmd_bench)
    return parser
