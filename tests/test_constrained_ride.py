"""Users' constrained ride vehicles through the ride pipeline: equilibrium, simulation with the
multipliers among the outputs, batches, modes, frequency response, gradients and the CLI.

References are independent of the constraint machinery:
- `HitchedTrailerTruck` (the trailer a free body held at the fifth wheel by a constraint)
  against `TrailerTruck` (the trailer hung on the fifth wheel by its coordinates): the same
  mechanics written two ways (experiments/trailer_truck/trailer_truck.py);
- a quarter car on a wheel that rolls without slip (X' = r phi', velocity-only) against the
  closed forms of a rolling body, (m + J/r^2) X'' = T/r, and against `jh.QuarterCar`.
"""

import json
import shutil
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr

import jaxhaul as jh
from jaxhaul._cli import main
from jaxhaul.testing import assert_energy_balance

EXAMPLE = Path(__file__).parents[1] / "experiments" / "trailer_truck"
sys.path.insert(0, str(EXAMPLE))
from trailer_truck import HitchedTrailerTruck, TrailerTruck  # noqa: E402

sys.path.remove(str(EXAMPLE))

from .helpers import finite_difference_grad  # noqa: E402
from .helpers_constrained import integrated_state_size, output_gaps, state_gap  # noqa: E402

BUMP = jh.make_road(jh.CosineBump(0.1, 2.0, 10.0))  # 10 cm, 2 m long, 10 m ahead
FLAT = jh.make_road(jh.FlatProfile())
RUN = jh.Scenario(speed=15.0, duration=3.0, save_every=0.005)
SHARED = [0, 1, 3, 4, 5, 6]  # the hitched truck's columns of TrailerTruck's coordinates
EPS = float(np.finfo(float).eps)


def _param(default):
    return eqx.field(converter=lambda x: jnp.asarray(x, dtype=float), default=default)


class RollingQuarterCar(jh.AbstractTruck):
    """jh.QuarterCar's masses and rates on a wheel of inertia J that rolls without slip:
    q = (X, z_s, z_u, phi), constraint X' − r phi' = 0 (no position form: velocity only)."""

    m_s: jax.Array = _param(300.0)
    m_u: jax.Array = _param(40.0)
    J: jax.Array = _param(1.2)
    r: jax.Array = _param(0.3)
    k_s: jax.Array = _param(2.0e4)
    c_s: jax.Array = _param(1.5e3)
    k_t: jax.Array = _param(2.0e5)
    tire_contact: str = eqx.field(static=True, default="unilateral")
    kinematics: str = eqx.field(static=True, default="small-angle")

    coordinate_names: ClassVar = ("X", "z_s", "z_u", "phi")
    coordinate_units: ClassVar = ("m", "m", "m", "rad")
    tire_names: ClassVar = ("tire",)
    suspension_names: ClassVar = ("suspension",)
    tire_sides: ClassVar = (0,)
    body_heave: ClassVar = "z_s"
    longitudinal: ClassVar = "X"
    constraint_names: ClassVar = ("rolling",)
    dependent_coordinates: ClassVar = ("phi",)

    def kinetic_energy(self, q, qd):
        m = self.m_s + self.m_u
        return 0.5 * (m * qd[0] ** 2 + self.m_s * qd[1] ** 2 + self.m_u * qd[2] ** 2
                      + self.J * qd[3] ** 2)  # fmt: skip

    def has_constant_mass_matrix(self):
        return True

    def gravity_potential(self, q, angle):
        return jh.GRAVITY * jnp.cos(angle) * (self.m_s * q[1] + self.m_u * q[2])

    def suspension_compression(self, q):
        return q[2:3] - q[1:2]

    def suspension_rates(self):
        return jnp.stack([self.k_s])

    def suspension_damping(self):
        return jnp.stack([self.c_s])

    def wheel_heights(self, q):
        return q[2:3]

    def contact_offsets(self):
        return jnp.zeros(1)

    def tire_rates(self):
        return jnp.stack([self.k_t])

    def tire_damping(self):
        return jnp.zeros(1)

    def positive_parameters(self):
        return {"m_s": self.m_s, "m_u": self.m_u, "J": self.J, "r": self.r}

    def wheel_radius(self):
        return self.r

    def rolling_resistance(self):
        return jnp.zeros(1)

    def drag(self):
        return jnp.zeros(())

    def constraint_matrix(self, q):
        return jnp.stack([jnp.stack([1.0, 0.0, 0.0, -self.r])])


