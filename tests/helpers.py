"""Shared test helpers: finite differences, model tables, vehicle variants."""

import collections
import contextlib
import dataclasses

import jax.monitoring
import numpy as np

import jaxhaul as jh

ALL_VEHICLES = (jh.QuarterCar, jh.PlanarDumpTruck, jh.SpatialDumpTruck)


_COMPILED = collections.Counter()  # XLA backend compiles so far, by jitted function name


def _count_compile(event, duration, fun_name=None, **_):
    if event == "/jax/core/compile/backend_compile_duration":
        _COMPILED[str(fun_name)] += 1


jax.monitoring.register_event_duration_secs_listener(_count_compile)


@contextlib.contextmanager
def compiles():
    """The XLA compiles in the block, by jitted function name (e.g. "jit(_run)"): a Counter,
    filled when the block ends. Exact: JAX reports each backend compile once."""
    before, counted = collections.Counter(_COMPILED), collections.Counter()
    yield counted
    counted.update(_COMPILED - before)


def finite_difference_grad(f, x: float, h: float) -> float:
    """Central difference (f(x + h) - f(x - h)) / 2h."""
    return (f(x + h) - f(x - h)) / (2 * h)


def flat_road():
    return jh.make_road(jh.FlatProfile())


def undamped(vehicle):
    """The same vehicle with every damping coefficient set to zero."""
    names = [n for n in ("c_s", "c_t", "mu_s1", "mu_s2", "mu_w1", "mu_w2") if hasattr(vehicle, n)]
    return dataclasses.replace(vehicle, **{n: 0.0 for n in names})


def step_error_bound(n_state: int, rtol: float, atol: float, scale):
    """Bound on one accepted step's local error in a state component of largest magnitude
    `scale` (array: one per component): sqrt(n_state) (rtol scale + atol).

    diffrax's PID controller accepts a step when the RMS over the n_state components of
    error / (atol + rtol |y|) is at most 1, so one component carries at most sqrt(n_state) of it.
    """
    return n_state**0.5 * (rtol * np.asarray(scale) + atol)


def global_error_bound(num_steps, n_state: int, settings, scale):
    """Allowance for the global error of one adaptive run, per state component, in the units of
    `scale` (the largest magnitude of that component over the run; an array gives one bound per
    component): accepted steps x `step_error_bound`.

    In a damped or conservative system (no growing mode) local errors are carried forward
    without amplification and add at most linearly over the accepted steps. Two runs of the
    same equations then differ by at most the sum of their bounds, whatever steps each took and
    however XLA rounds.
    """
    return float(num_steps) * step_error_bound(n_state, settings.rtol, settings.atol, scale)


def cf_label_problems(ds) -> list[str]:
    """What a CF reader would trip on in a result Dataset: a variable or coordinate without
    `units` or `long_name`, a `units` string that cf_xarray's UDUNITS registry (pint) cannot
    parse (for mixed units, each entry of the coordinate variable its `units_per_entry` names),
    or no global `Conventions`. Empty when the file is fit to hand on."""
    from cf_xarray.units import units as udunits

    problems = [] if ds.attrs.get("Conventions", "").startswith("CF-") else ["no Conventions"]
    for name in ds.variables:
        attrs = ds[name].attrs
        missing = {"units", "long_name"} - set(attrs)
        if missing:
            problems.append(f"{name}: no {', '.join(sorted(missing))}")
            continue
        per_entry = attrs.get("units_per_entry")  # mixed units (q of a truck: m and rad)
        if per_entry is not None and per_entry not in ds.variables:
            problems.append(f"{name}: units_per_entry {per_entry!r} is not in the file")
            continue
        for unit in ds[per_entry].values if per_entry else [attrs["units"]]:
            try:
                udunits(str(unit))
            except Exception as error:  # pint's errors have no common base worth naming
                problems.append(f"{name}: units {str(unit)!r} do not parse ({error})")
    return problems


def study_file(tmp_path, command: str, model: str, report: dict):
    """A study's report (`tune`, `calibrate`, `bound`, `lipschitz`) written as the netCDF that
    `--out RESULT.nc` writes, and opened again (xarray Dataset, loaded)."""
    import xarray as xr

    from jaxhaul._cli.report import study_dataset
    from jaxhaul._simulate.dataset import write_dataset

    path = tmp_path / f"{command}.nc"
    write_dataset(study_dataset(command, model)(report), path)
    with xr.open_dataset(path) as ds:
        return ds.load()
