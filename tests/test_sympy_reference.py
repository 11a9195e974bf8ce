"""Independent sympy reference for the ride models' equations of motion (spec/models-ride.md).

T, Π, D (and the longitudinal force Q_X of the trucks) are written here again from the model
statements, the Euler-Lagrange equations d/dt ∂L/∂q̇ − ∂L/∂q + ∂D/∂q̇ = Q are formed symbolically
(q(t) as sympy dynamic symbols, so d/dt also differentiates the moving road and h(x(t))), and
M, f of M q̈ = f are compared with jaxhaul's autodiff at random states, times and designs.

Tolerance: the force balance sums terms of magnitude ~1e6 N (stiffness 1e6-1e7 N/m times
deflections ~0.1 m, gravity on 80 t) in a different order here and in jaxhaul, so float64
rounding (eps ~ 2e-16 of each term) leaves differences of ~1e-15 to 1e-13 of the norm; 1e-10
keeps a wide margin and is still far below any modelling error (a wrong damping sign, a dropped
road-rate term or a missing cos(alpha) changes the result by more than 1e-6 relative).
"""

import functools

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest
import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

import jaxhaul as jh

RTOL = 1e-10
G = jh.GRAVITY
AIR_DENSITY = 1.2  # [kg/m^3], the drag law's density (ride_system.py)
SIGN_WIDTH = 0.01  # [m/s], rolling resistance sign smoothing Xd / sqrt(Xd^2 + w^2) (ride_system.py)
KINEMATICS = ("small-angle", "exact")
DRAWS = range(3)

QUARTER = dict(m_s=300.0, m_u=40.0, k_s=2.0e4, k_t=2.0e5, c_s=1.5e3, c_t=400.0)
PLANAR = dict(
    m_B=8.0e4, J_YB=4.0e5, m1=4.0e3, m2=8.0e3, a=2.0, b=2.5, c_s1=1.2e6, c_s2=2.4e6,
    mu_s1=6.0e4, mu_s2=1.2e5, c_w1=4.0e6, c_w2=8.0e6, mu_w1=1.0e4, mu_w2=2.0e4, r=1.35,
    J1=4.0e3, J2=8.0e3, f_k1=0.02, f_k2=0.02, drag_area=8.0, h_cg=2.0,
)  # fmt: skip
SPATIAL = {
    **{k: (0.5 * v if k[:3] in ("c_s", "mu_", "c_w") else v) for k, v in PLANAR.items()},
    **dict(J_XB=1.5e5, J_X1=6.0e3, J_X2=1.2e4, d=4.2),
}
NOMINAL = {"quarter": QUARTER, "planar": PLANAR, "spatial": SPATIAL}
VEHICLE = {"quarter": jh.QuarterCar, "planar": jh.PlanarDumpTruck, "spatial": jh.SpatialDumpTruck}
COORDS = {
    "quarter": ("z_s", "z_u"),
    "planar": ("X", "Z", "phi", "Z1", "Z2"),
    "spatial": ("X", "Z", "phi", "psi", "Z1", "Z2", "phi1", "phi2"),
}
ROAD = ("A_L", "lam_L", "ph_L", "A_R", "lam_R", "ph_R", "grade")
EXTRA = ("x0", "v", "tau")  # quarter-car contact travel x0 + v t; truck drive torque

t = sp.Symbol("t")


# ---------------------------------------------------------------- symbolic models
def _road_height(s, x, side):
    """Two harmonic tracks; side 0 (single-track vehicles) sees their mean."""
    left = s["A_L"] * sp.sin(2 * sp.pi * x / s["lam_L"] + s["ph_L"])
    right = s["A_R"] * sp.sin(2 * sp.pi * x / s["lam_R"] + s["ph_R"])
    return {1: left, -1: right, 0: (left + right) / 2}[side]


def _quarter_car(s, q, kinematics):
    zs, zu = q
    d = sp.diff
    cos_a = sp.cos(sp.atan(s["grade"]))  # z normal to the road plane, as for the trucks
    susp = zu - zs
    tire = _road_height(s, s["x0"] + s["v"] * t, 0) - zu
    T = (s["m_s"] * d(zs, t) ** 2 + s["m_u"] * d(zu, t) ** 2) / 2
    Pi = (s["k_s"] * susp**2 + s["k_t"] * tire**2) / 2 + G * cos_a * (s["m_s"] * zs + s["m_u"] * zu)
    D = (s["c_s"] * d(susp, t) ** 2 + s["c_t"] * d(tire, t) ** 2) / 2
    return T, Pi, D, [0, 0]


