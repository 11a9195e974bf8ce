"""`jaxhaul tune`: arguments, table and output (the study: `jaxhaul._config.tune`)."""

import sys
from pathlib import Path

from .._config.tune import load_tune_config, member_units, run_tune_config, tune_response_runs
from .._models import resolve_model
from .report import emit_report, study_dataset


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
    lines += convergence_notes(report)
    if report["held_out"]:
        hb, ht = report["held_out"]["baseline"], report["held_out"]["tuned"]
        lines += ["", f"held out ({len(hb['members'])} member(s)): baseline {fmt(hb['objective'])}"
                      f" -> tuned {fmt(ht['objective'])} (feasible: {hb['feasible']} -> "
                      f"{ht['feasible']})"]  # fmt: skip
    return "\n".join(lines)


def convergence_notes(report: dict) -> list[str]:
    """What the loss history says about convergence: a best iterate at the last iteration, the
    loss still falling, means that more iterations may lower it."""
    losses = [v for v in report["loss_history"] if v is not None]
    last = len(report["loss_history"]) - 1
    if last < 1 or report["best_iteration"] != last or len(losses) < 2:
        return []
    change = (losses[-1] - losses[-2]) / abs(losses[-2]) if losses[-2] else float("nan")
    return [f"  not converged: the best design is the last iterate ({last}), and the last step "
            f"changed the loss by {100 * change:+.3g} %; more [tune] iterations (or a larger "
            f"learning_rate) may lower it"]  # fmt: skip


def _progress(iterations: int, quiet: bool):
    """A progress bar over the tune's evaluations on stderr (the first compiles), or None."""
    if quiet:
        return None
    from tqdm import tqdm

    print(f"tune: {iterations} iterations; the first evaluation compiles the loss and its "
          f"gradient", file=sys.stderr)  # fmt: skip
    return tqdm(total=iterations + 1, unit="eval", desc="tune", file=sys.stderr)


def cmd_tune(args) -> int:
    config = load_tune_config(args.config)
    bar = _progress(config.iterations, args.quiet)

    def callback(i, loss, design):
        if bar is not None:
            bar.set_postfix(loss=f"{loss:.6g}", refresh=False)
            bar.update(1)

    try:
        result = run_tune_config(config, callback=callback)
    finally:
        if bar is not None:
            bar.close()
    report = result.report()
    emit_report(report, args, ".tune.json", format_tune_table,
                dataset=study_dataset("tune", config.model))
    if args.plot:
        from ..plotting import plot_tune, plot_tune_response

        rows = report["baseline"]["members"]
        units = member_units(resolve_model(config.model), rows[0]) if rows else {}
        paths = plot_tune(report, Path(args.plot), units)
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
    parser.add_argument("--out", metavar="RESULT.json|RESULT.nc",
                        help="JSON (default CONFIG.tune.json) or netCDF (.nc)")
    parser.add_argument("--plot", metavar="DIR", help="write the history and per-member plots")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=cmd_tune)
    return parser
