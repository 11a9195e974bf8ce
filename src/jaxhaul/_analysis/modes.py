"""Natural frequencies, damping ratios, mode shapes and labels about the static equilibrium.

Undamped modes solve K v = ω² M v (Cholesky-transformed to a symmetric eigenproblem); damped
ones come from the eigenvalues λ of the state matrix [[0, I], [−M⁻¹K, −M⁻¹C]], each paired with
the undamped mode its shape resembles most (mass-weighted modal assurance criterion, one-to-one).
An underdamped mode has λ = −ζ ω_n ± i ω_d; an overdamped one two real λ1, λ2 < 0 with
ω_n² = λ1 λ2, ζ = −(λ1 + λ2) / (2 ω_n) ≥ 1 and damped frequency 0. Rigid modes (ω = 0) are left
out. Each mode is labelled by its distribution of kinetic energy over the coordinates.
"""

import dataclasses
from collections.abc import Sequence

import equinox as eqx
import jax.numpy as jnp
import jax.scipy.linalg as jsl
import numpy as np
from jaxtyping import Array, Complex, Float

from .._road.base import Road
from .._simulate.settings import Scenario
from .._vehicle.base import AbstractRideVehicle
from .linearize import Linearization, linear_ride_system, linearize
from .loads import RideEquilibrium, ride_equilibrium

# The coordinate a mode's energy sits in names the mode. Axle roll is called "tramp", the
# vehicle engineer's word for the roll of a solid axle (the spec's "axle roll/tramp").
COORDINATE_LABELS = {
    "z_s": "body bounce",
    "z_u": "wheel hop",
    "Z": "body bounce",
    "phi": "body pitch",
    "psi": "body roll",
    "Z1": "front axle hop",
    "Z2": "rear axle hop",
    "phi1": "front axle tramp",
    "phi2": "rear axle tramp",
}
# A coordinate with at least this share of the kinetic energy names the mode. 0.7 rather than
# 0.6: degenerate front and rear axle modes (the default spatial truck's tramp modes, both
# 9.84 Hz uncoupled) mix 2:1 through the body, and such a mode is "mixed", not one axle's.
DOMINANCE = 0.7
RIGID_TOL = 1e-9  # ω² below this fraction of the largest ω² is a rigid mode


class Modes(eqx.Module):
    """Modes of a linearization, ascending in undamped frequency, rigid modes left out.

    **Attributes:**

    - `frequencies_hz` [Hz]: undamped natural frequencies, from K v = ω² M v.
    - `damped_frequencies_hz` [Hz]: Im λ / 2π of the paired damped mode (0 if overdamped).
    - `damping_ratios` [-]: ζ of the paired damped mode (≥ 1 if overdamped).
    - `eigenvalues` [1/s]: the state-space eigenvalue of each mode (Im ≥ 0; overdamped: the
      slower of its two real ones).
    - `shapes`: (n_dof, n_mode) undamped shapes [m, rad], largest component +1.
    - `energy_fractions`: (n_mode, n_dof) share of each coordinate in the modal kinetic energy,
      v_i (M v)_i / vᵀ M v (sums to 1 per mode).
    - `coordinate_names`, `labels`: names of the coordinates and of the modes.
    """

    frequencies_hz: Float[Array, " n_mode"]
    damped_frequencies_hz: Float[Array, " n_mode"]
    damping_ratios: Float[Array, " n_mode"]
    eigenvalues: Complex[Array, " n_mode"]
    shapes: Float[Array, "n_dof n_mode"]
    energy_fractions: Float[Array, "n_mode n_dof"]
    coordinate_names: tuple[str, ...] = eqx.field(static=True)
    labels: tuple[str, ...] = eqx.field(static=True)


def undamped_modes(
    lin: Linearization,
) -> tuple[Float[Array, " n_dof"], Float[Array, "n_dof n_dof"]]:
    """(ω² [1/s²] ascending, mass-normalized shapes Vᵀ M V = I) of K v = ω² M v.

    Uses the symmetric part of K (K is the Hessian of Π for conservative systems). jit-, vmap-
    and grad-safe (gradients of ω² need distinct frequencies).
    """
    L = jnp.linalg.cholesky(lin.M)
    K = 0.5 * (lin.K + lin.K.T)
    A = jsl.solve_triangular(L, jsl.solve_triangular(L, K, lower=True).T, lower=True)
    w2, Y = jnp.linalg.eigh(0.5 * (A + A.T))
    return w2, jsl.solve_triangular(L.T, Y, lower=False)