def _truck(s, q, kinematics, spatial):
    d = sp.diff
    exact = kinematics == "exact"
    trig = sp.sin if exact else (lambda a: a)
    if spatial:
        X, Z, phi, psi, Z1, Z2, phi1, phi2 = q
        corners = [(1, s["a"], 1), (1, s["a"], -1), (2, -s["b"], 1), (2, -s["b"], -1)]
    else:
        X, Z, phi, Z1, Z2 = q
        corners = [(1, s["a"], 0), (2, -s["b"], 0)]
    axle_z, axle_roll = {1: Z1, 2: Z2}, ({1: phi1, 2: phi2} if spatial else {})
    Pi = Dsum = rolling = 0
    for i, lever, e in corners:
        body = Z + lever * trig(phi)
        wheel = axle_z[i]
        if spatial:
            roll = sp.cos(phi) * sp.sin(psi) if exact else psi
            body += e * s["d"] / 2 * roll
            wheel += e * s["d"] / 2 * trig(axle_roll[i])
        susp = wheel - body
        tire = _road_height(s, X + lever, e) - wheel
        cs, mus, cw, muw, fk = (s[f"{n}{i}"] for n in ("c_s", "mu_s", "c_w", "mu_w", "f_k"))
        Pi += (cs * susp**2 + cw * tire**2) / 2
        Dsum += (mus * d(susp, t) ** 2 + muw * d(tire, t) ** 2) / 2
        rolling += fk * sp.Max(cw * tire + muw * d(tire, t), 0)  # f_k R, R = normal force
    alpha = sp.atan(s["grade"])
    body_x = X - s["h_cg"] * trig(phi)  # body centre of mass h_cg above the road-level point X
    along = (s["m1"] + s["m2"]) * X + s["m_B"] * body_x
    Pi += G * (sp.cos(alpha) * (s["m_B"] * Z + s["m1"] * Z1 + s["m2"] * Z2) + sp.sin(alpha) * along)
    rolling_mass = s["m1"] + s["m2"] + (s["J1"] + s["J2"]) / s["r"] ** 2
    inertia = [rolling_mass, s["m_B"], s["J_YB"], s["m1"], s["m2"]]
    if spatial:
        inertia = [rolling_mass, s["m_B"], s["J_YB"], s["J_XB"], s["m1"], s["m2"], s["J_X1"],
                   s["J_X2"]]  # fmt: skip
    T = sum(I * d(qi, t) ** 2 for I, qi in zip(inertia, q)) / 2 + s["m_B"] * d(body_x, t) ** 2 / 2
    Xd = d(X, t)
    Q_X = (
        s["tau"] / s["r"]
        - rolling * Xd / sp.sqrt(Xd**2 + SIGN_WIDTH**2)
        - AIR_DENSITY * s["drag_area"] * Xd * sp.Abs(Xd) / 2
    )
    return T, Pi, Dsum, [Q_X] + [0] * (len(q) - 1)


BUILDERS = {
    "quarter": _quarter_car,
    "planar": functools.partial(_truck, spatial=False),
    "spatial": functools.partial(_truck, spatial=True),
}


@functools.cache
def reference(model, kinematics):
    """Lambdified (M, f) of the sympy Euler-Lagrange equations, one per model and kinematics."""
    params = tuple(NOMINAL[model]) + ROAD + EXTRA
    s = {n: sp.Symbol(n, real=True) for n in params}
    q = dynamicsymbols(" ".join(COORDS[model]))
    T, Pi, D, Q = BUILDERS[model](s, q, kinematics)
    L = T - Pi
    qd = [sp.diff(qi, t) for qi in q]
    qdd = [sp.diff(qi, t, 2) for qi in q]
    eqs = sp.Matrix([
        sp.diff(sp.diff(L, v), t) - sp.diff(L, x) + sp.diff(D, v) - Qi
        for x, v, Qi in zip(q, qd, Q)
    ])  # fmt: skip
    M = eqs.jacobian(qdd)
    f = -eqs.subs({a: 0 for a in qdd})
    assert not M.has(*qdd) and not f.has(*qdd)
    n = len(q)
    Q_, V_ = sp.symbols(f"q0:{n}", real=True), sp.symbols(f"v0:{n}", real=True)
    plain = lambda e: e.subs(dict(zip(qd, V_))).subs(dict(zip(q, Q_)))  # noqa: E731
    args = [t, *Q_, *V_, *(s[p] for p in params)]
    return params, sp.lambdify(args, [plain(M), plain(f)], modules="numpy", cse=True)


