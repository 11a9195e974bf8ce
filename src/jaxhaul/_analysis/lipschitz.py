"""Lipschitz constants of the ride normal form x' = F(t, x; p) over a box (analysis.md,
"Generalising from sampled designs").

`L_x = sup ||dF/dx||₂` and `L_p = sup ||dF/dp||₂` over t ∈ [0, duration], x in a state box and p in
a parameter box, with ||·||₂ the induced 2-norm (spectral norm, largest singular value) of the
autodiff Jacobians in SI units (x = (q, q̇) in m, rad, m/s, rad/s; p in the parameters' own SI
units). Three numbers per constant:

- a sampled lower bound: the max of the norm over uniform samples of the box (vmapped `jacfwd`);
- `lower`: that max pushed up by projected gradient ascent (optax adam, clipped to the box) from
  the best samples; every value is the norm at a point of the box, so it stays a lower bound;
- `upper`: an *estimate*, not a proof: the 95 % bootstrap upper confidence limit of the endpoint of
  a generalized-extreme-value (reverse Weibull) fit to block maxima of the sampled norms; None when
  the fit says the tail is unbounded, fails, or falls below `lower`. When dF/dx is the same at
  every sample (F affine in x: bilateral tires, linear springs and dampers) and no parameter
  varies, L_x is that constant matrix's norm, exactly.
"""

import dataclasses
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import optax

from .._compile import jit
from .._simulate.ride import initial_state, ride_field, ride_system
from .._simulate.settings import Scenario

NORM = "2"
DEFAULT_POSITION_HALF_WIDTH = 0.05  # [m or rad] around the static equilibrium
DEFAULT_RATE_HALF_WIDTH = 1.0  # [m/s or rad/s] around the equilibrium rates

# Force elements -> the parameters that switch them off when zeroed, per model (for `terms`).
ELEMENTS = {
    "QuarterCar": {
        "suspension spring": ("k_s",), "suspension damper": ("c_s",),
        "tire spring": ("k_t",), "tire damper": ("c_t",),
    },
    "QuarterBench": {
        "suspension spring": ("k_s", "k_s3"), "bump stops": ("bump_rate", "rebound_rate"),
        "suspension damper": ("c_s", "c_max"), "suspension friction": ("friction",),
        "tire spring": ("k_t",), "tire damper": ("c_t",),
    },
    "PlanarDumpTruck": {
        "suspension springs": ("c_s1", "c_s2"), "suspension dampers": ("mu_s1", "mu_s2"),
        "tire springs": ("c_w1", "c_w2"), "tire dampers": ("mu_w1", "mu_w2"),
        "rolling resistance and drag": ("f_k1", "f_k2", "drag_area"),
    },
}  # fmt: skip
ELEMENTS["SpatialDumpTruck"] = ELEMENTS["PlanarDumpTruck"]
KINEMATIC_TERM = "kinematics and inertia"  # dF/dx with every element off: the q' = q̇ block, ...


@dataclasses.dataclass
class LipschitzResult:
    """Lipschitz constants of the normal form over a box (see the module docstring).

    **Attributes:**

    - `state`, `parameters`: {"lower", "upper", "sampled", "method", "argmax"}; `upper` None
      when no upper estimate is claimed.
    - `terms`: force element -> its share of ||dF/dx|| at the maximiser (shares sum to 1).
    - `state_box`: state name -> {"lo", "hi", "default"}; `param_box`: parameter -> [lo, hi].
    - `samples`, `notes`; `sampled_norms` (samples, 2): ||dF/dx|| and ||dF/dp|| at each sample
      (not in `report()`; the histogram of `jaxhaul lipschitz --plot`).
    """

    state: dict
    parameters: dict
    terms: dict
    state_box: dict
    param_box: dict
    samples: int
    duration: float
    notes: list
    sampled_norms: np.ndarray | None = None

    def report(self) -> dict:
        return {
            "norm": NORM,
            "units": "SI: x = (q, q̇) in m, rad, m/s, rad/s; p in each parameter's SI unit",
            "state": self.state, "parameters": self.parameters, "terms": self.terms,
            "state_box": self.state_box, "param_box": self.param_box,
            "time_box": [0.0, self.duration], "samples": self.samples, "notes": self.notes,
        }  # fmt: skip


def state_names(vehicle, road, scenario: Scenario) -> tuple[str, ...]:
    """Names of x = (q, q̇) of `ride_system`'s normal form: coordinates, then `<name>_dot`."""
    names = ride_system(vehicle, road, scenario).coordinate_names
    return tuple(names) + tuple(f"{n}_dot" for n in names)


