"""Allowances for comparing two adaptive solutions of one ride, derived from the solver's
tolerances (used by test_batch_grad, test_testing and test_sweep).

One accepted step of an adaptive solve passes the controller's test: the RMS norm over the n
state components of e_i / (atol + rtol |y_i|) is at most 1, so each component's local error
estimate is at most sqrt(n) (atol + rtol |y_i|). The ride systems here are damped (suspension
and tire dampers, no negative stiffness): their flow does not amplify a perturbation, so the
global error of a run of N accepted steps is at most the sum of the local errors,
N sqrt(n) (atol + rtol max|y|). Two runs of the same problem (batched and alone, shared and
independent steps, a sweep and a single run) differ by at most the sum of their two bounds.

Outputs that are functions of the state (q̈, tire forces) inherit the state error times their
sensitivity to the state: |δ out_i| <= Σ_j |∂out_i/∂x_j| |δx_j|. The ride fields are linear in
the state with every tire in contact (small-angle kinematics), and contact only switches rows
off (max(0, ·) is 1-Lipschitz), so the Jacobian at the static equilibrium bounds it everywhere.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from jaxhaul._simulate import ride as _ride

from .helpers import step_error_bound


def state_bound(num_steps, n_state: int, rtol: float, atol: float, scale) -> np.ndarray:
    """N sqrt(n) (atol + rtol scale): a run's global error in a component of size <= scale."""
    return np.asarray(num_steps, dtype=float) * step_error_bound(n_state, rtol, atol, scale)


@eqx.filter_jit
def _jacobians(vehicle, road, scenario):
    system, field, x0, _ = _ride._start(vehicle, road, scenario, False)
    full = system.innermost

    def outputs(x):
        out = _ride._outputs(system, field, full, jnp.zeros(()), x)
        return out[2], out[3]  # q̈ (full coordinates), tire forces

    jac_qdd, jac_tire = jax.jacfwd(outputs)(x0)
    return jac_qdd, jac_tire, system.n_dof


def sensitivities(vehicle, road, scenario) -> dict:
    """{"qdd": (L_q, L_qd), "tire_force": (L_q, L_qd)}: max over outputs of Σ_j |∂out/∂x_j|
    over the coordinates and over the rates of the integrated state, at the static equilibrium;
    and "n_state", the number of integrated state components."""
    jac_qdd, jac_tire, n = _jacobians(vehicle, road, scenario)
    n = int(n)
    result = {"n_state": 2 * n}
    for name, jac in (("qdd", jac_qdd), ("tire_force", jac_tire)):
        jac = np.abs(np.asarray(jac))
        result[name] = (float(jac[:, :n].sum(axis=1).max()), float(jac[:, n:].sum(axis=1).max()))
    return result


def run_bounds(sol, n_state: int, rtol: float, atol: float) -> tuple[float, float]:
    """(δq, δq̇): the global-error bounds of one run (one design) in its coordinates and rates,
    from its accepted steps and its largest |q|, |q̇| (every component bounded by the largest)."""
    steps = float(sol.num_steps)
    dq = float(state_bound(steps, n_state, rtol, atol, np.abs(np.asarray(sol.q)).max()))
    dv = float(state_bound(steps, n_state, rtol, atol, np.abs(np.asarray(sol.qd)).max()))
    return dq, dv


def pair_allowances(a, b, sens: dict, rtol: float, atol: float, rtol_b=None, atol_b=None
                    ) -> dict:  # fmt: skip
    """Allowed |a − b| per field for two runs a and b (RideSolution-like, one design) of one
    problem, a at (rtol, atol) and b at (rtol_b, atol_b) (default: the same): the sum of their
    global-error bounds, for q and q̇ directly, for q̈ and tire forces through the sensitivities."""
    n = sens["n_state"]
    qa, va = run_bounds(a, n, rtol, atol)
    rtol_b, atol_b = (rtol if rtol_b is None else rtol_b), (atol if atol_b is None else atol_b)
    qb, vb = run_bounds(b, n, rtol_b, atol_b)
    dq, dv = qa + qb, va + vb
    out = {"q": dq, "qd": dv}
    for name in ("qdd", "tire_force"):
        lq, lv = sens[name]
        out[name] = lq * dq + lv * dv
    return out


def assert_pair_close(a, b, allowed: dict, what: str = "") -> None:
    """|a.field − b.field| <= allowed[field] element-wise, with the worst excess in the message."""
    for field, allow in allowed.items():
        x, y = np.asarray(getattr(a, field)), np.asarray(getattr(b, field))
        diff = float(np.max(np.abs(x - y)))
        assert diff <= allow, f"{what}{field}: max |diff| {diff:.3e} > allowed {allow:.3e}"
