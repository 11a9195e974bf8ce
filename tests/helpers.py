"""Shared test helpers: finite differences, model tables, vehicle variants."""

import dataclasses

import jaxhaul as jh

ALL_VEHICLES = (jh.QuarterCar, jh.PlanarDumpTruck, jh.SpatialDumpTruck)


def finite_difference_grad(f, x: float, h: float) -> float:
    """Central difference (f(x + h) - f(x - h)) / 2h."""
    return (f(x + h) - f(x - h)) / (2 * h)


def flat_road():
    return jh.make_road(jh.FlatProfile())


def undamped(vehicle):
    """The same vehicle with every damping coefficient set to zero."""
    names = [n for n in ("c_s", "c_t", "mu_s1", "mu_s2", "mu_w1", "mu_w2") if hasattr(vehicle, n)]
    return dataclasses.replace(vehicle, **{n: 0.0 for n in names})
