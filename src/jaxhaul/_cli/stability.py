"""`jaxhaul stability`: arguments, table and output (the study: `jaxhaul._config.stability`)."""

from .._config.stability import run_stability
from .report import add_family_parser, emit_family_report, stage


def format_stability_table(report: dict) -> str:
    crit = report["critical_speed_m_s"]
    lines = [f"  {'speed [m/s]':>11s}  {'max Re(lambda) [1/s]':>20s}"]
    lines += [f"  {v:11.3f}  {g:20.6g}" for v, g in
              zip(report["speeds_m_s"], report["max_real_part"], strict=True)]  # fmt: skip
    lines.append(f"  critical speed: {crit:.6g} m/s at {report['frequency_hz']:.4g} Hz"
                 if crit is not None else "  stable over the whole range")  # fmt: skip
    return "\n".join(lines)


def cmd_stability(args) -> int:
    from ..plotting import plot_stability

    with stage("stability", "eigenvalues over the speeds", args.quiet):
        report = run_stability(args.config)
    # one report over the speed grid, never squeezed to scalars (n_members != 1)
    emit_family_report(args, report, 0, format_stability_table, plot_stability)
    return 0


def add_stability_parser(subparsers):
    return add_family_parser(
        subparsers, "stability", cmd_stability,
        help="linear stability over speed and the critical (hunting) speed of a rail vehicle",
        config="[vehicle] model, [scenario] speeds",
        plot="largest real part against speed; root locus")  # fmt: skip
