"""Velocity-level constraints by Lagrange multipliers, on systems with exact answers.

Two systems: a disc rolling without slip down an incline (a constant, linear constraint; the
motion has constant acceleration) and a pendulum in Cartesian coordinates (the rod as a holonomic
constraint given at velocity level, with its position residual for Baumgarte drift control).
"""

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._mechanics.constraints import (
    AbstractConstrainedSystem,
    constrained_accelerations,
    constrained_normal_form,
    constraint_forces,
    constraint_residual,
    project_velocities,
)
from jaxhaul._mechanics.euler_lagrange import mass_matrix

from .helpers import finite_difference_grad, global_error_bound

G = jh.GRAVITY
EPS = float(np.finfo(float).eps)
ROUND = 8 * EPS  # rounding per step of a value: the update y + h Σ b_i k_i over Tsit5's 7 stages


class RollingDisc(AbstractConstrainedSystem):
    """Disc on an incline, q = (x, phi): x [m] down the slope, phi [rad] turning the disc so that
    it rolls down for phi' > 0. No slip: x' − r phi' = 0. Optional slip velocity u(t) = u0 sin(w t)
    of a moving belt under the disc (a rheonomic b(t)), to test ∂b/∂t."""

    mass: jax.Array = eqx.field(converter=jnp.asarray)
    inertia: jax.Array = eqx.field(converter=jnp.asarray)
    radius: jax.Array = eqx.field(converter=jnp.asarray)
    incline: jax.Array = eqx.field(converter=jnp.asarray)  # slope angle [rad]
    belt_speed: float = 0.0
    belt_omega: float = 0.0

    @property
    def coordinate_names(self):
        return ("x", "phi")

    def kinetic_energy(self, t, q, qd):
        return 0.5 * self.mass * qd[0] ** 2 + 0.5 * self.inertia * qd[1] ** 2

    def potential_energy(self, t, q):
        # x down the slope: height −x sin(incline)
        return -self.mass * G * jnp.sin(self.incline) * q[0]

    def dissipation(self, t, q, qd):
        return jnp.zeros(())

    def generalized_forces(self, t, q, qd):
        return jnp.zeros_like(q)

    def has_constant_mass_matrix(self):
        return True

    def constraint_matrix(self, t, q):
        return jnp.stack([jnp.ones(()), -self.radius])[None, :]

    def constraint_rhs(self, t, q):
        return (self.belt_speed * jnp.sin(self.belt_omega * t))[None]

    def closed_form_acceleration(self):
        """x'' = m g sin(alpha) / (m + J / r²)."""
        return self.mass * G * jnp.sin(self.incline) / (self.mass + self.inertia / self.radius**2)


class CartesianPendulum(AbstractConstrainedSystem):
    """Point mass on a rigid rod from the origin, q = (x, y), y up. Rod: x x' + y y' = 0, with
    the position residual g = ½ (x² + y² − L²), whose rate is exactly that velocity residual."""

    mass: jax.Array = eqx.field(converter=jnp.asarray)
    length: jax.Array = eqx.field(converter=jnp.asarray)

    @property
    def coordinate_names(self):
        return ("x", "y")

    def kinetic_energy(self, t, q, qd):
        return 0.5 * self.mass * jnp.sum(qd**2)

    def potential_energy(self, t, q):
        return self.mass * G * q[1]

    def dissipation(self, t, q, qd):
        return jnp.zeros(())

    def generalized_forces(self, t, q, qd):
        return jnp.zeros_like(q)

    def has_constant_mass_matrix(self):
        return True

    @property
    def constraint_names(self):
        return ("rod",)

    def constraint_matrix(self, t, q):
        return q[None, :]

    def constraint_position(self, t, q):
        return (0.5 * (jnp.sum(q**2) - self.length**2))[None]


def _disc(**kw):
    base = dict(mass=2.0, inertia=0.5 * 2.0 * 0.3**2, radius=0.3, incline=0.2)
    return RollingDisc(**(base | kw))


