"""The wheelset (jaxhaul._rail.wheelset) and `jaxhaul stability`: the equations autodiff forms
from the creep forces against the spec's, Klingel's kinematic wavelength, and the critical
speed against the Routh-Hurwitz closed form (derived in `critical_speed_closed_form`)."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._analysis.linearize import linearize
from jaxhaul._config import ConfigError
from jaxhaul._rail.stability import eigenvalues_over_speeds, stability_over_speeds
from jaxhaul._config.stability import parse_stability_config, run_stability
from jaxhaul._rail.wheelset import Wheelset, critical_speed_closed_form, klingel_wavelength

WS = Wheelset()


def _closed(w):
    return float(critical_speed_closed_form(w.m, w.I, w.r0, w.l0, w.gamma, w.k_y, w.k_psi,
                                            w.f11, w.f22))  # fmt: skip


def test_linearization_is_the_spec_equations():
    """M, C, K by autodiff equal the two equations of models-rail.md term by term (exact: the
    model is linear, so the Jacobians are the coefficients up to rounding, rel 1e-14)."""
    w = Wheelset(speed=20.0)
    lin = linearize(w, jnp.zeros(2))
    V = 20.0
    C = [[2 * w.f22 / V, 0.0], [0.0, 2 * w.f11 * w.l0**2 / V]]
    K = [[w.k_y, -2 * w.f22], [2 * w.f11 * w.l0 * w.gamma / w.r0, w.k_psi]]
    np.testing.assert_allclose(np.asarray(lin.M), np.diag([w.m, w.I]), rtol=1e-14)
    np.testing.assert_allclose(np.asarray(lin.C), np.array(C, dtype=float), rtol=1e-14,
                               atol=1e-9)  # fmt: skip
    np.testing.assert_allclose(np.asarray(lin.K), np.array(K, dtype=float), rtol=1e-14)


def test_free_wheelset_has_klingels_wavelength_at_low_speed():
    """Free wheelset (k_y = k_psi = 0): the oscillatory eigenvalue's wavelength 2 pi V / omega
    tends to 2 pi sqrt(r0 l0 / gamma) as V -> 0, the inertia terms falling as V^2: measured rel
    1.7e-9 at 0.5 m/s, 2.7e-8 at 1, 4.2e-7 at 2 (tolerances 1e-8, 1e-7, 1e-6, and the error must
    fall with V). A time run at 1 m/s (Tsit5, rtol 1e-10) gives the same wavelength from the
    zero crossings of y (rel 1e-4: the crossings are found by linear interpolation on 2 ms
    saves)."""
    free = Wheelset(k_y=0.0, k_psi=0.0)
    klingel = float(klingel_wavelength(free.r0, free.l0, free.gamma))
    assert klingel == pytest.approx(10.99109, rel=1e-6)
    errors = []
    for v, tol in ((0.5, 1e-8), (1.0, 1e-7), (2.0, 1e-6)):
        lam = np.asarray(eigenvalues_over_speeds(free, jnp.asarray([v])))[0]
        omega = np.abs(lam.imag[np.abs(lam.imag) > 1e-9]).min()
        errors.append(abs(2 * math.pi * v / omega / klingel - 1))
        assert errors[-1] < tol
    assert errors[0] < errors[1] < errors[2]
    running = Wheelset(k_y=0.0, k_psi=0.0, speed=1.0)
    ts = jnp.arange(0.0, 25.0, 0.002)
    traj = jh.integrate(running, ts, jnp.array([1e-3, 0.0, 0.0, 0.0]),
                        jh.SolverSettings(rtol=1e-10, atol=1e-13))  # fmt: skip
    y = np.asarray(traj.q[:, 0])
    k = np.nonzero(np.sign(y[:-1]) != np.sign(y[1:]))[0]
    t0 = np.asarray(ts)[k] - y[k] * 0.002 / (y[k + 1] - y[k])
    wavelength = 1.0 * (t0[2] - t0[0])  # one full period between alternate crossings
    assert wavelength == pytest.approx(klingel, rel=1e-4)


def test_critical_speed_against_routh_hurwitz():
    """The critical speed found by eigenvalues over a grid and Brent refinement equals the
    Routh-Hurwitz closed form (rel 1e-9: brentq's xtol 1e-10 m/s on 60 m/s), for the default
    and for a softer, flatter design; below it every eigenvalue is stable, above one is not."""
    for w in (WS, Wheelset(k_y=2.0e5, k_psi=3.0e5, gamma=0.1)):
        closed = _closed(w)
        report = stability_over_speeds(w, np.linspace(1.0, 150.0, 30))
        assert report["critical_speed_m_s"] == pytest.approx(closed, rel=1e-9)
        assert report["frequency_hz"] > 0
        lam = np.asarray(eigenvalues_over_speeds(w, jnp.asarray([0.99 * closed, 1.01 * closed])))
        assert lam[0].real.max() < 0 < lam[1].real.max()
    assert _closed(WS) == pytest.approx(60.03196, rel=1e-6)


def test_stability_command(tmp_path, capsys):
    import json

    from jaxhaul._cli import main

    config = tmp_path / "ws.toml"
    config.write_text('[vehicle]\nmodel = "wheelset"\n[vehicle.params]\nk_y = 5.0e5\n'
                      '[scenario]\nspeeds = { range = [5.0, 120.0], points = 12 }\n')
    assert main(["stability", str(config), "--json", "--plot", str(tmp_path / "p")]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["critical_speed_m_s"] == pytest.approx(_closed(WS), rel=1e-9)
    assert len(report["speeds_m_s"]) == len(report["max_real_part"]) == 12
    assert (tmp_path / "p" / "stability.png").stat().st_size > 10_000
    stable = run_stability({"vehicle": {"model": "wheelset"},
                            "scenario": {"speeds": [5.0, 10.0, 20.0]}})  # fmt: skip
    assert stable["critical_speed_m_s"] is None


@pytest.mark.parametrize("raw, match", [
    ({"scenario": {"speeds": [1.0, 2.0]}}, r"\[vehicle\] model is required"),
    ({"vehicle": {"model": "tram"}, "scenario": {"speeds": [1.0, 2.0]}}, "wheelset"),
    ({"vehicle": {"model": "wheelset", "params": {"mass": 1.0}},
      "scenario": {"speeds": [1.0, 2.0]}}, "mass"),
    ({"vehicle": {"model": "wheelset"}, "scenario": {"speeds": [2.0, 1.0]}}, "increasing"),
    ({"vehicle": {"model": "wheelset"}}, "speeds is required"),
])  # fmt: skip
def test_stability_config_errors(raw, match):
    with pytest.raises(ConfigError, match=match):
        parse_stability_config(raw)
