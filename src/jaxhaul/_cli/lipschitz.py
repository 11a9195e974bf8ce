"""`jaxhaul lipschitz`: arguments, table and output (the study: `jaxhaul._config.lipschitz`)."""

import sys
from pathlib import Path

from .._config.lipschitz import load_lipschitz_config, run_lipschitz_config
from .report import emit_report, stage, study_dataset


def _fmt(v):
    return "none claimed" if v is None else f"{v:.6g}"


def format_lipschitz_table(report: dict) -> str:
    lines = [f"Lipschitz constants of x' = F(t, x; p), induced {report['norm']}-norm, "
             f"{report['samples']} samples, t in [0, {report['time_box'][1]:g}] s", ""]  # fmt: skip
    for label, key in (("L_x [1/s]", "state"), ("L_p (parameters)", "parameters")):
        r = report[key]
        lines.append(f"  {label:18s} lower {_fmt(r['lower'])}   upper {_fmt(r['upper'])}")
        lines.append(f"  {'':18s} {r['method']}")
    lines += ["", "state box:"]
    for n, b in report["state_box"].items():
        tag = "  (default)" if b["default"] else ""
        lines.append(f"  {n:12s} [{b['lo']:.6g}, {b['hi']:.6g}]{tag}")
    if report["param_box"]:
        lines += ["parameter box:"] + [f"  {k:12s} [{a:.6g}, {b:.6g}]"
                                       for k, (a, b) in report["param_box"].items()]  # fmt: skip
    if report["terms"]:
        lines += ["", "share of ||dF/dx|| at its maximiser:"]
        lines += [f"  {e:28s} {s:6.3f}" for e, s in report["terms"].items()]
    return "\n".join(lines)


def cmd_lipschitz(args) -> int:
    config = load_lipschitz_config(args.config)
    with stage("lipschitz", f"{config.samples} samples of the Jacobians, "
                            f"{config.ascent_steps} ascent steps", args.quiet):  # fmt: skip
        result = run_lipschitz_config(config)
    report = result.report()
    emit_report(report, args, ".lipschitz.json", format_lipschitz_table,
                dataset=study_dataset("lipschitz", config.model))
    for note in result.notes:
        print(f"note: {note}", file=sys.stderr)
    if args.plot:
        from ..plotting import plot_lipschitz

        paths = plot_lipschitz(result, Path(args.plot))
        print(f"wrote {len(paths)} plot(s) to {args.plot}", file=sys.stderr)
    return 0


def add_lipschitz_parser(subparsers):
    parser = subparsers.add_parser(
        "lipschitz", help="Lipschitz constants of the normal form over a box of states and designs"
    )
    parser.add_argument("config", help="CONFIG.toml with a [lipschitz] table")
    parser.add_argument("--json", action="store_true", help="print the contract's JSON object")
    parser.add_argument("--out", metavar="RESULT.json|RESULT.nc",
                        help="JSON (default CONFIG.lipschitz.json) or netCDF (.nc)")
    parser.add_argument("--plot", metavar="DIR", help="write the norm histograms and term shares")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    parser.set_defaults(func=cmd_lipschitz)
    return parser
