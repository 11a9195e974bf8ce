"""Modes and static loads against closed forms and independently hand-written M, C, K.

The references here never call jaxhaul's mechanics: M, C, K and the road-input matrices are
written from the model statements in spec/models-ride.md (small-angle, bilateral tires, X
left out), and their eigenproblems solved with scipy/numpy directly.

Tolerances: M, C, K from autodiff and from the hand expressions are sums of the same few terms
of size up to ~5e7 (N/m), so they agree to float64 rounding, ~1e-16 relative; eigenvalues of these
well-conditioned problems (distinct frequencies, condition numbers < 1e3) move by at most ~1e-13
relative, so the comparisons use rtol 1e-9 with a wide margin. A sign error, a dropped lever arm or
a wrong pairing changes them by more than 1e-3.
"""

import json

import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg

import jaxhaul as jh
from jaxhaul._analysis.linearize import linearize, linearize_ride
from jaxhaul._analysis.loads import EquilibriumError, ride_equilibrium
from jaxhaul._analysis.modes import format_modes_table, modes, modes_report, ride_modes

G = jh.GRAVITY
RTOL = 1e-9
FLAT = jh.make_road(jh.FlatProfile())
GRADE = jh.make_road(jh.FlatProfile(), grade=0.07)
SPEED = jh.Scenario(speed=10.0, duration=1.0)


# ------------------------------------------------------------ hand-written references
def _assemble(n, elements):
    """Σ k g gᵀ over (stiffness, gradient of the element's compression) pairs."""
    A = np.zeros((n, n))
    for k, g in elements:
        g = np.asarray(g, dtype=float)
        A += k * np.outer(g, g)
    return A


def hand_quarter(v):
    """(M, C, K, K_u, C_u) of the quarter car in (z_s, z_u): s = z_u − z_s, δ = u − z_u."""
    p = {n: float(getattr(v, n)) for n in ("m_s", "m_u", "k_s", "k_t", "c_s", "c_t")}
    gs, gt = [-1, 1], [0, -1]
    M = np.diag([p["m_s"], p["m_u"]])
    K = _assemble(2, [(p["k_s"], gs), (p["k_t"], gt)])
    C = _assemble(2, [(p["c_s"], gs), (p["c_t"], gt)])
    return M, C, K, np.array([[0.0], [p["k_t"]]]), np.array([[0.0], [p["c_t"]]])


def hand_planar(v):
    """(M, C, K, K_u, C_u) in (Z, phi, Z1, Z2): s1 = Z1 − Z − a phi, s2 = Z2 − Z + b phi,
    δi = u_i − Zi; the pitch inertia gains m_B h_cg² (body x = X − h_cg phi, X driven)."""
    p = {f: float(getattr(v, f)) for f in ("m_B", "J_YB", "m1", "m2", "a", "b", "h_cg", "c_s1",
                                           "c_s2", "mu_s1", "mu_s2", "c_w1", "c_w2", "mu_w1",
                                           "mu_w2")}  # fmt: skip
    a, b = p["a"], p["b"]
    g1, g2, t1, t2 = [-1, -a, 1, 0], [-1, b, 0, 1], [0, 0, -1, 0], [0, 0, 0, -1]
    M = np.diag([p["m_B"], p["J_YB"] + p["m_B"] * p["h_cg"] ** 2, p["m1"], p["m2"]])
    K = _assemble(4, [(p["c_s1"], g1), (p["c_s2"], g2), (p["c_w1"], t1), (p["c_w2"], t2)])
    C = _assemble(4, [(p["mu_s1"], g1), (p["mu_s2"], g2), (p["mu_w1"], t1), (p["mu_w2"], t2)])
    K_u = np.zeros((4, 2))
    C_u = np.zeros((4, 2))
    K_u[2, 0], K_u[3, 1], C_u[2, 0], C_u[3, 1] = p["c_w1"], p["c_w2"], p["mu_w1"], p["mu_w2"]
    return M, C, K, K_u, C_u


