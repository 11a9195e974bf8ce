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
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr

import jaxhaul as jh
from jaxhaul._cli import main
from jaxhaul.testing import (
    assert_batch_equals_single, assert_energy_balance, assert_grad_matches_fd,
    assert_trajectories_close,
)  # fmt: skip

EXAMPLE = Path(__file__).parents[1] / "experiments" / "trailer_truck"
sys.path.insert(0, str(EXAMPLE))
from trailer_truck import HitchedTrailerTruck, TrailerTruck  # noqa: E402

sys.path.remove(str(EXAMPLE))

BUMP = jh.make_road(jh.CosineBump(0.1, 2.0, 10.0))  # 10 cm, 2 m long, 10 m ahead
FLAT = jh.make_road(jh.FlatProfile())
RUN = jh.Scenario(speed=15.0, duration=3.0, save_every=0.005)
SHARED = [0, 1, 3, 4, 5, 6]  # the hitched truck's columns of TrailerTruck's coordinates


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
    assert int(plain.status) == 0 and int(hitched.status) == 0
    # two adaptive runs at rtol 1e-8, atol 1e-9 of different state vectors: they agree to the
    # tolerance accumulated over ~800 steps (measured 4.9e-8 m, 2.1e-4 m/s², 0.16 N of 2e5 N)
    names = TrailerTruck.coordinate_names
    assert_trajectories_close(hitched.q[:, SHARED], plain.q, rtol=0.0, atol=1e-6, names=names)
    assert_trajectories_close(hitched.qdd[:, SHARED], plain.qdd, rtol=0.0, atol=1e-3, names=names)
    assert_trajectories_close(hitched.tire_force, plain.tire_force, rtol=0.0, atol=1.0)
    # the trailer's heave is the fifth wheel's less a theta_t (the constraint); Baumgarte keeps
    # its drift at rounding (measured 2.6e-15 m)
    q = np.asarray(hitched.q)
    drift = q[:, 0] - float(truck.e) * q[:, 1] - q[:, 2] - float(truck.a) * q[:, 3]
    assert np.max(np.abs(drift)) < 1e-10
    # λ along A = ∂g/∂q: −λ lifts the trailer; at rest it is the lever rule's hitch load
    lam = np.asarray(hitched.multipliers[:, 0])
    np.testing.assert_allclose(-lam[0], _hitch_load(truck), rtol=1e-9)
    # through the bump, against the trailer's vertical balance in the parametrised run:
    # −λ = m_t (z_t'' + g) − k_s3 s_3 − c_s3 s_3'
    p = np.asarray
    zt_dd = p(plain.qdd[:, 0]) - float(truck.e) * p(plain.qdd[:, 1]) - float(truck.a) * p(plain.qdd[:, 2])
    s3 = p(plain.suspension_compression[:, 2])
    s3_rate = p(plain.qd[:, 5]) - (p(plain.qd[:, 0]) - float(truck.e) * p(plain.qd[:, 1])
                                   - float(truck.b) * p(plain.qd[:, 2]))  # fmt: skip
    reference = float(truck.m_t) * (zt_dd + jh.GRAVITY) - float(truck.k_s3) * s3 - float(truck.c_s3) * s3_rate
    assert np.ptp(reference) > 1e4  # the bump loads the hitch
    # 25 t times the runs' 2.1e-4 m/s² difference: 5 N; 20 N leaves a margin (3e-4 of λ)
    np.testing.assert_allclose(-lam, reference, rtol=0.0, atol=20.0)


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


def test_batches_of_constrained_designs_equal_single_runs():
    designs = eqx.filter_vmap(lambda m: HitchedTrailerTruck(m_t=m))(jnp.array([8000.0, 25000.0]))
    scenario = jh.Scenario(speed=15.0, duration=1.5, save_every=0.01)
    # shared steps: every design meets the tolerance with the batch's steps, so batch and single
    # runs agree to the accumulated tolerance, 1e-5 of each field's scale
    assert_batch_equals_single(designs, BUMP, scenario, jh.SolverSettings(batch_steps="shared"),
                               rtol=1e-5)  # fmt: skip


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
    # the start is consistent (phi' = X' / r, projected), and X is the constant-acceleration
    # parabola to rounding times the solver tolerance (measured 3e-14 m)
    np.testing.assert_allclose(sol.qd[0], [speed, 0.0, 0.0, speed / r], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(sol.q[:, 0], speed * ts + 0.5 * accel * ts**2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r * sol.qd[:, 3], sol.qd[:, 0], rtol=0, atol=1e-9)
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
    # two runs at rtol 1e-8: 1e-7 m is the accumulated tolerance with margin
    assert_trajectories_close(rolling.q[:, 1:3], quarter.q, rtol=0.0, atol=1e-7)


def test_gradient_through_a_constrained_run():
    torque, speed, r, m = 300.0, 5.0, 0.3, 340.0
    scenario = jh.Scenario(speed=speed, duration=1.0, save_every=0.05, drive="torque",
                           drive_torque=torque)  # fmt: skip

    def distance(J):
        return jh.simulate_ride(RollingQuarterCar(J=J), FLAT, scenario).q[-1, 0]

    J = 1.2
    exact = -0.5 * (torque / r) / (m + J / r**2) ** 2 / r**2  # d/dJ of X(1) = v + a / 2
    np.testing.assert_allclose(jax.grad(distance)(J), exact, rtol=1e-7)
    assert_grad_matches_fd(distance, J, rtol=1e-6)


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
    with pytest.raises(ValueError, match="contact_events"):
        jh.simulate_ride(HitchedTrailerTruck(), FLAT, jh.Scenario(duration=0.1),
                         jh.SolverSettings(contact_events=True))  # fmt: skip
