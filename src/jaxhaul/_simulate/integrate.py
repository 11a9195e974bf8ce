"""diffrax integration of a Lagrangian system's normal form."""

import diffrax as dfx
import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._custom_types import State
from .._mechanics.euler_lagrange import normal_form
from .._mechanics.system import AbstractLagrangianSystem
from .settings import SolverSettings


class Trajectory(eqx.Module):
    """States of one run at the save times.

    **Attributes:**

    - `ts` [s]; `q`, `qd`: coordinates and rates, shape (n_time, n_dof).
    - `result`: the diffrax `RESULTS` item (successful, max_steps_reached, ...).
    - `num_steps`: accepted steps taken.
    """

    ts: Float[Array, " n_time"]
    q: Float[Array, "n_time n_dof"]
    qd: Float[Array, "n_time n_dof"]
    result: dfx.RESULTS
    num_steps: Array


def integrate(
    system: AbstractLagrangianSystem,
    ts: Float[Array, " n_time"],
    x0: State,
    settings: SolverSettings = SolverSettings(),
    *,
    throw: bool = True,
) -> Trajectory:
    """Integrate x' = F(t, x) from x0 at ts[0], saving at `ts`.

    **Arguments:**

    - `system`: any Lagrangian system.
    - `ts` [s]: increasing save times.
    - `x0`: initial (q, q̇).
    - `settings`: tolerances, method, step limits.
    - `throw`: raise on solver failure; with False the failure is in `Trajectory.result`.
    """
    n = system.n_dof
    if jnp.shape(x0) != (2 * n,):
        raise ValueError(f"x0 must have shape ({2 * n},) = (q, qd); got {jnp.shape(x0)}")
    field = normal_form(system, ts[0], check=throw)
    dtmax = settings.dtmax
    if dtmax is None and ts.shape[0] > 1:
        dtmax = ts[1] - ts[0]
    solution = dfx.diffeqsolve(
        dfx.ODETerm(field),
        settings.solver(),
        t0=ts[0],
        t1=ts[-1],
        dt0=None,
        y0=x0,
        saveat=dfx.SaveAt(ts=ts),
        stepsize_controller=dfx.PIDController(rtol=settings.rtol, atol=settings.atol, dtmax=dtmax),
        max_steps=settings.max_steps,
        throw=throw,
    )
    return Trajectory(
        ts, solution.ys[:, :n], solution.ys[:, n:], solution.result, solution.stats["num_accepted_steps"]
    )
