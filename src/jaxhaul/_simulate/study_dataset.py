"""The studies' reports (`tune`, `calibrate`, `bound`, `lipschitz`) as labelled xarray Datasets:
what `--out RESULT.nc` writes. The numbers are the JSON report's.

Each study's lists become dims: `iteration` (tune's histories), `member` and `held_out_member`
(tune's members, with their inputs as coordinates: `speed`, `held_out_member__speed`),
`parameter` and `parameter_` (calibrate's correlation), `design` and `check_point` (bound's
computed and independent designs, the design parameters as coordinates), `adaptive_step`
(bound's gap history). A quantity with a unit of its own per design parameter is one variable
per parameter (`<quantity>__<parameter>`, e.g. `estimate__c_s`; calibrate's per output:
`rms_residual__q_z_s` for `q:z_s`), so every variable has one unit: the parameter's from its
vehicle class's `parameter_info` (raises if the class does not state it), a metric's from
`METRIC_UNITS`. Text, the boxes and the settings are global attributes (JSON for tables);
`Conventions` is "CF-1.10".
"""

import json

import numpy as np
import xarray as xr

from .._analysis.calibrate import TIME_SHIFT, output_unit
from .._analysis.metrics import METRIC_LONG_NAMES, METRIC_UNITS
from .._models import described
from .report_dataset import report_array


def _var(dims, values, units: str, long_name: str, **attrs) -> xr.Variable:
    """A variable of report values (None: NaN; booleans: int8 with -1 for None)."""
    array, kind = report_array(values if dims else [values])
    array = array if dims else array.reshape(())
    meta = {"long_name": long_name, "units": units if kind in ("number", "missing") else "1",
            **attrs}  # fmt: skip
    if kind == "flag":
        meta.update(flag_values=np.array([-1, 0, 1], dtype=np.int8),
                    flag_meanings="not_applicable false true")  # fmt: skip
    return xr.Variable(dims, array, meta)


def _parameter_unit(cls: type, name: str) -> str:
    if name == TIME_SHIFT:
        return "s"
    unit = described(cls, name)["unit"]
    if unit is None:
        raise ValueError(f"parameter {name!r}: {cls.__name__}.parameter_info states no unit")
    return unit


def _metric_unit(name: str) -> str:
    if name not in METRIC_UNITS:
        raise ValueError(f"metric {name!r}: no unit in METRIC_UNITS")
    return METRIC_UNITS[name]


def _metric_name(name: str) -> str:
    return METRIC_LONG_NAMES.get(name, name.replace("_", " "))


def _attrs(**tables) -> dict:
    out = {"Conventions": "CF-1.10", "producer": "jaxhaul"}
    for key, value in tables.items():
        if value is not None:
            out[key] = value if isinstance(value, str) else json.dumps(value)
    return out


def _member_unit(cls: type, key: str) -> str:
    if key == "speed":
        return "m s-1"
    if key in ("status", "road"):
        return "1"
    if key in METRIC_UNITS:
        return METRIC_UNITS[key]
    return _parameter_unit(cls, key)


def _members(rows: list[dict], dim: str, prefix: str, cls: type, metrics: set) -> dict:
    """Tune's member rows: inputs as coordinates of `dim`, metrics as `<prefix>__<metric>`."""
    out = {}
    for key in rows[0]:
        values = [r[key] for r in rows]
        if key in metrics or key == "status":
            name = f"{prefix}__{key}"
        else:  # an input: a coordinate of the dim
            name = key if dim == "member" else f"{dim}__{key}"
        if key == "status":
            long = f"{prefix} run status (0 = ok)"
        elif key in metrics:
            long = f"{prefix}: {_metric_name(key)}"
        else:
            long = "road index" if key == "road" else key.replace("_", " ")
        out[name] = _var((dim,), values, _member_unit(cls, key), long)
    return out


