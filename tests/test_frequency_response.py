"""Frequency response against long simulations on harmonic roads and hand-written matrices.

Simulation checks: a harmonic road h(x) = A sin(2π x / λ) passed at speed v puts h = A sin(ωt),
ω = 2π v / λ, at the body centre; the steady-state response is A |H| sin(ωt + arg H). The tires
are bilateral and the kinematics small-angle, so the simulated system is exactly linear and A
only scales it. `harmonic_steady_state_amplitude` fits H over the last seconds, after the
transients from the static start have decayed below 1e-5 of the response (durations from the
slowest decay rate ζω of each test vehicle, stated below), and the integration is tight
(rtol 1e-10): the fit then matches the FRF to ~1e-5, and 1e-4 relative is the tolerance. A
wrong delay sign, a missing C_u or a wrong track share changes H by 1e-2 or more.

The trucks in the simulation checks have three times the default suspension damping, so
that their slowest mode (body bounce, ζω = 0.40 1/s at the defaults) decays at 1.26 1/s and
11 s runs suffice; the defaults' FRF is checked against hand-written matrices instead.
"""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxhaul as jh
from jaxhaul._analysis.frequency_response import (
    frequency_response,
    harmonic_steady_state_amplitude,
)

from .test_modes import hand_planar, hand_spatial

AMPLITUDE = 1e-3  # [m]: any value gives the same H (the bilateral small-angle model is linear)
SPEED = 10.0  # [m/s]
FLAT = jh.make_road(jh.FlatProfile())
SETTINGS = jh.SolverSettings(rtol=1e-10, atol=1e-12)
RTOL_SIM = 1e-4


def _damped_truck(cls):
    base = cls()
    return dataclasses.replace(
        base, mu_s1=3 * base.mu_s1, mu_s2=3 * base.mu_s2, tire_contact="bilateral"
    )


def _simulate(vehicle, freqs, duration, track="both"):
    """One vmapped run per frequency on a harmonic road of wavelength v / f."""
    roads = [jh.make_road(jh.Harmonic(AMPLITUDE, SPEED / f), track=track) for f in freqs]
    roads = jax.tree.map(lambda *x: jnp.stack(x), *roads)
    scenario = jh.Scenario(speed=SPEED, duration=duration, save_every=0.005)
    run = eqx.filter_vmap(lambda r: jh.simulate_ride(vehicle, r, scenario, SETTINGS, throw=False))
    solution = run(roads)
    assert np.all(np.asarray(solution.status) == 0)
    return solution


def _fit(solution, k, series, f, fit_from):
    ts = np.asarray(solution.ts[k])
    keep = ts >= fit_from
    y = np.asarray(series)[keep]
    return harmonic_steady_state_amplitude(ts[keep], y, f) / AMPLITUDE


def _check(solution, response, vehicle, freqs, fit_from):
    iz = vehicle.coordinate_names.index(vehicle.body_heave)
    for k, f in enumerate(freqs):
        outputs = [(solution.qdd[k, :, iz], response.body_acceleration[k])]
        if response.pitch_acceleration is not None:
            i = vehicle.coordinate_names.index("phi")
            outputs.append((solution.qdd[k, :, i], response.pitch_acceleration[k]))
        if response.roll_acceleration is not None:
            i = vehicle.coordinate_names.index("psi")
            outputs.append((solution.qdd[k, :, i], response.roll_acceleration[k]))
        for j in range(len(vehicle.suspension_names)):
            outputs.append((solution.suspension_compression[k, :, j],
                            response.suspension_travel[k, j]))  # fmt: skip
        for j in range(len(vehicle.tire_names)):
            outputs.append((solution.tire_force[k, :, j], response.dynamic_tire_load[k, j]))
        for series, H in outputs:
            fitted = _fit(solution, k, series, f, fit_from)
            assert abs(fitted - complex(H)) <= RTOL_SIM * abs(H), (f, fitted, complex(H))


def test_quarter_car_frf_matches_simulation():
    # body ζω = 2.1 1/s, wheel hop ζω = 19 1/s: transients below 1e-5 after 5 s
    car = jh.QuarterCar(c_t=300.0, tire_contact="bilateral")
    freqs = np.array([1.0, 4.0, 11.0])
    scenario = jh.Scenario(speed=SPEED)
    response = frequency_response(car, FLAT, scenario, jnp.asarray(freqs))
    assert response.pitch_acceleration is None and response.roll_acceleration is None
    _check(_simulate(car, freqs, 7.0), response, car, freqs, fit_from=5.0)


def test_planar_truck_frf_with_wheelbase_delay_matches_simulation():
    truck = _damped_truck(jh.PlanarDumpTruck)
    freqs = np.array([0.8, 2.0, 6.0])
    scenario = jh.Scenario(speed=SPEED)
    response = frequency_response(truck, FLAT, scenario, jnp.asarray(freqs))
    no_delay = frequency_response(truck, FLAT, scenario, jnp.asarray(freqs),
                                  wheelbase_delay=False)  # fmt: skip
    # the delay a / v, b / v (0.2 s, 0.25 s) shifts the rear input by 0.9 of a period at 2 Hz
    for H, H0 in [(response.body_acceleration, no_delay.body_acceleration),
                  (response.pitch_acceleration, no_delay.pitch_acceleration)]:  # fmt: skip
        assert np.all(np.abs(np.asarray(H) - np.asarray(H0)) > 0.1 * np.abs(np.asarray(H)))
    solution = _simulate(truck, freqs, 11.0)
    _check(solution, response, truck, freqs, fit_from=9.0)  # ζω ≥ 1.26 1/s: e^-11 ~ 2e-5
    iz = truck.coordinate_names.index("Z")
    for k, f in enumerate(freqs):
        fitted = _fit(solution, k, solution.qdd[k, :, iz], f, 9.0)
        assert abs(fitted - complex(no_delay.body_acceleration[k])) > 0.1 * abs(fitted)


