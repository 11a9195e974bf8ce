"""ISO 2631-1 weightings against the standard's table; weighted RMS, VDV, the time-domain filter."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.signal

from jaxhaul._analysis.iso2631 import (
    WD,
    WK,
    time_integral,
    vibration_dose_value,
    weighted_rms,
    weighted_signal,
    weighting_factor,
)

# ISO 2631-1:1997, Table 3 ("Principal frequency weightings in one-third octaves"): weighting
# factors x 1000 at the nominal one-third-octave centre frequencies, band numbers x = -10 .. 26.
TABLE3_HZ = [
    0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0,
    5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0,
    200.0, 250.0, 315.0, 400.0,
]  # fmt: skip
TABLE3_WK = [
    31.2, 48.6, 79.0, 121, 182, 263, 352, 418, 459, 477, 482, 484, 494, 531, 631, 804, 967, 1039,
    1054, 1036, 988, 902, 768, 636, 513, 405, 314, 246, 186, 132, 88.7, 54.0, 28.5, 15.2, 7.90,
    3.98, 1.95,
]  # fmt: skip
# Wd at 10 Hz: transcriptions of the table give the factor 212 beside -13.91 dB, which is 201.7;
# the dB entry, the neighbours (253 at 8 Hz and 161 at 12.5 Hz, where Wd falls by 0.8 per band)
# and the Annex A filter all give 202, so 202 is used and 212 is taken as a misprint.
TABLE3_WD = [
    62.4, 97.3, 158, 243, 365, 530, 713, 853, 944, 992, 1011, 1008, 968, 890, 776, 642, 512, 409,
    323, 253, 202, 161, 125, 100, 80.0, 63.2, 49.4, 38.8, 29.5, 21.1, 14.1, 8.63, 4.55, 2.43, 1.26,
    0.64, 0.31,
]  # fmt: skip


def _last_digit(value: float) -> float:
    """One unit in the last printed digit: the table prints 1039, 988, 31.2, 7.90, 0.64."""
    return 1.0 if value >= 100 else 0.1 if value >= 10 else 0.01


@pytest.mark.parametrize("weighting, table", [(WK, TABLE3_WK), (WD, TABLE3_WD)], ids=["Wk", "Wd"])
def test_weighting_factors_match_iso2631_table3(weighting, table):
    computed = 1000 * np.asarray(weighting_factor(jnp.asarray(TABLE3_HZ), weighting))
    # The table is rounded to its last printed digit (half a unit) at the nominal band
    # frequencies (not 10^(x/10): at 0.125 Hz that would be off by 1.5 %); one unit also covers
    # the standard's own arithmetic (the 16 Hz Wk entry, 768, is 768.7 from the filter).
    tolerance = np.array([_last_digit(v) for v in table])
    np.testing.assert_array_less(np.abs(computed - np.asarray(table)), tolerance)


def test_weighting_factors_quoted_in_the_brief_and_by_name():
    # Table 3: |Wk(1 Hz)| = 0.482, |Wk(5 Hz)| = 1.039 (three decimals: 5e-4 is the rounding).
    np.testing.assert_allclose(weighting_factor(1.0, "Wk"), 0.482, atol=5e-4)
    np.testing.assert_allclose(weighting_factor(5.0, "Wk"), 1.039, atol=5e-4)
    # the DC bin of an FFT: the high-pass makes W(0) = 0 exactly, with no 0/0
    assert float(weighting_factor(0.0, "Wd")) == 0.0
    with pytest.raises(ValueError, match="weighting must be one of"):
        weighting_factor(1.0, "Wz")


DT = 1 / 512  # s; N = 4096 samples span 8 s, so every multiple of 1/8 Hz is a whole-period bin
N = 4096


@pytest.mark.parametrize("weighting", [WK, WD], ids=["Wk", "Wd"])
@pytest.mark.parametrize("frequency", [0.5, 1.0, 5.0, 12.5, 40.0])
def test_weighted_rms_and_vdv_of_a_sine(weighting, frequency):
    t = jnp.arange(N) * DT
    amplitude, phase = 1.7, 0.3
    a = amplitude * jnp.sin(2 * jnp.pi * frequency * t + phase)
    w = float(weighting_factor(frequency, weighting))
    # Whole periods on the DFT grid: the weighting multiplies exactly one bin, so a_w is the
    # sine scaled by |W| and shifted by arg W, and the rectangle rule integrates sin² and sin⁴
    # exactly; only rounding remains (1e-12).
    rms = weighted_rms(a, DT, weighting, periodic=True)
    np.testing.assert_allclose(rms, w * amplitude / math.sqrt(2), rtol=1e-12)
    vdv = vibration_dose_value(a, DT, weighting, periodic=True)
    closed_form = (3 / 8) ** 0.25 * amplitude * w * (N * DT) ** 0.25
    np.testing.assert_allclose(vdv, closed_form, rtol=1e-12)


def test_weighted_rms_gradient_and_zero_signal():
    t = jnp.arange(N) * DT
    sine = jnp.sin(2 * jnp.pi * 5.0 * t)
    grad = jax.grad(lambda A: weighted_rms(A * sine, DT, periodic=True))(2.0)
    # d a_w / dA = |W(5 Hz)| / sqrt(2), exact (a_w is linear in A); rounding only
    np.testing.assert_allclose(grad, float(weighting_factor(5.0)) / math.sqrt(2), rtol=1e-12)
    # a signal at rest (a flat road) gives 0 and a finite gradient, not the NaN of sqrt'(0)
    for metric in (weighted_rms, vibration_dose_value):
        g = jax.grad(lambda A, f=metric: f(A * jnp.ones(64), 0.01))(0.0)
        assert float(metric(jnp.zeros(64), 0.01)) == 0.0 and np.isfinite(g)


def _analog_weighting(w):
    """Numerator, denominator in s of ISO 2631-1 eqs. A.1-A.4, as written in the standard."""
    tp = 2 * np.pi
    w1, w2, w3, w4 = tp * w.f1, tp * w.f2, tp * w.f3, tp * w.f4
    num = np.polymul(np.polymul([1.0, 0.0, 0.0], [w2**2]), [1 / w3, 1.0])
    den = np.polymul([1.0, np.sqrt(2) * w1, w1**2], [1.0, np.sqrt(2) * w2, w2**2])
    den = np.polymul(den, [1 / w4**2, 1 / (w.q4 * w4), 1.0])
    if w.f5 is not None:
        w5, w6 = tp * w.f5, tp * w.f6
        num = np.polymul(num, np.array([1 / w5**2, 1 / (w.q5 * w5), 1.0]) * (w5 / w6) ** 2)
        den = np.polymul(den, [1 / w6**2, 1 / (w.q6 * w6), 1.0])
    return num, den


@pytest.mark.parametrize("weighting", [WK, WD], ids=["Wk", "Wd"])
def test_transient_weighting_matches_a_time_domain_analog_filter(weighting):
    # A transient at rest at the start: the zero-padded FFT must give the causal analog filter's
    # response from rest (phase included, which the table does not check), here from scipy's
    # state-space lsim of the transfer function written out independently. The late one-sided
    # pulse still rings at the end of the record: without the padding that ringing would wrap
    # around into the quiet start.
    dt = 1e-3
    t = np.arange(3001) * dt
    a = np.exp(-(((t - 1.0) / 0.25) ** 2)) * np.sin(2 * np.pi * 4.0 * t)
    a = a + np.exp(-(((t - 2.5) / 0.1) ** 2))
    _, reference, _ = scipy.signal.lsim(_analog_weighting(weighting), a, t)
    aw = np.asarray(weighted_signal(jnp.asarray(a), dt, weighting))
    # lsim interpolates the input linearly between samples, the FFT band-limitedly: they differ
    # by about (2π f dt)²/12 = 5e-5 at 4 Hz (measured 6e-5, and 1.4e-5 at dt/2), so 3e-4.
    np.testing.assert_allclose(aw, reference, rtol=0, atol=3e-4 * np.abs(reference).max())


def test_quadrature_rules():
    for n in (7, 8, 9, 10):  # even and odd numbers of intervals (Simpson 3/8 on the last three)
        t = jnp.linspace(0.0, 1.3, n)
        dt = 1.3 / (n - 1)
        cubic = jnp.stack([1 + t, 2 * t**3 - t**2], axis=1)
        exact = np.array([1.3 + 1.3**2 / 2, 1.3**4 / 2 - 1.3**3 / 3])
        # Simpson's rules are exact for cubics, the trapezoid rule for lines: rounding only
        np.testing.assert_allclose(time_integral(cubic, dt), exact, rtol=1e-13)
        trapezoid = time_integral(cubic[:, 0], dt, "trapezoid")
        np.testing.assert_allclose(trapezoid, exact[0], rtol=1e-13)
    with pytest.raises(ValueError, match="rule must be"):
        time_integral(jnp.ones(5), 0.1, "midpoint")
