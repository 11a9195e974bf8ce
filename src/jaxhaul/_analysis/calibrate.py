"""Calibration: fit chosen vehicle parameters of a ride model to measured time series.

Weighted least squares through the solver: the residuals are

    r_ij(θ) = (y_model_j(t_i − τ; p(θ)) − y_data_ij) / σ_j

for every data time t_i and output column j, with the model output interpolated linearly
(`jnp.interp`) from the scenario's save grid onto the data times. θ holds log p for every
parameter whose start value is positive (estimates are reported in SI) and p itself otherwise;
τ is an optional clock offset `time_shift` [s] (data clock = model clock + τ), fitted in linear
space. The minimiser is optimistix's Levenberg-Marquardt with reverse-mode Jacobians (diffrax's
default adjoint is reverse-mode only).

At the optimum, with J = ∂r/∂θ, N residuals and P fitted parameters:

- s² = Σ r² / (N − P): the residual variance (≈ 1 when σ_j is the true noise level); the
  covariance is s² (JᵀJ)⁻¹, so only the *relative* weights σ_j matter to it.
- covariance in SI by the chain rule, C_p = D C_θ D with D = diag(∂p/∂θ) = diag(p) for log
  parameters; standard errors √diag C_p; correlations C_ij / √(C_ii C_jj).
- condition number of the column-scaled JᵀJ (unit-free: invariant to parameter units); a
  warning when it exceeds `CONDITION_LIMIT` or a correlation exceeds `CORRELATION_LIMIT`.
"""

import dataclasses
import math
from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from .._compile import filter_jit
from .._simulate.ride import simulate_ride
from .._simulate.settings import Scenario, SolverSettings

CONDITION_LIMIT = 1e8  # cond(scaled JᵀJ) above this: the fit cannot separate the parameters
CORRELATION_LIMIT = 0.99  # |correlation| above this: the pair is not separately identifiable
SINGULAR_LIMIT = 1e14  # cond beyond this (float64 noise level): covariance reported as None
TIME_SHIFT = "time_shift"


def output_names(vehicle) -> list[str]:
    """The output names a data column may use for this vehicle."""
    names = []
    for kind in ("q", "qd", "qdd"):
        names += [f"{kind}:{c}" for c in vehicle.coordinate_names]
    names += [f"tire_force:{t}" for t in vehicle.tire_names]
    names += [f"suspension_compression:{s}" for s in vehicle.suspension_names]
    return names + ["body_acc"]


def output_index(vehicle, name: str) -> tuple[str, int]:
    """(RideSolution field, column) of an output name; ValueError if the vehicle has none."""
    if name == "body_acc":
        return "qdd", vehicle.coordinate_names.index(vehicle.body_heave)
    kind, _, item = name.partition(":")
    lists = {"q": vehicle.coordinate_names, "qd": vehicle.coordinate_names,
             "qdd": vehicle.coordinate_names, "tire_force": vehicle.tire_names,
             "suspension_compression": vehicle.suspension_names}  # fmt: skip
    if kind not in lists or item not in lists[kind]:
        raise ValueError(f"unknown output {name!r}; this vehicle has: {', '.join(output_names(vehicle))}")
    return kind, lists[kind].index(item)


def output_unit(vehicle, name: str) -> str:
    """The SI unit of an output name (`output_index`) of a vehicle (class or instance)."""
    kind, i = output_index(vehicle, name)
    if name == "body_acc":
        return "m s-2"
    if kind in ("q", "qd", "qdd"):
        unit = vehicle.coordinate_units[i]
        return {"q": unit, "qd": f"{unit} s-1", "qdd": f"{unit} s-2"}[kind]
    return {"tire_force": "N", "suspension_compression": "m"}[kind]


def model_outputs(solution, vehicle, outputs: Sequence[str]):
    """(n_time, n_outputs) array of the named outputs on the solution's save grid."""
    cols = []
    for name in outputs:
        field, i = output_index(vehicle, name)
        cols.append(getattr(solution, field)[:, i])
    return jnp.stack(cols, axis=1)


