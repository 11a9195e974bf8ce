"""Shared test helpers: comparisons with stated tolerances, finite differences, model tables."""

import dataclasses

import jax
import numpy as np

import jaxhaul as jh

ALL_VEHICLES = (jh.QuarterCar, jh.PlanarDumpTruck, jh.SpatialDumpTruck)


def tree_allclose(x, y, *, rtol, atol) -> bool:
    leaves_x, tree_x = jax.tree_util.tree_flatten(x)
    leaves_y, tree_y = jax.tree_util.tree_flatten(y)
    return tree_x == tree_y and all(
        np.allclose(np.asarray(a), np.asarray(b), rtol=rtol, atol=atol)
        for a, b in zip(leaves_x, leaves_y)
    )


def rel_err(a, b) -> float:
    """||a - b|| / ||b|| (2-norm over all entries)."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def finite_difference_grad(f, x: float, h: float) -> float:
    """Central difference (f(x + h) - f(x - h)) / 2h."""
    return (f(x + h) - f(x - h)) / (2 * h)


def flat_road():
    return jh.make_road(jh.FlatProfile())


def undamped(vehicle):
    """The same vehicle with every damping coefficient set to zero."""
    names = [n for n in ("c_s", "c_t", "mu_s1", "mu_s2", "mu_w1", "mu_w2") if hasattr(vehicle, n)]
    return dataclasses.replace(vehicle, **{n: 0.0 for n in names})
