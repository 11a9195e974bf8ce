"""ISO 2631-1:1997 whole-body vibration: frequency weightings Wk and Wd, weighted RMS and VDV.

The weightings are realised from the standard's analog filter definitions (ISO 2631-1:1997,
Annex A, equations A.1 to A.4, parameters of Table A.1), with p = j 2π f and ω_i = 2π f_i:

    band limiting, high pass   H_h(p) = p² / (p² + √2 ω1 p + ω1²)
    band limiting, low pass    H_l(p) = ω2² / (p² + √2 ω2 p + ω2²)
    a-v transition             H_t(p) = (1 + p/ω3) / (1 + p/(Q4 ω4) + p²/ω4²)
    upward step                H_s(p) = (1 + p/(Q5 ω5) + p²/ω5²) / (1 + p/(Q6 ω6) + p²/ω6²)
                                        · ω5²/ω6²

    W(p) = H_h H_l H_t H_s  (Wd has no upward step)

(A.1 and A.2 are written in the standard as 1 / (1 + √2 ω1/p + (ω1/p)²) and
1 / (1 + √2 p/ω2 + (p/ω2)²); the polynomial forms above are the same functions, finite at f = 0.)

How the weighting is applied, and why: the signal (uniform samples) is transformed with `rfft`,
multiplied by the analog W(j 2π f_k) at every bin and transformed back. This is the standard's own
definition (the analog filter) at every frequency up to Nyquist. A bilinear-transformed IIR
filter run with `lax.scan` would warp frequencies, f -> (fs/π) atan(π f/fs): at the 100 Hz
sampling of a 0.01 s save grid the 12.5 Hz corner of Wk moves to 11.9 Hz and the 100 Hz band
limit to 40 Hz (prewarping fixes one frequency only), and a long sequential scan is slower to
differentiate and to vmap. Being linear in the signal, the
weighting is exactly differentiable and vmaps. Its costs: the DFT treats the record as one period
of a periodic, band-limited signal. `periodic=True` takes that literally (steady state: exact
for a periodic signal sampled over whole periods, e.g. a harmonic road after its transients).
`periodic=False` (the default, for transients such as a ride run that starts at rest) zero-pads
the record so that the circular convolution becomes the linear one: the filter starts at rest
at the first sample, as a causal analog filter applied to a signal that is zero before it. The
part of the filter's impulse response that still wraps around decays like exp(-ω1 t / √2)
(1.78 1/s for f1 = 0.4 Hz) over the padded length, and a record that ends while the signal is
still large leaves a small band-limited (Gibbs) ripple in its last samples.
"""

import dataclasses
import math

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Complex, Float

from .._custom_types import Scalar, ScalarLike


@dataclasses.dataclass(frozen=True)
class Weighting:
    """Parameters of an ISO 2631-1 frequency weighting (Annex A, Table A.1).

    **Attributes:**

    - `name`: the standard's symbol ("Wk", "Wd").
    - `f1`, `f2` [Hz]: band-limiting high-pass and low-pass corners (Butterworth, Q = 1/√2).
    - `f3`, `f4` [Hz], `q4` [-]: acceleration-velocity transition.
    - `f5`, `f6` [Hz], `q5`, `q6` [-]: upward step (all None when the weighting has none).
    """

    name: str
    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float | None = None
    q5: float | None = None
    f6: float | None = None
    q6: float | None = None


# ISO 2631-1:1997 Table A.1. Wk: vertical (z) whole-body vibration, seated, standing, recumbent
# (comfort and health); Wd: horizontal (x, y) vibration.
WK = Weighting(
    "Wk", f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91
)
WD = Weighting("Wd", f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63)
WEIGHTINGS = {"Wk": WK, "Wd": WD}


def _weighting(weighting: "str | Weighting") -> Weighting:
    if isinstance(weighting, Weighting):
        return weighting
    if weighting not in WEIGHTINGS:
        raise ValueError(
            f"weighting must be one of {sorted(WEIGHTINGS)} or a Weighting; got {weighting!r}"
        )
    return WEIGHTINGS[weighting]


def weighting_response(
    frequency: Float[ArrayLike, "*shape"], weighting: "str | Weighting" = "Wk"
) -> Complex[Array, "*shape"]:
    """The complex analog weighting W(j 2π f) of ISO 2631-1 Annex A (see the module docstring).

    **Arguments:**

    - `frequency` [Hz], any shape, ≥ 0.
    - `weighting`: "Wk", "Wd" or a `Weighting`.

    **Returns:** W, the same shape; |W| is the standard's weighting factor.
    """
    w = _weighting(weighting)
    p = 2j * jnp.pi * jnp.asarray(frequency, dtype=float)
    w1, w2, w3, w4 = (2 * math.pi * f for f in (w.f1, w.f2, w.f3, w.f4))
    high = p**2 / (p**2 + math.sqrt(2) * w1 * p + w1**2)
    low = w2**2 / (p**2 + math.sqrt(2) * w2 * p + w2**2)
    transition = (1 + p / w3) / (1 + p / (w.q4 * w4) + (p / w4) ** 2)
    response = high * low * transition
    if w.f5 is not None:
        w5, w6 = 2 * math.pi * w.f5, 2 * math.pi * w.f6
        step = (1 + p / (w.q5 * w5) + (p / w5) ** 2) / (1 + p / (w.q6 * w6) + (p / w6) ** 2)
        response = response * step * (w5 / w6) ** 2
    return response


def weighting_factor(
    frequency: Float[ArrayLike, "*shape"], weighting: "str | Weighting" = "Wk"
) -> Float[Array, "*shape"]:
    """|W(j 2π f)| [-]: the weighting factor of ISO 2631-1 Table 3 at `frequency` [Hz]."""
    return jnp.abs(weighting_response(frequency, weighting))


