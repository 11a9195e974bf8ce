"""Articulated-steer vehicle (jaxhaul._fleet.articulated; docs/articulated_vehicle.md): the
no-slip model against the kinematic closed forms, the stiff-tire model against the no-slip one,
the mass matrix, energy, and jax.grad through the solver against central differences.

Every run is a steady turn at 30 degrees of articulation (1 s ramp, 2 s hold, Tsit5 at
rtol = atol = 1e-9, Baumgarte alpha = 2 /s for the no-slip model). The runs of each model class
share one compiled program (module fixtures), so the default run costs two forward compiles
and one forward-mode (jvp) derivative compile; the reverse-mode gradient (a ~60 s compile on
2 cores) is behind `slow`.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhaul._fleet.articulated import (
    ArticulatedNoSlip, ArticulatedVehicle, front_axle_radius, front_axle_radius_transient,
    kinematic_swept_path, offtracking, rear_axle_radius, steady_turn_articulated, swept_path,
)  # fmt: skip
from jaxhaul._mechanics.euler_lagrange import mass_matrix

GAMMA = math.radians(30.0)
SLOW, FAST = 1.0, 4.0  # m/s
OFFSET = dict(L_f=1.2, L_r=2.0, d_f=1.2, d_r=2.0)  # off-centre hinge, CoGs over the axles


def _scalars(out):
    keys = ("front_axle_radius_m", "rear_axle_radius_m", "offtracking_m", "front_slip_angle_rad",
            "rear_slip_angle_rad", "speed_m_s")  # fmt: skip
    return {k: float(out[k]) for k in keys}


def _lateral(vehicle, t, q, qd):
    """Lateral velocities of the front and rear axle centres [m/s], from the autodiff point
    velocities."""
    return jnp.stack([v[1] for v in vehicle.axle_velocities_body(t, q, qd)])


@pytest.fixture(scope="module")
def noslip():
    centre = steady_turn_articulated(ArticulatedNoSlip(), SLOW, GAMMA)
    offset = steady_turn_articulated(ArticulatedNoSlip(**OFFSET), SLOW, GAMMA)
    return centre, offset


@pytest.fixture(scope="module")
def stiff():
    base = ArticulatedVehicle()
    stiffer = ArticulatedVehicle(C_f=10.0 * base.C_f, C_r=10.0 * base.C_r)
    slow = steady_turn_articulated(stiffer, SLOW, GAMMA, radius="circle")
    fast = steady_turn_articulated(base, FAST, GAMMA, radius="circle")
    return slow, fast


def test_constraint_rows_are_the_axle_lateral_velocities():
    # The hand-written rows A q' - b against the autodiff point velocities at arbitrary states,
    # during the ramp (gamma' != 0) and after it: same quantity, so rounding only (rel 1e-12).
    vehicle = ArticulatedNoSlip(gamma_final=GAMMA, **OFFSET)
    q, qd = jnp.array([0.3, -0.2, 0.4]), jnp.array([1.1, 0.5, -0.3])

    @jax.jit
    @jax.vmap
    def both(t):
        rows = vehicle.constraint_matrix(t, q) @ qd - vehicle.constraint_rhs(t, q)
        return rows, _lateral(vehicle, t, q, qd)

    rows, lateral = both(jnp.array([0.3, 0.5, 1.5]))
    np.testing.assert_allclose(rows, lateral, rtol=1e-12, atol=1e-14)


def test_noslip_axle_lateral_velocity_is_zero(noslip):
    # Along the whole run (ramp and hold), the axle centres' lateral velocities (from the
    # autodiff point velocities, not from A) stay at the solver's error level: each step leaves
    # an error of order atol = 1e-9 in q', and the Baumgarte term pulls the residual back at
    # 2 alpha = 4 /s. Bound 1e-7 m/s = 100 atol at 1 m/s (a modelling error in A or b would give
    # slip of order gamma' L ~ 0.5 m/s during the ramp).
    for run in noslip:
        lateral = eqx.filter_jit(jax.vmap(_lateral, in_axes=(None, 0, 0, 0)))(
            run["vehicle"], run["ts"], run["q"], run["qd"]
        )
        assert float(jnp.max(jnp.abs(lateral))) < 1e-7
        assert float(jnp.max(jnp.abs(run["qd"][:, 2]))) > 0.1  # it did turn


def test_noslip_radii_match_the_closed_forms(noslip):
    # Path radius |v|^3 / |v x a| of each axle centre at the end against (L_r + L_f cos g)/sin g
    # and (L_f + L_r cos g)/sin g. No-slip kinematics is exact once gamma' = 0, whatever the
    # speed does, so only the solver error is left: each accepted step keeps its local error
    # below sqrt(6) (rtol |x| + atol) <= 1e-8 (|x| <= 3 m, rtol = atol = 1e-9), and these runs
    # take ~70 accepted steps (steady_turn_articulated does not return the count; a diffrax
    # solve of the same field counts 66-69), so the end state is within ~1e-6 absolute of the
    # O(1) kinematic quantities and the ~6 m radius |v|^3/|v x a| within ~2e-7 relative:
    # rel 1e-6. A sign or assignment error (front/rear swapped) is 3.5 % for the offset hinge.
    for run, geometry in zip(noslip, ({"L_f": 1.6, "L_r": 1.6}, OFFSET)):
        L_f, L_r = geometry["L_f"], geometry["L_r"]
        got = _scalars(run)
        assert got["front_axle_radius_m"] == pytest.approx(
            float(front_axle_radius(L_f, L_r, GAMMA)), rel=1e-6
        )
        assert got["rear_axle_radius_m"] == pytest.approx(
            float(rear_axle_radius(L_f, L_r, GAMMA)), rel=1e-6
        )


def test_seed_transient_radius_is_the_front_axle_path(noslip):
    # During the ramp (gamma' != 0), the front axle's path radius V / psi_f' (its velocity is
    # along its heading, so its path turns at psi_f') against the seed's formula read as the
    # front axle's, V (L_r + L_f cos g) / (V sin g + L_r g'). Solver error only: rel 1e-6; the
    # other readings (D1, D2 swapped, or the rear axle) are off by percents for the offset hinge.
    run = noslip[1]
    vehicle = run["vehicle"]

    @eqx.filter_jit
    @jax.vmap
    def both(t, q, qd):
        v = vehicle.point_velocity("front_axle", t, q, qd)
        speed = jnp.sqrt(jnp.dot(v, v))
        seed = front_axle_radius_transient(vehicle.L_f, vehicle.L_r, vehicle.gamma(t),
                                           vehicle.gamma_rate(t), speed)  # fmt: skip
        steady = front_axle_radius(vehicle.L_f, vehicle.L_r, vehicle.gamma(t))
        return speed / qd[2], seed, steady

    ramp = (np.asarray(run["ts"]) > 0.3) & (np.asarray(run["ts"]) < 0.95)
    model, seed, steady = both(run["ts"][ramp], run["q"][ramp], run["qd"][ramp])
    np.testing.assert_allclose(model, seed, rtol=1e-6)
    assert float(jnp.max(jnp.abs(model / steady - 1.0))) > 0.05  # gamma' matters here


def test_offtracking_centre_hinged_zero_offset_closed_form(noslip):
    # Centre-hinged (L_f = L_r): both axles on one circle, off-tracking 0 to the solver error
    # (1e-6 m on 6 m radii). Offset hinge: (L_r - L_f)(1 - cos g)/sin g = 0.214 m, to 1e-6 m.
    centre, offset = (_scalars(run) for run in noslip)
    assert abs(centre["offtracking_m"]) < 1e-6
    expected = float(offtracking(OFFSET["L_f"], OFFSET["L_r"], GAMMA))
    assert expected == pytest.approx(0.2143594, rel=1e-6)
    assert offset["offtracking_m"] == pytest.approx(expected, abs=1e-6)


def test_noslip_kinetic_energy_is_conserved_without_drive():
    # Speed hold off (time constant 1e12 s), gamma held after the ramp: the constraints are
    # scleronomic then and do no work, so T is constant over the hold. Bound rel 1e-7 (solver
    # error with rtol 1e-9 and the Baumgarte correction); wrong Coriolis terms would change T
    # by percents as the bodies yaw.
    vehicle = ArticulatedNoSlip(**OFFSET)
    run = steady_turn_articulated(vehicle, SLOW, GAMMA, speed_time_constant=1e12)
    turned = run["vehicle"]
    T = eqx.filter_jit(jax.vmap(type(turned).kinetic_energy, in_axes=(None, 0, 0, 0)))(
        turned, run["ts"], run["q"], run["qd"]
    )
    hold = np.asarray(run["ts"]) >= 1.0
    spread = float(jnp.max(T[hold]) - jnp.min(T[hold])) / float(jnp.mean(T[hold]))
    assert spread < 1e-7
    assert float(T[0]) != pytest.approx(float(T[-1]), rel=1e-3)  # the ramp did work


def test_stiff_tires_agree_at_low_speed_and_slip_at_speed(noslip, stiff):
    # Slow (1 m/s, 10x cornering stiffness): slip angles ~ m a_y / C ~ 3e-4 rad; they move the
    # turn centre by ~ L alpha / sin g ~ 2e-3 m, so rel 1e-3 on the radius and 1e-3 rad on the
    # slip angles. Fast (4 m/s, nominal stiffness): a_y ~ 2.7 m/s^2, slip ~ 0.05 rad, radii off
    # by decimetres: require > 5 cm and > 10x the slow difference.
    reference = _scalars(noslip[0])
    slow, fast = (_scalars(run) for run in stiff)
    for key in ("front_axle_radius_m", "rear_axle_radius_m"):
        assert slow[key] == pytest.approx(reference[key], rel=1e-3)
    assert abs(slow["front_slip_angle_rad"]) < 1e-3
    assert abs(slow["rear_slip_angle_rad"]) < 1e-3
    assert slow["speed_m_s"] == pytest.approx(SLOW, rel=1e-2)
    slow_gap = abs(slow["front_axle_radius_m"] - reference["front_axle_radius_m"])
    fast_gap = abs(fast["front_axle_radius_m"] - reference["front_axle_radius_m"])
    assert fast_gap > 0.05 and fast_gap > 10.0 * slow_gap
    assert abs(fast["front_slip_angle_rad"]) > 0.01 and abs(fast["rear_slip_angle_rad"]) > 0.01


def test_mass_matrix_spd_and_not_constant():
    # M = d2T/dqd2 by autodiff: symmetric to rounding (1e-9 relative, the library's own check),
    # positive definite, and varying with psi_f and t (so has_constant_mass_matrix() must be
    # False; a change of order m d ~ 1e4 kg m against 0).
    @eqx.filter_jit
    def matrices(vehicle, q):
        ts = jnp.array([0.0, 0.5, 2.0])
        Ms = jax.vmap(lambda t: mass_matrix(vehicle, t, q))(ts)
        dM_dq = jax.jacfwd(lambda x: mass_matrix(vehicle, 0.5, x))(q)
        dM_dt = jax.jacfwd(lambda tau: mass_matrix(vehicle, tau, q))(jnp.asarray(0.5))
        return Ms, jnp.linalg.eigvalsh(Ms), dM_dq, dM_dt

    q = jnp.array([1.0, 2.0, 0.7])
    for cls in (ArticulatedVehicle, ArticulatedNoSlip):
        vehicle = cls(gamma_final=GAMMA, **OFFSET)
        assert vehicle.has_constant_mass_matrix() is False
        Ms, eig, dM_dq, dM_dt = matrices(vehicle, q)
        scale = float(jnp.max(jnp.abs(Ms)))
        assert float(jnp.max(jnp.abs(Ms - jnp.swapaxes(Ms, 1, 2)))) <= 1e-9 * scale
        assert float(jnp.min(eig)) > 0.0
        assert float(jnp.max(jnp.abs(dM_dq))) > 1e3
        assert float(jnp.max(jnp.abs(dM_dt))) > 1e2


# mu = 0.3: the front axle reaches its friction limit in the ramp and leaves it again (15 of
# the 41 samples beyond it, adhesion margin down to -1.7), so the derivatives below cross two
# contact events of the linear tire model
SATURATING = ArticulatedVehicle(mu=0.3)


def _radius_of_L_f(adjoint):
    base = SATURATING

    def radius(L_f):
        vehicle = eqx.tree_at(lambda v: v.L_f, base, L_f)
        out = steady_turn_articulated(vehicle, FAST, GAMMA, radius="circle", adjoint=adjoint)
        return out["front_axle_radius_m"]

    return radius


def _central_difference(L_f=1.6, rel_step=1e-4):
    radius = _radius_of_L_f("reverse")  # the fixture's compiled forward program
    h = rel_step * L_f
    return (float(radius(jnp.asarray(L_f + h))) - float(radius(jnp.asarray(L_f - h)))) / (2 * h)


# d R_front / d L_f of the stiff-tire model at speed (slip and the front axle's friction limit
# included, `SATURATING`), through the adaptive solve, against central differences with
# h = 1e-4 L_f: the truncation error is
# h^2 R_fff / 6 ~ (h / L_f)^2 ~ 1e-8 relative (R varies on the scale L_f), and the solver's
# noise is rtol R / h ~ 1e-9 x 6 m / 1.6e-4 m ~ 4e-5 m/m on a derivative ~ 1.5, i.e. ~2.5e-5
# relative: rel 1e-4. The kinematic value, cot(g) = 1.73, is a sanity bound (rel 0.25: slip
# changes it).


def test_forward_mode_derivative_of_radius_against_central_differences(stiff):
    # The fast sibling of the reverse-mode test below: the same solve differentiated in forward
    # mode (diffrax ForwardMode, jax.jvp: about half the compile), the same central differences.
    radius = _radius_of_L_f("forward")
    _, tangent = jax.jit(lambda x: jax.jvp(radius, (x,), (jnp.ones_like(x),)))(jnp.asarray(1.6))
    run = steady_turn_articulated(SATURATING, FAST, GAMMA, radius="circle")  # the differences'
    margin = jax.vmap(run["vehicle"].contact_guards)(run["ts"], run["q"], run["qd"])[:, 0]
    assert float(margin.min()) < 0.0 < float(margin[-1])  # saturates, then grips again
    assert float(tangent) == pytest.approx(_central_difference(), rel=1e-4)
    assert float(tangent) == pytest.approx(1.0 / math.tan(GAMMA), rel=0.25)


@pytest.mark.slow
def test_grad_of_radius_against_central_differences(stiff):
    # jax.grad (reverse mode, RecursiveCheckpointAdjoint, the default adjoint): ~60 s of compile
    # on 2 cores; the forward-mode test above checks the same derivative in the default run.
    grad = float(jax.jit(jax.grad(_radius_of_L_f("reverse")))(jnp.asarray(1.6)))
    assert grad == pytest.approx(_central_difference(), rel=1e-4)
    assert grad == pytest.approx(1.0 / math.tan(GAMMA), rel=0.25)


def test_swept_path_of_the_steady_turn(noslip):
    # The swept path from the model's steady state equals the closed-form (kinematic) one to the
    # solver error (1e-6 m); for a centre-hinged vehicle the inner radius is R - w/2 (the inner
    # side at an axle is the nearest point), rel 1e-6.
    width, front, rear = 2.0, 2.6, 2.4
    sizes = dict(width=width, front_overhang=front, rear_overhang=rear)

    @eqx.filter_jit
    def both(run, L_f, L_r):
        n = run["q"].shape[1]
        x = run["x_end"]
        model = swept_path(run["vehicle"], run["t_end"], x[:n], x[n:], **sizes)
        return model, kinematic_swept_path(L_f, L_r, GAMMA, **sizes)

    for run, geometry in zip(noslip, ({"L_f": 1.6, "L_r": 1.6}, OFFSET)):
        keep = {k: run[k] for k in ("q", "x_end", "vehicle", "t_end")}
        model, closed = both(keep, jnp.asarray(geometry["L_f"]), jnp.asarray(geometry["L_r"]))
        for key in ("outer_radius_m", "inner_radius_m", "swept_width_m"):
            assert float(model[key]) == pytest.approx(float(closed[key]), abs=1e-6)
        if geometry["L_f"] == geometry["L_r"]:
            r = float(front_axle_radius(1.6, 1.6, GAMMA))
            assert float(closed["inner_radius_m"]) == pytest.approx(r - 0.5 * width, rel=1e-6)
            assert float(closed["outer_radius_m"]) == pytest.approx(
                math.hypot(front, r + 0.5 * width), rel=1e-6
            )


def test_turn_config_full_lock_reproduces_the_printed_turning_radii():
    """`jaxhaul turn` on the LHD and haul-truck category means at full articulation
    (`articulation_max_deg`, 42.5 deg) with no-slip wheels: the model's swept path returns the
    seed's printed inner and outer turning radii, which the preset rules turned into the
    wheelbase and overhangs (docs/underground_fleet.md, rules 3). A round trip through the
    simulation and the swept-path geometry, to the solver error (rel 1e-6); the stiff tires at
    1 m/s track slightly outside it (slip), within 1 %."""
    from jaxhaul._fleet import fleet_vehicle
    from jaxhaul._config.turn import parse_turn_config, run_turn_config

    names = ["lhd/mean", "haul-truck/mean"]
    for wheels, rel in (("no-slip", 1e-6), ("stiff", 1e-2)):
        config = parse_turn_config({
            "vehicle": {"presets": names, "params": {"wheels": wheels}},
            "scenario": {"speed": 1.0, "articulation_deg": 42.5},
        })  # fmt: skip
        report = run_turn_config(config)
        assert report["status"] == [0, 0]
        for i, name in enumerate(names):
            si = fleet_vehicle(name)["si"]
            assert report["inner_radius_m"][i] == pytest.approx(si["inner_turning_radius"], rel=rel)
            assert report["outer_radius_m"][i] == pytest.approx(si["outer_turning_radius"], rel=rel)
            assert report["offtracking_m"][i] == pytest.approx(0.0, abs=1e-5 if rel < 1e-3 else 0.05)