def hand_spatial(v):
    """(M, C, K, K_u, C_u) in (Z, phi, psi, Z1, Z2, phi1, phi2), corners FL, FR, RL, RR:
    Δ = Zi + e d/2 phi_i − Z − l phi − e d/2 psi, δ = u − Zi − e d/2 phi_i."""
    f = {n: float(getattr(v, n)) for n in ("m_B", "J_YB", "J_XB", "m1", "m2", "J_X1", "J_X2",
                                           "a", "b", "d", "c_s1", "c_s2", "mu_s1", "mu_s2",
                                           "c_w1", "c_w2", "mu_w1", "mu_w2")}  # fmt: skip
    M = np.diag([f["m_B"], f["J_YB"], f["J_XB"], f["m1"], f["m2"], f["J_X1"], f["J_X2"]])
    K, C = np.zeros((7, 7)), np.zeros((7, 7))
    K_u, C_u = np.zeros((7, 4)), np.zeros((7, 4))
    h = f["d"] / 2
    for j, (e, axle) in enumerate([(1, 1), (-1, 1), (1, 2), (-1, 2)]):
        lever = f["a"] if axle == 1 else -f["b"]
        wheel = np.zeros(7)
        wheel[3 if axle == 1 else 4] = 1.0
        wheel[5 if axle == 1 else 6] = e * h
        body = np.array([1.0, lever, e * h, 0, 0, 0, 0])
        ks, cs, kw, cw = (f[f"{n}{axle}"] for n in ("c_s", "mu_s", "c_w", "mu_w"))
        K += _assemble(7, [(ks, wheel - body), (kw, -wheel)])
        C += _assemble(7, [(cs, wheel - body), (cw, -wheel)])
        K_u[:, j], C_u[:, j] = kw * wheel, cw * wheel
    return M, C, K, K_u, C_u