def _hitch_load(truck):
    """Static load of the trailer on the fifth wheel [N]: the lever rule."""
    return float(truck.m_t * jh.GRAVITY * (truck.b - truck.a) / truck.b)


@pytest.fixture(scope="module")
def runs():
    return jh.simulate_ride(TrailerTruck(), BUMP, RUN), jh.simulate_ride(HitchedTrailerTruck(), BUMP, RUN)


def test_hitched_truck_runs_as_the_truck_with_the_trailer_in_its_coordinates(runs):
    plain, hitched = runs
    truck = HitchedTrailerTruck()
    e, a, b = float(truck.e), float(truck.a), float(truck.b)
    assert int(plain.status) == 0 and int(hitched.status) == 0
    # two adaptive runs (rtol 1e-8, atol 1e-9) of different state vectors: each within its
    # global error bound, N steps x sqrt(n) (rtol |x| + atol) per component (helpers_constrained;
    # n = 12 plain states, 14 hitched ones); q̈ and the tire forces within that bound times
    # their Lipschitz constants |M⁻¹ ∂f/∂x| and k_t (output_gaps, TrailerTruck's M, K, C)
    settings = jh.SolverSettings()
    n_plain, free = integrated_state_size(TrailerTruck(), BUMP, RUN)
    n_hitched, _ = integrated_state_size(truck, BUMP, RUN)
    as_plain = SimpleNamespace(q=hitched.q[:, SHARED], qd=hitched.qd[:, SHARED],
                               num_steps=hitched.num_steps)  # fmt: skip
    dq, dqd = state_gap([(plain, n_plain), (as_plain, n_hitched)], settings, free)
    gaps = output_gaps(TrailerTruck(), BUMP, RUN, plain, dq, dqd)
    names = TrailerTruck.coordinate_names
    for field, bound in (("q", dq), ("qd", dqd), ("qdd", gaps["qdd"])):
        ours = np.asarray(getattr(hitched, field))[:, SHARED]
        diff = np.max(np.abs(ours - np.asarray(getattr(plain, field))), axis=0)
        assert np.all(diff <= bound), (field, dict(zip(names, diff)), dict(zip(names, bound)))
    diff = np.max(np.abs(np.asarray(hitched.tire_force) - np.asarray(plain.tire_force)), axis=0)
    assert np.all(diff <= gaps["tire_force"]), (diff, gaps["tire_force"])
    # the trailer's heave is the fifth wheel's less a theta_t (the constraint). It is linear in
    # q, so Runge-Kutta steps keep it (Baumgarte's g'' = −2α g' − β² g starts at g = g' = 0):
    # only rounding, at most eps (1 + e + 1 + a) max|q| per stage of each step
    q = np.asarray(hitched.q)
    drift = q[:, 0] - e * q[:, 1] - q[:, 2] - a * q[:, 3]
    rounding = int(hitched.num_steps) * 7 * EPS * (2 + e + a) * float(np.max(np.abs(q)))
    assert np.max(np.abs(drift)) <= rounding, (np.max(np.abs(drift)), rounding)
    # λ along A = ∂g/∂q: −λ lifts the trailer; at rest it is the lever rule's hitch load. The
    # start is the equilibrium solve's (residual below its atol 1e-10 m/s²: 2.5e-6 N on 25 t,
    # 1.5e-11 of the load); 1e-9 also covers rounding of the 7 + 1 dense solve (cond ~1e5, 2e-11)
    lam = np.asarray(hitched.multipliers[:, 0])
    np.testing.assert_allclose(-lam[0], _hitch_load(truck), rtol=1e-9)
    # through the bump, against the trailer's vertical balance in the parametrised run:
    # −λ = m_t (z_t'' + g) − k_s3 s_3 − c_s3 s_3'
    p = np.asarray
    zt_dd = p(plain.qdd[:, 0]) - e * p(plain.qdd[:, 1]) - a * p(plain.qdd[:, 2])
    s3 = p(plain.suspension_compression[:, 2])
    s3_rate = p(plain.qd[:, 5]) - (p(plain.qd[:, 0]) - e * p(plain.qd[:, 1]) - b * p(plain.qd[:, 2]))
    m_t, k_s3, c_s3 = float(truck.m_t), float(truck.k_s3), float(truck.c_s3)
    reference = m_t * (zt_dd + jh.GRAVITY) - k_s3 * s3 - c_s3 * s3_rate
    assert np.ptp(reference) > 1e4  # the bump loads the hitch
    # the same balance holds at the hitched run's states, off by m_t g'' of its drift; so −λ and
    # the reference differ by the balance's terms at states within (dq, dqd) of each other
    g_rate = p(hitched.qd[:, 0]) - e * p(hitched.qd[:, 1]) - p(hitched.qd[:, 2]) - a * p(hitched.qd[:, 3])
    alpha, beta = truck.baumgarte
    held = m_t * (2 * alpha * np.max(np.abs(g_rate)) + beta**2 * np.max(np.abs(drift)))
    g = gaps["qdd"]
    allowed = (m_t * (g[0] + e * g[1] + a * g[2]) + k_s3 * (dq[5] + dq[0] + e * dq[1] + b * dq[2])
               + c_s3 * (dqd[5] + dqd[0] + e * dqd[1] + b * dqd[2]) + held)  # fmt: skip
    np.testing.assert_allclose(-lam, reference, rtol=0.0, atol=allowed)