def natural_frequencies_hz(lin: Linearization) -> Float[Array, " n_dof"]:
    """Undamped natural frequencies √(ω²)/2π [Hz], ascending, rigid ones included (as 0)."""
    w2, _ = undamped_modes(lin)
    return jnp.sqrt(jnp.maximum(w2, 0.0)) / (2 * jnp.pi)


def _mac(M, phi, x):
    """Mass-weighted modal assurance criterion |φᵀ M x|² / (φᵀ M φ · xᴴ M x), in [0, 1]."""
    return np.abs(phi @ M @ x) ** 2 / ((phi @ M @ phi) * np.real(np.conj(x) @ M @ x))


def _damped_modes(M, C, K):
    """[(ω_n, ζ, ω_d, λ, displacement shapes)] from the state-space eigenvalues."""
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])  # fmt: skip
    lam, X = np.linalg.eig(A)
    real = np.abs(lam.imag) <= 1e-12 * np.maximum(np.abs(lam), 1e-300)
    out = [(abs(lam[i]), -lam[i].real / abs(lam[i]), lam[i].imag, lam[i], [X[:n, i]])
           for i in np.flatnonzero(~real & (lam.imag > 0))]  # fmt: skip
    # overdamped: pair the real eigenvalues whose shapes are most alike
    left = list(np.flatnonzero(real))
    while len(left) >= 2:
        pairs = [(i, j) for a, i in enumerate(left) for j in left[a + 1:]]
        i, j = max(pairs, key=lambda p: _mac(M, np.real(X[:n, p[0]]), X[:n, p[1]]))
        l1, l2 = lam[i].real, lam[j].real
        wn = np.sqrt(max(l1 * l2, 0.0))
        zeta = -(l1 + l2) / (2 * wn) if wn > 0 else np.inf
        slow = lam[i] if abs(l1) < abs(l2) else lam[j]
        out.append((wn, zeta, 0.0, slow, [X[:n, i], X[:n, j]]))
        left = [k for k in left if k not in (i, j)]
    return out


def _label(fractions, names, dominance=DOMINANCE):
    order = np.argsort(fractions)[::-1]
    # a coordinate without a label (a user's vehicle) is named as what it is: "z_p motion"
    label = [COORDINATE_LABELS.get(names[i], f"{names[i]} motion") for i in order]
    if fractions[order[0]] >= dominance or len(order) == 1:
        return label[0]
    return f"mixed: {label[0]} + {label[1]}"


def modes(lin: Linearization, *, dominance: float = DOMINANCE) -> Modes:
    """Natural frequencies, damping ratios, shapes and labels of `lin`, rigid modes left out.

    Labels: the coordinate holding at least `dominance` of a mode's kinetic energy names it
    (`COORDINATE_LABELS`: "body bounce", "body pitch", "body roll", "wheel hop", "front axle
    hop", "rear axle hop", "front axle tramp", "rear axle tramp"; another coordinate q: "q
    motion"); otherwise "mixed: A + B" with the two largest shares. Not jittable (the number of modes and the labels depend on
    values); `undamped_modes` and `natural_frequencies_hz` are.
    """
    w2, V = (np.asarray(x, dtype=float) for x in undamped_modes(lin))
    M, C, K = (np.asarray(x, dtype=float) for x in (lin.M, lin.C, lin.K))
    if not np.all(np.isfinite(w2)):
        raise ValueError("modes: non-finite eigenvalues; is M positive definite and K finite?")
    scale = max(np.max(np.abs(w2)), 1e-300)
    if np.min(w2) < -RIGID_TOL * scale:
        i = int(np.argmin(w2))
        raise ValueError(
            f"modes: the equilibrium is unstable (K has a negative eigenvalue ω² = {w2[i]:.4g} "
            f"1/s² in a mode of {dict(zip(lin.coordinate_names, np.round(V[:, i], 4)))})"
        )
    flex = np.flatnonzero(w2 > RIGID_TOL * scale)
    w2, V = w2[flex], V[:, flex]
    damped = _damped_modes(M, C, K)
    cost = np.array([[1.0 - max(_mac(M, V[:, a], x) for x in d[4]) for d in damped]
                     for a in range(V.shape[1])])  # fmt: skip
    from scipy.optimize import linear_sum_assignment  # here: scipy.optimize costs 0.4 s

    rows, cols = linear_sum_assignment(cost)
    pick = [damped[c] for c in cols[np.argsort(rows)]]
    energy = (V * (M @ V)).T
    energy = energy / energy.sum(axis=1, keepdims=True)
    shapes = V / V[np.argmax(np.abs(V), axis=0), np.arange(V.shape[1])]
    names = tuple(lin.coordinate_names)
    return Modes(
        frequencies_hz=jnp.asarray(np.sqrt(w2) / (2 * np.pi)),
        damped_frequencies_hz=jnp.asarray([d[2] / (2 * np.pi) for d in pick], dtype=float),
        damping_ratios=jnp.asarray([d[1] for d in pick], dtype=float),
        eigenvalues=jnp.asarray([d[3] for d in pick], dtype=complex),
        shapes=jnp.asarray(shapes),
        energy_fractions=jnp.asarray(energy),
        coordinate_names=names,
        labels=tuple(_label(e, names, dominance) for e in energy),
    )