@dataclasses.dataclass
class CalibrationResult:
    """A fit: estimates and their Gauss-Newton uncertainty (see the module docstring).

    `estimates`, `std_errors`: name -> value (SI; `time_shift` in s); `covariance`,
    `correlation`: (P, P) in the order of `params` (NaN where singular); `times`, `data`,
    `fitted`, `residuals` (data − model, in data units): (n_time,) / (n_time, n_outputs).
    """

    params: list[str]
    outputs: list[str]
    estimates: dict
    initial: dict
    std_errors: dict
    covariance: np.ndarray
    correlation: np.ndarray
    condition_number: float
    cost: float  # ½ Σ r² at the optimum (weighted residuals)
    residual_variance: float  # s²
    n_residuals: int
    noise: dict  # σ per output column, and whether it was given or the column's std
    noise_source: dict
    log_space: dict
    converged: bool
    num_steps: int
    status: int  # simulation status at the estimate (0 ok)
    stationarity: float  # max_i |cos(r, J_i)| at the estimate: 0 at a least-squares optimum
    warnings: list[str]
    times: np.ndarray
    data: np.ndarray
    fitted: np.ndarray
    rms_residual: dict

    @property
    def residuals(self) -> np.ndarray:
        return self.data - self.fitted

    def report(self) -> dict:
        """A JSON-ready dict (non-finite numbers as null)."""

        def num(x):
            x = float(x)
            return x if math.isfinite(x) else None

        def mat(a):
            return [[num(v) for v in row] for row in np.asarray(a)]

        return {
            "params": self.params,
            "outputs": self.outputs,
            "estimates": {k: num(v) for k, v in self.estimates.items()},
            "initial": {k: num(v) for k, v in self.initial.items()},
            "std_errors": {k: num(v) for k, v in self.std_errors.items()},
            "covariance": mat(self.covariance),
            "correlation": mat(self.correlation),
            "condition_number": num(self.condition_number),
            "cost": num(self.cost),
            "residual_variance": num(self.residual_variance),
            "n_residuals": self.n_residuals,
            "noise": {k: num(v) for k, v in self.noise.items()},
            "noise_source": self.noise_source,
            "log_space": self.log_space,
            "rms_residual": {k: num(v) for k, v in self.rms_residual.items()},
            "converged": self.converged,
            "num_steps": self.num_steps,
            "stationarity": num(self.stationarity),
            "status": self.status,
            "warnings": self.warnings,
        }


