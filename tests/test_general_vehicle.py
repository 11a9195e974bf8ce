"""Vehicles from a description (seed 001): the general-description dump truck with coordinates
suspended is the hand-written spatial truck; the described wheelset is the hand-written one; the
69-coordinate locomotive is assembled, differentiable and energy-consistent."""

import tomllib
from pathlib import Path

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._general.description import DescriptionError, parse_description
from jaxhaul._general.locomotive import description_toml, mine_locomotive_description
from jaxhaul._general.rail_vehicle import described_rail_vehicle
from jaxhaul._general.road_vehicle import described_vehicle
from jaxhaul._rail.stability import stability_over_speeds
from jaxhaul._rail.wheelset import critical_speed_closed_form

DESCRIPTIONS = Path(jh.__file__).parent / "presets" / "descriptions"
TRUCK = DESCRIPTIONS / "general_dump_truck.toml"
WHEELSET = DESCRIPTIONS / "restrained_wheelset.toml"
LOCOMOTIVE = DESCRIPTIONS / "mine_locomotive.toml"
HELD = ("Y", "chi", "Y1", "Y2")  # the general truck's lateral and yaw coordinates

# One compiled program per system structure: the states are batched (vmap) and the numbers
# that vary between calls (time, speed) are arrays, not static Python floats.
_accelerations = eqx.filter_jit(jax.vmap(jh.accelerations, in_axes=(None, None, 0, 0)))
_kinetic = eqx.filter_jit(lambda vehicle, q, qd: vehicle.kinetic_energy(q, qd))


def _random_states(key, n, count=4, scale=(0.05, 0.3)):
    keys = jax.random.split(key, 2 * count)
    return [(scale[0] * jax.random.normal(keys[2 * i], (n,)),
             scale[1] * jax.random.normal(keys[2 * i + 1], (n,))) for i in range(count)]  # fmt: skip


@pytest.mark.parametrize("contact", ["bilateral", "unilateral"])
def test_general_truck_with_coordinates_suspended_is_the_spatial_truck(contact):
    values = dict(d=3.9, a=1.8, c_s1=5.0e5, mu_w2=1.1e4, J1=3.5e3, f_k2=0.03)  # off the defaults
    general = described_vehicle(TRUCK)(**values, tire_contact=contact)
    spatial = jh.SpatialDumpTruck(**values, tire_contact=contact)
    road = jh.make_road(jh.SumProfile((jh.Harmonic(0.03, 6.0), jh.CosineBump(0.25, 1.0, 8.0))))
    reduced = jh.suspend(jh.RideSystem(general, road, drive_torque=1.0e4),
                         {n: 0.0 for n in HELD})  # fmt: skip
    reference = jh.RideSystem(spatial, road, drive_torque=1.0e4)
    assert len(general.coordinate_names) == 12
    assert sorted(reduced.coordinate_names) == sorted(reference.coordinate_names)
    order = np.array([reduced.coordinate_names.index(n) for n in reference.coordinate_names])
    states = _random_states(jax.random.PRNGKey(3), 8)
    q, qd = (jnp.stack([s[i] for s in states]) for i in (0, 1))
    scatter = jnp.zeros((len(states), 8)).at[:, order]
    t = jnp.asarray(0.4)
    expected = _accelerations(reference, t, q, qd)
    got = _accelerations(reduced, t, scatter.set(q), scatter.set(qd))[:, order]
    for g, e in zip(got, expected, strict=True):
        # 1e-12: the same equations summed in a different order (float64 rounding only): each
        # acceleration sums ~20 terms (springs, dampers, gravity, road rates) whose sizes the
        # largest acceleration bounds within ~1e2 (the static spring and gravity forces cancel),
        # so rounding is ~20 x 1e2 x eps = 4e-13 of max|q''| at most
        np.testing.assert_allclose(g, e, rtol=1e-12, atol=1e-12 * float(jnp.max(jnp.abs(e))))


