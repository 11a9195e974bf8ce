"""Scenario and solver settings: what is simulated, and how accurately."""

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

DRIVES = ("speed", "torque")
BATCH_STEPS = ("independent", "shared")
# how derivatives go through a solve: reverse mode (jax.grad, jax.jacrev) through diffrax's
# checkpointed adjoint, or forward mode (jax.jvp, jax.jacfwd) through a plain loop
ADJOINTS = {"reverse": dfx.RecursiveCheckpointAdjoint, "forward": dfx.ForwardMode}
METHODS = {
    "tsit5": dfx.Tsit5,
    "dopri5": dfx.Dopri5,
    "dopri8": dfx.Dopri8,
    "heun": dfx.Heun,
    "kvaerno5": dfx.Kvaerno5,
}
IMPLICIT_METHODS = ("kvaerno5",)  # stable at any step on decaying modes (L-stable)


def _f(x):
    return jnp.asarray(x, dtype=float)


class Scenario(eqx.Module):
    """A run: how X moves, for how long, and where results are saved.

    **Attributes:**

    - `speed` [m/s]: constant speed of a kinematically driven X (drive "speed"), or the initial
      speed of a free X (drive "torque").
    - `x0` [m]: starting position of X (the body centre of mass) along the road.
    - `duration` [s], `save_every` [s]: saves at 0, save_every, ..., duration.
    - `drive`: "speed" (X = x0 + speed t, X leaves the equations) or "torque" (X free under
      `drive_torque`, rolling resistance, drag and grade).
    - `drive_torque` [N m]: total torque at the driven wheels (drive "torque").
    - `throttle` [-], in [0, 1]: the engine's constant throttle (`adaptive-car` only: it starts
      rolling at `speed` and is driven through its drivetrain).
    """

    speed: Float[Array, ""] = eqx.field(converter=_f, default=10.0)
    x0: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    duration: float = eqx.field(static=True, default=10.0)
    save_every: float = eqx.field(static=True, default=0.01)
    drive: str = eqx.field(static=True, default="speed")
    drive_torque: Float[Array, ""] = eqx.field(converter=_f, default=0.0)
    throttle: Float[Array, ""] = eqx.field(converter=_f, default=0.0)

    def __check_init__(self):
        if self.drive not in DRIVES:
            raise ValueError(f"scenario.drive must be one of {DRIVES}; got {self.drive!r}")
        if not self.duration > 0:
            raise ValueError(f"scenario.duration must be > 0 s; got {self.duration}")
        if not 0 < self.save_every <= self.duration:
            raise ValueError(
                f"scenario.save_every must be in (0, duration]; got {self.save_every} s "
                f"with duration {self.duration} s"
            )

    @property
    def n_saves(self) -> int:
        return int(round(self.duration / self.save_every)) + 1

    def save_times(self) -> Float[Array, " n_time"]:
        """0, save_every, ..., duration [s]."""
        return jnp.linspace(0.0, self.n_saves * self.save_every - self.save_every, self.n_saves)


def _tolerance(x):
    """A tolerance as a float64 scalar array (NumPy, so that making one does not start JAX);
    a JAX array (a traced tolerance) as it is."""
    return x if isinstance(x, jax.Array) else np.asarray(x, dtype=np.float64)