def _pendulum():
    return CartesianPendulum(mass=1.5, length=1.2)


def _pendulum_start(system, theta0=1.0):
    L = system.length
    return jnp.stack([L * jnp.sin(theta0), -L * jnp.cos(theta0), 0.0, 0.0])


def _solve(field, ts, x0, rtol, atol, dt=None):
    """Tsit5 over ts, adaptive with (rtol, atol) or fixed steps dt: the states."""
    return _solve_steps(field, ts, x0, rtol, atol, dt)[0]


@eqx.filter_jit
def _solve_steps(field, ts, x0, rtol, atol, dt=None):
    """The states and the number of accepted steps."""
    if dt is None:
        controller, dt0 = dfx.PIDController(rtol=rtol, atol=atol), None
    else:
        controller, dt0 = dfx.ConstantStepSize(), dt
    solution = dfx.diffeqsolve(
        dfx.ODETerm(field), dfx.Tsit5(), ts[0], ts[-1], dt0, x0,
        saveat=dfx.SaveAt(ts=ts), stepsize_controller=controller, max_steps=100_000,
    )  # fmt: skip
    return solution.ys, solution.stats["num_accepted_steps"]


def _energy(system, ys):
    n = system.n_dof
    return jax.vmap(lambda y: jh.total_energy(system, 0.0, y[:n], y[n:]))(ys)


# --- accelerations and multipliers against closed forms ------------------------------------


def test_rolling_disc_closed_form():
    disc = _disc()
    q = jnp.array([0.7, -1.3])
    qd = jnp.array([0.9, 0.9 / disc.radius])
    qdd, lam = constrained_accelerations(disc, 0.4, q, qd)
    a = disc.closed_form_acceleration()
    # one dense 3x3 solve of O(1) entries: error of a few ulp, so 1e-12 relative is generous
    np.testing.assert_allclose(qdd, jnp.stack([a, a / disc.radius]), rtol=1e-12)
    # M qdd = f + A^T lam: the friction force on the disc is lam along +x, i.e. up the slope:
    # lam = −J x'' / r²
    np.testing.assert_allclose(lam, -disc.inertia * a / disc.radius**2 * jnp.ones(1), rtol=1e-12)
    assert lam[0] < 0
    np.testing.assert_allclose(constraint_forces(disc, 0.4, q, qd), lam, rtol=1e-15)


def test_jit_and_vmap_over_designs():
    inertias = jnp.linspace(0.01, 0.4, 5)
    q, qd = jnp.zeros(2), jnp.zeros(2)

    @jax.jit
    @jax.vmap
    def accel(J):
        return constrained_accelerations(_disc(inertia=J), 0.0, q, qd)

    qdd, lam = accel(inertias)
    expected = jax.vmap(lambda J: _disc(inertia=J).closed_form_acceleration())(inertias)
    np.testing.assert_allclose(qdd[:, 0], expected, rtol=1e-12)  # as above: a few ulp
    np.testing.assert_allclose(lam[:, 0], -inertias * expected / 0.3**2, rtol=1e-12)


def test_acceleration_constraint_drift_terms():
    """A q̈ = ∂b/∂t − (∂A/∂t + (∂A/∂q) q̇) q̇ − 2α r − β² g, with the drift terms from jvp,
    against the hand-written derivatives of both systems."""
    w, u0 = 3.0, 0.25
    belt = _disc(belt_speed=u0, belt_omega=w)
    t, q, qd = 0.7, jnp.array([0.1, 0.2]), jnp.array([0.5, 1.0])
    for alpha in (0.0, 4.0):
        qdd, _ = constrained_accelerations(belt, t, q, qd, baumgarte=(alpha, 7.0))
        r = qd[0] - belt.radius * qd[1] - u0 * np.sin(w * t)
        expected = u0 * w * np.cos(w * t) - 2 * alpha * r  # no position residual: beta unused
        # a few ulp of O(1) terms
        np.testing.assert_allclose(belt.constraint_matrix(t, q) @ qdd, [expected], rtol=1e-12)

    pendulum = _pendulum()
    q, qd = jnp.array([0.8, -0.95]), jnp.array([1.1, 0.7])  # off the constraint on purpose
    alpha, beta = 2.0, 5.0
    qdd, _ = constrained_accelerations(pendulum, 0.0, q, qd, baumgarte=(alpha, beta))
    r = q @ qd
    g = 0.5 * (q @ q - pendulum.length**2)
    # d/dt (x x' + y y') = x x'' + y y'' + |v|²
    expected = -(qd @ qd) - 2 * alpha * r - beta**2 * g
    np.testing.assert_allclose(q @ qdd, expected, rtol=1e-12)


