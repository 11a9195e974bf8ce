"""`jaxhaul stop`: arguments, table and output (the study: `jaxhaul._config.stop`)."""

from .._config.stop import load_stop_config, run_stop_config
from .report import add_family_parser, emit_family_report, stage


def format_stop_table(report: dict) -> str:
    mem = report["members"]
    lines = ["  preset                               load    v [m/s] grade  delay  stop [m]  "
             "time [s]  dead [m]  limit [m]  ok"]  # fmt: skip
    for i, name in enumerate(mem["preset"]):
        d = report["distance_m"][i]
        ok = report["msha_within_limit"][i]
        dist = f"{d:8.2f}" if d is not None else "    none"
        t = f"{report['time_s'][i]:8.2f}" if report["time_s"][i] is not None else "    none"
        flag = {True: "yes", False: "NO", None: report["reason"][i]}[ok]
        lines.append(f"  {name:36s} {mem['load'][i]:7s} {mem['speed'][i]:7.3f} "
                     f"{mem['grade'][i]:6.3f} "
                     f"{mem['delay'][i]:5.2f}  {dist}  {t}  {report['dead_travel_m'][i]:8.2f}  "
                     f"{report['msha_limit_m'][i]:9.2f}  {flag}")  # fmt: skip
    return "\n".join(lines)


def cmd_stop(args) -> int:
    from ..plotting import plot_stop

    config = load_stop_config(args.config)
    with stage("stop", f"{len(config.members)} member(s)", args.quiet):
        report = run_stop_config(config)
    emit_family_report(args, report, len(config.members), format_stop_table, plot_stop)
    return 0 if all(s == 0 for s in report["status"]) else 3


def add_stop_parser(subparsers):
    return add_family_parser(
        subparsers, "stop", cmd_stop,
        help="straight-line stopping distance and time of the underground fleet presets",
        config="[vehicle] preset, [scenario] speed, [brake]",
        plot="stopping distance vs speed per grade")  # fmt: skip
