"""Error allowances derived from the solver's tolerance (tests of energy, bench, contact events
and the adaptive car): each test states which bound it uses beside its assertion."""

import numpy as np

from .helpers import step_error_bound

EPS = float(np.finfo(float).eps)


def local_error(rtol: float, atol: float, ys) -> np.ndarray:
    """Per-component bound on one accepted step's local error, sqrt(m) (rtol |y_i| + atol).

    diffrax's PID controller accepts a step when the RMS over the m components of
    err_i / (atol + rtol max(|y_i|)) is at most 1, so one component can carry at most sqrt(m)
    of it; |y_i| is taken at its largest over `ys` (n_time, m)."""
    ys = np.asarray(ys, dtype=float)
    ys = ys.reshape(-1, ys.shape[-1])
    return step_error_bound(ys.shape[-1], rtol, atol, np.max(np.abs(ys), axis=0))


def global_error(steps, rtol: float, atol: float, ys) -> np.ndarray:
    """Per-component global-error bound for a damped, non-amplifying system: the local errors of
    the `steps` accepted steps add up, at most `local_error` each."""
    return float(steps) * local_error(rtol, atol, ys)


def fd_allowance(x: float, h: float, grad: float, value_error: float) -> float:
    """Allowed |grad / fd - 1| for a central difference of step h at x.

    Truncation: (f(x+h) - f(x-h)) / 2h = f' + h² f''' / 6 + ..., for a response smooth on the
    parameter's own scale (f''' ~ f' / x²) that is (h / x)² / 6 relative. Noise: the
    numerical f is smooth in x except where one step's accept/reject decision flips, where
    it jumps by at most one step's local error `value_error` (in f's units); the two
    evaluations then differ from smooth ones by at most 2 value_error, so value_error / h in
    the difference, relative to |grad|."""
    return (h / x) ** 2 / 6 + value_error / (h * abs(grad))


def two_step_allowance(grad, fd_h, fd_10h, h, value_error):
    """Allowed |grad / fd_h - 1| from central differences at h and 10 h (the issue's two step
    sizes). Truncation: fd(h) = f' + c h² + O(h⁴), so fd(10 h) - fd(h) = 99 c h² and the
    truncation at h is |fd(10 h) - fd(h)| / 99, less the noise of the two differences (at most
    value_error / h and value_error / 10 h: one step's local error flipping in each
    evaluation, `fd_allowance`), which is added back; plus fd(h)'s own noise."""
    noise_h, noise_10h = value_error / h, value_error / (10 * h)
    truncation = (abs(fd_10h - fd_h) + noise_h + noise_10h) / 99
    return (truncation + noise_h) / abs(grad)