# --- trajectories ---------------------------------------------------------------------------


def test_rolling_disc_trajectory_energy_and_drift():
    disc = _disc()
    field = constrained_normal_form(disc)
    ts = jnp.linspace(0.0, 3.0, 31)
    # a consistent start from an inconsistent guess
    x0 = jnp.array([0.0, 0.0])
    v0 = project_velocities(disc, 0.0, x0, jnp.array([0.5, 0.0]))
    ys, steps = _solve_steps(field, ts, jnp.concatenate([x0, v0]), 1e-10, 1e-12)
    a = disc.closed_form_acceleration()
    expected = v0[0] * ts + 0.5 * a * ts**2
    # The exact motion is quadratic in t, which Tsit5 (order 5) integrates exactly: only
    # rounding remains, at most N steps x (7 + 1) eps of the largest value (the closed form's
    # own evaluation adds a few eps)
    rounding = (int(steps) + 4) * ROUND
    y_max = np.max(np.abs(np.asarray(ys)), axis=0)
    np.testing.assert_allclose(ys[:, 0], expected, rtol=0, atol=rounding * y_max[0])
    residual = jax.vmap(lambda y: constraint_residual(disc, 0.0, y[:2], y[2:]))(ys)
    # Runge-Kutta methods conserve linear invariants exactly, and A q' = 0 is one: the residual
    # x' − r phi' is rounding of both velocities, with or without Baumgarte
    residual_bound = rounding * (y_max[2] + float(disc.radius) * y_max[3])
    assert float(jnp.max(jnp.abs(residual))) <= residual_bound

    # ideal constraint: no work, so T + Pi is conserved, to the rounding of the states (the
    # motion is polynomial) times |∂E/∂x| = (|m v|, |J w|, |m g sin α|), and of E's own terms
    energy = _energy(disc, ys)
    m, J = float(disc.mass), float(disc.inertia)
    gradient = np.array([m * G * np.sin(float(disc.incline)), 0.0, m * y_max[2], J * y_max[3]])
    terms = 0.5 * m * y_max[2] ** 2 + 0.5 * J * y_max[3] ** 2 + gradient[0] * y_max[0]
    allowed = rounding * float(gradient @ y_max) + 4 * EPS * terms
    assert float(jnp.max(jnp.abs(energy - energy[0]))) <= allowed
    # power of the constraint force lam . (A q'): |lam| times the residual bound
    lam = jax.vmap(lambda y: field.multipliers(0.0, y))(ys)
    power = jax.vmap(
        lambda y: field.multipliers(0.0, y) @ constraint_residual(disc, 0.0, y[:2], y[2:])
    )(ys)
    assert float(jnp.max(jnp.abs(power))) <= float(jnp.max(jnp.abs(lam))) * residual_bound