def default_state_box(vehicle, road, scenario, state_box=None):
    """The box as {name: (lo, hi, is_default)}: listed entries kept, unlisted ones a default box
    around the static equilibrium (positions ± 0.05 m or rad, rates ± 1 m/s or rad/s)."""
    state_box = dict(state_box or {})
    names = state_names(vehicle, road, scenario)
    x_eq, _ = initial_state(vehicle, road, scenario, throw=False)
    x_eq = np.asarray(x_eq)
    n = len(names) // 2
    out = {}
    for i, name in enumerate(names):
        if name in state_box:
            lo, hi = state_box[name]
            out[name] = (float(lo), float(hi), False)
        else:
            half = DEFAULT_POSITION_HALF_WIDTH if i < n else DEFAULT_RATE_HALF_WIDTH
            out[name] = (float(x_eq[i] - half), float(x_eq[i] + half), True)
    return out


def make_rhs(vehicle, road, scenario, param_names):
    """F(t, x, p) of the ride system, p the values of `param_names` (a vector)."""

    def rhs(t, x, p):
        v = dataclasses.replace(vehicle, **{k: p[i] for i, k in enumerate(param_names)})
        return ride_field(ride_system(v, road, scenario), v, check=False)(t, x)

    return rhs


def _spectral(j):
    if j.shape[1] == 0:
        return jnp.zeros((), j.dtype)
    return jnp.linalg.svd(j, compute_uv=False)[0]


