"""diffrax integration, the one module that calls it: a Lagrangian system's normal form (one
system, or a batch of designs integrated as one system with shared steps), and end states of
small auxiliary fields (`solve_end_state`)."""

from collections.abc import Callable

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._custom_types import State
from .._mechanics.constraints import constrained_normal_form
from .._mechanics.euler_lagrange import normal_form
from .._mechanics.system import AbstractLagrangianSystem
from .contact_events import WrappedController, contact_event_parts, has_contact_events
from .fused_rk import FusedERK
from .settings import IMPLICIT_METHODS, METHODS, SolverSettings


class Trajectory(eqx.Module):
    """States of one run at the save times.

    **Attributes:**

    - `ts` [s]; `q`, `qd`: coordinates and rates, shape (n_time, n_dof), or (n_design, n_time,
      n_dof) from `integrate_shared`.
    - `result`: the diffrax `RESULTS` item (successful, max_steps_reached, ...).
    - `num_steps`: accepted steps taken.
    """

    ts: Float[Array, " n_time"]
    q: Float[Array, "*batch n_time n_dof"]
    qd: Float[Array, "*batch n_time n_dof"]
    result: dfx.RESULTS
    num_steps: Array


def integrate(
    system: AbstractLagrangianSystem,
    ts: Float[Array, " n_time"],
    x0: State,
    settings: SolverSettings = SolverSettings(),
    *,
    throw: bool = True,
    t0=None,
    baumgarte=(0.0, 0.0),
) -> Trajectory:
    """Integrate x' = F(t, x) from x0 at t0 (default ts[0]), saving at `ts`.

    **Arguments:**

    - `system`: any Lagrangian system.
    - `ts` [s]: increasing save times.
    - `x0`: initial (q, q̇).
    - `settings`: tolerances, method, step limits.
    - `throw`: raise on solver failure; with False the failure is in `Trajectory.result`.
    - `t0` [s]: start time, at or before ts[0]: a settling period before the save times,
      stepped by the error control alone (`settings.dtmax`, or the save interval, caps the
      steps from ts[0] on), which costs steps, not memory.
    - `baumgarte`: (alpha, beta) [1/s] drift control of an `AbstractConstrainedSystem`, whose
      constraints enter by multipliers (`constrained_normal_form`); ignored otherwise.
    """
    n = system.n_dof
    if jnp.shape(x0) != (2 * n,):
        raise ValueError(f"x0 must have shape ({2 * n},) = (q, qd); got {jnp.shape(x0)}")
    t_start = ts[0] if t0 is None else t0
    constrained = system.constrained
    if constrained:  # the constraints by multipliers (docs/constraints.md), never dropped
        field = constrained_normal_form(system, t_start, baumgarte=baumgarte)
    else:
        field = normal_form(system, t_start, check=throw)
    events = settings.contact_events is not False and has_contact_events(field, t_start, x0)
    solution = solve_field(field, ts, x0, settings, throw=throw, t0=t_start, events=events,
                      settle=t0 is not None, solver=solver_of(settings, constrained=constrained))
    ys, steps = solution.ys, solution.stats["num_accepted_steps"]
    return Trajectory(ts, ys[:, :n], ys[:, n:], solution.result, steps)


def solver_of(settings: SolverSettings, *, constrained: bool = False) -> dfx.AbstractSolver:
    """The diffrax solver for `settings.method`; Tsit5 and Dopri5 with their stages fused
    (`FusedERK`: the same steps, several times cheaper per step on small systems), except for
    a `constrained` normal form. There every stage solves for the multipliers, the
    per-stage overhead that fusing removes is small beside that solve, and the stages written
    out inline the field once per stage: diffrax's own loop over the stages traces it once.
    Measured on the 2-core machine (one run, rtol 1e-8): the hitched trailer truck compiles in
    3.0 s instead of 5.0 s and runs in 9.9 ms instead of 15.4 ms; the seed-002 car in 4.6 s
    instead of 10.3 s, and 44 ms instead of 88 ms."""
    if FusedERK.supports(settings.method) and not constrained:
        return FusedERK.of(settings.method)
    return settings.solver()


def worst_design_rms(scaled_error: Array) -> Array:
    """Step-size control norm of a batch integrated as one system, state (n_design, n_state):
    each design's RMS scaled error, then the maximum over designs, so every design meets the
    tolerance. Non-finite designs are left out (they are flagged afterwards, and must not stall
    the others)."""
    rms = jnp.sqrt(jnp.mean(scaled_error**2, axis=-1))
    return jnp.max(jnp.where(jnp.isfinite(rms), rms, 0.0))


