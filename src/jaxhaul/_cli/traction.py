"""`jaxhaul traction`: arguments, table and output (the study: `jaxhaul._config.traction`)."""

from .._config.traction import run_traction
from .report import add_family_parser, emit_family_report, stage


def format_traction_table(report: dict) -> str:
    has_motor = "motor_voltage_v" in report
    head = f"  {'speed [m/s]':>11s}  {'F [N]':>10s}  {'F_adh [N]':>10s}  {'F_pow [N]':>10s}"
    lines = [head + (f"  {'U [V]':>8s}" if has_motor else "")]
    for i, v in enumerate(report["speeds_m_s"]):
        row = (f"  {v:11.3f}  {report['tractive_force_n'][i]:10.1f}  "
               f"{report['adhesion_limit_n'][i]:10.1f}  {report['power_limit_n'][i]:10.1f}")
        lines.append(row + (f"  {report['motor_voltage_v'][i]:8.2f}" if has_motor else ""))
    crit = report["critical_speed_m_s"]
    lines.append(f"  critical speed: {crit:.6g} m/s" if crit is not None else
                 "  critical speed: not found")  # fmt: skip
    lines.append(f"  max torque per axle: {report['max_torque_per_axle_nm']:.6g} N m")
    if report.get("line_voltage_speed_m_s") is not None:
        lines.append(f"  motor voltage reaches the line {report['line_voltage_v']:g} V at "
                     f"{report['line_voltage_speed_m_s']:.4g} m/s")  # fmt: skip
    if "braking" in report:
        b = report["braking"]
        dist = "no stop" if b["braking_distance_m"] is None else f"{b['braking_distance_m']:.2f} m"
        lines.append(f"  braking from {b['speed_m_s']:g} m/s: {dist} (limit "
                     f"{b['braking_limit_m']:g} m with {b['cargo']}): "
                     f"{'within' if b['within_limit'] else 'NOT within'}")  # fmt: skip
    return "\n".join(lines)


def cmd_traction(args) -> int:
    from ..plotting._traction import plot_traction

    with stage("traction", "traction, adhesion and braking over the speeds", args.quiet):
        report = run_traction(args.config)
    emit_family_report(args, report, 0, format_traction_table, plot_traction)
    return 0


def add_traction_parser(subparsers):
    return add_family_parser(
        subparsers, "traction", cmd_traction,
        help="tractive force against speed, critical speed, torque per axle, motor voltage and "
        "braking distance of a mine locomotive",
        config='[vehicle] model = "mine-locomotive", [vehicle.params], [scenario] speeds, '
        "optional [braking]",
        plot="tractive force and motor voltage against speed, braking distance")  # fmt: skip