class CalibrationProblem:
    """The residual function of one model, parameter set and output set, compiled once.

    Build it once and call `fit` for several data sets of the same length (the compiled solve
    and Jacobian are reused; the data, weights and start values are arguments, not constants).

    **Arguments:**

    - `vehicle`, `road`, `scenario`, `settings`: the model (the vehicle gives the parameter
      values that are not fitted). Its save grid should be finer than the data (interpolated).
    - `params`: vehicle parameter names to fit; `"time_shift"` adds the clock offset τ [s].
    - `outputs`: output names (`output_names(vehicle)`), one per data column.
    - `rtol`, `atol`: Levenberg-Marquardt tolerances (on θ and on the cost); `max_steps`.
    """

    def __init__(self, vehicle, road, scenario: Scenario, settings: SolverSettings = SolverSettings(),
                 *, params: Sequence[str], outputs: Sequence[str], rtol: float = 1e-6,
                 atol: float = 1e-6, max_steps: int = 64):  # fmt: skip
        fields = {f.name for f in dataclasses.fields(vehicle)}
        params = list(params)
        if not params:
            raise ValueError("no parameters to fit")
        for name in params:
            if name != TIME_SHIFT and name not in fields:
                raise ValueError(f"unknown parameter {name!r} of {type(vehicle).__name__}")
        if len(set(params)) != len(params):
            raise ValueError(f"parameters listed twice: {params}")
        for name in outputs:
            output_index(vehicle, name)
        # J has a column per parameter (a few) and a row per residual (hundreds): forward mode,
        # one tangent per parameter, is the cheap direction (about half the compile time and a
        # third of the run time of reverse mode through the solver's checkpointed adjoint)
        settings = dataclasses.replace(settings, adjoint="forward")
        self.vehicle, self.road, self.scenario, self.settings = vehicle, road, scenario, settings
        self.params, self.outputs = params, list(outputs)
        self.vehicle_params = [p for p in params if p != TIME_SHIFT]
        self.max_steps = max_steps
        self._solver = optx.LevenbergMarquardt(rtol=rtol, atol=atol)
        self._solve = filter_jit(self._solve_impl)
        # the statistics at an estimate in one program: J by forward mode, with the residuals,
        # the parameters, the fitted outputs and the run's status from the same primal pass
        self._statistics = filter_jit(jax.jacfwd(self._residuals_and_fit, has_aux=True))

    # θ -> p: exp where log_mask, identity elsewhere
    def _physical(self, theta, log_mask):
        return jnp.where(log_mask, jnp.exp(theta), theta)

    def _model_at_impl(self, p, times):
        values = dict(zip(self.params, list(p)))
        shift = values.pop(TIME_SHIFT, 0.0)
        vehicle = dataclasses.replace(self.vehicle, **values)
        sol = simulate_ride(vehicle, self.road, self.scenario, self.settings, throw=False)
        out = model_outputs(sol, vehicle, self.outputs)
        t_model = times - shift  # the data clock runs τ ahead of the model's
        fitted = jax.vmap(lambda col: jnp.interp(t_model, sol.ts, col), in_axes=1, out_axes=1)(out)
        return fitted, sol.status

    def _residuals_and_fit(self, theta, args):
        """(r, (r, p, fitted, status)): the weighted residuals, and as auxiliary output the
        same with the physical parameters, the model outputs at the data times and the run's
        status."""
        times, data, sigma, log_mask = args
        p = self._physical(theta, log_mask)
        fitted, status = self._model_at_impl(p, times)
        r = ((fitted - data) / sigma[None, :]).reshape(-1)
        r = jnp.where(status == 0, r, jnp.inf)  # a failed run is never accepted
        return r, (r, p, fitted, status)

    def _residuals(self, theta, args):
        return self._residuals_and_fit(theta, args)[0]

    def _solve_impl(self, theta0, args):
        sol = optx.least_squares(
            self._residuals, self._solver, theta0, args=args, options={"jac": "fwd"},
            max_steps=self.max_steps, throw=False,
        )  # fmt: skip
        return sol.value, sol.result == optx.RESULTS.successful, sol.stats["num_steps"]

    def fit(self, times, data, *, noise=None, initial=None, solve: bool = True) -> CalibrationResult:
        """Fit to `data` (n_time, n_outputs) at `times` (n_time,) [s].

        `noise`: σ per output (sequence or name -> value); None entries / missing names: the
        column's standard deviation. `initial`: name -> start value (default the vehicle's;
        `time_shift` 0). `solve=False`: no fit, the statistics at `initial` (an identifiability
        check before measuring: Jacobian only, nothing iterated).
        """
        times = np.asarray(times, dtype=float)
        data = np.asarray(data, dtype=float).reshape(len(times), len(self.outputs))
        sigma, source = _noise(noise, self.outputs, data)
        start = {n: (0.0 if n == TIME_SHIFT else float(getattr(self.vehicle, n))) for n in self.params}
        start.update({k: float(v) for k, v in (initial or {}).items()})
        unknown = set(start) - set(self.params)
        if unknown:
            raise ValueError(f"initial values for parameters not fitted: {sorted(unknown)}")
        log_mask = np.array([n != TIME_SHIFT and start[n] > 0 for n in self.params])
        p0 = np.array([start[n] for n in self.params])
        theta0 = jnp.asarray(np.where(log_mask, np.log(np.where(log_mask, p0, 1.0)), p0))
        args = (jnp.asarray(times), jnp.asarray(data), jnp.asarray(sigma), jnp.asarray(log_mask))
        if solve:
            theta, ok, steps = self._solve(theta0, args)
        else:
            theta, ok, steps = theta0, True, 0
        J, (r, p, fitted, status) = self._statistics(theta, args)
        J, r, p, fitted = (np.asarray(a) for a in (J, r, p, fitted))
        diag = gauss_newton_statistics(J, r, dp_dtheta=np.where(log_mask, p, 1.0))
        warnings = identifiability_warnings(self.params, diag["condition_number"], diag["correlation"])
        if int(status) != 0:
            warnings.insert(0, f"the simulation at the estimate failed (status {int(status)})")
        if solve and not bool(ok):
            warnings.append(f"Levenberg-Marquardt did not converge in {self.max_steps} steps "
                            "(raise [calibrate] max_steps or start closer)")  # fmt: skip
        dt_data = np.min(np.diff(times)) if len(times) > 1 else np.inf
        if float(self.scenario.save_every) > dt_data + 1e-12:
            warnings.append(f"the model saves every {float(self.scenario.save_every):g} s, coarser "
                            f"than the data ({dt_data:g} s): interpolation smooths the model")  # fmt: skip
        se = np.sqrt(np.diag(diag["covariance"]))
        return CalibrationResult(
            params=self.params, outputs=self.outputs,
            estimates=dict(zip(self.params, p.tolist())), initial=start,
            std_errors=dict(zip(self.params, se.tolist())), covariance=diag["covariance"],
            correlation=diag["correlation"], condition_number=diag["condition_number"],
            cost=0.5 * float(r @ r), residual_variance=diag["residual_variance"],
            n_residuals=r.size, noise=dict(zip(self.outputs, sigma.tolist())), noise_source=source,
            log_space=dict(zip(self.params, log_mask.tolist())), converged=bool(ok),
            num_steps=int(steps), status=int(status), stationarity=diag["stationarity"],
            warnings=warnings, times=times, data=data,
            fitted=fitted,
            rms_residual={o: float(np.sqrt(np.mean((data[:, j] - fitted[:, j]) ** 2)))
                          for j, o in enumerate(self.outputs)},
        )  # fmt: skip


