"""Contact changes as events: steps end where a one-sided contact engages or releases.

An explicit Runge-Kutta step across a tire's landing or lift-off evaluates its stages on both
sides of the switch. Its error control shrinks such a step until the *value* is accurate, but the
step's *derivative* (what `jax.grad` differentiates) keeps an error of the order of the step
times the jump in the Jacobian: summed over many contact changes, gradients of a bouncing wheel
come out 1 % off. Here:

1. Over each step the contacts' states (modes) are held at their state at the step's start, so
   every step integrates a smooth vector field (`AbstractLagrangianSystem.with_contact_modes`).
2. The step-size controller rejects a step at whose end a contact is beyond its switch by more
   than `tol` (in the units of `contact_guards`, metres for tires) and retries it to the secant
   estimate of the switching time, until the step ends at the switch within `tol`.
3. The next step starts in the new mode (chosen by the direction in which the switching function
   moves when it is within `tol` of zero). Where the vector field jumps at the switch (a damped
   tire landing: the force jumps by μ δ'), the saltation term (F_before − F_after) ∂t_s/∂p is
   added to the state's derivative, so gradients are right on both sides of every event.

The values are those of the switching model to the tolerances; only the steps differ.
"""

import dataclasses
from collections.abc import Callable

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
from diffrax._root_finder import use_stepsize_tol

from .._custom_types import ScalarLike
from .._mechanics.constraints import ConstrainedNormalForm
from .._mechanics.euler_lagrange import NormalForm

AnyField = NormalForm | ConstrainedNormalForm  # x' = F(t, x) of a system, constrained or not
SECANT_CLIP = (0.01, 0.99)  # a retried step is cut to this fraction range of the rejected one


def has_contact_events(field: AnyField, t0, x0) -> bool:
    """Whether the system behind `field` has switching contacts (trace-time check)."""
    n = field.system.n_dof
    return field.system.contact_guards(t0, x0[:n], x0[n:]) is not None


def field_in_mode(field: AnyField, mode) -> AnyField:
    """`field` with the contacts held at `mode` (None: they switch by themselves)."""
    if mode is None:
        return field
    return dataclasses.replace(field, system=field.system.with_contact_modes(mode))


def _guards(system, t, y):
    n = system.n_dof
    return system.contact_guards(t, y[:n], y[n:])


def contact_modes(field: AnyField, t, y, f, tol: ScalarLike):
    """Each contact's state over a step from (t, y): engaged where the switching function is above
    `tol`, released below −`tol`, and in between by the direction it moves along f = y'."""
    system = field.system
    t = jnp.asarray(t, dtype=y.dtype)
    g, g_rate = jax.jvp(lambda tt, yy: _guards(system, tt, yy), (t, y), (jnp.ones_like(t), f))
    return jnp.where(jnp.abs(g) > tol, g > 0, g_rate > 0)


def _zeros_for_none(primal, tangent):
    if tangent is None and eqx.is_inexact_array(primal):
        return jnp.zeros_like(primal)
    return tangent


@eqx.filter_custom_jvp
def _enter_modes(y0, field, t0, before, after):
    """y0, unchanged in value; in its derivative, the saltation of the contacts switched from
    `before` to `after` at t0 (see the module docstring)."""
    return y0


@_enter_modes.def_jvp
def _enter_modes_jvp(primals, tangents):
    y0, field, t0, before, after = primals
    y0_dot, field_dot = tangents[0], tangents[1]
    y0_dot = jnp.zeros_like(y0) if y0_dot is None else y0_dot
    field_dot = jtu.tree_map(_zeros_for_none, field, field_dot, is_leaf=lambda x: x is None)
    t0 = jnp.asarray(t0, dtype=y0.dtype)

    def guards(fld, y):
        return _guards(fld.system, t0, y)

    # first-order shift of each switching time: g(t_s) = 0 → ∂t_s = −∂g / ġ
    _, g_dot = eqx.filter_jvp(guards, (field, y0), (field_dot, y0_dot))
    f_before = field_in_mode(field, before)(t0, y0)
    _, g_rate = jax.jvp(lambda tt: _guards(field.system, tt, y0 + (tt - t0) * f_before),
                        (t0,), (jnp.ones_like(t0),))  # fmt: skip
    changed = before != after
    safe_rate = jnp.where(changed & (g_rate != 0), g_rate, 1.0)
    shift = jnp.where(changed & (g_rate != 0), -g_dot / safe_rate, 0.0)
    # (F_before − F_after) for each contact switched alone: the state's jump in derivative
    out_dot = y0_dot
    for i in range(before.shape[0]):
        alone = before.at[i].set(after[i])
        jump = f_before - field_in_mode(field, alone)(t0, y0)
        out_dot = out_dot + jump * shift[i]
    return y0, out_dot