def tune_dataset(report: dict, cls: type) -> xr.Dataset:
    """`jaxhaul tune`'s report; `cls` the tuned vehicle class (the parameters' units)."""
    data, coords = {}, {}
    objective = report["objective"]
    unit = _metric_unit(objective)
    n = len(report["objective_history"])
    coords["iteration"] = _var(("iteration",), list(range(n)), "1",
                               "tuning iteration (0: baseline)")
    data["objective_history"] = _var(("iteration",), report["objective_history"], unit,
                                     f"{report['aggregate']} over the members of {objective}")
    data["loss_history"] = _var(("iteration",), report["loss_history"], "1",
                                "loss: objective and penalties over the baseline's objective")
    data["penalty_history"] = _var(("iteration",), report["penalty_history"], "1",
                                   "constraint penalty part of the loss")
    for p, values in report["param_history"].items():
        data[f"param_history__{p}"] = _var(("iteration",), values, _parameter_unit(cls, p),
                                           f"design parameter {p} at each iteration")
    metrics = set(METRIC_UNITS)
    sides = [("baseline", report["baseline"], "member"), ("tuned", report["tuned"], "member")]
    if report["held_out"]:
        sides += [("held_out_baseline", report["held_out"]["baseline"], "held_out_member"),
                  ("held_out_tuned", report["held_out"]["tuned"], "held_out_member")]
    for name, side, dim in sides:
        for p, value in side["design"].items():
            data[f"{name}_design__{p}"] = _var((), value, _parameter_unit(cls, p),
                                               f"{name.replace('_', ' ')} design: {p}")
        data[f"{name}_objective"] = _var((), side["objective"], unit,
                                         f"{name.replace('_', ' ')}: {report['aggregate']} "
                                         f"of {objective}")  # fmt: skip
        data[f"{name}_feasible"] = _var((), side["feasible"], "1",
                                        f"{name.replace('_', ' ')}: every constraint met")
        for key, var in _members(side["members"], dim, name, cls, metrics).items():
            (data if "__" in key else coords)[key] = var
    data["improvement"] = _var((), report["improvement"], "1",
                               "1 - tuned objective / baseline objective")
    data["best_iteration"] = _var((), report["best_iteration"], "1", "iteration of the best design")
    return xr.Dataset(data, coords=coords, attrs=_attrs(
        objective=objective, aggregate=report["aggregate"], params=report["params"],
        constraints=report["constraints"], penalty=str(report["penalty"]),
        temperature=report["temperature"], cvar_fraction=report["cvar_fraction"]))


def calibrate_dataset(report: dict, cls: type) -> xr.Dataset:
    """`jaxhaul calibrate`'s report; `cls` the calibrated vehicle class. The covariance is
    `correlation` times the standard errors (one unit per variable: it is not written apart)."""
    params, outputs = report["params"], report["outputs"]
    data = {}
    for p in params:
        unit = _parameter_unit(cls, p)
        data[f"initial__{p}"] = _var((), report["initial"][p], unit, f"initial value of {p}")
        data[f"estimate__{p}"] = _var((), report["estimates"][p], unit, f"estimate of {p}")
        data[f"std_error__{p}"] = _var((), report["std_errors"][p], unit,
                                       f"standard error of the estimate of {p}")
    data["correlation"] = _var(("parameter", "parameter_"), report["correlation"], "1",
                               "correlation of the estimates")
    data["log_space"] = _var(("parameter",), [report["log_space"][p] for p in params], "1",
                             "fitted in log space")
    for o in outputs:
        unit, name = output_unit(cls, o), o.replace(":", "_")
        data[f"noise__{name}"] = _var((), report["noise"][o], unit,
                                      f"noise standard deviation of {o}",
                                      comment=f"from: {report['noise_source'][o]}")
        data[f"rms_residual__{name}"] = _var((), report["rms_residual"][o], unit,
                                             f"RMS residual (data - model) of {o}")
    for key, long in (("condition_number", "condition number of the scaled JᵀJ"),
                      ("cost", "least-squares cost (noise-weighted)"),
                      ("residual_variance", "residual variance s² (noise-weighted)"),
                      ("n_residuals", "number of residuals"), ("converged", "solver converged"),
                      ("num_steps", "Levenberg-Marquardt steps"),
                      ("stationarity", "first-order optimality: max |cos(residuals, J column)|"),
                      ("status", "0 = ok")):  # fmt: skip
        data[key] = _var((), report[key], "1", long)
    coords = {"parameter": _var(("parameter",), params, "1", "calibrated parameter"),
              "parameter_": _var(("parameter_",), params, "1", "calibrated parameter")}
    return xr.Dataset(data, coords=coords, attrs=_attrs(outputs=outputs,
                                                        warnings=report["warnings"]))


