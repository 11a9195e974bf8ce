"""`jaxhaul simulate CONFIG.toml --out RESULT.nc [--plot DIR]`: one run, or a batch."""

import sys
from pathlib import Path

from .report import stage


def cmd_simulate(args) -> int:
    from .._config import load_config, read_toml
    from .._config.rail import is_rail_config
    from .._config.run_ride import run_config
    from .._simulate.dataset import write_dataset

    if is_rail_config(read_toml(args.config)):
        return _simulate_rail(args)
    config = load_config(args.config)
    if "sweep" in config.raw:
        print("note: the config has a [sweep] table; `jaxhaul simulate` runs the base design "
              "only (use `jaxhaul sweep` for the family)", file=sys.stderr)  # fmt: skip
    n = 1 if config.n_designs is None else config.n_designs
    with stage("simulate", f"{config.model}, {n} design(s)", args.quiet):
        ds = run_config(config)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_dataset(ds, out)
    failed = int((ds.status != 0).sum())
    print(f"wrote {out}: {config.model}, {n} design(s), {ds.sizes['time']} samples, "
          f"{failed} failed")  # fmt: skip
    print(_metric_summary(ds))
    if failed and config.n_designs is None:
        print(f"run failed: {ds.reason.item()}", file=sys.stderr)
    if args.plot:
        from .. import plotting

        paths = plotting.plot_run(ds, Path(args.plot))
        print(f"wrote {len(paths)} plots to {args.plot}")
    return 0 if failed == 0 else 3


def _metric_summary(ds) -> str:
    """The run's ride metrics, one per line with its unit (a batch: the range over its designs
    that ran); what a quick look needs without opening the file."""
    import numpy as np

    from .._analysis.metrics import METRIC_UNITS

    ok = ds.status.values.reshape(-1) == 0
    lines = ["ride metrics" + ("" if "design" not in ds.dims else
                               f" (range over the {int(ok.sum())} designs that ran)") + ":"]
    for name, unit in METRIC_UNITS.items():
        if name not in ds or set(ds[name].dims) - {"design"}:
            continue  # absent, or per tire / per element: in the file
        values = np.asarray(ds[name].values, dtype=float).reshape(-1)[ok]
        values = values[np.isfinite(values)]
        if values.size == 0:
            text = "-"
        elif values.size == 1 or values.min() == values.max():
            text = f"{values[0]:.6g}"
        else:
            text = f"{values.min():.6g} .. {values.max():.6g}"
        lines.append(f"  {name:28s} {text} {'' if unit == '1' else unit}".rstrip())
    return "\n".join(lines)


def _simulate_rail(args) -> int:
    from .._config.rail import run_rail_simulation
    from .._simulate.dataset import write_dataset

    with stage("simulate", "a rail vehicle over its track", args.quiet):
        ds = run_rail_simulation(args.config)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_dataset(ds, out)
    failed = int((ds.status != 0).sum())
    n = ds.sizes.get("design", 1)
    print(f"wrote {out}: {ds.attrs['model']} ({ds.attrs['submodel']}, {ds.sizes['coordinate']} "
          f"coordinates), {n} design(s), {ds.sizes['time']} samples, {failed} failed")
    if failed and "design" not in ds.dims:
        print(f"run failed: {ds.reason.item()}", file=sys.stderr)
    if args.plot:
        from ..plotting import plot_rail_run

        paths = plot_rail_run(ds, Path(args.plot))
        print(f"wrote {len(paths)} plots to {args.plot}")
    return 0 if failed == 0 else 3
