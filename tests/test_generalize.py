"""The designer's bound: from N computed designs to the whole box, checked on a dense sample."""

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.stats import qmc

import jaxhaul as jh
from jaxhaul._analysis.generalize import (
    adapt_designs, check_bound, gronwall_factor, metric_bound,
)  # fmt: skip
from jaxhaul._analysis.metrics import ride_metrics

LO, HI = np.array([1000.0, 1.5e4]), np.array([3000.0, 3.0e4])  # c_s [N s/m], k_s [N/m]
SCENARIO = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)


def _metric(name, bump):
    road = jh.make_road(jh.CosineBump(bump, 1.0, 2.0))

    def metric(p):
        car = jh.QuarterCar(c_s=p[0], k_s=p[1])
        return ride_metrics(jh.simulate_ride(car, road, SCENARIO), car)[name]

    return metric


def _designs(n, seed):
    return qmc.scale(qmc.Sobol(2, seed=seed).random(n), LO, HI)


def test_the_bound_holds_on_a_dense_sample_for_a_smooth_metric():
    metric = _metric("body_acc_rms", 0.02)  # a 2 cm bump: the wheel stays on the road
    # 1.5: the designs' largest gradient underestimates the box's (16 designs); the safety
    # factor is part of the statement
    bound = metric_bound(metric, _designs(16, 0), LO, HI, safety=1.5)
    check = check_bound(bound, metric, _designs(64, 1), LO, HI)  # independent points
    assert check["holds"] and bound.consistent, check
    assert bound.lower <= check["values"].min() and check["values"].max() <= bound.upper
    assert 0 < bound.covering_radius < 0.5  # 16 Sobol points in the unit square


def test_the_bound_fails_for_a_metric_that_jumps():
    # lift-off time on a bump that throws the wheel off in part of the box: zero gradient where
    # the wheel stays down, a jump where it starts lifting off; the dense sample shows the bound
    # failing and check_bound reports it
    metric = _metric("liftoff_time", 0.10)
    bound = metric_bound(metric, _designs(16, 0), LO, HI, safety=1.5)
    check = check_bound(bound, metric, _designs(64, 1), LO, HI)
    assert not check["holds"] and check["violations"] > 0 and check["worst_excess"] > 0
    assert not bound.consistent  # the designs already refute the constant (zero gradients)


def test_adaptive_designs_shrink_the_gap():
    metric = _metric("body_acc_rms", 0.02)
    bound, history = adapt_designs(metric, _designs(4, 0), LO, HI, tolerance=0.0, budget=6,
                                   dense=1024, safety=1.5)  # fmt: skip
    assert len(bound.designs) == 10 and history[-1] < 0.7 * history[0]


def test_gronwall_is_vacuous_for_stiff_tires():
    assert gronwall_factor(1.0, 1.0) == pytest.approx(np.e - 1.0, rel=1e-12)
    assert gronwall_factor(5800.0, 1.0) == float("inf")  # L_x of a quarter car's tire: useless
    assert gronwall_factor(5800.0, 1e-3) > 50 * 1e-3  # even over a millisecond: e^5.8 - 1