def test_hitched_truck_energy_balance(runs):
    # ideal constraints do no work: the balance closes as for any vehicle (rtol 1e-6 of the
    # energy scale covers the solver tolerance, as for the built-ins)
    assert_energy_balance(HitchedTrailerTruck(), BUMP, RUN, runs[1])


def test_modes_and_frequency_response_eliminate_the_dependent_coordinate():
    plain = jh.ride_modes(TrailerTruck(), FLAT, RUN)
    hitched = jh.ride_modes(HitchedTrailerTruck(), FLAT, RUN)
    lin = hitched.linearization
    assert lin.coordinate_names == TrailerTruck.coordinate_names  # z_t eliminated
    assert lin.full_coordinate_names == HitchedTrailerTruck.coordinate_names
    # the same reduced equations: rounding only (the constrained K holds λ* = the hitch load)
    for name in ("frequencies_hz", "damping_ratios"):
        np.testing.assert_allclose(getattr(hitched.modes, name), getattr(plain.modes, name),
                                   rtol=1e-10)  # fmt: skip
    assert hitched.modes.labels == plain.modes.labels
    report = hitched.report()
    np.testing.assert_allclose(-report["constraint_forces"]["hitch"],
                               _hitch_load(HitchedTrailerTruck()), rtol=1e-9)  # fmt: skip
    for tire, force in plain.report()["static_tire_forces"].items():
        np.testing.assert_allclose(report["static_tire_forces"][tire], force, rtol=1e-10)
    f = jnp.array([0.5, 1.4, 3.0, 9.0])
    a = jh.frequency_response(TrailerTruck(), FLAT, RUN, f)
    b = jh.frequency_response(HitchedTrailerTruck(), FLAT, RUN, f)
    assert b.coordinate_names == HitchedTrailerTruck.coordinate_names
    scale = float(np.max(np.abs(a.coordinates)))
    np.testing.assert_allclose(b.coordinates[:, SHARED], a.coordinates, rtol=0.0, atol=1e-10 * scale)
    e, a_ = float(HitchedTrailerTruck().e), float(HitchedTrailerTruck().a)
    trailer = a.coordinates[:, 0] - e * a.coordinates[:, 1] - a_ * a.coordinates[:, 2]
    np.testing.assert_allclose(b.coordinates[:, 2], trailer, rtol=0.0, atol=1e-10 * scale)
    load = float(np.max(np.abs(a.dynamic_tire_load)))
    np.testing.assert_allclose(b.dynamic_tire_load, a.dynamic_tire_load, rtol=0.0, atol=1e-10 * load)