def test_general_truck_couples_roll_to_an_offset_centre_of_mass():
    # With h_cg != 0 the described body's centre of mass moves sideways under roll (-h psi),
    # which the hand-written truck leaves out ("roll is not coupled to it"): T differs by
    # exactly 1/2 m_B h^2 psi'^2 and by nothing else.
    h = 0.7
    general = described_vehicle(TRUCK)(h_cg=h)
    spatial = jh.SpatialDumpTruck(h_cg=h)
    names = general.coordinate_names
    keep = [n for n in names if n not in HELD]
    ref_names = spatial.coordinate_names
    q, qd = _random_states(jax.random.PRNGKey(4), 8, count=1)[0]
    full = lambda v: jnp.zeros(12).at[np.array([names.index(n) for n in ref_names])].set(v)  # noqa
    t_gen = _kinetic(general, full(q), full(qd))
    psi_d = qd[ref_names.index("psi")]
    expected = _kinetic(spatial, q, qd) + 0.5 * spatial.m_B * h**2 * psi_d**2
    # 1e-13: a sum of ~10 positive quadratic terms formed in a different order (rounding,
    # ~10 eps = 2e-15 relative: no cancellation among positive terms)
    np.testing.assert_allclose(t_gen, expected, rtol=1e-13)
    assert len(keep) == 8


def test_a_description_read_again_is_the_same_class():
    # a class is part of a vehicle's PyTree structure: a new class per reading would compile
    # every run of the same model anew (jit caches by structure)
    assert described_rail_vehicle(WHEELSET) is described_rail_vehicle(WHEELSET)
    assert described_vehicle(TRUCK) is described_vehicle(TRUCK)
    assert described_vehicle(TRUCK) is described_vehicle(tomllib.loads(TRUCK.read_text()))
    # other defaults are another class
    assert described_rail_vehicle(WHEELSET, speed=20.0) is not described_rail_vehicle(WHEELSET)


def test_described_wheelset_is_the_wheelset_model():
    described = described_rail_vehicle(WHEELSET)
    assert described.coordinate_names == ("y", "psi")
    states = _random_states(jax.random.PRNGKey(5), 2, scale=(3e-3, 3e-2))
    q, qd = (jnp.stack([s[i] for s in states]) for i in (0, 1))
    t = jnp.asarray(0.0)
    for speed in (8.0, 30.0, 90.0):
        v = jnp.asarray(speed)  # traced: the three speeds share one program per model
        a, b = described(speed=v), jh.rail.Wheelset(speed=v)
        # 1e-12: the same five terms per row (two creep forces, two springs, inertia) in another
        # order: ~5 eps x the terms' size over the result's (creep and spring partly cancel,
        # < 1e2 here) ~ 1e-13
        np.testing.assert_allclose(_accelerations(a, t, q, qd), _accelerations(b, t, q, qd),
                                   rtol=1e-12)  # fmt: skip
    report = stability_over_speeds(described(), np.linspace(5.0, 120.0, 24))
    w = jh.rail.Wheelset()
    closed = critical_speed_closed_form(w.m, w.I, w.r0, w.l0, w.gamma, w.k_y, w.k_psi, w.f11,
                                        w.f22)  # fmt: skip
    # 1e-8: Brent's method to 1e-10 m/s on the eigenvalues; the closed form is exact
    np.testing.assert_allclose(report["critical_speed_m_s"], float(closed), rtol=1e-8)