def bound_dataset(report: dict, cls: type) -> xr.Dataset:
    """`jaxhaul bound`'s report; `cls` the vehicle class (the box's units)."""
    metric, unit = report["metric"], _metric_unit(report["metric"])
    names = list(report["param_box"])
    data, coords = {}, {}
    for key, long in (("lipschitz", f"Lipschitz constant of {metric} per box width"),
                      ("upper", f"upper bound of {metric} over the box"),
                      ("lower", f"lower bound of {metric} over the box"),
                      ("gap", "upper bound minus the largest computed value"),
                      ("sampled_max", f"largest computed {metric}"),
                      ("sampled_min", f"smallest computed {metric}")):  # fmt: skip
        data[key] = _var((), report[key], unit, long)
    data["covering_radius"] = _var((), report["covering_radius"], "1",
                                   "covering radius of the designs in the box scaled to [0, 1]")
    data["safety"] = _var((), report["safety"], "1", "safety factor on the Lipschitz constant")
    for key, long in (("consistent", "every computed value within the bound"),
                      ("finite", "every computed value finite")):  # fmt: skip
        data[key] = _var((), report[key], "1", long)
    rows = report["design_points"]
    for p in names:
        coords[p] = _var(("design",), [r[p] for r in rows], _parameter_unit(cls, p),
                         f"design parameter {p}")
    data[metric] = _var(("design",), [r[metric] for r in rows], unit, _metric_name(metric))
    data["gradient_norm"] = _var(("design",), [r["gradient_norm"] for r in rows], unit,
                                 f"norm of the gradient of {metric} in the scaled box")
    check = report["check"]
    if check is not None:
        samples = check["samples"]
        for p in names:
            coords[f"check__{p}"] = _var(("check_point",), [s[p] for s in samples],
                                         _parameter_unit(cls, p), f"check point: {p}")
        for key, long in (("value", f"computed {metric}"), ("lower", "local lower bound"),
                          ("upper", "local upper bound")):  # fmt: skip
            data[f"check__{key}"] = _var(("check_point",), [s[key] for s in samples], unit,
                                         f"independent check point: {long}")
        data["check__violations"] = _var((), check["violations"], "1",
                                         "check points outside their bound")
        data["check__holds"] = _var((), check["holds"], "1", "the bound holds at every point")
        data["check__worst_excess"] = _var((), check["worst_excess"], unit,
                                           "largest excess over a local bound (< 0: inside)")
    adaptive = report["adaptive"]
    if adaptive is not None:
        data["adaptive__gap_history"] = _var(("adaptive_step",), adaptive["gap_history"], unit,
                                             "gap after each adaptive step")
        data["adaptive__added"] = _var((), adaptive["added"], "1", "designs added adaptively")
    return xr.Dataset(data, coords=coords, attrs=_attrs(
        metric=metric, statement=report["statement"], norm=report["norm"],
        param_box=report["param_box"],
        adaptive=None if adaptive is None else {k: v for k, v in adaptive.items()
                                                if k != "gap_history"}))  # fmt: skip


def lipschitz_dataset(report: dict, cls: type) -> xr.Dataset:
    """`jaxhaul lipschitz`'s report. L_x in 1/s (the state's SI units, as the table prints);
    L_p has no single unit (x' per unit of each parameter): units "1" and a comment say so."""
    data = {}
    mixed = {"comment": "mixed SI units: the state's rate per unit of each parameter"}
    for key, unit, extra in (("state", "s-1", {}), ("parameters", "1", mixed)):
        r = report[key]
        for bound in ("lower", "upper", "sampled"):
            data[f"{key}__{bound}"] = _var((), r[bound], unit,
                                           f"Lipschitz constant in the {key}: {bound}", **extra)
    names = list(report["terms"])
    data["terms"] = _var(("term",), [report["terms"][n] for n in names], "1",
                         "share of ||dF/dx|| at its maximiser")
    coords = {"term": _var(("term",), names, "1", "force element")}
    return xr.Dataset(data, coords=coords, attrs=_attrs(
        norm=report["norm"], units_note=report["units"],
        state_method=report["state"]["method"], parameters_method=report["parameters"]["method"],
        state_argmax=report["state"].get("argmax"),
        parameters_argmax=report["parameters"].get("argmax"), state_box=report["state_box"],
        param_box=report["param_box"], time_box=report["time_box"],
        samples=str(report["samples"]), notes=report.get("notes")))


