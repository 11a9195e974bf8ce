"""Frequency response to road input: body acceleration, suspension travel, dynamic tire load.

A road profile h(x) passed at speed v (the body centre of mass at x0 + v t) puts the height
u_i(t) = s_i h(x0 + v t + l_i) under tire i, with l_i its contact offset ahead of the body centre
of mass (`vehicle.contact_offsets()`) and s_i the share of the profile on its side (`track`). For
h = e^{iωt} at the body centre (per unit road height) the tire inputs are

    U_i(ω) = s_i exp(i ω l_i / v)            (the wheelbase delay: the front tire leads),

and the linearized equations M q̈ + C q̇ + K q = K_u u + C_u u̇ (`linearize_ride`) give

    Q(ω) = (K − ω² M + i ω C)⁻¹ (K_u + i ω C_u) U(ω).

Outputs are complex amplitudes per unit road height, with the convention that the response to
h(t) = sin(ωt) (= Im e^{iωt}) is y(t) = |H| sin(ωt + arg H) (`harmonic_steady_state_amplitude`
fits H from a time series). The FRF is about the equilibrium on the road's grade with flat
tracks: the profile of `road` is ignored (only its grade is used).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Complex, Float

from .._compile import filter_jit
from .._road.base import Road
from .._road.base import FlatProfile
from .._simulate.equilibrium import static_equilibrium
from .._simulate.settings import Scenario
from .._vehicle.base import AbstractRideVehicle
from .._vehicle.ride_system import ride_core, with_contact_inputs
from .linearize import Linearization, linear_ride_system, linearize

TRACKS = ("both", "left", "right", "anti")


class FrequencyResponse(eqx.Module):
    """Complex responses per unit road height at `frequencies_hz`.

    **Attributes:**

    - `frequencies_hz` [Hz]: (n_freq,).
    - `tire_input`: (n_freq, n_tire) road height under each tire [m/m] (U above).
    - `coordinates`: (n_freq, n_dof) displacement of each linearized coordinate [m/m, rad/m]
      (of a constrained vehicle: every coordinate, the eliminated ones too).
    - `body_acceleration`: (n_freq,) vertical acceleration of `vehicle.body_heave` [(m/s²)/m].
    - `pitch_acceleration`, `roll_acceleration`: (n_freq,) body angular accelerations
      [(rad/s²)/m] of `phi` and `psi` (None when the model has no such coordinate).
    - `suspension_travel`: (n_freq, n_suspension) suspension compression [m/m].
    - `dynamic_tire_load`: (n_freq, n_tire) tire force about its static value [N/m].
    - `coordinate_names`, `suspension_names`, `tire_names`: labels of the columns.
    """

    frequencies_hz: Float[Array, " n_freq"]
    tire_input: Complex[Array, "n_freq n_tire"]
    coordinates: Complex[Array, "n_freq n_dof"]
    body_acceleration: Complex[Array, " n_freq"]
    pitch_acceleration: Complex[Array, " n_freq"] | None
    roll_acceleration: Complex[Array, " n_freq"] | None
    suspension_travel: Complex[Array, "n_freq n_suspension"]
    dynamic_tire_load: Complex[Array, "n_freq n_tire"]
    coordinate_names: tuple[str, ...] = eqx.field(static=True)
    suspension_names: tuple[str, ...] = eqx.field(static=True)
    tire_names: tuple[str, ...] = eqx.field(static=True)


def linear_response(
    lin: Linearization,
    frequencies_hz: Float[ArrayLike, " n_freq"],
    inputs: Complex[ArrayLike, "n_freq n_input"],
) -> Complex[Array, "n_freq n_dof"]:
    """Q(ω) = (K − ω² M + i ω C)⁻¹ (K_u + i ω C_u) U(ω): steady-state amplitudes of q.

    **Arguments:**

    - `lin`: the linearization.
    - `frequencies_hz` [Hz]: excitation frequencies f = ω / 2π.
    - `inputs`: complex input amplitudes U per frequency and input [m].
    """
    w = 2 * jnp.pi * jnp.asarray(frequencies_hz, dtype=float)
    inputs = jnp.asarray(inputs, dtype=complex)

    def one(wk, u):
        dynamic = lin.K - wk**2 * lin.M + 1j * wk * lin.C
        return jnp.linalg.solve(dynamic, (lin.K_u + 1j * wk * lin.C_u) @ u)

    return jax.vmap(one)(w, inputs)


def track_shares(vehicle: AbstractRideVehicle, track: str) -> Float[Array, " n_tire"]:
    """Share s_i of the road profile under each tire for `track`.

    "both": the profile on both tracks (in phase: bounce and pitch); "left" / "right": on one
    track only; "anti": +profile on the left, −profile on the right (roll). A centre tire
    (side 0, single-track models) sees the mean of the two tracks, as on `jaxhaul.Road`.
    """
    if track not in TRACKS:
        raise ValueError(f"track must be one of {TRACKS}; got {track!r}")
    left, right = {"both": (1.0, 1.0), "left": (1.0, 0.0), "right": (0.0, 1.0),
                   "anti": (1.0, -1.0)}[track]  # fmt: skip
    side = {1: left, -1: right, 0: 0.5 * (left + right)}
    return jnp.asarray([side[s] for s in vehicle.tire_sides], dtype=float)


def road_inputs(
    vehicle: AbstractRideVehicle,
    scenario: Scenario,
    frequencies_hz: Float[ArrayLike, " n_freq"],
    track: str = "both",
    *,
    wheelbase_delay: bool = True,
) -> Complex[Array, "n_freq n_tire"]:
    """U_i(ω) = s_i exp(i ω l_i / v) per unit road height at the body centre [m/m].

    `v` is `scenario.speed` (> 0 when the contacts have different offsets); with
    `wheelbase_delay=False` every tire sees the road at the body centre (no delay).
    """
    w = 2 * jnp.pi * jnp.asarray(frequencies_hz, dtype=float)
    offsets = vehicle.contact_offsets()
    shares = track_shares(vehicle, track)
    if not wheelbase_delay:
        return jnp.broadcast_to(shares.astype(complex), (w.shape[0], shares.shape[0]))
    staggered = jnp.any(offsets != offsets[0])
    speed = eqx.error_if(
        scenario.speed,
        staggered & (scenario.speed <= 0),
        "frequency response: scenario.speed must be > 0 m/s for the wheelbase delay l_i / v",
    )
    delay = jnp.where(offsets == 0, 0.0, offsets / jnp.where(speed > 0, speed, 1.0))
    return shares[None, :] * jnp.exp(1j * w[:, None] * delay[None, :])


def _output_matrices(system, q_eq):
    """Suspension-compression and tire-force Jacobians (in the linearized coordinates)."""
    core = ride_core(system)
    n, m = system.n_dof, len(core.vehicle.tire_names)

    def full(q, qd):
        return system.full_state(0.0, q, qd)

    def suspension(q):
        return core.vehicle.suspension_compression(full(q, jnp.zeros(n))[0])

    def tires(q, qd, u, ud):
        s = with_contact_inputs(system, u, ud)
        return ride_core(s).tire_forces(0.0, *full(q, qd))

    zero_q, zero_u = jnp.zeros(n), jnp.zeros(m)
    S = jax.jacfwd(suspension)(q_eq)
    F = jax.jacfwd(tires, argnums=(0, 1, 2, 3))(q_eq, zero_q, zero_u, zero_u)
    return S, F


@filter_jit
def frequency_response(
    vehicle: AbstractRideVehicle,
    road: Road,
    scenario: Scenario,
    frequencies_hz: Float[ArrayLike, " n_freq"],
    track: str = "both",
    *,
    wheelbase_delay: bool = True,
) -> FrequencyResponse:
    """Frequency response of `vehicle` to a road profile, per unit road height.

    Linearized about the static equilibrium on `road`'s grade (flat tracks) with bilateral
    tires (exact for unilateral tires while in contact: small amplitudes), X left out (driven
    at `scenario.speed`, or held for drive "torque"); the speed sets the wheelbase delay.
    jit-, vmap- and grad-safe.

    **Arguments:**

    - `frequencies_hz` [Hz]: excitation frequencies (speed / road wavelength).
    - `track`: "both", "left", "right" or "anti" (see `track_shares`).
    - `wheelbase_delay`: False to ignore the delay between the axles (for comparison).
    """
    frequencies_hz = jnp.asarray(frequencies_hz, dtype=float)
    grade_only = Road(FlatProfile(), FlatProfile(), road.grade)
    system = linear_ride_system(vehicle, grade_only, scenario)
    q_eq = static_equilibrium(system).q
    lin = linearize(system, q_eq)
    U = road_inputs(vehicle, scenario, frequencies_hz, track, wheelbase_delay=wheelbase_delay)
    Q = linear_response(lin, frequencies_hz, U)
    w = 2 * jnp.pi * frequencies_hz
    S, (Fq, Fqd, Fu, Fud) = _output_matrices(system, q_eq)
    Q = lin.full_deviations(Q)  # a constrained vehicle's eliminated coordinates too
    iw = (1j * w)[:, None]
    tire_load = Q @ Fq.T + iw * (Q @ Fqd.T) + U @ Fu.T + iw * (U @ Fud.T)
    names = lin.all_coordinate_names

    def acceleration(name):
        return None if name not in names else -(w**2) * Q[:, names.index(name)]

    return FrequencyResponse(
        frequencies_hz=frequencies_hz,
        tire_input=U,
        coordinates=Q,
        body_acceleration=acceleration(vehicle.body_heave),
        pitch_acceleration=acceleration("phi"),
        roll_acceleration=acceleration("psi"),
        suspension_travel=Q @ S.T,
        dynamic_tire_load=tire_load,
        coordinate_names=names,
        suspension_names=tuple(vehicle.suspension_names),
        tire_names=tuple(vehicle.tire_names),
    )


def harmonic_steady_state_amplitude(
    ts: Float[ArrayLike, " n_time"],
    y: Float[ArrayLike, " n_time"],
    frequency_hz: float,
) -> complex:
    """Complex amplitude Y of y(t) ≈ Im(Y e^{iωt}) + c, by least squares (a numpy helper).

    Fits y = a sin(ωt) + b cos(ωt) + c and returns a + i b, so that for a road h = A sin(ωt)
    at the body centre, Y / A is the frequency response H. Use samples after the transients.
    """
    ts, y = np.asarray(ts, dtype=float), np.asarray(y, dtype=float)
    w = 2 * np.pi * frequency_hz
    basis = np.stack([np.sin(w * ts), np.cos(w * ts), np.ones_like(ts)], axis=1)
    (a, b, _), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return complex(a, b)