def test_locomotive_description_is_shipped_and_has_69_coordinates():
    raw = mine_locomotive_description()
    shipped = tomllib.loads(LOCOMOTIVE.read_text())
    assert parse_description(shipped) == parse_description(raw)  # the file is the generator's
    assert parse_description(tomllib.loads(description_toml(raw))) == parse_description(raw)
    loco = described_rail_vehicle(LOCOMOTIVE)()
    assert loco.n_dof == 69
    n = loco.n_dof

    @eqx.filter_jit
    def mass_and_static_force(system):
        zero = jnp.zeros(n)
        M = jax.hessian(lambda v: system.kinetic_energy(0.0, zero, v))(zero)
        return jnp.linalg.eigvalsh(M).min(), jax.grad(lambda q: system.potential_energy(0.0, q))(
            zero)

    smallest, p = mass_and_static_force(loco)
    assert float(smallest) > 0.0  # every coordinate carries inertia
    np.testing.assert_array_equal(p, 0.0)  # coordinates measured from the static equilibrium


def test_locomotive_accelerations_and_their_gradient():
    Loco = described_rail_vehicle(LOCOMOTIVE)
    loco = Loco(speed=6.0, T_m=150.0)
    n = loco.n_dof
    q, qd = _random_states(jax.random.PRNGKey(6), n, count=1, scale=(1e-3, 1e-2))[0]

    @jax.jit
    def output(k_pz):
        system = eqx.tree_at(lambda s: s.k_pz, loco, k_pz)
        return jh.accelerations(system, 0.2, q, qd)[loco.coordinate_names.index("bogie1_z")]

    k = jnp.asarray(loco.k_pz)
    g = jax.jit(jax.grad(output))(k)
    h = 1e-4 * k
    fd = (output(k + h) - output(k - h)) / (2 * h)
    # 1e-6: central difference, truncation O(h^2) ~ 1e-8 relative, rounding ~ 1e-12 / 1e-4
    np.testing.assert_allclose(g, fd, rtol=1e-6)
    assert abs(float(g)) > 0.0


def test_rail_energy_balance_with_creep_dissipation():
    # The described wheelset on saturating (Shen-Hedrick-Elkins) creep, with a damped lateral
    # spring, released from an offset on a perfect track: E(t) - E(0) must equal the work of the
    # creep forces Q.q' minus the dampers' 2 D, integrated beside the motion (the creep forces
    # are not potential: they only dissipate, W < 0).
    raw = tomllib.loads(WHEELSET.read_text())
    raw["wheelsets"][0].update(saturation="shen-hedrick-elkins", mu=0.17)
    raw["couplings"][0]["damping"] = 2.0e3
    system = described_rail_vehicle(raw)(speed=8.0)
    n = system.n_dof

    def energy(t, q, qd):
        return system.kinetic_energy(t, q, qd) + system.potential_energy(t, q)

    def rhs(t, y, args):
        q, qd = y[:n], y[n:2 * n]
        qdd = jh.accelerations(system, t, q, qd)
        power = jnp.dot(system.generalized_forces(t, q, qd), qd) - 2 * system.dissipation(t, q, qd)
        return jnp.concatenate([qd, qdd, power[None]])

    y0 = jnp.zeros(2 * n + 1).at[0].set(4e-3)
    sol = dfx.diffeqsolve(dfx.ODETerm(rhs), dfx.Tsit5(), 0.0, 1.0, None, y0,
                          stepsize_controller=dfx.PIDController(rtol=1e-10, atol=1e-13),
                          saveat=dfx.SaveAt(ts=jnp.linspace(0.0, 1.0, 11)), max_steps=200_000)

    @jax.jit
    @jax.vmap
    def energy_and_slope(t, y):
        e = energy(t, y[:n], y[n:2 * n])
        slope = jax.grad(lambda x: energy(t, x[:n], x[n:]))(y[:2 * n])
        return e, jnp.sum(jnp.abs(slope)), jnp.sum(jnp.abs(y[:2 * n] * slope))

    e, slope_l1, euler = energy_and_slope(sol.ts, sol.ys)
    work = sol.ys[:, -1]
    assert float(work[-1]) < -0.5 * float(e[0])  # creep takes most of the energy in 1 s
    # The solver's bound: a step is accepted when the RMS over the 2n + 1 components of
    # (local error / (atol + rtol |x_i|)) is <= 1, so each component's local error is
    # <= sqrt(2n + 1) (atol + rtol |x_i|); the motion is damped (no amplification), so over N
    # accepted steps |dx_i| <= N sqrt(2n + 1) (atol + rtol max|x_i|). Through E:
    # |dE| <= sum |dE/dx_i| |dx_i| <= N sqrt(2n + 1) (atol |grad E|_1 + rtol sum |x_i dE/dx_i|)
    # and W adds N sqrt(2n + 1) (atol + rtol max|W|); the sums are evaluated along the run.
    steps = int(sol.stats["num_accepted_steps"])
    per_step = np.sqrt(2 * n + 1) * (1e-13 * (float(slope_l1.max()) + 1.0)
                                     + 1e-10 * (float(euler.max()) + float(np.abs(work).max())))
    np.testing.assert_allclose(e - e[0], work, rtol=0, atol=steps * per_step)
    assert steps * per_step < 1e-3 * float(e[0])  # far below the creep work (> 0.5 E(0))


