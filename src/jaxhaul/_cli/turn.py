"""`jaxhaul turn`: arguments, table and output (the study: `jaxhaul._config.turn`)."""

from .._config.turn import load_turn_config, run_turn_config
from .report import add_family_parser, emit_family_report, stage


def format_turn_table(report: dict) -> str:
    mem = report["members"]
    angle = "steer_deg" if report["model"] == "rigid-vehicle" else "articulation_deg"
    lines = [f"  {'preset':32s} load    v [m/s] {angle[:5]:>6s}  R_front  R_rear  offtrack  "
             f"swept [m]  K [deg/g]"]  # fmt: skip

    def num(x, fmt):
        return format(x, fmt) if isinstance(x, float | int) and x is not None else "    -"

    for i, name in enumerate(mem["preset"]):
        if report["status"][i] != 0:
            lines.append(f"  {name or report['model']:32s} {mem['load'][i]:7s} "
                         f"{mem['speed'][i]:7.3f} {mem[angle][i]:6.1f}  {report['reason'][i]}")
            continue
        swept = report.get("swept_width_m", [None] * len(mem["preset"]))[i]
        k = report.get("understeer_gradient_deg_per_g", [None] * len(mem["preset"]))[i]
        lines.append(f"  {name or report['model']:32s} {mem['load'][i]:7s} {mem['speed'][i]:7.3f} "
                     f"{mem[angle][i]:6.1f}  {report['front_axle_radius_m'][i]:7.3f} "
                     f"{report['rear_axle_radius_m'][i]:7.3f}  "
                     f"{report['offtracking_m'][i]:8.4f}  {num(swept, '9.3f')}  "
                     f"{num(k, '9.3f')}")  # fmt: skip
    return "\n".join(lines)


def cmd_turn(args) -> int:
    from ..plotting import plot_turn

    config = load_turn_config(args.config)
    with stage("turn", f"{len(config.members)} member(s)", args.quiet):
        report = run_turn_config(config)
    emit_family_report(args, report, len(config.members), format_turn_table, plot_turn)
    return 0 if all(s == 0 for s in report["status"]) else 3


def add_turn_parser(subparsers):
    return add_family_parser(
        subparsers, "turn", cmd_turn,
        help="steady turning radii, off-tracking, understeer and swept path of the rigid and "
        "articulated vehicles",
        config="[vehicle], [scenario] speed and steer_deg or articulation_deg",
        plot="radii and off-tracking against the steering input; swept paths")  # fmt: skip