class ContactModeSolver(dfx.AbstractAdaptiveSolver):
    """`solver` stepping with the contacts held in the modes they have at each step's start
    (passed to the vector field as its `args`); pair with `ContactEventController`."""

    solver: dfx.AbstractAdaptiveSolver
    field: AnyField
    tol: ScalarLike

    term_structure = dfx.AbstractTerm

    @property
    def interpolation_cls(self):  # type: ignore[override]
        return self.solver.interpolation_cls

    def order(self, terms):
        return self.solver.order(terms)

    def init(self, terms, t0, t1, y0, args):
        mode = contact_modes(self.field, t0, y0, self.field(t0, y0), self.tol)
        return self.solver.init(terms, t0, t1, y0, mode), mode

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        inner_state, before = solver_state
        mode = contact_modes(self.field, t0, y0, self.field(t0, y0), self.tol)
        y0 = _enter_modes(y0, self.field, t0, before, mode)
        switched = jnp.any(mode != before)  # the stored f(t0, y0) of an FSAL method is stale
        y1, y_error, dense, inner_state, result = self.solver.step(
            terms, t0, t1, y0, mode, inner_state, switched | made_jump
        )
        return y1, y_error, dense, (inner_state, mode), result

    def func(self, terms, t0, y0, args):
        return self.solver.func(terms, t0, y0, args)


class WrappedController(dfx.AbstractAdaptiveStepSizeController):
    """A step-size controller that changes `controller`'s steps (subclasses override
    `adapt_step_size` and perhaps `init`): the tolerances, norm and direction are its."""

    controller: dfx.AbstractAdaptiveStepSizeController  # a PIDController (or one wrapped)

    @property
    def rtol(self):  # type: ignore[override]
        return self.controller.rtol

    @property
    def atol(self):  # type: ignore[override]
        return self.controller.atol

    @property
    def norm(self) -> Callable:  # type: ignore[override]
        return self.controller.norm

    def wrap(self, direction):
        return dataclasses.replace(self, controller=self.controller.wrap(direction))

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        return self.controller.init(terms, t0, t1, y0, dt0, args, func, error_order)


class ContactEventController(WrappedController):
    """`controller`'s step sizes, with steps ended at contact switches: a step that ends with a
    contact beyond its switch by more than `tol` is retried to the secant estimate of the
    switching time (`SECANT_CLIP` of its length)."""

    field: AnyField
    tol: ScalarLike

    def adapt_step_size(self, t0, t1, y0, y1_candidate, args, y_error, error_order,
                        controller_state):  # fmt: skip
        accept, next_t0, next_t1, jump, state, result = self.controller.adapt_step_size(
            t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state
        )
        system = self.field.system
        mode = contact_modes(self.field, t0, y0, self.field(t0, y0), self.tol)
        g0, g1 = _guards(system, t0, y0), _guards(system, t1, y1_candidate)
        conflict = jnp.where(mode, g1 < -self.tol, g1 > self.tol)
        denominator = jnp.where(conflict, g0 - g1, 1.0)
        fraction = jnp.where(conflict, jnp.clip(g0 / denominator, *SECANT_CLIP), 1.0)
        event = jnp.any(conflict)
        # step times carry no derivative (as diffrax's own controller): the switching time's
        # derivative enters through the saltation term instead
        cut = t0 + jax.lax.stop_gradient(jnp.min(fraction)) * (t1 - t0)
        retry = event & jnp.isfinite(cut)
        # a step the error control rejected anyway is retried at the shorter of the two
        next_t1 = jnp.where(retry, jnp.where(accept, cut, jnp.minimum(cut, next_t1)), next_t1)
        next_t0 = jnp.where(retry, t0, next_t0)
        state = jtu.tree_map(lambda old, new: jnp.where(retry, old, new), controller_state, state)
        return accept & ~retry, next_t0, next_t1, jump, state, result


def contact_event_parts(field: AnyField, controller: dfx.AbstractAdaptiveStepSizeController,
                        solver, tol: ScalarLike):
    """(term, solver, controller) for a diffrax solve with contact events. An implicit
    `solver`'s root finder gets the controller's tolerances and norm here, where diffrax would
    give them to it (`use_stepsize_tol`): the wrapper hides the solver from diffrax."""
    term = dfx.ODETerm(lambda t, y, mode: field_in_mode(field, mode)(t, y))
    if isinstance(solver, dfx.AbstractImplicitSolver):
        finder = solver.root_finder
        names = [a for a in ("rtol", "atol", "norm") if getattr(finder, a) is use_stepsize_tol]
        solver = eqx.tree_at(lambda s: [getattr(s.root_finder, a) for a in names], solver,
                             [getattr(controller, a) for a in names])  # fmt: skip
    return (term, ContactModeSolver(solver, field, tol),
            ContactEventController(controller, field, tol))  # fmt: skip