def test_baumgarte_decays_velocity_residual():
    """From an inconsistent start, r' = −2α r exactly for the disc: r(t) = r0 exp(−2α t), and
    r stays at r0 without stabilisation."""
    disc = _disc()
    ts = jnp.linspace(0.0, 2.0, 21)
    x0 = jnp.array([0.0, 0.0, 0.5, 0.0])  # r0 = 0.5 m/s of slip
    alpha = 1.5

    def residual(ys):
        return jax.vmap(lambda y: constraint_residual(disc, 0.0, y[:2], y[2:])[0])(ys)

    free_ys, free_steps = _solve_steps(constrained_normal_form(disc), ts, x0, 1e-10, 1e-12)
    damped_ys, steps = _solve_steps(constrained_normal_form(disc, baumgarte=(alpha, alpha)), ts,
                                    x0, 1e-10, 1e-12)  # fmt: skip
    free, damped = residual(free_ys), residual(damped_ys)
    radius = float(disc.radius)
    # linear invariant: rounding of both velocities only
    v_max = np.max(np.abs(np.asarray(free_ys[:, 2:])), axis=0)
    free_bound = int(free_steps) * ROUND * (v_max[0] + radius * v_max[1])
    np.testing.assert_allclose(free, 0.5 * jnp.ones_like(ts), rtol=0, atol=free_bound)
    # r = x' − r phi' obeys r' = −2α r, which contracts errors: its error is at most the sum of
    # the local errors of the two velocities it combines (helpers.global_error_bound, n = 4)
    v_max = np.max(np.abs(np.asarray(damped_ys[:, 2:])), axis=0)
    settings = jh.SolverSettings(rtol=1e-10, atol=1e-12)
    bound = global_error_bound(steps, 4, settings, v_max) @ np.array([1.0, radius])
    np.testing.assert_allclose(damped, 0.5 * jnp.exp(-2 * alpha * ts), rtol=0, atol=bound)
    assert float(damped[-1]) < 1e-2 * float(free[-1])


def _pendulum_drift(baumgarte, rtol):
    pendulum = _pendulum()
    ts = jnp.linspace(0.0, 10.0, 501)
    field = constrained_normal_form(pendulum, baumgarte=baumgarte)
    ys, steps = _solve_steps(field, ts, _pendulum_start(pendulum), rtol, 1e-3 * rtol)
    radius = jnp.sqrt(jnp.sum(ys[:, :2] ** 2, axis=1))
    return pendulum, ys, jnp.max(jnp.abs(radius - pendulum.length)), steps


def test_pendulum_baumgarte_bounds_position_drift():
    """The rod at velocity level alone lets |r| − L drift with the integration error; the
    Baumgarte position term pulls it back to the constraint."""
    rtol = 1e-6  # loose on purpose, so that the unstabilised drift is well above rounding
    pendulum, _, drift_free, _ = _pendulum_drift((0.0, 0.0), rtol)
    _, _, drift_damped, _ = _pendulum_drift((10.0, 10.0), rtol)
    step_error = rtol * float(pendulum.length)  # what one step may leave off the constraint
    # measured over 10 s (3 periods): 1.7e-5 m (14 step errors) without, accumulating with
    # time; 1.4e-7 m (0.12 step errors) with alpha = beta = 10/s, which pulls each step's error
    # back (time constant 0.1 s) so it never accumulates
    assert float(drift_free) > 2 * step_error  # the drift is real: a test of the test
    assert float(drift_damped) < step_error
    assert float(drift_damped) < 0.05 * float(drift_free)


