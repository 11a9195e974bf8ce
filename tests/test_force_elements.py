"""Suspension force elements of the seed-002 car: characteristics, control laws, Lipschitz."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhaul._force.suspension import (
    adaptive_damper_force, damper_control, dry_friction_force, dry_friction_lipschitz,
    progressive_spring_energy, progressive_spring_force, torsional_energy,
)  # fmt: skip

SPRING = dict(k=2.0e4, k3=1.0e6, bump_clearance=0.05, bump_rate=2.0e5,
              rebound_clearance=0.08, rebound_rate=1.0e5)  # fmt: skip


def test_progressive_spring_force_is_the_hand_characteristic():
    s = np.array([-0.12, -0.08, -0.03, 0.0, 0.02, 0.05, 0.07])
    k, k3, sb, kb, sr, kr = (SPRING[n] for n in ("k", "k3", "bump_clearance", "bump_rate",
                                                 "rebound_clearance", "rebound_rate"))  # fmt: skip
    expected = k * s + k3 * s**3 + kb * np.maximum(s - sb, 0) - kr * np.maximum(-s - sr, 0)
    got = jax.vmap(lambda x: progressive_spring_force(x, **SPRING))(jnp.asarray(s))
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-9)  # N: rounding only


def test_bump_stop_engages_past_its_clearance_and_force_stays_continuous():
    f = lambda x: float(progressive_spring_force(x, **SPRING))  # noqa: E731
    sb = SPRING["bump_clearance"]
    eps = 1e-9
    assert f(sb + eps) - f(sb - eps) == pytest.approx(0.0, abs=1e-3)  # continuous force
    stiffness = jax.grad(lambda x: progressive_spring_force(x, **SPRING))
    # the rate steps up by the stop's rate at the clearance
    step = float(stiffness(sb + 1e-6)) - float(stiffness(sb - 1e-6))
    assert step == pytest.approx(SPRING["bump_rate"], rel=1e-3)


def test_no_stops_and_no_progression_is_a_linear_spring():
    s = jnp.linspace(-0.2, 0.2, 9)
    got = jax.vmap(lambda x: progressive_spring_force(x, 3.0e4))(s)
    np.testing.assert_allclose(got, 3.0e4 * s, rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize("law", ["passive", "factory", "skyhook", "groundhook"])
def test_adaptive_damper_always_dissipates(law):
    key = jax.random.PRNGKey(0)
    rate, zb, zw = jax.random.normal(key, (3, 200))
    u = damper_control(law, rate, zb, zw, 0.05)
    assert np.all((u >= 0) & (u <= 1))
    force = adaptive_damper_force(rate, 500.0, 4000.0, u)
    assert np.all(force * rate >= 0)


def test_skyhook_is_hard_when_the_damper_opposes_the_body_and_soft_otherwise():
    width = 0.01
    # body moving up (ż_b = 0.5) while the suspension extends (ṡ = -0.3): the damper force pulls
    # the body down, against its velocity: u -> 1 (hard)
    assert float(damper_control("skyhook", -0.3, 0.5, 0.0, width)) > 0.999
    # body moving up while compressing: the damper would push the body up: u -> 0 (soft)
    assert float(damper_control("skyhook", 0.3, 0.5, 0.0, width)) < 1e-3
    assert float(damper_control("factory", 0.3, 0.0, 0.0, width)) > 0.999
    assert float(damper_control("factory", -0.3, 0.0, 0.0, width)) < 1e-3


def test_unknown_damper_law_is_a_clear_error():
    with pytest.raises(ValueError, match="skyhook"):
        damper_control("semi", 0.1, 0.0, 0.0, 0.01)


@pytest.mark.parametrize("width", [1e-1, 1e-2, 1e-3])
def test_dry_friction_lipschitz_constant_scales_as_one_over_width(width):
    # sampled difference quotients approach P / v_f near zero rate and never exceed it
    P = 300.0
    v = jnp.linspace(-5 * width, 5 * width, 2001)
    quotients = jnp.abs(jnp.diff(dry_friction_force(v, P, width)) / jnp.diff(v))
    bound = dry_friction_lipschitz(P, width)
    assert float(jnp.max(quotients)) <= bound * (1 + 1e-12)
    assert float(jnp.max(quotients)) == pytest.approx(bound, rel=1e-4)
    assert float(dry_friction_force(1.0, P, width)) == pytest.approx(P * np.tanh(1 / width))


def test_torsional_energy_gives_the_torque_by_autodiff():
    torque = jax.grad(lambda a: torsional_energy(a, 8.0e4))(0.01)
    assert float(torque) == pytest.approx(800.0, rel=1e-14)
