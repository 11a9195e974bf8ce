"""Allowances for comparing two adaptive ride runs, derived from the solver's tolerance.

Two runs of the same motion (different steps: shared against independent, a constrained
vehicle against its hand-parametrised twin, a batch against single runs) differ by at most the
sum of their global errors. The bound used here, for each state component k:

    |x_a,k − x_b,k| ≤ (N_a + N_b) √n (rtol S_k + atol).

- Each accepted step keeps the controller's scaled error estimate, the RMS over the n state
  components of e_k / (rtol |x_k| + atol), at most 1, so no component's local error exceeds
  √n (rtol S_k + atol), S_k = max |x_k| over the run (Tsit5 propagates the 5th-order
  solution, whose local error is below the 4th-order estimate the controller bounds).
- The vehicles are damped and their tires and springs passive, so an error made at one step is
  not amplified by the later ones: the global error is at most the sum of the N local errors.

Quantities computed from the state inherit the state bound through their Lipschitz constants
(`output_gaps`): accelerations through |∂q̈/∂x| = |M⁻¹ ∂f/∂x| (with the multipliers' projection
for a constrained vehicle), tire forces through the tire rate and damping, damper powers
μ ṡ² through 2 μ max|ṡ|. The Jacobians are taken at the static state with every tire on the
road: a lifted tire only removes its (diagonal, positive) rate, so |∂f/∂q| is largest there.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import jaxhaul as jh
from jaxhaul._mechanics.constraints import AbstractConstrainedSystem
from jaxhaul._mechanics.euler_lagrange import generalized_force_balance, mass_matrix
from jaxhaul._vehicle.ride_system import ride_core

from .helpers import global_error_bound


def state_gap(runs, settings, free, n_state=None):
    """Bounds on |q_a − q_b| and |q̇_a − q̇_b| (n_dof,) each, full coordinates, for the runs
    `runs` = [(solution, n_state), ...] of the same motion (or solutions with `n_state` given):
    Σ_runs N √n (rtol S_k + atol), S_k the largest |x_k| in any of them. `free`: the columns
    that are integrated (a prescribed X is the same function of time in both: gap 0)."""
    runs = [r if isinstance(r, tuple) else (r, n_state) for r in runs]
    q = np.concatenate([np.asarray(s.q).reshape(-1, np.shape(s.q)[-1]) for s, _ in runs])
    qd = np.concatenate([np.asarray(s.qd).reshape(-1, np.shape(s.qd)[-1]) for s, _ in runs])
    mask = np.zeros(q.shape[1])
    mask[np.asarray(free)] = 1.0

    def gap(x):  # helpers.global_error_bound of each run, summed
        scale = np.max(np.abs(x), axis=0)
        bound = sum(global_error_bound(np.max(np.asarray(s.num_steps)), n, settings, scale)
                    for s, n in runs)  # fmt: skip
        return bound * mask

    return gap(q), gap(qd)


@eqx.filter_jit
def _force_jacobians(system, t, q, qd):
    """(M, ∂f/∂q, ∂f/∂q̇) of M q̈ = f at (t, q, q̇)."""
    f = lambda x, v: generalized_force_balance(system, t, x, v)  # noqa: E731
    return (mass_matrix(system, t, q), *jax.jacfwd(f, argnums=(0, 1))(q, qd))


@eqx.filter_jit
def _kinematic_jacobians(vehicle, q):
    """∂s/∂q of the suspension compressions and ∂h/∂q of the wheel heights."""
    return jax.jacfwd(vehicle.suspension_compression)(q), jax.jacfwd(vehicle.wheel_heights)(q)


def output_gaps(vehicle, road, scenario, solution, dq, dqd):
    """Bounds on the differences of the outputs computed from states that differ by at most
    (dq, dqd): a dict field -> (n_column,) for qdd, tire_force, suspension_power and, for a
    constrained vehicle, multipliers. `solution`: one of the runs (its static state and its
    largest damper rates). Small-angle kinematics only (s, h and A linear in q)."""
    if vehicle.kinematics != "small-angle" or vehicle.has_suspension_forces():
        raise ValueError("output_gaps needs linear kinematics and linear dampers")
    system = jh.ride_system(vehicle, road, scenario)
    full = ride_core(system)  # all coordinates, a prescribed X among them
    q0, qd0 = jnp.asarray(solution.q[0]), jnp.asarray(solution.qd[0])
    M, f_q, f_qd = (np.asarray(a) for a in _force_jacobians(full, jnp.asarray(0.0), q0, qd0))
    J_s, J_h = (np.abs(np.asarray(a)) for a in _kinematic_jacobians(vehicle, q0))
    df = np.abs(f_q) @ dq + np.abs(f_qd) @ dqd  # |δf| [N, N m]
    free = np.asarray([full.coordinate_names.index(n) for n in system.coordinate_names])
    gaps = {}
    constrained = isinstance(system, AbstractConstrainedSystem)
    if len(free) < len(q0) and constrained:
        raise ValueError("output_gaps: a constrained vehicle with a prescribed X is not covered")
    if len(free) < len(q0):  # X held at its speed (Ẍ = 0): M_ff q̈_f = f_f
        gaps["qdd"] = np.zeros(len(q0))
        gaps["qdd"][free] = np.abs(np.linalg.inv(M[np.ix_(free, free)])) @ df[free]
        M = None
    else:
        inv_m = np.linalg.inv(M)
    if constrained:
        # λ = S⁻¹ (c − A M⁻¹ f), S = A M⁻¹ Aᵀ, c = −2α A q̇ − β² g (A constant: no drift term);
        # q̈ = M⁻¹ (f + Aᵀ λ)
        A = np.asarray(vehicle.constraint_matrix(q0))
        alpha, beta = vehicle.baumgarte
        dc = 2 * alpha * np.abs(A) @ dqd + beta**2 * np.abs(A) @ dq
        inv_s = np.linalg.inv(A @ inv_m @ A.T)
        gaps["multipliers"] = np.abs(inv_s @ A @ inv_m) @ df + np.abs(inv_s) @ dc
        project = inv_m - inv_m @ A.T @ inv_s @ A @ inv_m
        gaps["qdd"] = np.abs(project) @ df + np.abs(inv_m @ A.T @ inv_s) @ dc
    elif M is not None:
        gaps["qdd"] = np.abs(inv_m) @ df
    # tire force k_t max(δ, 0) + c_t δ̇ (clamped ≥ 0): Lipschitz k_t in δ, c_t in δ̇, and the
    # road under each tire is the same function of time in both runs
    k_t, c_t = np.asarray(vehicle.tire_rates()), np.asarray(vehicle.tire_damping())
    gaps["tire_force"] = k_t * (J_h @ dq) + c_t * (J_h @ dqd)
    # damper power μ ṡ²: |δP| ≤ 2 μ max|ṡ| |δṡ| + μ |δṡ|², max|ṡ| = sqrt(max P / μ)
    mu = np.asarray(vehicle.suspension_damping())
    rate = np.sqrt(np.max(np.asarray(solution.suspension_power), axis=0) / mu)
    ds = J_s @ dqd
    gaps["suspension_power"] = 2 * mu * rate * ds + mu * ds**2
    return gaps


def integrated_state_size(vehicle, road, scenario):
    """n of the controller's RMS norm: 2 × the integrated coordinates, and their columns."""
    system = jh.ride_system(vehicle, road, scenario)
    names = system.coordinate_names
    return 2 * len(names), [vehicle.coordinate_names.index(n) for n in names]