def sympy_eom(model, kinematics, tt, q, qd, values):
    params, fn = reference(model, kinematics)
    M, f = fn(tt, *q, *qd, *(values[p] for p in params))
    return np.asarray(M, dtype=float), np.asarray(f, dtype=float).ravel()


# ---------------------------------------------------------------- random draws
def draw(model, seed, rolling=True):
    """Design, road and extras, every parameter scaled by a random factor in [0.7, 1.3]."""
    rng = np.random.default_rng([list(NOMINAL).index(model), seed])
    values = {k: v * rng.uniform(0.7, 1.3) for k, v in NOMINAL[model].items()}
    if model != "quarter" and not rolling:
        values.update(f_k1=0.0, f_k2=0.0, drag_area=0.0)
    values.update(
        A_L=rng.uniform(0.03, 0.1), lam_L=rng.uniform(4.0, 12.0), ph_L=rng.uniform(0, 2 * np.pi),
        A_R=rng.uniform(0.03, 0.1), lam_R=rng.uniform(4.0, 12.0), ph_R=rng.uniform(0, 2 * np.pi),
        grade=0.07 * rng.uniform(0.7, 1.3), x0=rng.uniform(-20, 20), v=rng.uniform(3, 20),
        tau=rng.uniform(-1, 1) * 2e5,
    )  # fmt: skip
    return values, rng


def random_state(model, rng, compressed=False):
    """(q, qd): broad random states, or wheels well below the road with slow motion."""
    n = len(COORDS[model])
    scale = {"X": 50, "phi": 0.15, "psi": 0.1, "phi1": 0.1, "phi2": 0.1}
    q = np.array([rng.uniform(-1, 1) * scale.get(c, 0.2) for c in COORDS[model]])
    qd = rng.uniform(-1, 1, n) * (0.2 if compressed else 1.5)
    if model != "quarter":
        qd[0] = rng.uniform(-1, 1) * 10 ** rng.uniform(-2.5, 1.3)  # includes |Xd| ~ SIGN_WIDTH
    if compressed:
        for i, c in enumerate(COORDS[model]):
            if c in ("z_u", "Z1", "Z2"):
                q[i] = -rng.uniform(0.3, 0.4)
            if c in ("phi1", "phi2"):
                q[i] *= 0.1
    return q, qd


def make_road(values):
    left = jh.Harmonic(values["A_L"], values["lam_L"], values["ph_L"])
    right = jh.Harmonic(values["A_R"], values["lam_R"], values["ph_R"])
    return jh.Road(left, right, values["grade"])


def make_system(model, kinematics, values, contact="bilateral"):
    design = {k: values[k] for k in NOMINAL[model]}
    vehicle = VEHICLE[model](**design, tire_contact=contact, kinematics=kinematics)
    if model == "quarter":
        return jh.RideSystem(vehicle, make_road(values), x0=values["x0"], speed=values["v"])
    return jh.RideSystem(vehicle, make_road(values), drive_torque=values["tau"])


def as_jax(tt, q, qd):
    return jnp.asarray(tt, dtype=float), jnp.asarray(q, dtype=float), jnp.asarray(qd, dtype=float)


@eqx.filter_jit
def _eom(system, tt, q, qd):
    """One compiled program per model, kinematics and contact: the draws' designs, roads,
    times and states are arrays, so they reuse it."""
    balance = jh.mechanics.generalized_force_balance(system, tt, q, qd)
    return jh.mass_matrix(system, tt, q), balance, jh.accelerations(system, tt, q, qd)


def jaxhaul_eom(system, tt, q, qd):
    return tuple(np.asarray(a) for a in _eom(system, *as_jax(tt, q, qd)))


def assert_rel(actual, expected, rtol, what):
    # Norm-relative with no absolute floor: M, f and q̈ always have a norm of the size of their
    # largest terms (inertia, gravity), so entries that are identically zero (off-diagonal M)
    # need no floor of their own.
    err, ref = np.linalg.norm(actual - expected), np.linalg.norm(expected)
    assert err <= rtol * ref, f"{what}: |a - b| / |b| = {err / ref:.3e}\n a={actual}\n b={expected}"