def _evt_upper(values, lower, *, confidence, bootstrap, rng):
    """(upper or None, note): the GEV endpoint's bootstrap upper confidence limit."""
    from scipy import stats

    n = len(values)
    n_blocks = min(50, n // 20)
    if n_blocks < 10:
        return None, f"{n} samples: too few for an extreme-value fit (needs >= 200)"
    size = n // n_blocks
    maxima = values[: n_blocks * size].reshape(n_blocks, size).max(axis=1)
    spread = maxima.max() - maxima.min()
    if spread <= 1e-12 * abs(maxima.max()):
        return None, "block maxima all equal: no extreme-value fit"
    scale0 = maxima.std()

    def endpoint(m):
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            c, loc, scale = stats.genextreme.fit(m, 0.5, loc=m.mean(),
                                                 scale=max(m.std(), scale0 * 1e-3))
        # scipy's shape c = -ξ: c > 0 is the reverse-Weibull domain with endpoint loc + scale / c
        return (loc + scale / c) if (c > 0 and np.isfinite(loc + scale / c)) else np.inf, c

    point, c = endpoint(maxima)
    if not np.isfinite(point):
        return None, (f"extreme-value fit to {n_blocks} block maxima of {size} samples has shape "
                      f"ξ = {-c:.3g} >= 0 (tail not bounded): no upper estimate")  # fmt: skip
    ends = np.array([endpoint(rng.choice(maxima, n_blocks))[0] for _ in range(bootstrap)])
    with np.errstate(all="ignore"):
        upper = float(np.quantile(ends, confidence))
    if not np.isfinite(upper):
        return None, (f"extreme-value fit: the endpoint's {100 * confidence:g} % bootstrap limit "
                      f"is unbounded ({np.mean(~np.isfinite(ends)):.0%} of {bootstrap} refits "
                      f"have ξ >= 0): no upper estimate")  # fmt: skip
    if upper < lower:
        return None, (f"extreme-value endpoint {upper:.6g} is below the ascent's lower bound "
                      f"{lower:.6g}: the samples miss the tail; no upper estimate")  # fmt: skip
    return upper, (f"upper: {100 * confidence:g} % bootstrap ({bootstrap} refits) upper limit of "
                   f"the endpoint of a GEV fit (ξ = {-c:.3g} < 0) to {n_blocks} block maxima of "
                   f"{size} samples; point endpoint {point:.6g}; an estimate, not a bound")


def _terms(vehicle, road, scenario, param_names, t, x, p):
    """Share of each force element in dF/dx at (t, x, p); see `lipschitz_constants`."""
    # a user's vehicle may declare its own map: force_elements = {"seat spring": ("k_p",), ...}
    elements = ELEMENTS.get(type(vehicle).__name__) or getattr(vehicle, "force_elements", None)
    if elements is None:
        return {}, [f"no force-element map for {type(vehicle).__name__}: terms not attributed "
                    f"(give the class a force_elements = {{element: (parameter, ...)}} ClassVar)"]
    v = dataclasses.replace(vehicle, **{k: p[i] for i, k in enumerate(param_names)})
    present = {e: ks for e, ks in elements.items() if any(hasattr(v, k) for k in ks)}

    def jac_norm(off):
        w = dataclasses.replace(v, **{k: jnp.zeros(()) for k in off if hasattr(v, k)})
        f = ride_field(ride_system(w, road, scenario), w, check=False)
        return jax.jacfwd(lambda xx: f(t, xx))(x)

    all_off = [k for ks in present.values() for k in ks]
    j0 = jac_norm(all_off)
    norms = {KINEMATIC_TERM: float(_spectral(j0))}
    for e, ks in present.items():
        only = [k for k in all_off if k not in ks]
        norms[e] = float(_spectral(jac_norm(only) - j0))
    total = sum(norms.values())
    return {e: val / total for e, val in norms.items()}, []


def lipschitz_constants(
    vehicle, road, scenario: Scenario, state_box=None, param_box=None, *, samples: int = 2048,
    key=None, ascent_steps: int = 200, starts: int = 8, learning_rate: float = 0.01,
    confidence: float = 0.95, bootstrap: int = 200,
) -> LipschitzResult:  # fmt: skip
    """Lipschitz constants of the ride normal form over a box of t, x and p.

    **Arguments:**

    - `state_box`: state name (a coordinate, or `<name>_dot`) -> (lo, hi); unlisted states get
      the default box around the static equilibrium (`default_state_box`).
    - `param_box`: vehicle parameter -> (lo, hi); the others stay at the vehicle's values.
    - `samples`: uniform samples of the box (t ∈ [0, scenario.duration], x, p).
    - `key`: a `jax.random` key (default PRNGKey(0)); `ascent_steps`, `starts`, `learning_rate`:
      projected adam on the norm (step size cosine-decayed to 1e-3 of `learning_rate`), in box
      coordinates scaled to [0, 1], from the `starts` best samples and `starts` samples with
      every rate at rest (0 clipped into the box); `confidence`, `bootstrap`:
      the extreme-value upper estimate.

    **Terms:** at the maximiser of ||dF/dx||, J_0 = dF/dx with every force element switched off
    (its stiffness, damping or friction parameters zeroed: the q' = q̇ block and what inertia and
    gravity give), and for each element e, J_e − J_0 with only e on. Shares are the spectral norms
    of J_0 and of each J_e − J_0 over their sum (they sum to 1; an attribution, not a
    decomposition: for a nonlinear F the J_e − J_0 need not add up to dF/dx).
    """
    key = jax.random.PRNGKey(0) if key is None else key
    param_box = dict(param_box or {})
    box = default_state_box(vehicle, road, scenario, state_box)
    pnames = tuple(param_box)
    nx = len(box)
    lo = np.array([0.0] + [b[0] for b in box.values()] + [param_box[k][0] for k in pnames])
    hi = np.array([scenario.duration] + [b[1] for b in box.values()]
                  + [param_box[k][1] for k in pnames])  # fmt: skip
    lo_j, width = jnp.asarray(lo), jnp.asarray(hi - lo)
    rhs = make_rhs(vehicle, road, scenario, pnames)

    def split(u):
        z = lo_j + width * u
        return z[0], z[1 : 1 + nx], z[1 + nx :]

    def norms(u):
        t, x, p = split(u)
        jx = jax.jacfwd(rhs, argnums=1)(t, x, p)
        jp = jax.jacfwd(rhs, argnums=2)(t, x, p)
        return jnp.stack([_spectral(jx), _spectral(jp)]), jx

    u = jax.random.uniform(key, (samples, len(lo)), dtype=lo_j.dtype)
    rates = slice(1 + nx // 2, 1 + nx)  # the q̇ block of (t, x, p)
    at_rest = np.array(u)
    at_rest[:, rates] = np.clip((0.0 - lo[rates]) / (hi[rates] - lo[rates]), 0.0, 1.0)
    vals, jxs = jit(jax.vmap(norms))(u)
    vals, jxs = np.asarray(vals), np.asarray(jxs)
    notes = []
    if not np.all(np.isfinite(vals)):
        bad = int(np.sum(~np.all(np.isfinite(vals), axis=1)))
        notes.append(f"{bad} of {samples} samples gave a non-finite Jacobian norm; ignored")
        vals = np.where(np.isfinite(vals), vals, -np.inf)
    constant_x = bool(np.max(np.abs(jxs - jxs[0])) <= 1e-12 * np.max(np.abs(jxs[0])))

    def ascend(which, starts_u):
        opt = optax.adam(optax.cosine_decay_schedule(learning_rate, ascent_steps, alpha=1e-3))

        def loss(u):
            return -jnp.log(norms(u)[0][which])

        def step(carry, _):
            u, state, best, best_u = carry
            value, g = jax.value_and_grad(loss)(u)
            better = -value > best
            best, best_u = jnp.where(better, -value, best), jnp.where(better, u, best_u)
            g = jnp.where(jnp.isfinite(g), g, 0.0)
            updates, state = opt.update(g, state)
            u = jnp.clip(optax.apply_updates(u, updates), 0.0, 1.0)
            return (u, state, best, best_u), None

        def run(u0):
            init = (u0, opt.init(u0), -jnp.inf, u0)
            (u, _, best, best_u), _ = jax.lax.scan(step, init, None, length=ascent_steps)
            final = norms(u)[0][which]
            return jnp.where(final > best, final, best), jnp.where(final > best, u, best_u)

        best, best_u = jit(jax.vmap(run))(starts_u)
        i = int(jnp.argmax(best))
        return float(best[i]), np.asarray(best_u[i])

    rng = np.random.default_rng(int(jax.random.randint(key, (), 0, 2**31 - 1)))
    results = []
    for which, label in ((0, "state"), (1, "parameters")):
        v = vals[:, which]
        sampled = float(np.max(v))
        i_best = int(np.argmax(v))
        if which == 1 and not pnames:
            results.append({"lower": 0.0, "upper": 0.0, "sampled": 0.0, "method": "no "
                            "param_box: no parameter varies", "argmax": None})  # fmt: skip
            continue
        order = np.argsort(v)[::-1][:starts]
        lower, u_best = sampled, u[i_best]
        if ascent_steps > 0:
            # the best samples, and as many more with every rate at rest: smoothed dry friction
            # and damper switches peak in a layer |ṡ| ≲ width around zero rate that uniform
            # samples of a wide rate box almost never hit (docs/lipschitz_failures.md)
            asc, asc_u = ascend(which, np.concatenate([u[order], at_rest[:starts]]))
            if asc > lower:
                lower, u_best = asc, asc_u
        t, x, p = (np.asarray(a) for a in split(jnp.asarray(u_best)))
        argmax = {"t": float(t), **{n: float(x[k]) for k, n in enumerate(box)},
                  **{n: float(p[k]) for k, n in enumerate(pnames)}}  # fmt: skip
        if which == 0 and constant_x and not pnames:
            upper, method = lower, ("exact: dF/dx is the same matrix at every sample (F affine "
                                    "in x over the box, e.g. bilateral tires and linear springs "
                                    "and dampers); L_x is its spectral norm")  # fmt: skip
        else:
            upper, method = _evt_upper(v, lower, confidence=confidence, bootstrap=bootstrap,
                                       rng=rng)  # fmt: skip
            if which == 0 and constant_x:
                method = ("dF/dx is the same at every state sample for given p (F affine in x); "
                          "it varies with p only. " + method)  # fmt: skip
        results.append({"lower": lower, "upper": upper, "sampled": sampled, "method": method,
                         "argmax": argmax})  # fmt: skip
        if lower > sampled:
            notes.append(f"{label}: gradient ascent raised the sampled max {sampled:.6g} to "
                         f"{lower:.6g}")  # fmt: skip
    state_res, param_res = results
    t_s = state_res["argmax"]["t"]
    x_s = jnp.asarray([state_res["argmax"][n] for n in box])
    p_s = jnp.asarray([state_res["argmax"][n] for n in pnames])
    terms, term_notes = _terms(vehicle, road, scenario, pnames, t_s, x_s, p_s)
    notes += term_notes
    defaults = [n for n, b in box.items() if b[2]]
    if defaults:
        notes.append(f"default state box around the static equilibrium (positions ± "
                     f"{DEFAULT_POSITION_HALF_WIDTH:g} m or rad, rates ± "
                     f"{DEFAULT_RATE_HALF_WIDTH:g} m/s or rad/s) for: {', '.join(defaults)}")
    return LipschitzResult(
        state=state_res, parameters=param_res, terms=terms,
        state_box={n: {"lo": b[0], "hi": b[1], "default": b[2]} for n, b in box.items()},
        param_box={k: [float(a), float(b)] for k, (a, b) in param_box.items()},
        samples=samples, duration=float(scenario.duration), notes=notes, sampled_norms=vals,
    )  # fmt: skip