def test_pendulum_tension_and_energy():
    rtol = 1e-10
    alpha = beta = 10.0
    pendulum, ys, drift, steps = _pendulum_drift((alpha, beta), rtol)
    field = constrained_normal_form(pendulum, baumgarte=(alpha, beta))
    lam = jax.vmap(lambda y: field.multipliers(0.0, y)[0])(ys)
    L, m = float(pendulum.length), float(pendulum.mass)
    p, v = np.asarray(ys[:, :2]), np.asarray(ys[:, 2:])
    v2 = np.sum(v**2, axis=1)
    cos_theta = -p[:, 1] / L
    tension = m * (v2 / L + G * cos_theta)
    # A^T lam = lam (x, y) is the rod force on the bob: tension T pulls it to the pivot, so
    # lam = −T / L on the constraint. At the run's states, q.q'' = −|v|² − 2α r − β² g gives
    # lam = m (−|v|² + g y − 2α r − β² g) / |q|² exactly (r = q.v, g = (|q|² − L²) / 2): off the
    # constraint lam and −T / L differ by m (g y − |v|²)(1/|q|² − 1/L²) − m (2α r + β² g) / |q|²,
    # which bounds the difference, with rounding of the terms (a few eps of each)
    r2 = np.sum(p**2, axis=1)
    r, g = np.sum(p * v, axis=1), 0.5 * (r2 - L**2)
    off = np.abs(m * (G * p[:, 1] - v2) * (1 / r2 - 1 / L**2))
    off = off + m * np.abs(2 * alpha * r + beta**2 * g) / r2
    terms = m * (v2 + G * np.abs(p[:, 1]) + 2 * alpha * np.abs(r) + beta**2 * np.abs(g)) / r2
    diff = np.abs(np.asarray(lam) + tension / L)
    assert np.all(diff <= off + 16 * EPS * terms), np.max(diff / (off + 16 * EPS * terms))
    assert float(drift) < rtol * L
    # constraint forces do no work on the constraint: T + Pi conserved, to the states' error
    # bound (helpers.global_error_bound, n = 4) times |∂E/∂x| = (0, m g, m |v_x|, m |v_y|),
    # plus the work of the Baumgarte force off the constraint, ∫ |lam r| dt
    scale = np.max(np.abs(np.asarray(ys)), axis=0)
    settings = jh.SolverSettings(rtol=rtol, atol=1e-3 * rtol)
    gradient = np.array([0.0, m * G, m * scale[2], m * scale[3]])
    work = float(np.max(np.abs(np.asarray(lam) * r))) * 10.0  # over the 10 s run
    allowed = float(global_error_bound(steps, 4, settings, scale) @ gradient) + work
    energy = _energy(pendulum, ys)
    assert float(jnp.max(jnp.abs(energy - energy[0]))) <= allowed


# --- gradients ------------------------------------------------------------------------------


def test_gradient_through_constrained_solve_matches_finite_differences():
    ts = jnp.array([0.0, 1.0])

    def disc_x1(inertia, incline):
        disc = _disc(inertia=inertia, incline=incline)
        x0 = jnp.zeros(4)
        # rtol 1e-10 / atol 1e-12 only set the steps: the motion is polynomial, so any steps
        # give it to rounding, and the bounds below count the steps actually taken
        ys, steps = _solve_steps(constrained_normal_form(disc), ts, x0, 1e-10, 1e-12)
        return ys[-1, 0], steps

    J, incline = 0.09, 0.2
    m, r = 2.0, 0.3
    # one compiled program for the value, the steps and the gradient; the differences' too
    run = jax.jit(jax.value_and_grad(disc_x1, argnums=(0, 1), has_aux=True))
    (value, steps), grads = run(J, incline)
    value, steps = float(value), int(steps)
    # x(1) = a / 2, a = c / (m + J / r²), c = m g sin(incline): the motion is polynomial, so the
    # solve is exact up to rounding (N steps x (7 + 1) eps) and has no step noise
    rounding = (steps + 4) * ROUND
    inertia = m + J / r**2
    exact = -0.5 * m * G * np.sin(incline) / r**2 / inertia**2
    np.testing.assert_allclose(grads[0], exact, rtol=rounding)
    # central differences with h = 1e-4 x: truncation h² |x⁽³⁾| / 6, from the closed form
    # (x⁽³⁾ in J: −3 c / (r⁶ (m + J / r²)⁴); in the incline: −m g cos(incline) / (2 (m + J/r²)));
    # noise: the rounding of each value, 2 of them over 2h
    third = {0: 3 * m * G * np.sin(incline) / (r**6 * inertia**4),
             1: 0.5 * m * G * np.cos(incline) / inertia}  # fmt: skip
    for k, x in enumerate((J, incline)):
        h = 1e-4 * x
        at = (lambda v: run(v, incline)) if k == 0 else (lambda v: run(J, v))
        fd = finite_difference_grad(lambda v: float(at(v)[0][0]), x, h)
        allowed = h**2 / 6 * third[k] + rounding * abs(value) / h
        assert abs(float(grads[k]) - fd) <= allowed, (k, float(grads[k]), fd, allowed)

    def pendulum_x1(length, theta0):
        pendulum = CartesianPendulum(mass=1.5, length=length)
        field = constrained_normal_form(pendulum, baumgarte=(5.0, 5.0))
        return _solve(field, ts, _pendulum_start(pendulum, theta0), 0.0, 0.0, dt=1e-2)[-1, 0]

    # fixed steps: the discrete solution is a smooth function of the parameters, so central
    # differences of it check the gradient of the same computation, through A(q), the jvp
    # drift terms, the Baumgarte terms and the dense solve. Truncation estimated from the
    # differences at h and 2h (Richardson: fd(2h) − fd(h) = 3 x the truncation of fd(h));
    # noise: rounding of each value over the 100 steps, 2 of them over 2h
    run = jax.jit(jax.value_and_grad(pendulum_x1, argnums=(0, 1)))  # the differences' too
    grads = run(1.2, 1.0)[1]
    for k, (x, h) in enumerate(((1.2, 1.2e-5), (1.0, 1e-5))):
        at = (lambda v: run(v, 1.0)[0]) if k == 0 else (lambda v: run(1.2, v)[0])
        fd, fd_2h = (finite_difference_grad(lambda v: float(at(v)), x, j * h) for j in (1, 2))
        noise = (100 + 4) * ROUND * abs(float(at(x))) / h
        allowed = abs(fd_2h - fd) / 3 + noise
        assert abs(float(grads[k]) - fd) <= allowed, (k, float(grads[k]), fd, allowed)


