"""Error allowances derived from the solver's tolerance (tests of energy, bench, contact events
and the adaptive car): each test states which bound it uses beside its assertion."""

import jax
import jax.numpy as jnp
import numpy as np

import jaxhaul as jh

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


def ride_outputs(vehicle, road, scenario, settings, coordinates):
    """(outputs, run): the end values of `coordinates` (indices into q) and the energy E = ∫ Σ P
    dt [J] of the suspension dampers over the run, what the gradient checks across contact
    switches differentiate."""
    sol = jh.simulate_ride(vehicle, road, scenario, settings)
    energy = jnp.sum(jh.metrics.dissipated_energy(sol.suspension_power, scenario.save_every))
    return jnp.stack([sol.q[-1, i] for i in coordinates] + [energy]), sol


def ride_output_noise(vehicle, sol, settings, coordinates, dt) -> list:
    """One step's local error (`local_error`) in each of `ride_outputs`: the value noise of a
    central difference. The coordinates' directly; the energy's through its integrand c_i ṡ_i²,
    whose first-order change is 2 c_i |ṡ_i| |δṡ_i| with |δṡ_i| <= Σ_j |∂s_i/∂q_j| e(q̇_j) after
    a flipped step (a damped system does not amplify it): at most Σ_i 2 c_i |δṡ_i| ∫ |ṡ_i| dt."""
    q, qd = np.asarray(sol.q), np.asarray(sol.qd)
    e = local_error(settings.rtol, settings.atol, np.concatenate([q, qd], axis=1))
    e_rates = e[q.shape[1]:]
    J_s = np.asarray(jax.jacfwd(vehicle.suspension_compression)(sol.q[-1]))  # constant: small angles
    path = np.trapezoid(np.abs(qd @ J_s.T), dx=dt, axis=0)  # ∫ |ṡ_i| dt per damper
    c = np.asarray(vehicle.suspension_damping())
    return [e[i] for i in coordinates] + [float(np.sum(2 * c * (np.abs(J_s) @ e_rates) * path))]


def central_difference_check(outputs_jacobian, p: float, h: float, noise):
    """Per output: |d/dp / fd(h) - 1| and its allowance (`two_step_allowance`), with the run.

    `outputs_jacobian(p)` gives (d outputs/dp, (outputs, run)) from one compiled program,
    which the differences at p ± h and p ± 10 h evaluate too; `noise(run)` gives each output's
    value noise (`ride_output_noise`)."""
    grad, (_, sol) = outputs_jacobian(p)
    grad = np.asarray(grad)

    def fd(step):
        up = np.asarray(outputs_jacobian(p + step)[1][0])
        down = np.asarray(outputs_jacobian(p - step)[1][0])
        return (up - down) / (2 * step)

    fd_h, fd_10h = fd(h), fd(10 * h)
    errors = np.abs(grad / fd_h - 1)
    allowed = np.array([two_step_allowance(float(g), float(d), float(d10), h, float(ve))
                        for g, d, d10, ve in zip(grad, fd_h, fd_10h, noise(sol))])  # fmt: skip
    return errors, allowed, sol