def test_description_errors_name_the_entry():
    raw = mine_locomotive_description()
    bad = dict(raw, couplings=[dict(raw["couplings"][0], stiffness="k_missing")])
    with pytest.raises(DescriptionError, match="k_missing.*not a parameter"):
        parse_description(bad)
    bad = dict(raw, bodies=[dict(raw["bodies"][0], coordinates={"heave": "z"})])
    with pytest.raises(DescriptionError, match="frame.coordinates: unknown key"):
        parse_description(bad)
    bad = dict(raw, torsions=[dict(raw["torsions"][0], coordinates=["frame_x", "gear1_spin"])])
    with pytest.raises(DescriptionError, match="two rotation coordinates"):
        parse_description(bad)
    with pytest.raises(DescriptionError, match="only numbers, parameter names"):
        parse_description(dict(raw, drives=[{"coordinate": "rotor1_spin",
                                             "torque": "__import__('os')"}]))  # fmt: skip
    with pytest.raises(DescriptionError, match="needs \\[\\[wheels\\]\\]"):
        described_vehicle(raw)


def test_polach_creep_in_a_described_wheelset():
    # Polach's law with k_A = k_S = 1 and constant friction has Kalker's slope at zero creep:
    # near the centre the wheelset's accelerations are the linear ones; far out the creep
    # force is bounded by mu N and falls further with slip when A < 1.
    raw = tomllib.loads(WHEELSET.read_text())
    linear = described_rail_vehicle(raw)(speed=20.0)
    raw["wheelsets"][0].update(saturation="polach", mu=0.17)
    polach = described_rail_vehicle(raw)(speed=20.0)
    q, qd = jnp.array([[1e-8, -1e-8]]), jnp.array([[1e-7, 1e-7]])
    t = jnp.asarray(0.0)
    # 1e-6: the law's first nonlinear term is O(eps^2) ~ (f xi / mu N)^2 ~ 1e-6 here
    np.testing.assert_allclose(_accelerations(polach, t, q, qd),
                               _accelerations(linear, t, q, qd), rtol=1e-6)  # fmt: skip

    @eqx.filter_jit
    def contact(system, q, qd):
        return system.creep_forces(0.0, q, qd), system.normal_loads(0.0, q, qd)

    big = (jnp.array([0.01, 0.0]), jnp.array([0.0, 0.0]))
    (fx, fy), load = contact(polach, *big)
    assert float(jnp.max(jnp.hypot(fx, fy) / (0.17 * load))) <= 1.0
    raw["wheelsets"][0].update(polach_ratio=0.4, polach_decay=0.6)
    falling = described_rail_vehicle(raw)(speed=20.0)
    (gx, gy), _ = contact(falling, *big)
    assert float(jnp.max(jnp.hypot(gx, gy))) < float(jnp.max(jnp.hypot(fx, fy)))