class CappedFrom(WrappedController):
    """`controller`'s step sizes, with the steps after `t_cap` [s] at most `dtmax` [s] long and
    none before it ending later than `t_cap` (unless within `dtmax` of it): a settling period
    stepped by the error control alone, then a record stepped no coarser than its samples."""

    t_cap: Array
    dtmax: Array

    def _clip(self, t0, t1):
        return jnp.minimum(t1, jnp.maximum(self.t_cap, t0 + self.dtmax))

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        t_next, state = self.controller.init(terms, t0, t1, y0, dt0, args, func, error_order)
        return self._clip(t0, t_next), state

    def adapt_step_size(self, t0, t1, y0, y1_candidate, args, y_error, error_order,
                        controller_state):  # fmt: skip
        accept, next_t0, next_t1, jump, state, result = self.controller.adapt_step_size(
            t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state
        )
        return accept, next_t0, self._clip(next_t0, next_t1), jump, state, result


# largest |h λ| of an explicit step at a regularised switch's rate λ: half each method's real
# stability interval (3.51, 3.31, 5.17 and 2.0, from diffrax's tableaus), where its step
# factor R(h λ) on that mode is 0.18, 0.20, 0.075 and 0.50 (exact e^{h λ}: 0.17, 0.19, 0.076,
# 0.37), falling monotonically from 1 at h λ = 0 (tests/test_narrow_switch_gradients.py)
SMOOTHING_STEP = {"tsit5": 1.75, "dopri5": 1.65, "dopri8": 2.58, "heun": 1.0}


def smoothing_step(rate, method: str) -> Array:
    """The longest step [s] of the explicit `method` on a mode decaying (or growing) at `rate`
    [1/s]: `SMOOTHING_STEP[method]` / |rate| (inf at rate 0).

    Where a regularised switch is in its narrow layer (dry friction sticking, an adaptive
    damper switching), the state moves there on a mode of rate λ ~ P / (v_f m). Left to itself,
    an explicit method's error control steps there at the edge of its stability region, where
    its factor R(h λ) on that mode nears −1: the state stays within tolerance, since that
    mode's share of it is nil, but the state's derivative is the same method applied to the
    variational equation, whose forcing keeps exciting the mode, and it never decays. The
    error control does not see it: reverse mode through Tsit5 gave the wrong sign at v_f = 1e-4
    m/s (docs/lipschitz_failures.md). At half the stability interval the mode is damped by
    R ≤ 0.5 per step, as in the exact solution, and the derivative is right (measured at
    |h λ| = 1, 2, 2.5 and 3 alike). A step size, so never differentiated."""
    rate = jnp.abs(jax.lax.stop_gradient(jnp.asarray(rate, dtype=float)))
    positive = rate > 0
    return jnp.where(positive, SMOOTHING_STEP[method] / jnp.where(positive, rate, 1.0), jnp.inf)


def smoothing_step_cap(system, t0, y0, method: str = "tsit5") -> Callable | None:
    """`(t, y) -> ` the longest step [s] of the explicit `method` at `system`'s regularised
    switches in state y (`smoothing_step` of its `smoothing_rate`), or None when the system
    declares none (checked at (t0, y0), at trace time) or the method is implicit (stable at
    any h λ ≤ 0)."""
    n = system.n_dof
    if method in IMPLICIT_METHODS or system.smoothing_rate(t0, y0[:n], y0[n:]) is None:
        return None
    return lambda t, y: smoothing_step(system.smoothing_rate(t, y[:n], y[n:]), method)


class SmoothingCap(WrappedController):
    """`controller`'s step sizes, each at most `cap(t, y)` [s] at the time and state it starts
    from (`smoothing_step_cap`): an explicit method's steps where a regularised switch is in
    its layer."""

    cap: Callable

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        t_next, state = self.controller.init(terms, t0, t1, y0, dt0, args, func, error_order)
        return jnp.minimum(t_next, t0 + self.cap(t0, y0)), state

    def adapt_step_size(self, t0, t1, y0, y1_candidate, args, y_error, error_order,
                        controller_state):  # fmt: skip
        accept, next_t0, next_t1, jump, state, result = self.controller.adapt_step_size(
            t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state
        )
        y_next = jnp.where(accept, y1_candidate, y0)
        return accept, next_t0, jnp.minimum(next_t1, next_t0 + self.cap(next_t0, y_next)), \
            jump, state, result