def hand_damped(M, C, K):
    """State-space eigenvalues with Im ≥ 0 (one per underdamped pair; every real one)."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    lam, X = np.linalg.eig(A)
    keep = lam.imag >= 0
    return lam[keep], X[:n, keep]


def _undamped_hz(M, K):
    return np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)) / (2 * np.pi)


def _check_matrices(lin, hand):
    for name, ref in zip(("M", "C", "K", "K_u", "C_u"), hand):
        got = np.asarray(getattr(lin, name))
        # rounding of sums of terms up to ~5e7: absolute 1e-12 of the largest entry
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max(), err_msg=name)


# ------------------------------------------------------------------------ quarter car
def test_quarter_car_closed_form_frequencies_and_damped_eigenvalues():
    car = jh.QuarterCar(c_t=300.0)
    lin = linearize_ride(car, FLAT, SPEED)
    hand = hand_quarter(car)
    _check_matrices(lin, hand)
    m = modes(lin)
    ms, mu, ks, kt = 300.0, 40.0, 2.0e4, 2.0e5
    b = ks * mu + (ks + kt) * ms  # ms mu w^4 − b w^2 + ks kt = 0
    w2 = (b + np.array([-1.0, 1.0]) * np.sqrt(b**2 - 4 * ms * mu * ks * kt)) / (2 * ms * mu)
    np.testing.assert_allclose(m.frequencies_hz, np.sqrt(w2) / (2 * np.pi), rtol=RTOL)
    lam, _ = hand_damped(*hand[:3])
    lam = lam[np.argsort(np.abs(lam))]  # well-separated modes: order by |λ| pairs them
    np.testing.assert_allclose(m.damping_ratios, -lam.real / np.abs(lam), rtol=RTOL)
    np.testing.assert_allclose(m.damped_frequencies_hz, lam.imag / (2 * np.pi), rtol=RTOL)
    assert m.labels == ("body bounce", "wheel hop")


def test_quarter_car_overdamped_wheel_hop():
    car = jh.QuarterCar(c_t=1.0e4)  # tire damping: wheel hop ζ about 2, body underdamped
    m = modes(linearize_ride(car, FLAT, SPEED))
    assert m.labels == ("body bounce", "wheel hop")
    lam, _ = hand_damped(*hand_quarter(car)[:3])
    real = lam[lam.imag == 0].real
    assert real.shape == (2,)
    wn = np.sqrt(real[0] * real[1])
    zeta = -(real[0] + real[1]) / (2 * wn)
    assert zeta > 1
    np.testing.assert_allclose(m.damping_ratios[1], zeta, rtol=RTOL)
    assert float(m.damped_frequencies_hz[1]) == 0.0
    body = lam[lam.imag > 0][0]
    np.testing.assert_allclose(m.damping_ratios[0], -body.real / abs(body), rtol=RTOL)
    np.testing.assert_allclose(m.damped_frequencies_hz[0], body.imag / (2 * np.pi), rtol=RTOL)


# ------------------------------------------------------------------------ trucks
def _dominant(M, x, names):
    energy = np.real(np.conj(x) * (M @ x))
    return names[int(np.argmax(energy))]


@pytest.mark.parametrize(
    "truck, hand",
    [
        (jh.PlanarDumpTruck(), hand_planar),
        (jh.PlanarDumpTruck(h_cg=1.8, a=1.7, mu_s2=2.0e5), hand_planar),
        (jh.SpatialDumpTruck(), hand_spatial),
        (jh.SpatialDumpTruck(c_s1=5.0e5, J_XB=2.0e5, b=2.8), hand_spatial),
    ],
    ids=["planar", "planar-h_cg", "spatial", "spatial-varied"],
)
def test_truck_modes_match_hand_written_matrices(truck, hand):
    lin = linearize_ride(truck, GRADE, SPEED)
    ref = hand(truck)
    _check_matrices(lin, ref)
    m = modes(lin)
    M, C, K = ref[:3]
    np.testing.assert_allclose(m.frequencies_hz, _undamped_hz(M, K), rtol=RTOL)
    # damping ratios paired through the coordinate holding most of each mode's energy; in the
    # hand solution only the underdamped pairs of these trucks appear (all ζ < 1 here)
    lam, X = hand_damped(M, C, K)
    assert np.all(lam.imag > 0)
    zeta_of = {}
    for k in range(lam.shape[0]):
        zeta_of.setdefault(_dominant(M, X[:, k], lin.coordinate_names), []).append(
            -lam[k].real / abs(lam[k]))
    got = np.asarray(m.energy_fractions).argmax(axis=1)
    for i, mode_zeta in enumerate(np.asarray(m.damping_ratios)):
        candidates = zeta_of[lin.coordinate_names[got[i]]]
        assert min(abs(mode_zeta / z - 1) for z in candidates) < RTOL
    np.testing.assert_allclose(np.sort(m.damping_ratios),
                               np.sort(-lam.real / np.abs(lam)), rtol=RTOL)  # fmt: skip
    np.testing.assert_allclose(np.sort(m.damped_frequencies_hz),
                               np.sort(lam.imag) / (2 * np.pi), rtol=RTOL)  # fmt: skip
    # energy fractions sum to 1 per mode (diagonal M: exact up to rounding)
    np.testing.assert_allclose(np.sum(m.energy_fractions, axis=1), 1.0, rtol=1e-12)


def test_planar_truck_labels():
    m = ride_modes(jh.PlanarDumpTruck(), FLAT, SPEED).modes
    assert len(m.labels) == 4
    for label in m.labels[:2]:  # body bounce and pitch couple (front and rear rates differ)
        assert label in ("body bounce", "body pitch") or (
            label.startswith("mixed: ") and "bounce" in label and "pitch" in label
        )
    assert set(m.labels[2:]) == {"front axle hop", "rear axle hop"}
    assert np.all(np.asarray(m.frequencies_hz)[2:] > 3 * np.asarray(m.frequencies_hz)[:2])


def test_symmetric_spatial_truck_roll_modes_decouple():
    m = ride_modes(jh.SpatialDumpTruck(), FLAT, SPEED).modes
    names = m.coordinate_names
    roll = [names.index(n) for n in ("psi", "phi1", "phi2")]
    share = np.asarray(m.energy_fractions)[:, roll].sum(axis=1)
    is_roll = share > 0.5
    assert is_roll.sum() == 3
    # left-right symmetry decouples roll exactly; rounding leaves < 1e-12 of the energy
    np.testing.assert_allclose(share[is_roll], 1.0, atol=1e-12)
    np.testing.assert_allclose(share[~is_roll], 0.0, atol=1e-12)
    for label, rolls in zip(m.labels, is_roll):
        assert rolls == ("roll" in label or "tramp" in label), label
    assert "body roll" in m.labels


def test_rigid_longitudinal_mode_is_left_out():
    truck = jh.PlanarDumpTruck()
    torque = jh.Scenario(speed=0.0, drive="torque", duration=1.0)
    held = ride_modes(truck, FLAT, torque)
    assert "X" not in held.modes.coordinate_names and len(held.modes.labels) == 4
    assert np.all(np.asarray(held.modes.frequencies_hz) > 0.5)
    # the full system with X free (bilateral tires): a rigid X mode, dropped by `modes`
    bilateral = jh.PlanarDumpTruck(tire_contact="bilateral")
    full = jh.RideSystem(bilateral, FLAT)
    q_eq = jnp.asarray([held.equilibrium.coordinates[n] for n in full.coordinate_names])
    free = modes(linearize(full, q_eq))
    assert "X" in free.coordinate_names and len(free.labels) == 4
    np.testing.assert_allclose(free.frequencies_hz, held.modes.frequencies_hz, rtol=RTOL)
    np.testing.assert_allclose(free.damping_ratios, held.modes.damping_ratios, rtol=RTOL)


# ------------------------------------------------------------------------ report, loads
def test_contract_json_has_exactly_the_keys_and_types():
    report = modes_report(jh.SpatialDumpTruck(), GRADE, SPEED)
    assert set(report) == {"frequencies_hz", "damping_ratios", "labels", "equilibrium",
                           "static_tire_forces"}  # fmt: skip
    assert json.loads(json.dumps(report)) == report
    n = len(report["frequencies_hz"])
    assert n == 7 and len(report["damping_ratios"]) == n and len(report["labels"]) == n
    assert all(type(x) is float for x in report["frequencies_hz"] + report["damping_ratios"])
    assert all(type(x) is str for x in report["labels"])
    assert list(report["equilibrium"]) == list(jh.SpatialDumpTruck.coordinate_names)
    assert list(report["static_tire_forces"]) == ["FL", "FR", "RL", "RR"]
    assert all(type(x) is float for x in report["equilibrium"].values())
    assert all(type(x) is float for x in report["static_tire_forces"].values())
    assert report["frequencies_hz"] == sorted(report["frequencies_hz"])
    table = format_modes_table(report, ["X is held"])
    assert "body roll" in table and "FL" in table and "note: X is held" in table
    # with the coordinates' units, as `jaxhaul modes` prints it
    units = dict(zip(jh.SpatialDumpTruck.coordinate_names, jh.SpatialDumpTruck.coordinate_units,
                     strict=True))  # fmt: skip
    table = format_modes_table(report, units=units)
    assert f" Z = {report['equilibrium']['Z']: .6g} m" in table
    assert f" phi = {report['equilibrium']['phi']: .6g} rad" in table


def _planar_loads(t, grade):
    """Axle loads by moments about the axles (h_cg = 0) and the sag they cause."""
    g = G * np.cos(np.arctan(grade))
    m_B, m1, m2, a, b = (float(getattr(t, n)) for n in ("m_B", "m1", "m2", "a", "b"))
    L = a + b
    body = np.array([m_B * b / L, m_B * a / L]) * g  # suspension forces
    R = body + np.array([m1, m2]) * g
    Z1, Z2 = -R / np.array([float(t.c_w1), float(t.c_w2)])
    front, rear = np.array([Z1, Z2]) - body / np.array([float(t.c_s1), float(t.c_s2)])
    phi = (front - rear) / L
    return R, body, np.array([front - a * phi, phi, Z1, Z2])


@pytest.mark.parametrize("grade", [0.0, 0.07])
def test_equilibrium_and_axle_loads_match_moments(grade):
    road = jh.make_road(jh.FlatProfile(), grade=grade)
    planar = jh.PlanarDumpTruck()
    R, springs, q = _planar_loads(planar, grade)
    eq = ride_equilibrium(planar, road, SPEED)
    # Newton converges to rounding; forces ~5e5 N agree to ~1e-15 relative
    np.testing.assert_allclose(list(eq.tire_forces.values()), R, rtol=1e-10)
    np.testing.assert_allclose(list(eq.axle_loads.values()), R, rtol=1e-10)
    np.testing.assert_allclose(list(eq.suspension_forces.values()), springs, rtol=1e-10)
    np.testing.assert_allclose([eq.coordinates[n] for n in ("Z", "phi", "Z1", "Z2")], q,
                               rtol=1e-10)  # fmt: skip
    assert eq.coordinates["X"] == 0.0 and not eq.longitudinal_held
    spatial = modes_report(jh.SpatialDumpTruck(), road, SPEED)  # per-corner = half per-axle
    np.testing.assert_allclose(list(spatial["static_tire_forces"].values()),
                               np.repeat(R / 2, 2), rtol=1e-10)  # fmt: skip
    car = jh.QuarterCar()
    eq = ride_equilibrium(car, road, SPEED)
    np.testing.assert_allclose(eq.axle_loads["axle"], 340.0 * G * np.cos(np.arctan(grade)),
                               rtol=1e-12)  # fmt: skip


def test_free_longitudinal_on_a_grade_is_held_or_explained():
    truck = jh.PlanarDumpTruck()
    scenario = jh.Scenario(speed=0.0, drive="torque", drive_torque=2.0e4, x0=3.0, duration=1.0)
    eq = ride_equilibrium(truck, GRADE, scenario)
    weight = 92.0e3 * G
    hold = weight * np.sin(np.arctan(0.07)) - 2.0e4 / 1.35
    assert eq.longitudinal_held and eq.coordinates["X"] == 3.0
    np.testing.assert_allclose(eq.longitudinal_force, hold, rtol=1e-10)
    assert any("held" in n for n in eq.notes)
    with pytest.raises(EquilibriumError, match=r"free X .* 7 % grade has no static equilibrium"):
        ride_equilibrium(truck, GRADE, scenario, hold_longitudinal=False)
    balanced = jh.Scenario(speed=0.0, drive="torque", duration=1.0,
                           drive_torque=1.35 * weight * np.sin(np.arctan(0.07)))  # fmt: skip
    eq = ride_equilibrium(truck, GRADE, balanced, hold_longitudinal=False)
    assert not eq.longitudinal_held
    # held or driven, the modes about the equilibrium are the same (X left out either way)
    held = modes_report(truck, GRADE, scenario)
    driven = modes_report(truck, GRADE, SPEED)
    np.testing.assert_allclose(held["frequencies_hz"], driven["frequencies_hz"], rtol=RTOL)


def test_no_equilibrium_errors():
    with pytest.raises(EquilibriumError, match="no static equilibrium found"):
        ride_equilibrium(jh.QuarterCar(k_t=0.0), FLAT, SPEED)  # nothing holds the car up
    steep = jh.make_road(jh.FlatProfile(), grade=0.5)
    with pytest.raises(EquilibriumError, match="front .* would have to pull"):
        ride_equilibrium(jh.PlanarDumpTruck(h_cg=8.0), steep, SPEED)  # tips backwards
    pulling = jh.PlanarDumpTruck(h_cg=8.0, tire_contact="bilateral")
    eq = ride_equilibrium(pulling, steep, SPEED)
    assert eq.in_contact == {"front": False, "rear": True}
    with pytest.raises(EquilibriumError, match="front not in contact"):
        ride_modes(pulling, steep, SPEED)


def test_labels_name_every_coordinate_as_a_motion():
    from jaxhaul._analysis.modes import _label

    names = ("z_s", "z_p")
    assert _label(np.array([0.6, 0.4]), names) == "mixed: body bounce + z_p motion"
    assert _label(np.array([0.1, 0.9]), names) == "z_p motion"
    assert _label(np.array([0.75, 0.25]), names) == "body bounce"  # at or above 0.7: dominant
