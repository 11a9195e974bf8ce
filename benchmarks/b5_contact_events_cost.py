"""What contact events cost: a B1-like ride sweep whose wheels lift off, through the public path.

256 quarter-car designs (k_s, c_s drawn uniformly from [1.5e4, 3e4] N/m x [800, 3000] N s/m)
over a 0.12 m x 1 m cosine bump at 10 m/s, 1.5 s saved every 5 ms, default tolerances, run by
`jh.sweep_designs` with the default settings (contact events on) and with `contact_events =
false`, three times each in one process (the first includes compilation).

    python benchmarks/b5_contact_events_cost.py
"""
import time

import numpy as np
import jaxhaul as jh
base = {"vehicle": {"model": "quarter-car"},
        "road": {"type": "bump", "height": 0.12, "length": 1.0, "position": 2.0},
        "scenario": {"speed": 10.0, "duration": 1.5, "save_every": 0.005}}
rng = np.random.default_rng(0)
n = 256
designs = {"k_s": rng.uniform(1.5e4, 3e4, n), "c_s": rng.uniform(800, 3000, n)}
for events in (False, None):
    raw = dict(base, solver={} if events is None else {"contact_events": False})
    cfg = jh.parse_config(raw)
    for rep in range(3):
        t = time.perf_counter()
        ds = jh.sweep_designs(cfg, designs, progress=False)
        dt = time.perf_counter() - t
        print(f"contact_events={events}: run {rep} {dt:6.2f} s ({dt / n * 1e3:.2f} ms/design); "
              f"lift-off in {int((ds['tire_force_min'].values == 0).sum())}/{n}; ok {int((ds['status'].values == 0).sum())}", flush=True)
