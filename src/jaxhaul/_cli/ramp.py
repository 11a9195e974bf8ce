"""`jaxhaul ramp`: arguments, table and output (the study: `jaxhaul._config.ramp`)."""

from .._config.ramp import load_ramp_config, run_ramp_config
from .report import add_family_parser, emit_family_report, stage


def format_ramp_table(report: dict) -> str:
    mem = report["members"]
    lines = ["  preset                               load    grade   f_r   model [m/s] gear "
             " engine [rpm]  rule [m/s]"]  # fmt: skip
    for i, name in enumerate(mem["preset"]):
        v = report["ramp_speed_m_s"][i]
        rule = report["rule_ramp_speed_m_s"][i]
        if v is None:
            model = "   cannot climb            "
        else:
            model = (f"{v:11.3f} {report['gear'][i]:4d}  {report['engine_speed_rpm'][i]:12.0f}")
        rule_text = f"{rule:10.3f}" if rule is not None else "      none"
        lines.append(f"  {name:36s} {mem['load'][i]:7s} {mem['grade'][i]:6.3f} "
                     f"{mem['rolling_resistance'][i]:5.3f} {model}  {rule_text}")  # fmt: skip
    return "\n".join(lines)


def cmd_ramp(args) -> int:
    from ..plotting import plot_ramp

    config = load_ramp_config(args.config)
    with stage("ramp", f"{len(config.members)} member(s)", args.quiet):
        report = run_ramp_config(config)
    emit_family_report(args, report, len(config.members), format_ramp_table, plot_ramp)
    return 0 if all(report["can_climb"]) else 3


def add_ramp_parser(subparsers):
    return add_family_parser(
        subparsers, "ramp", cmd_ramp,
        help="steady full-throttle ramp speed of the underground fleet presets (engine, gears, "
        "rotating inertias)", config="[vehicle] preset, [road] grade, [powertrain]",
        plot="ramp speed vs grade, model and rule")  # fmt: skip