def test_batches_of_constrained_designs_equal_single_runs(runs):
    masses = jnp.array([8000.0, 25000.0])  # the second is the default: the `runs` fixture's
    designs = eqx.filter_vmap(lambda m: HitchedTrailerTruck(m_t=m))(masses)
    scenario = RUN  # with the default tolerances, the single runs are the fixture's program
    settings = jh.SolverSettings(batch_steps="shared")
    batch = jh.simulate_ride_batch(designs, BUMP, scenario, settings)
    n_state, free = integrated_state_size(HitchedTrailerTruck(), BUMP, scenario)
    for i, m_t in enumerate(masses):
        design = HitchedTrailerTruck(m_t=m_t)
        single = runs[1] if i == 1 else jh.simulate_ride(design, BUMP, scenario)
        ours = jax.tree_util.tree_map(lambda x: x[i], batch)
        assert int(ours.status) == int(single.status) == 0
        # shared steps: every design meets the tolerance with the batch's steps, so batch and
        # single runs are each within their global error bound (helpers_constrained), the
        # outputs and multipliers within it times their Lipschitz constants
        dq, dqd = state_gap([ours, single], settings, free, n_state)
        allowed = output_gaps(design, BUMP, scenario, single, dq, dqd) | {"q": dq, "qd": dqd}
        for name in ("q", "qd", "qdd", "tire_force", "suspension_power", "multipliers"):
            diff = np.max(np.abs(np.asarray(getattr(ours, name)) - np.asarray(getattr(single, name))),
                          axis=0)  # fmt: skip
            assert np.all(diff <= allowed[name]), (i, name, diff, allowed[name])


def test_rolling_wheel_with_a_free_x_follows_the_closed_form():
    car = RollingQuarterCar()
    torque, speed = 300.0, 5.0
    scenario = jh.Scenario(speed=speed, duration=2.0, save_every=0.01, drive="torque",
                           drive_torque=torque)  # fmt: skip
    sol = jh.simulate_ride(car, FLAT, scenario)
    assert int(sol.status) == 0
    m, J, r = 340.0, 1.2, 0.3
    accel = (torque / r) / (m + J / r**2)  # the wheel's inertia adds J / r² to the mass
    ts = np.asarray(sol.ts)
    # the start is consistent (phi' = X' / r, projected: rounding of a 5 x 5 solve of O(1e3)
    # entries, well below 1e-12 of the O(10) rates), and X is the constant-acceleration
    # parabola, which Tsit5 integrates exactly: rounding only, N steps x (7 + 1) eps of max |X|
    # (the rolling constraint, linear in the rates, is kept the same way)
    np.testing.assert_allclose(sol.qd[0], [speed, 0.0, 0.0, speed / r], rtol=1e-12, atol=1e-12)
    rounding = (int(sol.num_steps) + 4) * 8 * EPS
    X_max, Xd_max = float(np.max(np.abs(sol.q[:, 0]))), float(np.max(np.abs(sol.qd[:, 0])))
    np.testing.assert_allclose(sol.q[:, 0], speed * ts + 0.5 * accel * ts**2, rtol=0,
                               atol=rounding * X_max)  # fmt: skip
    np.testing.assert_allclose(r * sol.qd[:, 3], sol.qd[:, 0], rtol=0, atol=2 * rounding * Xd_max)
    # λ: the road's tangential force on the wheel, −J X'' / r² [N]
    np.testing.assert_allclose(sol.multipliers[:, 0], -J * accel / r**2, rtol=1e-9)
    # driven X: phi' = v / r throughout and no tangential force on a flat road
    driven = jh.simulate_ride(car, FLAT, jh.Scenario(speed=speed, duration=0.5, save_every=0.01))
    np.testing.assert_allclose(driven.qd[:, 3], speed / r, rtol=1e-12)
    np.testing.assert_allclose(driven.multipliers, 0.0, atol=1e-9)


def test_rolling_wheel_modes_and_vertical_run_equal_the_quarter_car():
    car, reference = RollingQuarterCar(), jh.QuarterCar()
    rolling_modes = jh.ride_modes(car, FLAT, RUN)
    assert rolling_modes.linearization.coordinate_names == ("z_s", "z_u")
    np.testing.assert_allclose(rolling_modes.modes.frequencies_hz,
                               jh.ride_modes(reference, FLAT, RUN).modes.frequencies_hz,
                               rtol=1e-10)  # fmt: skip
    scenario = jh.Scenario(speed=10.0, duration=1.0, save_every=0.005)
    rolling = jh.simulate_ride(car, BUMP, scenario)
    quarter = jh.simulate_ride(reference, BUMP, scenario)
    # two runs at rtol 1e-8 of different state vectors: each within its global error bound
    # (helpers_constrained: N steps x sqrt(n) (rtol |x| + atol) per component)
    n_rolling, _ = integrated_state_size(car, BUMP, scenario)
    n_quarter, free = integrated_state_size(reference, BUMP, scenario)
    as_quarter = SimpleNamespace(q=rolling.q[:, 1:3], qd=rolling.qd[:, 1:3],
                                 num_steps=rolling.num_steps)  # fmt: skip
    dq, dqd = state_gap([(as_quarter, n_rolling), (quarter, n_quarter)], jh.SolverSettings(), free)
    for field, bound in (("q", dq), ("qd", dqd)):
        diff = np.max(np.abs(np.asarray(getattr(as_quarter, field))
                             - np.asarray(getattr(quarter, field))), axis=0)  # fmt: skip
        assert np.all(diff <= bound), (field, diff, bound)