class SolverSettings(eqx.Module):
    """Integration settings (diffrax).

    **Attributes:**

    - `rtol`, `atol`: PID step-size controller tolerances. Arrays, not static values: runs at
      other tolerances (a convergence study) reuse one compiled program.
    - `method`: one of "tsit5" (default), "dopri5", "dopri8", "heun", "kvaerno5" (implicit).
    - `dtmax` [s]: largest step (None: the save interval, so no road feature is stepped over).
      An explicit method's steps are also capped where a regularised switch (dry friction, an
      adaptive damper) is in its narrow layer, so derivatives through it are right
      (`smoothing_rate`; docs/lipschitz_failures.md).
    - `max_steps`: step budget; a run that needs more is flagged, not silently cut.
    - `batch_steps`: how a batch of designs steps. "independent" (default): each design its own
      steps (`vmap` of the solve), so a design's result does not depend on its batch;
      "shared": the batch as one system, steps sized by the worst design (every design meets
      the tolerances; several times faster on small models, docs/sweeps.md).
    - `contact_events`: end steps where a unilateral tire lands or lifts off, a rail flange
      engages or lets go, or an articulated vehicle's axle reaches its friction limit (to within
      `atol` [m]), and hold each contact's state over a step, so gradients through contact
      changes are right (docs/bench.md, "Gradients through separation"). None (default): on
      wherever a contact can switch and the run supports it (independent steps, constrained
      systems and the seed-002 car included); off for shared steps, which cannot end at each
      design's switches. True: on,
      and an error where it cannot be. False: off; values stay accurate to the tolerances, but the
      gradient of a run in which a contact switches is then off by up to tens of per cent.
    - `checkpoints`: states stored for reverse-mode gradients (diffrax's
      `RecursiveCheckpointAdjoint`); None: diffrax's choice (about sqrt(2 max_steps)), which
      recomputes the steps between them. The recomputed steps are the original ones, so this
      trades memory against time only (docs/bench.md, "Gradients through separation").
    - `adjoint`: "reverse" (default): derivatives by reverse mode (`jax.grad`, `jax.jacrev`);
      "forward": by forward mode only (`jax.jvp`, `jax.jacfwd`; `jax.grad` then raises). For a
      few parameters forward mode is the cheaper one: a 2-parameter Jacobian of a quarter-car
      run compiles in about half the time and runs about 3x faster (docs/bench.md).
    """

    rtol: float = eqx.field(converter=_tolerance, default=1e-8)
    atol: float = eqx.field(converter=_tolerance, default=1e-9)
    method: str = eqx.field(static=True, default="tsit5")
    dtmax: float | None = eqx.field(static=True, default=None)
    max_steps: int = eqx.field(static=True, default=200_000)
    batch_steps: str = eqx.field(static=True, default="independent")
    contact_events: bool | None = eqx.field(static=True, default=None)
    checkpoints: int | None = eqx.field(static=True, default=None)
    adjoint: str = eqx.field(static=True, default="reverse")

    def __check_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"solver.method must be one of {sorted(METHODS)}; got {self.method!r}")
        if self.batch_steps not in BATCH_STEPS:
            raise ValueError(f"solver.batch_steps must be one of {BATCH_STEPS}; "
                             f"got {self.batch_steps!r}")  # fmt: skip
        if self.contact_events not in (None, True, False):
            raise ValueError(f"solver.contact_events must be true, false or unset; "
                             f"got {self.contact_events!r}")
        if self.contact_events is True and self.batch_steps == "shared":
            raise ValueError("solver.contact_events needs batch_steps = \"independent\" (shared "
                             "steps do not end at each design's contact changes)")  # fmt: skip
        if self.adjoint not in ADJOINTS:
            raise ValueError(f"solver.adjoint must be one of {sorted(ADJOINTS)}; "
                             f"got {self.adjoint!r}")  # fmt: skip
        concrete = not any(isinstance(x, jax.core.Tracer) for x in (self.rtol, self.atol))
        if concrete and not (self.rtol > 0 and self.atol > 0):
            raise ValueError(f"solver.rtol and solver.atol must be > 0; got {self.rtol}, {self.atol}")

    def __hash__(self):
        # hashable as when every field was static (a cache key), for concrete tolerances
        return hash((float(self.rtol), float(self.atol), self.method, self.dtmax, self.max_steps,
                     self.batch_steps, self.contact_events, self.checkpoints, self.adjoint))

    def solver(self):
        """The diffrax solver, its stage loop the kind diffrax picks for the adjoint ("lax" for
        forward mode, "bounded" for reverse); set here, so a solver wrapped for contact events,
        which diffrax cannot look into, gets it too (forward mode fails through the default)."""
        return METHODS[self.method](scan_kind="lax" if self.adjoint == "forward" else "bounded")

    def diffrax_adjoint(self):
        """diffrax's adjoint for `adjoint` (reverse: with `checkpoints`)."""
        if self.adjoint == "forward":
            return dfx.ForwardMode()
        return dfx.RecursiveCheckpointAdjoint(checkpoints=self.checkpoints)