@dataclasses.dataclass(frozen=True)
class RideModes:
    """The modes of a ride vehicle with the equilibrium they are about.

    **Attributes:** `equilibrium` (`RideEquilibrium`: loads, notes such as a held X),
    `linearization` (`Linearization`, bilateral tires, X left out), `modes` (`Modes`),
    `coordinate_units` (coordinate name -> unit, for the equilibrium).
    """

    equilibrium: RideEquilibrium
    linearization: Linearization
    modes: Modes
    coordinate_units: dict[str, str] = dataclasses.field(default_factory=dict)  # name -> unit

    def report(self) -> dict:
        """The contract object of `jaxhaul modes CONFIG.toml --json` (plain Python values)."""
        return {
            "frequencies_hz": [float(f) for f in self.modes.frequencies_hz],
            "damping_ratios": [float(z) for z in self.modes.damping_ratios],
            "labels": list(self.modes.labels),
            "equilibrium": dict(self.equilibrium.coordinates),
            "static_tire_forces": dict(self.equilibrium.tire_forces),
        } | ({"constraint_forces": dict(self.equilibrium.constraint_forces)}
             if self.equilibrium.constraint_forces else {})  # fmt: skip


def ride_modes(
    vehicle: AbstractRideVehicle, road: Road, scenario: Scenario = Scenario()
) -> RideModes:
    """Modes of `vehicle` about its static equilibrium on `road` at the scenario's start.

    The equilibrium (`ride_equilibrium`, X held for drive "torque" on a grade) must have every
    tire in contact; the linearization uses bilateral tires, which is exact for unilateral
    tires while they stay in contact, and leaves X out (its rigid mode).

    **Raises:** `EquilibriumError` when there is no equilibrium or a tire carries no load.
    """
    eq = ride_equilibrium(vehicle, road, scenario, require_contact=True)
    system = linear_ride_system(vehicle, road, scenario)
    free = system.coordinate_names
    q_eq = jnp.asarray([eq.coordinates[n] for n in free])
    lin = linearize(system, q_eq)
    units = dict(zip(vehicle.coordinate_names, vehicle.coordinate_units, strict=True))
    return RideModes(eq, lin, modes(lin), units)


def modes_report(
    vehicle: AbstractRideVehicle, road: Road, scenario: Scenario = Scenario()
) -> dict:
    """`{"frequencies_hz", "damping_ratios", "labels", "equilibrium", "static_tire_forces"}`.

    Frequencies undamped [Hz], ascending, rigid modes left out; equilibrium coordinate ->
    value [m, rad] (X included); static tire forces tire -> [N]. See `ride_modes`.
    """
    return ride_modes(vehicle, road, scenario).report()


def format_modes_table(report: dict, notes: Sequence[str] = (), units: dict | None = None) -> str:
    """A readable table of a `modes_report` (and optional notes, e.g. `equilibrium.notes`;
    `units`: coordinate name -> unit of the equilibrium, e.g. `RideModes.coordinate_units`)."""
    lines = [f"{'mode':>4}  {'frequency [Hz]':>14}  {'damping ratio':>13}  label"]
    for i, (f, z, label) in enumerate(
        zip(report["frequencies_hz"], report["damping_ratios"], report["labels"]), start=1
    ):
        lines.append(f"{i:>4}  {f:>14.4f}  {z:>13.4f}  {label}")
    lines.append("")
    lines.append("static equilibrium (from the spring-free configuration):")
    units = units or {}
    lines += [f"  {name:>6} = {value: .6g} {units.get(name, '')}".rstrip()
              for name, value in report["equilibrium"].items()]  # fmt: skip
    lines.append("static tire forces [N]:")
    lines += [f"  {name:>6} = {value: .6g}" for name, value in report["static_tire_forces"].items()]
    if report.get("constraint_forces"):
        lines.append("constraint forces (multipliers) [N, N m]:")
        lines += [f"  {name:>6} = {value: .6g}" for name, value in report["constraint_forces"].items()]
    lines += [f"note: {n}" for n in notes]
    return "\n".join(lines)