def test_gradient_through_a_constrained_run():
    torque, speed, r, m = 300.0, 5.0, 0.3, 340.0
    scenario = jh.Scenario(speed=speed, duration=1.0, save_every=0.05, drive="torque",
                           drive_torque=torque)  # fmt: skip

    def run(J):
        sol = jh.simulate_ride(RollingQuarterCar(J=J), FLAT, scenario)
        return sol.q[-1, 0], sol.num_steps

    J = 1.2
    run = jax.jit(jax.value_and_grad(run, has_aux=True))  # one program, the differences' too
    (value, steps), grad = run(J)
    value, steps, grad = float(value), int(steps), float(grad)
    inertia = m + J / r**2
    exact = -0.5 * (torque / r) / inertia**2 / r**2  # d/dJ of X(1) = v + a / 2
    # X is the constant-acceleration parabola, which Tsit5 integrates exactly: the discrete
    # solve and its derivative are exact up to rounding, N steps x (7 + 1) eps of each value
    # (the vertical coordinates rest at equilibrium throughout)
    rounding = steps * 8 * EPS
    np.testing.assert_allclose(grad, exact, rtol=rounding)
    # central differences, h = 1e-3 J: truncation h² |X'''| / 6 with X''' = −3 (T / r) /
    # (r⁶ (m + J / r²)⁴); noise: each value's rounding, 2 of them over 2h
    h = 1e-3 * J
    fd = finite_difference_grad(lambda v: float(run(v)[0][0]), J, h)
    truncation = h**2 / 6 * 3 * (torque / r) / (r**6 * inertia**4)
    noise = rounding * abs(value) / h
    assert abs(grad - fd) <= truncation + noise, (grad, fd, truncation, noise)


def test_cli_runs_the_hitched_truck_by_import_path(tmp_path, capsys):
    for name in ("trailer_truck.py", "hitched_trailer_truck.toml"):
        shutil.copy(EXAMPLE / name, tmp_path / name)
    config = str(tmp_path / "hitched_trailer_truck.toml")
    assert main(["modes", config, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert len(report["frequencies_hz"]) == 6
    np.testing.assert_allclose(-report["constraint_forces"]["hitch"],
                               _hitch_load(HitchedTrailerTruck()), rtol=1e-9)  # fmt: skip
    assert main(["simulate", config, "--out", str(tmp_path / "run.nc"), "--plot",
                 str(tmp_path / "plots")]) == 0  # fmt: skip
    assert (tmp_path / "plots" / "constraint_forces.png").stat().st_size > 10_000
    ds = xr.open_dataset(tmp_path / "run.nc")
    assert int(ds["status"]) == 0 and list(ds["constraint"].values) == ["hitch"]
    np.testing.assert_allclose(-float(ds["multipliers"][0, 0]), _hitch_load(HitchedTrailerTruck()),
                               rtol=1e-9)  # fmt: skip
    assert main(["sweep", config, "--out", str(tmp_path / "sweep.nc"), "--quiet"]) == 0
    sweep = xr.open_dataset(tmp_path / "sweep.nc")
    assert sweep.sizes["design"] == 6 and np.all(sweep["status"].values == 0)


def test_constrained_vehicle_errors_name_the_fix():
    class NoDependent(HitchedTrailerTruck):
        dependent_coordinates: ClassVar = ()

    with pytest.raises(ValueError, match="dependent_coordinates"):
        jh.ride_modes(NoDependent(), FLAT, RUN)

    class NoMatrix(TrailerTruck):
        constraint_names: ClassVar = ("hitch",)

    with pytest.raises(NotImplementedError, match="constraint_matrix"):
        jh.simulate_ride(NoMatrix(), FLAT, jh.Scenario(duration=0.1))
    system = jh.ride_system(HitchedTrailerTruck(), FLAT, RUN)
    with pytest.raises(TypeError, match="constrained_normal_form"):
        jh.normal_form(system)