def solve_field(field, ts, y0, settings, *, throw, norm=None, t0=None, events=False,
                solver=None, settle=False, step_cap=None):
    """The diffrax solve of x' = `field`(t, x) from y0, saved at `ts`: `settings`' method (or
    `solver`), tolerances and adjoint, steps capped at `settings.dtmax` (None: the save
    interval; with `settle`, only from ts[0] on), contact `events` if asked: the solve behind
    every ride, rail and car run. An explicit method's steps are also capped by `step_cap`
    (t, y) [s] (None: `smoothing_step_cap` of `field.system`, where the field has one)."""
    dtmax = settings.dtmax
    if dtmax is None and ts.shape[0] > 1:
        dtmax = ts[1] - ts[0]
    if step_cap is None and hasattr(field, "system"):
        step_cap = smoothing_step_cap(field.system, ts[0] if t0 is None else t0, y0,
                                      settings.method)  # fmt: skip
    controller_norm = {} if norm is None else dict(norm=norm)
    term = dfx.ODETerm(lambda t, y, args: field(t, y))
    solver = solver_of(settings) if solver is None else solver
    settling = settle and dtmax is not None  # from t0 to ts[0] uncapped (`integrate`'s t0)
    controller = dfx.PIDController(
        rtol=settings.rtol, atol=settings.atol, dtmax=None if settling else dtmax,
        **controller_norm,
    )  # fmt: skip
    if settling:
        controller = CappedFrom(controller, jnp.asarray(ts[0], dtype=float),
                                jnp.asarray(dtmax, dtype=float))  # fmt: skip
    if step_cap is not None:
        controller = SmoothingCap(controller, step_cap)
    if events:  # steps end at contact switches (contact_events.py); tolerance: atol [m]
        term, solver, controller = contact_event_parts(field, controller, solver, settings.atol)
    return dfx.diffeqsolve(
        term,
        solver,
        t0=ts[0] if t0 is None else t0,
        t1=ts[-1],
        dt0=None,
        y0=y0,
        saveat=dfx.SaveAt(ts=ts),
        stepsize_controller=controller,
        max_steps=settings.max_steps,
        throw=throw,
        adjoint=settings.diffrax_adjoint(),
    )


def integrate_shared(
    batch_field: Callable[[Array, Array], Array],
    ts: Float[Array, " n_time"],
    x0s: Float[Array, "n_design n_state"],
    settings: SolverSettings = SolverSettings(),
    step_cap=None,
) -> Trajectory:
    """Integrate a batch of designs as one system X' = F(t, X), X of shape (n_design, 2 n_dof).

    All designs take the same steps, sized by the worst design's error (`worst_design_rms`),
    so each still meets `settings`' tolerances. Per step this is one fused update of the whole
    batch, and anything that depends on t only (the road under a driven X) is evaluated once per
    stage for the batch. The trade-off: a design's steps, and so its rounding, depend on the
    other designs in the batch (results agree with `integrate` to the tolerance, not bit for
    bit), and one stiff design sets the step for all. Never raises: failures are in `result`.
    `step_cap`: (t, X) -> the batch's longest step [s] at its regularised switches (the
    smallest of its designs' `smoothing_step`), or None.
    """
    n = x0s.shape[-1] // 2
    solution = solve_field(batch_field, ts, x0s, settings, throw=False, norm=worst_design_rms,
                           step_cap=step_cap)  # fmt: skip
    ys = jnp.moveaxis(solution.ys, 0, 1)  # (n_design, n_time, n_state)
    return Trajectory(
        ts, ys[..., :n], ys[..., n:], solution.result, solution.stats["num_accepted_steps"]
    )


def solve_end_state(field: Callable[[Array, Array], Array], t0, t1, y0, *, rtol: float,
                    atol: float, max_steps: int, method: str = "tsit5", jump_ts=None,
                    checkpoints: int | None = None, throw: bool = False):
    """(y(t1), diffrax result) of y' = `field`(t, y) from y0 at t0, only the end state saved:
    the solve behind the fleet's stops and accelerations (the speed as the independent
    variable, `jump_ts` at the phase boundaries or gear shifts) and the energy balance's
    interval works (`jaxhaul.testing`). PID steps at `rtol`, `atol`; reverse-mode gradients
    through diffrax's checkpointed adjoint (`checkpoints`: None, diffrax's choice)."""
    solution = dfx.diffeqsolve(
        dfx.ODETerm(lambda t, y, args: field(t, y)), METHODS[method](), t0=t0, t1=t1, dt0=None,
        y0=y0, saveat=dfx.SaveAt(t1=True),
        stepsize_controller=dfx.PIDController(rtol=rtol, atol=atol, jump_ts=jump_ts),
        max_steps=max_steps, throw=throw,
        adjoint=dfx.RecursiveCheckpointAdjoint(checkpoints=checkpoints),
    )  # fmt: skip
    return solution.ys[-1], solution.result
