"""Time-history plots of ride results (the seed-000 figure set), with matplotlib.

The only jaxhaul module that imports matplotlib. It uses the object-oriented API
(`matplotlib.figure.Figure`, no pyplot), so it needs no display and never changes the global
backend: figures are drawn and saved off-screen, and the functions compose with a caller's own
axes.

Every function takes a result Dataset from `jaxhaul.run_config` / `jaxhaul.to_dataset` (or one
read back with `xarray.open_dataset`). Single-axes plots take an optional `ax` and return the
Axes; multi-panel plots take an optional `fig` and return the Figure. A batched Dataset (with a
`design` dim) is drawn as an overlay of up to `max_designs` designs (evenly spaced over the
batch), labelled by the design coordinates (the swept parameters) where there are any; failed
designs (`status != 0`) are drawn dashed and marked "failed".

Units: time in s, heights in m (heave as the displacement from the static equilibrium at t = 0),
angles in degrees, accelerations in m/s^2 or rad/s^2, forces in kN, power in kW.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = [
    "DPI",
    "FIGURE_NAMES",
    "available_figures",
    "make_figures",
    "plot_accelerations",
    "plot_body_acceleration",
    "plot_body_angles",
    "plot_body_heave",
    "plot_constraint_forces",
    "plot_coordinates",
    "plot_longitudinal_acceleration",
    "plot_power",
    "plot_run",
    "plot_tire_forces",
]

DPI = 120
MAX_DESIGNS = 10
_WIDTH = 9.0  # in
_PANEL_HEIGHT = 2.4  # in, per stacked panel
_ROAD_COLORS = ("tab:brown", "tab:olive", "tab:cyan", "tab:purple")

# File stem -> description, in the order of the seed-000 figures.
FIGURE_NAMES = {
    "body_heave": "body heave with the road under each tire",
    "body_angles": "body pitch phi (and roll psi)",
    "body_acceleration": "body centre-of-mass vertical acceleration",
    "longitudinal_acceleration": "longitudinal acceleration (torque drive only)",
    "body_angular_acceleration": "body pitch and roll angular accelerations",
    "axle_angular_acceleration": "front and rear axle roll angular accelerations",
    "axle_vertical_acceleration": "front and rear axle (or wheel) vertical accelerations",
    "tire_forces": "tire normal forces with lift-off shading",
    "power_dissipated": "power dissipated in dampers and tires",
    "constraint_forces": "constraint forces (multipliers) of a constrained vehicle",
}

_PRETTY = {
    "X": "X", "Z": "Z", "phi": "φ", "psi": "ψ", "Z1": "Z₁", "Z2": "Z₂",
    "phi1": "φ₁", "phi2": "φ₂", "z_s": "z_s", "z_u": "z_u",
}  # fmt: skip
_DESCRIBE = {
    "X": "longitudinal", "Z": "body heave", "phi": "body pitch", "psi": "body roll",
    "Z1": "front axle", "Z2": "rear axle", "phi1": "front axle roll", "phi2": "rear axle roll",
    "z_s": "sprung mass", "z_u": "wheel (unsprung mass)",
}  # fmt: skip


# ----------------------------------------------------------------------------------------------
# helpers


def _coords(ds: xr.Dataset) -> list[str]:
    return [str(c) for c in ds.coordinate.values]


def _heave_name(ds: xr.Dataset) -> str:
    names = _coords(ds)
    for name in ("Z", "z_s"):
        if name in names:
            return name
    return names[0]


def _unit(ds: xr.Dataset, name: str, kind: str) -> str:
    var = {"q": "coordinate_unit", "qd": "coordinate_rate_unit", "qdd": "coordinate_acc_unit"}[kind]
    if var in ds.coords:
        return str(ds[var].sel(coordinate=name).values).replace("^2", "²")
    return {"q": "m or rad", "qd": "m/s or rad/s", "qdd": "m/s² or rad/s²"}[kind]


def _is_angle(ds: xr.Dataset, name: str) -> bool:
    return _unit(ds, name, "q") == "rad"


def _design_label(ds: xr.Dataset, i: int) -> str:
    names = [str(k) for k, c in ds.coords.items() if c.dims == ("design",) and k != "design"]
    if not names:
        return f"design {i}"
    return ", ".join(f"{n}={float(ds[n].values[i]):.4g}" for n in names[:3])


def _runs(ds: xr.Dataset, max_designs: int = MAX_DESIGNS):
    """[(label or None, single-design Dataset, failed)] for the designs to draw."""
    if "design" not in ds.dims:
        return [(None, ds, int(ds.status) != 0)]
    n = ds.sizes["design"]
    idx = np.unique(np.linspace(0, n - 1, min(n, max_designs)).round().astype(int))
    out = []
    for i in idx:
        sub = ds.isel(design=int(i))
        failed = int(sub.status) != 0
        out.append((_design_label(ds, int(i)) + (" (failed)" if failed else ""), sub, failed))
    return out


def _shown_note(ds: xr.Dataset, max_designs: int) -> str:
    if "design" not in ds.dims:
        if int(ds.status) != 0:
            return f" (run failed: {str(ds.reason.values)})"
        return ""
    n = ds.sizes["design"]
    return f" ({min(n, max_designs)} of {n} designs)" if n > max_designs else f" ({n} designs)"


def _model(ds: xr.Dataset) -> str:
    return str(ds.attrs.get("model_name", ds.attrs.get("model", "")))


def _new_axes(ax: Axes | None, height: float = 3.6) -> Axes:
    if ax is not None:
        return ax
    fig = Figure(figsize=(_WIDTH, height), dpi=DPI, layout="constrained")
    return fig.add_subplot()


def _finish(ax: Axes, ylabel: str, title: str | None = None, legend: bool = True) -> Axes:
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.35)
    ax.margins(x=0)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize="small", framealpha=0.85)
    return ax


def _overlay(ax: Axes, ds: xr.Dataset, y: Callable[[xr.Dataset], np.ndarray], label: str | None,
             max_designs: int, **kw) -> None:
    """One line per shown design (or one line, labelled `label`, for a single run)."""
    for i, (dlabel, sub, failed) in enumerate(_runs(ds, max_designs)):
        style = dict(kw)
        if dlabel is not None:
            style["color"] = f"C{i % 10}"
            style["label"] = dlabel
        else:
            style["label"] = label
        if failed:
            style["linestyle"] = "--"
        ax.plot(sub.time.values, y(sub), lw=style.pop("lw", 1.2), **style)


def _intervals(mask: np.ndarray, t: np.ndarray, dt: float):
    """Contiguous [t_start, t_end) spans where mask is True (each sample covers dt)."""
    if not mask.any():
        return []
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(t[s] - dt / 2, t[e - 1] + dt / 2) for s, e in zip(starts, ends)]


def _tire(name: str) -> str:
    return "tire" if name == "tire" else f"{name} tire"


def _dt(ds: xr.Dataset) -> float:
    t = ds.time.values
    return float(t[1] - t[0]) if t.size > 1 else 0.0


# ----------------------------------------------------------------------------------------------
# single plots


def plot_coordinates(
    ds: xr.Dataset,
    names: Sequence[str] | None = None,
    *,
    kind: str = "q",
    ax: Axes | None = None,
    max_designs: int = MAX_DESIGNS,
) -> Axes:
    """Time histories of coordinates `names` (default: all) on one Axes.

    `kind`: "q" (positions, m or rad), "qd" (rates, m/s or rad/s) or "qdd" (accelerations,
    m/s^2 or rad/s^2); values in the Dataset's SI units (no conversion).
    """
    if kind not in ("q", "qd", "qdd"):
        raise ValueError(f"kind must be 'q', 'qd' or 'qdd'; got {kind!r}")
    names = list(names) if names is not None else _coords(ds)
    missing = [n for n in names if n not in _coords(ds)]
    if missing:
        raise ValueError(f"coordinates {missing} not in the dataset (has {_coords(ds)})")
    ax = _new_axes(ax)
    units = {_unit(ds, n, kind) for n in names}
    batched = "design" in ds.dims
    for j, n in enumerate(names):
        sel = ds[kind].sel(coordinate=n)
        if batched:
            for i, (dlabel, sub, failed) in enumerate(_runs(ds, max_designs)):
                ax.plot(sub.time.values, sub[kind].sel(coordinate=n).values, lw=1.1,
                        color=f"C{(i + j * 3) % 10}", ls="--" if failed else "-",
                        label=f"{n}: {dlabel}")  # fmt: skip
        else:
            ax.plot(ds.time.values, sel.values, lw=1.2, label=f"{n} [{_unit(ds, n, kind)}]")
    what = {"q": "coordinates", "qd": "velocities", "qdd": "accelerations"}[kind]
    unit = units.pop() if len(units) == 1 else "SI units"
    return _finish(ax, f"{what} [{unit}]", f"{_model(ds)}: generalized {what}")


def plot_body_heave(ds: xr.Dataset, ax: Axes | None = None, *, road_ax: Axes | None = None,
                    max_designs: int = MAX_DESIGNS) -> Axes:
    """Body heave (Z or z_s) from its static equilibrium [m], and below it, on an axes of its
    own (a bump of 0.2 m would dwarf a heave of 3 cm), the road height under each tire [m].

    The road lines (irregularity height on top of the grade, design 0 for a batch) show what
    each tire rolls over; tires on a flat track (height identically zero) are listed but drawn
    as one line. `ax` None: a new figure with both axes, the heave's returned. `ax` given: the
    heave there, and the road on `road_ax` if given (else not drawn).
    """
    if ax is None:
        fig = Figure(figsize=(_WIDTH, 5.2), dpi=DPI, layout="constrained")
        ax, road_ax = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    heave = _heave_name(ds)
    name = _PRETTY.get(heave, heave)

    def rel_heave(s):
        z = s.q.sel(coordinate=heave).values
        return z - z[0]

    _overlay(ax, ds, rel_heave, f"body heave {name} − {name}(0)", max_designs, color="k", lw=1.5)
    title = f"{_model(ds)}: body heave and road{_shown_note(ds, max_designs)}"
    _finish(ax, "body heave [m]", title)
    if road_ax is None:
        return ax
    first = _runs(ds, 1)[0][1]
    road = first.road_height
    flat_done = False
    for k, tire in enumerate(road.tire.values):
        h = road.sel(tire=tire).values
        if np.allclose(h, 0.0):
            if flat_done:
                continue
            flat = [str(t) for t in road.tire.values if np.allclose(road.sel(tire=t).values, 0.0)]
            label = f"under {', '.join(flat)} (flat track)"
            flat_done = True
        else:
            label = f"under {_tire(str(tire))}"
        road_ax.plot(first.time.values, h, lw=0.9, color=_ROAD_COLORS[k % len(_ROAD_COLORS)],
                     label=label)  # fmt: skip
    ax.set_xlabel("")  # the road's axes below carries the time axis
    _finish(road_ax, "road height [m]", legend=False)
    road_ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize="small")
    return ax


def plot_body_angles(ds: xr.Dataset, fig: Figure | None = None, *,
                     max_designs: int = MAX_DESIGNS) -> Figure:
    """Body pitch phi (nose up > 0) and, for the spatial truck, roll psi (left up > 0) [deg].

    Absolute angles (coordinates are measured from the spring-free configuration, so the static
    sag shows as a constant pitch); a single run also marks the static equilibrium at t = 0.
    """
    names = [n for n in ("phi", "psi") if n in _coords(ds)]
    if not names:
        raise ValueError("the dataset has no body pitch coordinate 'phi'")
    fig = fig or Figure(figsize=(_WIDTH, 1.2 + _PANEL_HEIGHT * len(names)), dpi=DPI,
                        layout="constrained")  # fmt: skip
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for ax, n in zip(axes, names):
        batched = "design" in ds.dims
        _overlay(ax, ds, lambda s, n=n: np.degrees(s.q.sel(coordinate=n).values),
                 f"{_DESCRIBE[n]} {_PRETTY[n]}", max_designs, color=None if batched else "C0")
        if not batched:
            static = float(np.degrees(ds.q.sel(coordinate=n).values[0]))
            ax.axhline(static, color="0.3", lw=0.9, ls="--",
                       label=f"static equilibrium ({static:.3g}°)")
        _finish(ax, f"{_DESCRIBE[n]} {_PRETTY[n]} [deg]", legend=(not batched or ax is axes[0]))
    for ax in axes[:-1]:
        ax.set_xlabel("")
    what = " and roll" if "psi" in names else ""
    fig.suptitle(f"{_model(ds)}: body pitch{what}{_shown_note(ds, max_designs)}")
    return fig


def plot_body_acceleration(ds: xr.Dataset, ax: Axes | None = None, *,
                           max_designs: int = MAX_DESIGNS) -> Axes:
    """Body centre-of-mass vertical acceleration `body_acc` [m/s^2], with its RMS in the legend."""
    ax = _new_axes(ax)
    label = None
    if "design" not in ds.dims:
        a = ds.body_acc.values
        label = f"body_acc (RMS {np.sqrt(np.mean(a**2)):.3g}, peak {np.abs(a).max():.3g} m/s²)"
    _overlay(ax, ds, lambda s: s.body_acc.values, label, max_designs, color=None)
    return _finish(ax, "vertical acceleration [m/s²]",
                   f"{_model(ds)}: body vertical acceleration{_shown_note(ds, max_designs)}")


def plot_longitudinal_acceleration(ds: xr.Dataset, ax: Axes | None = None, *,
                                   max_designs: int = MAX_DESIGNS) -> Axes:
    """Longitudinal acceleration of X [m/s^2] (zero for a speed-driven X)."""
    if "X" not in _coords(ds):
        raise ValueError("the dataset has no longitudinal coordinate 'X'")
    ax = _new_axes(ax)
    _overlay(ax, ds, lambda s: s.qdd.sel(coordinate="X").values, "d²X/dt²", max_designs,
             color=None)
    return _finish(ax, "longitudinal acceleration d²X/dt² [m/s²]",
                   f"{_model(ds)}: longitudinal acceleration{_shown_note(ds, max_designs)}")


def plot_accelerations(ds: xr.Dataset, names: Sequence[str], *, title: str = "",
                       fig: Figure | None = None, max_designs: int = MAX_DESIGNS) -> Figure:
    """Accelerations (qdd) of `names`, one stacked panel each [m/s^2 or rad/s^2]."""
    names = [n for n in names if n in _coords(ds)]
    if not names:
        raise ValueError("none of the requested coordinates is in the dataset")
    fig = fig or Figure(figsize=(_WIDTH, 1.2 + _PANEL_HEIGHT * len(names)), dpi=DPI,
                        layout="constrained")  # fmt: skip
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    batched = "design" in ds.dims
    for j, (ax, n) in enumerate(zip(axes, names)):
        _overlay(ax, ds, lambda s, n=n: s.qdd.sel(coordinate=n).values, None, max_designs,
                 color=None if batched else f"C{j}")  # fmt: skip
        desc = _DESCRIBE.get(n, n)
        ylabel = f"d²{_PRETTY.get(n, n)}/dt² [{_unit(ds, n, 'qdd')}]"
        _finish(ax, ylabel, desc, legend=batched and j == 0)
    for ax in axes[:-1]:
        ax.set_xlabel("")
    fig.suptitle(f"{_model(ds)}: {title}{_shown_note(ds, max_designs)}")
    return fig


def plot_tire_forces(ds: xr.Dataset, fig: Figure | None = None, *,
                     max_designs: int = MAX_DESIGNS) -> Figure:
    """Tire normal forces [kN], one panel per tire, with lift-off (tire_in_contact == 0) shaded.

    The legend gives each tire's lift-off time (s); for a batch the shading marks samples where
    any shown design's tire is off the ground.
    """
    tires = [str(t) for t in ds.tire.values]
    ncols = 2 if len(tires) == 4 else 1
    nrows = int(np.ceil(len(tires) / ncols))
    fig = fig or Figure(figsize=(_WIDTH + (2 if ncols == 2 else 0), 1.2 + _PANEL_HEIGHT * nrows),
                        dpi=DPI, layout="constrained")  # fmt: skip
    axes = fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False).ravel()
    runs = _runs(ds, max_designs)
    batched = "design" in ds.dims
    dt = _dt(ds)
    for j, (ax, tire) in enumerate(zip(axes, tires)):
        _overlay(ax, ds, lambda s, tire=tire: s.tire_force.sel(tire=tire).values / 1e3,
                 _tire(tire), max_designs, color=None if batched else f"C{j}")  # fmt: skip
        off = np.zeros(ds.sizes["time"], bool)
        for _, sub, _ in runs:
            off |= sub.tire_in_contact.sel(tire=tire).values == 0
        spans = _intervals(off, ds.time.values, dt)
        what = "lift-off, any shown design" if batched else f"lift-off ({off.sum() * dt:.3g} s)"
        for k, (t0, t1) in enumerate(spans):
            ax.axvspan(t0, t1, color="red", alpha=0.2, lw=0, label=what if k == 0 else None)
        ax.axhline(0.0, color="0.4", lw=0.8)
        _finish(ax, f"{_tire(tire)} force [kN]", _tire(tire),
                legend=(not batched) or j == 0 or bool(spans))  # fmt: skip
    for ax in axes[len(tires):]:
        ax.set_visible(False)
    for ax in axes[: len(tires) - ncols]:
        ax.set_xlabel("")
    fig.suptitle(f"{_model(ds)}: tire normal forces{_shown_note(ds, max_designs)}")
    return fig


def plot_power(ds: xr.Dataset, ax: Axes | None = None, *, max_designs: int = MAX_DESIGNS) -> Axes:
    """Total power dissipated in suspension and tire dampers [kW]; the energy in the legend: the
    run's `energy_dissipated` metric (Simpson over the samples, as in the summary), or the
    trapezoid rule where the file has no metrics."""
    ax = _new_axes(ax)
    label = None
    if "design" not in ds.dims:
        energy = (float(ds.energy_dissipated) if "energy_dissipated" in ds else
                  np.trapezoid(ds.power_dissipated.values, ds.time.values))  # fmt: skip
        label = f"power dissipated (energy {energy / 1e3:.4g} kJ)"
    _overlay(ax, ds, lambda s: s.power_dissipated.values / 1e3, label, max_designs, color=None)
    return _finish(ax, "power dissipated [kW]",
                   f"{_model(ds)}: power dissipated{_shown_note(ds, max_designs)}")


def plot_constraint_forces(ds: xr.Dataset, fig: Figure | None = None, *,
                           max_designs: int = MAX_DESIGNS) -> Figure:
    """The multipliers of a constrained vehicle [kN, or kN m for a torque row], one panel per
    constraint (`ds.multipliers`, dims time and constraint)."""
    names = [str(c) for c in ds.constraint.values]
    fig = fig or Figure(figsize=(_WIDTH, 1.2 + _PANEL_HEIGHT * len(names)), dpi=DPI,
                        layout="constrained")  # fmt: skip
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False).ravel()
    batched = "design" in ds.dims
    for j, (ax, name) in enumerate(zip(axes, names)):
        _overlay(ax, ds, lambda s, name=name: s.multipliers.sel(constraint=name).values / 1e3,
                 name, max_designs, color=None if batched else f"C{j}")  # fmt: skip
        ax.axhline(0.0, color="0.4", lw=0.8)
        _finish(ax, f"λ {name} [kN, kN m]", name, legend=batched and j == 0)
    for ax in axes[:-1]:
        ax.set_xlabel("")
    fig.suptitle(f"{_model(ds)}: constraint forces{_shown_note(ds, max_designs)}")
    return fig


# ----------------------------------------------------------------------------------------------
# the figure set


def available_figures(ds: xr.Dataset) -> list[str]:
    """The names (keys of FIGURE_NAMES) of the seed-000 figures this Dataset has data for.

    The longitudinal acceleration is included only for a torque drive (`ds.attrs["drive"]`);
    with a speed-driven X it is identically zero.
    """
    names = set(_coords(ds))
    out = ["body_heave"]
    if "phi" in names:
        out.append("body_angles")
    out.append("body_acceleration")
    if "X" in names and ds.attrs.get("drive") == "torque":
        out.append("longitudinal_acceleration")
    if names & {"phi", "psi"}:
        out.append("body_angular_acceleration")
    if names & {"phi1", "phi2"}:
        out.append("axle_angular_acceleration")
    if names & {"Z1", "Z2", "z_u"}:
        out.append("axle_vertical_acceleration")
    out += ["tire_forces", "power_dissipated"]
    if "multipliers" in ds.data_vars:
        out.append("constraint_forces")
    return out


def make_figures(ds: xr.Dataset, *, max_designs: int = MAX_DESIGNS) -> dict[str, Figure]:
    """name -> Figure for every figure of `available_figures(ds)` (not saved)."""
    m = max_designs
    makers = {
        "body_heave": lambda: plot_body_heave(ds, max_designs=m).figure,
        "body_angles": lambda: plot_body_angles(ds, max_designs=m),
        "body_acceleration": lambda: plot_body_acceleration(ds, max_designs=m).figure,
        "longitudinal_acceleration": lambda: plot_longitudinal_acceleration(
            ds, max_designs=m).figure,
        "body_angular_acceleration": lambda: plot_accelerations(
            ds, ["phi", "psi"], title="body pitch and roll angular accelerations", max_designs=m),
        "axle_angular_acceleration": lambda: plot_accelerations(
            ds, ["phi1", "phi2"], title="front and rear axle roll angular accelerations",
            max_designs=m),
        "axle_vertical_acceleration": lambda: plot_accelerations(
            ds, ["Z1", "Z2", "z_u"], title=("wheel vertical acceleration" if "z_u" in _coords(ds)
                                             else "front and rear axle vertical accelerations"),
            max_designs=m),
        "tire_forces": lambda: plot_tire_forces(ds, max_designs=m),
        "power_dissipated": lambda: plot_power(ds, max_designs=m).figure,
        "constraint_forces": lambda: plot_constraint_forces(ds, max_designs=m),
    }  # fmt: skip
    return {name: makers[name]() for name in available_figures(ds)}


def plot_run(ds: xr.Dataset, out_dir: str | Path, *, max_designs: int = MAX_DESIGNS) -> list[Path]:
    """Write the seed-000 figure set that `ds` has data for as PNGs (dpi 120) to `out_dir`.

    Files are `<name>.png` for each name of `available_figures(ds)` (see FIGURE_NAMES), e.g.
    body_heave.png, body_angles.png, body_acceleration.png, body_angular_acceleration.png,
    axle_angular_acceleration.png, axle_vertical_acceleration.png, tire_forces.png,
    power_dissipated.png, constraint_forces.png. A batched Dataset is overlaid, up to `max_designs` designs evenly
    spaced over the batch, labelled by the design coordinates. Returns the paths written.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in make_figures(ds, max_designs=max_designs).items():
        path = out_dir / f"{name}.png"
        fig.savefig(path, dpi=DPI)
        paths.append(path)
    return paths
