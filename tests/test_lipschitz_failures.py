"""Dry friction breaks the Lipschitz constant, not dissipativity (docs/lipschitz_failures.md)."""

import jax
import jax.numpy as jnp
import numpy as np

import jaxhaul as jh
from jaxhaul._analysis.lipschitz import make_rhs


def _sqrtm(a):
    e, v = np.linalg.eigh(a)
    return v @ np.diag(np.sqrt(e)) @ v.T


def test_friction_is_dissipative_in_the_energy_norm_at_any_width():
    """||dF/dx||₂ grows as 1/v_f, but the logarithmic norm of dF/dx in the energy norm
    ||x||² = qᵀKq + q̇ᵀMq̇ stays at 0: the smoothed sign is monotone, so the one-sided constant
    (what a Gronwall bound in that norm uses) does not depend on the width."""
    bench = jh.QuarterBench(friction=200.0, tire_contact="bilateral")
    road, scenario = jh.make_road(jh.FlatProfile()), jh.Scenario(duration=1.0)
    k_s, k_t, m_s, m_u = 2.0e4, 2.0e5, 300.0, 40.0  # QuarterBench defaults
    K = np.array([[k_s, -k_s], [-k_s, k_s + k_t]])
    w_mat = np.block([[_sqrtm(K), np.zeros((2, 2))],
                      [np.zeros((2, 2)), np.diag(np.sqrt([m_s, m_u]))]])  # fmt: skip
    W, W_inv = jnp.asarray(w_mat), jnp.asarray(np.linalg.inv(w_mat))
    rhs = make_rhs(bench, road, scenario, ("friction_width",))
    u = jax.random.uniform(jax.random.PRNGKey(0), (256, 4), minval=-1.0, maxval=1.0)

    @jax.jit
    def norms(w):
        # positions ± 5 cm (dF/dx does not depend on them here: linear springs, bilateral tire),
        # rates in the friction layer |ż| ≤ v_f
        xs = jnp.concatenate([0.05 * u[:, :2], w * u[:, 2:]], axis=1)

        def one(x):
            j = jax.jacfwd(rhs, argnums=1)(0.0, x, w[None])
            a = W @ j @ W_inv
            sym = jnp.linalg.eigvalsh(0.5 * (a + a.T))
            return jnp.linalg.norm(j, 2), sym[-1], sym[0]

        lx, top, bottom = jax.vmap(one)(xs)
        return jnp.max(lx), jnp.max(top), jnp.min(bottom)

    (l_wide, top_wide, _), (l_narrow, top_narrow, bottom) = norms(1e-2), norms(1e-4)
    # measured 5575 -> 71600 1/s (12.8x): friction dominates at 1e-4 m/s
    assert l_narrow > 10.0 * l_wide
    # 0 up to rounding: measured |top| <= 3e-16 of ||dF/dx||; 1e-12 leaves a wide margin, while a
    # friction or damper of the wrong sign would give +P/(m v_f) ~ 1e4 1/s here
    for lx, top in ((l_wide, top_wide), (l_narrow, top_narrow)):
        assert top <= 1e-12 * lx
    # and the friction is in the symmetric part: -(P/v_f)(1/m_s + 1/m_u) sech²(ṡ/v_f) at ṡ ≈ 0
    # (-5.7e4 1/s; the samples reach sech² > 0.9, the bound asks for 0.5)
    assert bottom < -0.5 * (200.0 / 1e-4) * (1.0 / m_s + 1.0 / m_u)


def test_the_ascent_finds_the_friction_peak_in_the_default_box():
    """Uniform samples of the default ±1 m/s rate box almost never land in the friction layer
    |ṡ| ≲ v_f = 1e-4 m/s, where ||dF/dx|| peaks at ≈ P/(m_eff v_f); the ascent's starts at rest
    must find it. Without them the lower bound stays at the tire's 5.5e3 1/s (measured)."""
    bench = jh.QuarterBench(friction=200.0, friction_width=1e-4, tire_contact="bilateral")
    road, scenario = jh.make_road(jh.FlatProfile()), jh.Scenario(duration=1.0)
    m_eff = 1.0 / (np.sqrt(2.0) * np.linalg.norm([1.0 / 300.0, 1.0 / 40.0]))  # 28.0 kg
    peak = 200.0 / (m_eff * 1e-4)  # 7.13e4 1/s, the friction block's norm at ṡ = 0
    result = jh.lipschitz_constants(bench, road, scenario, samples=64, ascent_steps=20,
                                    bootstrap=10, key=jax.random.PRNGKey(1))  # fmt: skip
    # the tire's k_t/m_u = 5e3 and the springs add a few % on top of the friction block
    assert 0.95 * peak < result.state["lower"] < 1.1 * peak, result.state
