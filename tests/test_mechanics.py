"""The autodiff Euler-Lagrange engine on systems with exact answers."""

import dataclasses

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh

from .helpers import ALL_VEHICLES, flat_road, global_error_bound


class Oscillator(jh.AbstractLagrangianSystem):
    """1-dof mass-spring-damper with an optional external force; a user's own system."""

    mass: jax.Array
    stiffness: jax.Array
    damping: jax.Array
    force_by_virtual_work: bool = eqx.field(static=True, default=False)

    @property
    def coordinate_names(self):
        return ("x",)

    def kinetic_energy(self, t, q, qd):
        return 0.5 * self.mass * qd[0] ** 2

    def potential_energy(self, t, q):
        return 0.5 * self.stiffness * q[0] ** 2

    def dissipation(self, t, q, qd):
        return 0.0 * qd[0] if self.force_by_virtual_work else 0.5 * self.damping * qd[0] ** 2

    def generalized_forces(self, t, q, qd):
        if not self.force_by_virtual_work:
            return jnp.zeros_like(q)
        # the same linear damper as an element between the wall and the mass (B8):
        # compression s = -x, force F = c s' pushing the ends apart
        s, ds_dt, J = jh.mechanics.deflection_jacobians(lambda t, q: -q, t, q)
        return jh.virtual_work(J, self.damping * (ds_dt + J @ qd))

    def has_constant_mass_matrix(self):
        return True


class Pendulum(jh.AbstractLagrangianSystem):
    """Planar pendulum in polar form on a spring: M depends on q, so the mixed terms matter."""

    mass: jax.Array
    stiffness: jax.Array
    rest_length: jax.Array

    @property
    def coordinate_names(self):
        return ("r", "theta")

    def kinetic_energy(self, t, q, qd):
        r = q[0]
        return 0.5 * self.mass * (qd[0] ** 2 + r**2 * qd[1] ** 2)

    def potential_energy(self, t, q):
        r, th = q
        return 0.5 * self.stiffness * (r - self.rest_length) ** 2 - self.mass * 9.81 * r * jnp.cos(th)

    def dissipation(self, t, q, qd):
        return jnp.zeros(())

    def generalized_forces(self, t, q, qd):
        return jnp.zeros_like(q)

    def has_constant_mass_matrix(self):
        return False


def _osc(**kw):
    base = dict(mass=jnp.array(2.0), stiffness=jnp.array(50.0), damping=jnp.array(0.0))
    return Oscillator(**(base | kw))


def test_one_dof_frequency_matches_sqrt_k_over_m():
    osc = _osc()
    ts = jnp.linspace(0.0, 3.0, 301)
    settings = jh.SolverSettings(rtol=1e-11, atol=1e-13)
    traj = jh.integrate(osc, ts, jnp.array([0.1, 0.0]), settings)
    omega = np.sqrt(50.0 / 2.0)
    # the run's global-error bound (accepted steps x tolerance; conservative: no growth), |q| <= 0.1
    error = np.abs(traj.q[:, 0] - 0.1 * np.cos(omega * np.asarray(ts)))
    assert error.max() <= global_error_bound(traj.num_steps, 2, settings, 0.1), error.max()


def test_damped_one_dof_matches_closed_form_and_virtual_work_agrees_with_rayleigh():
    m, k, c = 2.0, 50.0, 3.0
    ts = jnp.linspace(0.0, 3.0, 301)
    settings = jh.SolverSettings(rtol=1e-11, atol=1e-13)
    x0 = jnp.array([0.1, 0.0])
    rayleigh = jh.integrate(_osc(damping=jnp.array(c)), ts, x0, settings)
    element = jh.integrate(_osc(damping=jnp.array(c), force_by_virtual_work=True), ts, x0, settings)
    zeta, wn = c / (2 * np.sqrt(k * m)), np.sqrt(k / m)
    wd = wn * np.sqrt(1 - zeta**2)
    t = np.asarray(ts)
    exact = 0.1 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    # each run within its global-error bound (damped: no growth) of the closed form, |q| <= 0.1;
    # the two formulations are the same ODE, so they differ by at most the sum of the bounds
    bounds = [global_error_bound(r.num_steps, 2, settings, 0.1) for r in (rayleigh, element)]
    for run, bound in zip((rayleigh, element), bounds):
        assert np.abs(run.q[:, 0] - exact).max() <= bound
    assert np.abs(element.q[:, 0] - rayleigh.q[:, 0]).max() <= sum(bounds)


