"""Figures of `jaxhaul ramp`: steady full-throttle ramp speed against grade, from the powertrain
model (with its gear) and from the rule `eta P / (m g (sin theta + f_r cos theta))`."""

from pathlib import Path

from matplotlib.figure import Figure


def plot_ramp(report: dict, outdir: Path) -> list[Path]:
    """Ramp speed vs grade, one figure per (preset, rolling resistance), one line pair (model,
    rule) per load; each model point is labelled with its gear. Returns the files written."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    mem = report["members"]
    groups: dict = {}
    for i in range(len(mem["preset"])):
        groups.setdefault((mem["preset"][i], mem["rolling_resistance"][i]), []).append(i)
    paths = []
    for (name, rr), idx in groups.items():
        fig = Figure(figsize=(6.4, 4.2), layout="constrained")
        ax = fig.add_subplot()
        for k, load in enumerate(sorted({mem["load"][i] for i in idx})):
            sel = sorted((i for i in idx if mem["load"][i] == load), key=lambda i: mem["grade"][i])
            grades = [mem["grade"][i] for i in sel]
            model = [report["ramp_speed_m_s"][i] for i in sel]
            rule = [report["rule_ramp_speed_m_s"][i] for i in sel]
            color = f"C{k}"
            ax.plot(grades, [float("nan") if v is None else v for v in model], "o-", color=color,
                    label=f"model, {load}")  # fmt: skip
            ax.plot(grades, [float("nan") if v is None else v for v in rule], "--", color=color,
                    label=f"rule eta P / R, {load}")  # fmt: skip
            for i, g, v in zip(sel, grades, model, strict=True):
                if v is not None:
                    ax.annotate(str(report["gear"][i]), (g, v), textcoords="offset points",
                                xytext=(3, 3), fontsize=7, color=color)  # fmt: skip
        ax.set_xlabel("grade [rise over run]")
        ax.set_ylabel("steady speed at full throttle [m/s]")
        ax.set_title(f"{name}, rolling resistance {rr:g} (numbers: gear)", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        path = outdir / f"ramp_{name.replace('/', '_')}_fr{rr:g}.png"
        fig.savefig(path, dpi=120)
        paths.append(path)
    return paths