def test_spatial_truck_left_track_frf_matches_simulation():
    truck = _damped_truck(jh.SpatialDumpTruck)
    freqs = np.array([1.4, 5.0])
    scenario = jh.Scenario(speed=SPEED)
    response = frequency_response(truck, FLAT, scenario, jnp.asarray(freqs), track="left")
    roll = np.abs(np.asarray(response.roll_acceleration))
    assert np.all(roll > 0.1 * np.abs(np.asarray(response.pitch_acceleration)))
    # slowest decay: body bounce ζω = 1.26 1/s, as the planar truck's
    _check(_simulate(truck, freqs, 11.0, track="left"), response, truck, freqs, fit_from=9.0)


def _hand_response(hand, vehicle, freqs, shares):
    """H from hand-written matrices: body heave row 0, tires at offsets (a, −b)."""
    M, C, K, K_u, C_u = hand(vehicle)
    w = 2 * np.pi * freqs
    offsets = np.asarray(vehicle.contact_offsets())
    out = []
    for wk in w:
        U = shares * np.exp(1j * wk * offsets / SPEED)
        Q = np.linalg.solve(K - wk**2 * M + 1j * wk * C, (K_u + 1j * wk * C_u) @ U)
        out.append(Q)
    return w, np.array(out)


# the frequencies of the hand-matrix checks; the superposition check uses them too, so that it
# reuses their compiled programs (one per vehicle, track and number of frequencies)
HAND_FREQS = np.array([0.5, 0.72, 1.14, 3.0, 5.75, 12.0])


@pytest.mark.parametrize("track", ["both", "left", "anti"])
def test_default_truck_frf_matches_hand_written_matrices(track):
    freqs = HAND_FREQS
    scenario = jh.Scenario(speed=SPEED)
    cases = [(jh.PlanarDumpTruck(), hand_planar, np.full(2, {"both": 1.0, "left": 0.5,
                                                            "anti": 0.0}[track])),
             (jh.SpatialDumpTruck(), hand_spatial, {"both": np.ones(4),
                                                    "left": np.array([1.0, 0, 1, 0]),
                                                    "anti": np.array([1.0, -1, 1, -1])}[track])]
    for vehicle, hand, shares in cases:  # fmt: skip
        response = frequency_response(vehicle, FLAT, scenario, jnp.asarray(freqs), track=track)
        w, Q = _hand_response(hand, vehicle, freqs, shares)
        np.testing.assert_allclose(response.tire_input, np.exp(
            1j * w[:, None] * np.asarray(vehicle.contact_offsets()) / SPEED) * shares,
            rtol=1e-14, atol=1e-14)  # fmt: skip
        # linear solves of matrices equal to rounding; near resonance the condition number
        # is ~1e2-1e3, so rounding stays below 1e-12 of the norm
        scale = np.abs(Q).max()
        np.testing.assert_allclose(response.coordinates, Q, rtol=0, atol=1e-10 * scale)
        acc = -(w**2) * Q[:, 0]
        np.testing.assert_allclose(response.body_acceleration, acc, rtol=0,
                                   atol=1e-10 * scale * w.max() ** 2)  # fmt: skip
    if track == "anti":  # the symmetric truck's bounce and pitch see no antisymmetric input
        assert np.abs(np.asarray(response.body_acceleration)).max() < 1e-9 * np.abs(
            np.asarray(response.roll_acceleration)).max()  # fmt: skip


def test_left_track_is_half_both_plus_half_anti():
    truck = jh.SpatialDumpTruck()
    freqs = jnp.asarray(HAND_FREQS)
    scenario = jh.Scenario(speed=SPEED)
    left, both, anti = (frequency_response(truck, FLAT, scenario, freqs, track=t)
                        for t in ("left", "both", "anti"))  # fmt: skip
    for field in ("coordinates", "suspension_travel", "dynamic_tire_load"):
        expected = 0.5 * (np.asarray(getattr(both, field)) + np.asarray(getattr(anti, field)))
        # linearity: the three solves share K - w^2 M + i w C and differ in the right-hand side
        # only, so the superposition is exact up to the solves' rounding, eps x cond (~1e2-1e3
        # near resonance, as above) ~ 2e-13 of the largest entry: 1e-12
        np.testing.assert_allclose(getattr(left, field), expected, rtol=0,
                                   atol=1e-12 * np.abs(expected).max())  # fmt: skip


def test_harmonic_fit_recovers_amplitude_and_phase():
    ts = np.linspace(0.0, 3.0, 601)
    H = 0.7 * np.exp(0.4j)
    y = 0.7 * np.sin(2 * np.pi * 1.3 * ts + 0.4) + 0.2
    # exact data: least squares recovers H to rounding
    np.testing.assert_allclose(harmonic_steady_state_amplitude(ts, y, 1.3), H, rtol=1e-12)