def default_fft_length(n_time: int) -> int:
    """FFT length for a transient record of `n_time` samples: the power of two ≥ max(4 n, 4096).

    At least 3 record lengths of zeros follow the record, so the wrapped-around impulse response is
    below exp(-1.78 · 3 T) of its start (3e-4 for T = 1.5 s, 1e-23 for T = 10 s), and at least
    4096 - n samples, so short records at fine sampling are padded by whole seconds too.
    """
    return 1 << (max(4 * n_time, 4096) - 1).bit_length()


def weighted_signal(
    acceleration: Float[Array, " n_time"],
    dt: ScalarLike,
    weighting: "str | Weighting" = "Wk",
    *,
    periodic: bool = False,
    n_fft: int | None = None,
) -> Float[Array, " n_time"]:
    """Frequency-weighted acceleration a_w(t) at the same samples [m/s²].

    **Arguments:**

    - `acceleration` [m/s²]: uniform samples a(t_0 + i dt).
    - `dt` [s]: sample interval.
    - `weighting`: "Wk" (vertical), "Wd" (horizontal) or a `Weighting`.
    - `periodic`: True: the record is one period of a periodic signal (its n samples span n dt;
      do not repeat the first sample at the end). False: the signal is zero before the record
      (filter at rest), zero-padded to `n_fft` samples.
    - `n_fft`: FFT length when not periodic (≥ n); default `default_fft_length(n)`.
    """
    n = acceleration.shape[0]
    if periodic:
        length = n
    else:
        length = default_fft_length(n) if n_fft is None else n_fft
        if length < n:
            raise ValueError(f"n_fft must be >= the number of samples {n}; got {n_fft}")
    spectrum = jnp.fft.rfft(acceleration, n=length)
    frequencies = jnp.arange(length // 2 + 1) / (length * jnp.asarray(dt, dtype=float))
    return jnp.fft.irfft(spectrum * weighting_response(frequencies, weighting), n=length)[:n]


def time_integral(
    values: Float[Array, " n_time *rest"], dt: ScalarLike, rule: str = "simpson"
) -> Float[Array, "*rest"]:
    """∫ y dt over uniform samples (axis 0) from the first to the last sample.

    `rule`: "simpson" (composite Simpson 1/3, with Simpson's 3/8 rule on the last three intervals
    when their number is odd; O(dt⁴) on smooth data), "trapezoid" (O(dt²)), or "rectangle"
    (dt Σ y over all n samples: the integral over n dt of a periodic record, exact for
    trigonometric polynomials below the Nyquist frequency).
    """
    n = values.shape[0]
    weights = _quadrature_weights(n, rule)
    return jnp.asarray(dt, dtype=float) * jnp.tensordot(jnp.asarray(weights), values, axes=1)


def _quadrature_weights(n: int, rule: str) -> np.ndarray:
    if rule == "rectangle":
        return np.ones(n)
    if rule not in ("simpson", "trapezoid"):
        raise ValueError(f"rule must be 'simpson', 'trapezoid' or 'rectangle'; got {rule!r}")
    w = np.zeros(n)
    if n < 2:
        return w
    if rule == "trapezoid" or n == 2:
        w[:] = 1.0
        w[[0, -1]] = 0.5
        return w
    m = n if (n - 1) % 2 == 0 else n - 3  # points covered by Simpson 1/3
    if m >= 3:
        w[:m] += np.r_[1.0, np.tile([4.0, 2.0], (m - 3) // 2), 4.0, 1.0] / 3.0
    if m < n:
        w[n - 4 :] += np.array([3.0, 9.0, 9.0, 3.0]) / 8.0
    return w


def _safe_root(x, power):
    """x**power for x ≥ 0 with a finite gradient (0) at x = 0, instead of inf/NaN."""
    positive = x > 0
    return jnp.where(positive, jnp.where(positive, x, 1.0) ** power, 0.0)


def weighted_rms(
    acceleration: Float[Array, " n_time"],
    dt: ScalarLike,
    weighting: "str | Weighting" = "Wk",
    *,
    periodic: bool = False,
    n_fft: int | None = None,
) -> Scalar:
    """ISO 2631-1 (6.1) weighted RMS acceleration a_w = [(1/T) ∫ a_w(t)² dt]^½ [m/s²].

    Periodic records: the mean over the n samples, T = n dt (by Parseval, the same as summing
    |W(f_k)|² times the power of each DFT bin). Transient records: Simpson's rule over
    T = (n − 1) dt. Arguments as for `weighted_signal`.
    """
    aw = weighted_signal(acceleration, dt, weighting, periodic=periodic, n_fft=n_fft)
    n = aw.shape[0]
    rule, duration = ("rectangle", n * dt) if periodic else ("simpson", (n - 1) * dt)
    return _safe_root(time_integral(aw**2, dt, rule) / duration, 0.5)


def vibration_dose_value(
    acceleration: Float[Array, " n_time"],
    dt: ScalarLike,
    weighting: "str | Weighting" = "Wk",
    *,
    periodic: bool = False,
    n_fft: int | None = None,
) -> Scalar:
    """ISO 2631-1 (6.3.2) vibration dose value VDV = [∫ a_w(t)⁴ dt]^¼ [m/s^1.75].

    Quadrature as in `weighted_rms` (rectangle over n dt when periodic, Simpson otherwise).
    """
    aw = weighted_signal(acceleration, dt, weighting, periodic=periodic, n_fft=n_fft)
    return _safe_root(time_integral(aw**4, dt, "rectangle" if periodic else "simpson"), 0.25)
