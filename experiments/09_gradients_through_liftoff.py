"""Gradients of ride metrics through a wheel's lift-off, with and without contact events.

A quarter car (c_t = 0) over a 0.12 m x 1 m cosine bump at 10 m/s leaves the road. For
`body_acc_rms`, `energy_dissipated` and `suspension_travel_max`, `jax.jacrev` with respect to
k_s, c_s and m_u is compared with central differences at 1e-4 and 1e-3 of each parameter, with
the default settings (contact events on) and with `contact_events=False`, at rtol 1e-10.

    python experiments/09_gradients_through_liftoff.py [--out DIR]

Prints the relative errors (the table in docs/bench.md) and writes them to DIR/gradients.md.
"""

import argparse
import dataclasses
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import jaxhaul as jh

ROAD = jh.make_road(jh.CosineBump(0.12, 1.0, 2.0))
SCENARIO = jh.Scenario(speed=10.0, duration=1.5, save_every=0.005)
METRICS = ("body_acc_rms", "energy_dissipated", "suspension_travel_max")
PARAMS = ("k_s", "c_s", "m_u")


def errors(contact_events):
    """{(metric, param): (|AD / FD(1e-4) - 1|, |FD(1e-4) / FD(1e-3) - 1|)}."""
    settings = jh.SolverSettings(rtol=1e-10, atol=1e-12, contact_events=contact_events)
    base = jh.QuarterCar()

    def outputs(p):
        car = dataclasses.replace(base, **p)
        metrics = jh.ride_metrics(jh.simulate_ride(car, ROAD, SCENARIO, settings), car)
        return jnp.stack([metrics[m] for m in METRICS])

    at = {k: jnp.asarray(float(getattr(base, k))) for k in PARAMS}
    jac = eqx.filter_jit(jax.jacrev(outputs))(at)
    forward = eqx.filter_jit(outputs)
    table = {}
    for k in PARAMS:
        fd = []
        for rel in (1e-4, 1e-3):
            h = float(at[k]) * rel
            up, down = dict(at, **{k: at[k] + h}), dict(at, **{k: at[k] - h})
            fd.append((np.asarray(forward(up)) - np.asarray(forward(down))) / (2 * h))
        ad = np.asarray(jac[k])
        for i, m in enumerate(METRICS):
            table[m, k] = (abs(ad[i] / fd[0][i] - 1), abs(fd[0][i] / fd[1][i] - 1))
    return table


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out"))
    args = parser.parse_args(argv)
    lines = ["| metric, contact events | " + " | ".join(f"d/d{k}" for k in PARAMS) + " |",
             "|---|" + "---|" * len(PARAMS)]  # fmt: skip
    for label, events in (("default (on)", None), ("false", False)):
        table = errors(events)
        for m in METRICS:
            cells = " | ".join(f"{table[m, k][0]:.1e} (FD h/10h {table[m, k][1]:.0e})" for k in PARAMS)
            lines.append(f"| `{m}`, {label} | {cells} |")
    text = "\n".join(lines)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "gradients.md").write_text(text + "\n")


if __name__ == "__main__":
    main()