# --- consistent initial conditions ----------------------------------------------------------


def test_project_velocities():
    pendulum = _pendulum()
    q = jnp.array([0.7, -0.9])
    qd = jnp.array([0.4, 1.3])
    projected = project_velocities(pendulum, 0.0, q, qd)
    # on the constraint to rounding of O(1) terms
    assert abs(float(constraint_residual(pendulum, 0.0, q, projected)[0])) < 1e-14
    # M-orthogonal: the correction M (qd − projected) is a constraint force, along A^T
    correction = mass_matrix(pendulum, 0.0, q) @ (qd - projected)
    assert abs(float(correction[0] * q[1] - correction[1] * q[0])) < 1e-14
    again = project_velocities(pendulum, 0.0, q, projected)
    np.testing.assert_allclose(again, projected, rtol=1e-14)  # a projection: idempotent

    belt = _disc(belt_speed=0.3, belt_omega=2.0)
    projected = project_velocities(belt, 0.5, jnp.zeros(2), jnp.array([1.0, 0.0]))
    assert abs(float(constraint_residual(belt, 0.5, jnp.zeros(2), projected)[0])) < 1e-14


# --- errors ---------------------------------------------------------------------------------


class _Broken(RollingDisc):
    matrix_shape: tuple = eqx.field(static=True, default=(1, 2))
    rhs_shape: tuple = eqx.field(static=True, default=(1,))
    names: tuple | None = eqx.field(static=True, default=None)

    def constraint_matrix(self, t, q):
        return jnp.ones(self.matrix_shape)

    def constraint_rhs(self, t, q):
        return jnp.zeros(self.rhs_shape)

    @property
    def constraint_names(self):
        return super().constraint_names if self.names is None else self.names


def _broken(**kw):
    return _Broken(mass=2.0, inertia=0.1, radius=0.3, incline=0.2, **kw)