STUDY_DATASETS = {"tune": tune_dataset, "calibrate": calibrate_dataset, "bound": bound_dataset,
                  "lipschitz": lipschitz_dataset}  # fmt: skip


def modes_dataset(report: dict, cls: type) -> xr.Dataset:
    """`jaxhaul modes`' report: frequencies, damping ratios and labels over `mode`; the static
    equilibrium per coordinate (`equilibrium__<coordinate>`, in its unit), the static tire
    forces per tire (`static_tire_force__<tire>` [N]), and a constrained vehicle's constraint
    forces (`constraint_force__<constraint>`, N or N m: units "1" and a comment)."""
    n = len(report["frequencies_hz"])
    coords = {"mode": _var(("mode",), list(range(n)), "1", "mode index (ascending frequency)")}
    data = {"frequency": _var(("mode",), report["frequencies_hz"], "Hz",
                              "undamped natural frequency"),
            "damping_ratio": _var(("mode",), report["damping_ratios"], "1", "damping ratio"),
            "label": _var(("mode",), report["labels"], "1", "what the mode moves")}  # fmt: skip
    units = dict(zip(cls.coordinate_names, cls.coordinate_units, strict=True))
    for name, value in report["equilibrium"].items():
        data[f"equilibrium__{name}"] = _var((), value, units[name],
                                            f"static equilibrium of {name} (from the "
                                            f"spring-free configuration)")  # fmt: skip
    for name, value in report["static_tire_forces"].items():
        data[f"static_tire_force__{name}"] = _var((), value, "N", f"static force of tire {name}")
    for name, value in report.get("constraint_forces", {}).items():
        data[f"constraint_force__{name}"] = _var(
            (), value, "1", f"static constraint force {name}",
            comment="N for a force row, N m for a moment row of the constraint matrix")
    return xr.Dataset(data, coords=coords, attrs=_attrs())


def bench_dataset(report: dict, cls: type) -> xr.Dataset:
    """`jaxhaul bench`'s report: the outputs per support frequency over `frequency`; the
    amplitude, settling time, static tire force and separation onset as scalars."""
    dim = ("frequency",)
    coords = {"frequency": _var(dim, report["frequencies_hz"], "Hz", "support frequency")}
    data = {}
    for key, unit, long in (
            ("min_force_ratio", "1", "minimum tire force over the static tire force"),
            ("separated_fraction", "1", "fraction of the time the tire carries no force"),
            ("separated_fraction_r0", "1", "fraction of the time the wheel centre is farther "
                                           "from the support than at rest (the seed's R > R0)"),
            ("body_acc_amplitude", "m s-2", "body acceleration amplitude after transients"),
            ("body_disp_amplitude", "m", "body displacement amplitude after transients"),
            ("force_margin", "1", "minimum of the linear tire force k_t δ + c_t δ' over the "
                                  "static force (< 0: the wheel would pull on the support)"),
            ("status", "1", "0 = ok, else the run failed")):  # fmt: skip
        if key in report:
            data[key] = _var(dim, report[key], unit, long)
    for key, unit, long in (("amplitude_m", "m", "support motion amplitude"),
                            ("settle_s", "s", "settling time before the measured window"),
                            ("static_tire_force", "N", "static tire force"),
                            ("onset_hz", "Hz", "lowest frequency at which the wheel separates "
                                               "(NaN: none in the range)")):  # fmt: skip
        data[key] = _var((), report[key], unit, long)
    return xr.Dataset(data, coords=coords, attrs=_attrs())


STUDY_DATASETS |= {"modes": modes_dataset, "bench": bench_dataset}
