"""Amplitude-frequency characteristics (seed 000): |H(f)| of body, suspension and tire responses."""

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

DPI = 120
LINE_STYLES = ("-", "--", ":", "-.")  # per tire or suspension of one response

# quantity -> (FrequencyResponse attribute, y label, title)
QUANTITIES = {
    "body_acceleration": ("body_acceleration", "|body vertical acc.| / road [(m/s²)/m]",
                          "Body vertical acceleration"),
    "pitch_acceleration": ("pitch_acceleration", "|pitch acc.| / road [(rad/s²)/m]",
                           "Body pitch acceleration"),
    "roll_acceleration": ("roll_acceleration", "|roll acc.| / road [(rad/s²)/m]",
                          "Body roll acceleration"),
    "suspension_travel": ("suspension_travel", "|suspension travel| / road [m/m]",
                          "Suspension travel"),
    "dynamic_tire_load": ("dynamic_tire_load", "|dynamic tire load| / road [kN/m]",
                          "Dynamic tire load"),
}  # fmt: skip


def _columns(response, attribute):
    value = getattr(response, attribute)
    if value is None:
        return []
    value = np.asarray(value)
    if value.ndim == 1:
        return [("", value)]
    names = response.tire_names if attribute == "dynamic_tire_load" else response.suspension_names
    return list(zip(names, value.T))


def plot_frequency_responses(responses: dict, quantity: str, ax=None):
    """|H(f)| of `quantity` for several labelled `FrequencyResponse`s on one log-log Axes.

    **Arguments:**

    - `responses`: label -> `jaxhaul.FrequencyResponse`.
    - `quantity`: one of body_acceleration, pitch_acceleration, roll_acceleration,
      suspension_travel, dynamic_tire_load.
    """
    attribute, ylabel, title = QUANTITIES[quantity]
    if ax is None:
        ax = Figure(figsize=(9.5, 4.2), dpi=DPI, layout="constrained").add_subplot()
    scale = 1e-3 if quantity == "dynamic_tire_load" else 1.0
    # one colour per response, one line style per tire or suspension: every curve distinct
    cmap = matplotlib.colormaps["tab10" if len(responses) <= 10 else "viridis"]
    n = max(len(responses) - 1, 1)
    for k, (label, response) in enumerate(responses.items()):
        f = np.asarray(response.frequencies_hz)
        color = cmap(k) if len(responses) <= 10 else cmap(k / n)
        for j, (column, values) in enumerate(_columns(response, attribute)):
            name = f"{label} {column}".strip()
            ax.loglog(f, scale * np.abs(values), label=name, color=color,
                      linestyle=LINE_STYLES[j % len(LINE_STYLES)])  # fmt: skip
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:  # beside the axes, never over the curves
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return ax


def plot_frf_set(responses: dict, out_dir: str | Path, prefix: str = "frf") -> list[Path]:
    """Write one PNG per available quantity (`<prefix>_<quantity>.png`); returns the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for quantity, (attribute, _, _) in QUANTITIES.items():
        if not any(getattr(r, attribute) is not None for r in responses.values()):
            continue
        ax = plot_frequency_responses(responses, quantity)
        path = out_dir / f"{prefix}_{quantity}.png"
        ax.figure.savefig(path)
        paths.append(path)
    return paths