def _noise(noise, outputs, data):
    if noise is None:
        noise = {}
    if not isinstance(noise, dict):
        noise = dict(zip(outputs, noise))
    unknown = set(noise) - set(outputs)
    if unknown:
        raise ValueError(f"noise given for outputs not fitted: {sorted(unknown)}")
    sigma, source = [], {}
    for j, name in enumerate(outputs):
        if noise.get(name) is not None:
            s, source[name] = float(noise[name]), "given"
        else:
            s, source[name] = float(np.std(data[:, j])), "column std"
        if not (s > 0 and math.isfinite(s)):
            raise ValueError(f"noise scale of {name!r} must be > 0 (a constant column has std 0: "
                             f"give noise = {{{name!r} = sigma}}); got {s!r}")  # fmt: skip
        sigma.append(s)
    return np.array(sigma), source


def gauss_newton_statistics(J, r, dp_dtheta) -> dict:
    """Covariance (SI), correlation, condition number, s² and the stationarity (max_i
    |J_iᵀ r| / (‖J_i‖ ‖r‖), the first-order optimality: 0 at the optimum) from the weighted
    residuals `r` (N,) and their Jacobian `J` (N, P) in θ; `dp_dtheta` (P,): the chain-rule
    factors."""
    J, r = np.asarray(J, float), np.asarray(r, float)
    n, m = J.shape
    s2 = float(r @ r) / max(n - m, 1)
    norms = np.linalg.norm(J, axis=0)
    scale = np.where(norms > 0, norms, 1.0)
    Js = J / scale
    sv = np.linalg.svd(Js, compute_uv=False)
    cond = float((sv[0] / sv[-1]) ** 2) if sv[-1] > 0 and np.all(norms > 0) else math.inf
    if cond < SINGULAR_LIMIT:
        cov_theta = s2 * np.linalg.inv(Js.T @ Js) / np.outer(scale, scale)
        D = np.asarray(dp_dtheta, float)
        cov = cov_theta * np.outer(D, D)
        sd = np.sqrt(np.diag(cov))
        corr = cov / np.outer(sd, sd)
    else:
        cov = np.full((m, m), np.nan)
        corr = np.full((m, m), np.nan)
        # the unit-free correlation of the normal matrix still shows which pair collapses
    # first-order optimality, unit-free: the largest |cosine| between r and a column of J (0 at a
    # least-squares optimum, where r is orthogonal to every column)
    r_norm = float(np.linalg.norm(r))
    stationarity = float(np.max(np.abs(Js.T @ r)) / r_norm) if r_norm > 0 else 0.0
    return {"covariance": cov, "correlation": corr, "condition_number": cond,
            "residual_variance": s2, "scaled_normal_matrix": Js.T @ Js,
            "stationarity": stationarity}  # fmt: skip


def identifiability_warnings(params, condition_number, correlation) -> list[str]:
    """Warnings for an ill-conditioned fit: the condition number and strongly correlated pairs."""
    out = []
    if not condition_number < CONDITION_LIMIT:
        out.append(f"ill-conditioned: cond(scaled JᵀJ) = {condition_number:.3g} > "
                   f"{CONDITION_LIMIT:g}: the outputs cannot determine all of "
                   f"{', '.join(params)} (fix some parameters or add outputs)")  # fmt: skip
    corr = np.asarray(correlation)
    for i in range(len(params)):
        for j in range(i + 1, len(params)):
            if abs(corr[i, j]) > CORRELATION_LIMIT:
                out.append(f"parameters {params[i]} and {params[j]} are not separately identifiable "
                           f"from these outputs (correlation {corr[i, j]:+.4f})")  # fmt: skip
    return out


def calibrate(vehicle, road, scenario: Scenario, settings: SolverSettings = SolverSettings(), *,
              times, data: dict, params: Sequence[str], noise=None, initial=None,
              max_steps: int = 64) -> CalibrationResult:  # fmt: skip
    """Fit `params` of `vehicle` to `data` (output name -> (n_time,) values at `times` [s]).

    One-shot form of `CalibrationProblem(...).fit(...)`; see the module docstring.
    """
    outputs = list(data)
    problem = CalibrationProblem(vehicle, road, scenario, settings, params=params,
                                 outputs=outputs, max_steps=max_steps)  # fmt: skip
    values = np.stack([np.asarray(data[o], float) for o in outputs], axis=1)
    return problem.fit(times, values, noise=noise, initial=initial)