def check_against_sympy(model, kinematics, values, tt, q, qd):
    M_ref, f_ref = sympy_eom(model, kinematics, tt, q, qd, values)
    M, f, qdd = jaxhaul_eom(make_system(model, kinematics, values), tt, q, qd)
    assert_rel(M, M_ref, RTOL, "mass matrix")
    assert_rel(f, f_ref, RTOL, "force balance")
    assert_rel(qdd, np.linalg.solve(M_ref, f_ref), RTOL, "accelerations")


# ---------------------------------------------------------------- tests
@pytest.mark.parametrize("seed", DRAWS)
def test_quarter_car_matches_sympy(seed):
    values, rng = draw("quarter", seed)
    q, qd = random_state("quarter", rng)
    check_against_sympy("quarter", "small-angle", values, rng.uniform(0, 5), q, qd)


@pytest.mark.parametrize("seed", DRAWS)
@pytest.mark.parametrize("kinematics", KINEMATICS)
@pytest.mark.parametrize("model", ["planar", "spatial"])
def test_free_truck_matches_sympy(model, kinematics, seed):
    """Bilateral tires, no rolling resistance or drag: Q_X = drive_torque / r."""
    values, rng = draw(model, seed, rolling=False)
    q, qd = random_state(model, rng)
    check_against_sympy(model, kinematics, values, rng.uniform(0, 20), q, qd)


@pytest.mark.parametrize("seed", DRAWS)
@pytest.mark.parametrize("kinematics", KINEMATICS)
@pytest.mark.parametrize("model", ["planar", "spatial"])
def test_truck_rolling_resistance_and_drag_match_sympy(model, kinematics, seed):
    """Q_X with f_k R_i smooth_sign(Xd) and drag, at states where every tire carries load."""
    values, rng = draw(model, 100 + seed)
    q, qd = random_state(model, rng, compressed=True)
    tt = rng.uniform(0, 20)
    system = make_system(model, kinematics, values)
    assert np.all(np.asarray(system.tire_forces(*as_jax(tt, q, qd))) > 0)
    check_against_sympy(model, kinematics, values, tt, q, qd)


@pytest.mark.parametrize("seed", DRAWS)
@pytest.mark.parametrize("kinematics", KINEMATICS)
@pytest.mark.parametrize("model", ["planar", "spatial"])
def test_driven_truck_matches_sympy_rows(model, kinematics, seed):
    """X = x0 + v t prescribed: the free rows of the full sympy equations with Xdd = 0."""
    values, rng = draw(model, 200 + seed)
    x0, v, tt = values["x0"], values["v"], rng.uniform(0, 20)
    q, qd = random_state(model, rng)
    q[0], qd[0] = x0 + v * tt, v
    M_ref, f_ref = sympy_eom(model, kinematics, tt, q, qd, values)
    M_ff, f_f = M_ref[1:, 1:], f_ref[1:] - M_ref[1:, 0] * 0.0  # Xdd = 0
    full = make_system(model, kinematics, values)
    driven = jh.SuspendedSystem(full, ("X",), jnp.array([x0]), jnp.array([v]))
    M, f, qdd = jaxhaul_eom(driven, tt, q[1:], qd[1:])
    assert driven.coordinate_names == COORDS[model][1:]
    assert_rel(M, M_ff, RTOL, "reduced mass matrix")
    assert_rel(f, f_f, RTOL, "reduced force balance")
    assert_rel(qdd, np.linalg.solve(M_ff, f_f), RTOL, "reduced accelerations")


@pytest.mark.parametrize("seed", DRAWS)
@pytest.mark.parametrize(
    "model, kinematics",
    [("quarter", "small-angle"), ("planar", "small-angle"), ("spatial", "exact")],
)
def test_unilateral_tire_equals_bilateral_when_pushing(model, kinematics, seed):
    values, rng = draw(model, 300 + seed)
    q, qd = random_state(model, rng, compressed=True)
    tt = rng.uniform(0, 20)
    args = as_jax(tt, q, qd)
    bilateral = make_system(model, kinematics, values, "bilateral")
    unilateral = make_system(model, kinematics, values, "unilateral")
    assert np.all(np.asarray(unilateral.tire_compression(*args[:2])) > 0)
    assert np.all(np.asarray(bilateral.tire_forces(*args)) > 0)
    f_uni = np.asarray(jh.mechanics.generalized_force_balance(unilateral, *args))
    f_bi = np.asarray(jh.mechanics.generalized_force_balance(bilateral, *args))
    assert_rel(f_uni, f_bi, 1e-12, "unilateral vs bilateral force balance")