def test_non_constant_mass_matrix_conserves_energy():
    """Mixed terms (dM/dq) q' are needed here: dropping them breaks energy conservation."""
    pend = Pendulum(jnp.array(1.5), jnp.array(200.0), jnp.array(1.0))
    ts = jnp.linspace(0.0, 5.0, 501)
    x0 = jnp.array([1.1, 0.6, 0.0, 0.0])
    traj = jh.integrate(pend, ts, x0, jh.SolverSettings(rtol=1e-12, atol=1e-12, method="dopri8"))
    energy = jax.vmap(lambda q, qd: jh.total_energy(pend, 0.0, q, qd))(traj.q, traj.qd)
    drift = np.max(np.abs(energy - energy[0])) / abs(float(energy[0]))
    assert drift < 1e-9, drift  # tolerance 1e-12 per step over ~3000 steps


def test_pendulum_accelerations_match_hand_derivation():
    pend = Pendulum(jnp.array(1.5), jnp.array(200.0), jnp.array(1.0))
    q, qd = jnp.array([1.2, 0.4]), jnp.array([0.3, -0.7])
    r, th = q
    rd, thd = qd
    rdd = r * thd**2 - 200.0 / 1.5 * (r - 1.0) + 9.81 * jnp.cos(th)
    thdd = (-2 * rd * thd - 9.81 * jnp.sin(th)) / r
    np.testing.assert_allclose(jh.accelerations(pend, 0.0, q, qd), [rdd, thdd], rtol=1e-12)


def test_mass_matrix_not_positive_definite_is_a_clear_error():
    osc = _osc(mass=jnp.array(-1.0))
    with pytest.raises(Exception, match="not positive definite"):
        jh.vector_field(0.0, jnp.array([0.1, 0.0]), osc)
    cars = jax.vmap(lambda m: jh.QuarterCar(m_s=m))(jnp.array([300.0, -5.0]))
    with pytest.raises(Exception, match="not positive definite"):
        eqx.filter_vmap(lambda c: jh.normal_form(jh.RideSystem(c, flat_road())).inverse_mass)(cars)


def test_wrong_state_shape_is_a_clear_error():
    system = jh.RideSystem(jh.QuarterCar(), flat_road())
    with pytest.raises(ValueError, match=r"q must have shape \(2,\).*z_s"):
        jh.accelerations(system, 0.0, jnp.zeros(3), jnp.zeros(3))
    with pytest.raises(ValueError, match=r"x0 must have shape \(4,\)"):
        jh.integrate(system, jnp.linspace(0, 1, 3), jnp.zeros(3))


@pytest.mark.parametrize("cls", ALL_VEHICLES)
def test_constant_mass_matrix_flag_is_honest(cls, getkey):
    """Every vehicle claims a constant M: check dM/dq = 0 at random states by autodiff."""
    system = jh.RideSystem(cls(), jh.make_road(jh.Harmonic(0.05, 3.0), grade=0.07))
    assert system.has_constant_mass_matrix()
    q = jax.random.normal(getkey(), (system.n_dof,))
    dM = jax.jacfwd(lambda x: jh.mass_matrix(system, 0.3, x))(q)
    assert float(jnp.max(jnp.abs(dM))) == 0.0