@pytest.mark.parametrize(
    "kw, match",
    [
        (
            dict(matrix_shape=(2,)),
            r"_Broken.constraint_matrix must return A of shape \(m, 2\).*got shape \(2,\)",
        ),
        (
            dict(matrix_shape=(1, 3)),
            r"constraint_matrix must return A of shape \(m, 2\).*\('x', 'phi'\)",
        ),
        (dict(matrix_shape=(3, 2), rhs_shape=(3,)), r"1 <= m <= 2"),
        (
            dict(rhs_shape=(2,)),
            r"_Broken.constraint_rhs must return shape \(1,\).*got shape \(2,\)",
        ),
        (dict(names=("a", "b")), r"constraint_names must name the 1 rows"),
    ],
)
def test_wrong_shapes_raise(kw, match):
    system = _broken(**kw)
    with pytest.raises(ValueError, match=match):
        jax.jit(lambda q: constrained_accelerations(system, 0.0, q, q))(jnp.zeros(2))


def test_other_errors():
    pendulum = _pendulum()

    class BadPosition(CartesianPendulum):
        def constraint_position(self, t, q):
            return q

    with pytest.raises(ValueError, match=r"BadPosition.constraint_position must return shape"):
        constraint_residual(BadPosition(mass=1.0, length=1.0), 0.0, jnp.ones(2), jnp.ones(2))
    with pytest.raises(ValueError, match=r"baumgarte alpha must be >= 0"):
        constrained_normal_form(pendulum, baumgarte=(-1.0, 0.0))
    with pytest.raises(ValueError, match=r"baumgarte must be a pair \(alpha, beta\)"):
        constrained_accelerations(pendulum, 0.0, jnp.ones(2), jnp.ones(2), baumgarte=(1.0,))
    with pytest.raises(ValueError, match=r"needs an AbstractConstrainedSystem"):
        constrained_normal_form(jh.RideSystem(jh.QuarterCar(), jh.make_road(jh.FlatProfile())))
    with pytest.raises(ValueError, match=r"state x must have shape \(4,\)"):
        constrained_normal_form(pendulum)(0.0, jnp.zeros(3))
    with pytest.raises(ValueError, match=r"q must have shape \(2,\)"):
        constrained_accelerations(pendulum, 0.0, jnp.ones(3), jnp.ones(3))
    assert pendulum.constraint_names == ("rod",)
    assert _disc().constraint_names == ("c0",) and _disc().n_constraints == 1


def test_integrate_keeps_the_constraints():
    """`jh.integrate` on an AbstractConstrainedSystem integrates the constrained equations (by
    multipliers), never the free ones: the disc rolls with the closed-form acceleration
    (quadratic motion, exact for Tsit5: rel 1e-9 as above), and with Baumgarte rates the
    pendulum's length drift stays below the unstabilised run's."""
    disc = _disc()
    ts = jnp.linspace(0.0, 3.0, 31)
    x0 = jnp.array([0.0, 0.0])
    v0 = project_velocities(disc, 0.0, x0, jnp.array([0.5, 0.0]))
    settings = jh.SolverSettings(rtol=1e-10, atol=1e-12)
    traj = jh.integrate(disc, ts, jnp.concatenate([x0, v0]), settings)
    a = disc.closed_form_acceleration()
    np.testing.assert_allclose(traj.q[:, 0], v0[0] * ts + 0.5 * a * ts**2, rtol=1e-9,
                               atol=1e-12)  # fmt: skip
    # (integrated free, without the rolling constraint, the disc would slide at g sin(slope))
    pendulum = _pendulum()
    x0 = _pendulum_start(pendulum)
    ts = jnp.linspace(0.0, 5.0, 51)
    plain = jh.integrate(pendulum, ts, x0, jh.SolverSettings(rtol=1e-6, atol=1e-9))
    held = jh.integrate(pendulum, ts, x0, jh.SolverSettings(rtol=1e-6, atol=1e-9),
                        baumgarte=(10.0, 10.0))  # fmt: skip

    def drift(traj):
        return float(jnp.max(jnp.abs(jnp.hypot(traj.q[:, 0], traj.q[:, 1]) - pendulum.length)))

    assert drift(held) < drift(plain)