def test_suspend_holds_coordinates_and_rejects_unknown_names():
    system = jh.RideSystem(jh.PlanarDumpTruck(), flat_road())
    reduced = jh.suspend(system, {"X": 3.0, "phi": 0.0}, {"X": 10.0})
    assert reduced.coordinate_names == ("Z", "Z1", "Z2")
    full = reduced.full_coordinates(jnp.array(0.5), jnp.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(full, [8.0, 1.0, 0.0, 2.0, 3.0], rtol=0, atol=0)
    with pytest.raises(ValueError, match=r"cannot suspend \['theta'\]"):
        jh.suspend(system, {"theta": 0.0})


def test_a_settling_period_before_the_saves_is_stepped_by_the_error_control_alone():
    # from t0 = 0 to the first save at 2 s the steps are the error control's; over the 1 s
    # record they are capped at dtmax = 1 ms, so the record alone takes >= 1000 steps, and the
    # cap over the settling would add >= 2000 more. The error control alone never steps that
    # finely: at h = 1 ms, h ω = 0.005 (ω = 5 rad/s), and Tsit5's local error ~ (h ω)^5 |q|
    # = 3e-12 |q| is far below rtol 1e-6, so it takes much longer steps while settling
    m, k, c = 2.0, 50.0, 3.0
    ts = jnp.linspace(2.0, 3.0, 101)
    settings = jh.SolverSettings(rtol=1e-6, atol=1e-9, dtmax=1e-3)
    traj = jh.integrate(_osc(damping=jnp.array(c)), ts, jnp.array([0.1, 0.0]), settings,
                        t0=jnp.zeros(()))  # fmt: skip
    assert 1000 <= int(traj.num_steps) < 3000
    zeta, wn = c / (2 * np.sqrt(k * m)), np.sqrt(k / m)
    wd, t = wn * np.sqrt(1 - zeta**2), np.asarray(ts)
    exact = 0.1 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    bound = global_error_bound(traj.num_steps, 2, settings, 0.1)  # damped: no growth
    assert np.abs(traj.q[:, 0] - exact).max() <= bound


def test_integrate_reports_failure_instead_of_raising_when_asked():
    osc = _osc()
    settings = dataclasses.replace(jh.SolverSettings(), max_steps=4)
    traj = jh.integrate(osc, jnp.linspace(0, 10, 11), jnp.array([0.1, 0.0]), settings, throw=False)
    assert traj.result == dfx.RESULTS.max_steps_reached


class _CountingOscillator(Oscillator):
    """The oscillator, counting how often its potential energy is traced (a Python side effect:
    it runs once per trace, never at run time)."""

    traces: list = eqx.field(static=True, default_factory=list)

    def potential_energy(self, t, q):
        self.traces.append(1)
        return super().potential_energy(t, q)


def test_the_vector_field_is_traced_once_per_structure():
    # F(t, x) is one jitted function (`euler_lagrange._evaluate`): later calls with the same
    # structure and shapes reuse its trace, at other times (Python floats too: t is passed as an
    # array, not as a static value), in a solver's stages and in its gradient (JAX differentiates
    # the traced program; the energies are not traced again). The counts are exact, properties
    # of tracing and not of the machine; without the shared trace they were 3 and 4.
    osc = _CountingOscillator(jnp.asarray(2.0), jnp.asarray(50.0), jnp.asarray(0.3))
    field = jh.normal_form(osc)
    traced = len(osc.traces)  # normal_form forms M only (constant): Π is not traced
    x = jnp.array([0.1, 0.0])
    for t in (0.0, 0.1, 0.2):
        field(t, x)
    assert len(osc.traces) - traced == 1
    ts = jnp.linspace(0.0, 1.0, 11)
    settings = jh.SolverSettings(rtol=1e-8, atol=1e-10)  # any: only traces are counted here

    def height(k):
        system = dataclasses.replace(osc, stiffness=k)
        return jh.integrate(system, ts, x, settings).q[-1, 0]

    before = len(osc.traces)
    jax.grad(height)(jnp.asarray(50.0))  # 6 stages a step, the adjoint's re-traces of a step
    assert len(osc.traces) == before


def test_forward_mode_adjoint_gives_the_reverse_mode_derivative():
    with pytest.raises(ValueError, match="solver.adjoint must be one of"):
        jh.SolverSettings(adjoint="backward")
    osc = _osc(damping=jnp.array(0.3))
    ts = jnp.linspace(0.0, 1.0, 11)
    x0 = jnp.array([0.1, 0.0])

    settings = jh.SolverSettings(rtol=1e-8, atol=1e-10)  # any: both modes differentiate its steps

    def path(params, adjoint):
        k, c = params
        settings_in = dataclasses.replace(settings, adjoint=adjoint)
        system = dataclasses.replace(osc, stiffness=k, damping=c)
        run = jh.integrate(system, ts, x0, settings_in)
        return run.q[:, 0], run.num_steps

    p = jnp.array([50.0, 0.3])  # one compiled program each way, the steps from the same run
    forward, _ = jax.jit(jax.jacfwd(lambda p: path(p, "forward"), has_aux=True))(p)
    reverse, steps = jax.jit(jax.jacrev(lambda p: path(p, "reverse"), has_aux=True))(p)
    steps = int(steps)
    # an error bound, not a measured difference: both differentiate the same discrete solution
    # (the same accepted steps; step sizes carry no derivative in either), in a different order
    # of the same float64 operations. Rounding: ~10 operations a stage x 6 stages a step, each
    # relative eps of |J|, summed over the steps (the damped oscillator does not amplify them)
    bound = 60 * steps * np.finfo(float).eps * float(jnp.max(jnp.abs(reverse)))
    assert float(jnp.max(jnp.abs(forward - reverse))) <= bound
    with pytest.raises(ValueError, match="Reverse-mode differentiation does not work"):
        jax.grad(lambda p: path(p, "forward")[0][-1])(p)
