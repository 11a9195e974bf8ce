"""Issue 6, item 4: gradient-based suspension tuning of the seed-000 spatial dump truck.

Runs `jaxhaul tune` (its config parser and `jh.tune`, the same code as the CLI) on
experiments/configs/spatial_truck_tune.toml: spring rate and damping per corner, front and rear
(`c_s1`, `c_s2`, `mu_s1`, `mu_s2`), over a family of body mass (empty 25 t, full 80 t), speed
(5, 20, 40 km/h) and ISO 8608 road class (C and D, independent seeds left and right): the CVaR
(mean of the worst quarter of the members) of the ISO 2631-1 Wk-weighted RMS body acceleration,
with no wheel separation (min F/F_static >= 0.1) and a suspension travel limit (0.10 m from
static). Then it checks the baseline and the tuned design

- on the config's held-out members (12 and 30 km/h x 40, 52.5, 65 t, on the tuning roads),
- on held-out roads (`HELD_OUT_ROADS`: class B, and classes C and D with seeds not tuned on),
  for the tuning and held-out members together,

prints a before/after table (per member: objective and constraint metrics) and the improvement
of the aggregate, and writes to OUT (default out/05):

- results.json: the `jaxhaul tune` results (as `--out`), plus `held_out_roads` and wall times;
- tune_history.png, tune_members.png, tune_response.png: the `jaxhaul tune --plot` figures
  (the last: body acceleration and tire forces over time at the worst baseline member);
- summary.md: the tables printed.

Compilation is most of the cost: `jh.tune` compiles the family's metrics (baseline), their
gradient and, again, the metrics for the held-out members; the held-out roads take one more
compile (the road is an argument there). JAX's persistent compilation cache does not help: the
executables hold host callbacks (equinox's runtime checks), which it does not store.

Usage: .venv/bin/python experiments/05_dump_truck_tuning.py [--out out/05] [--iterations N]
(9-11 minutes on a shared 2-core CPU, compilation included; docs/tuning.md, Study).
"""

import argparse
import dataclasses
import json
import time
import tomllib
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import jaxhaul as jh
from jaxhaul.cli import format_tune_table  # the table `jaxhaul tune` prints
from jaxhaul.config import load_tune_config, tune_response_runs  # the command's config
from jaxhaul.plotting import plot_tune, plot_tune_response

CONFIG = Path(__file__).resolve().parent / "configs" / "spatial_truck_tune.toml"
COMPONENTS = 32  # as the tuning roads: every held-out road has the same structure (one compile)
# (class, left seed, right seed): roads not tuned on; seeds 20/21 (C) and 30/31 (D) are tuned on
HELD_OUT_ROADS = (("B", 10, 11), ("C", 22, 23), ("D", 32, 33))
KEYS = ("iso2631_wk_rms", "tire_force_ratio_min", "suspension_travel_max")


def iso_road(road_class: str, left: int, right: int) -> jh.Road:
    """An ISO 8608 road, independent seeds per track: what the config's [[tune.roads]] build."""
    side = lambda seed: jh.SumProfile((jh.iso8608_profile(  # noqa: E731
        road_class, key=jax.random.PRNGKey(seed), n_components=COMPONENTS),))
    return jh.Road(side(left), side(right), 0.0)


def held_out_roads(problem: jh.TuneProblem, designs: dict) -> dict:
    """Per held-out road, per design: the metrics of the tuning and held-out members together.

    The road is an argument of one compiled function (not a constant, as in `problem.metrics`),
    and the design values are arrays, so every road and design reuses one executable."""
    grid = {k: np.concatenate([problem.member_grid()[k], problem.member_grid(held_out=True)[k]])
            for k in problem.members}  # fmt: skip
    run = eqx.filter_jit(
        lambda road, d, g: dataclasses.replace(problem, roads=[road]).metrics(d, g))
    out = {}
    for cls, left, right in HELD_OUT_ROADS:
        road = iso_road(cls, left, right)
        name = f"{cls} (seeds {left}/{right})"
        out[name] = {}
        for label, design in designs.items():
            d = {k: jnp.asarray(v) for k, v in design.items()}
            m = run(road, d, grid)
            out[name][label] = {k: np.asarray(v).tolist() for k, v in m.items()}
        print(f"  held-out road {name}: done", flush=True)
    return {"members": {k: v.tolist() for k, v in grid.items()}, "roads": out}


HEADER = [
    "| member | Wk RMS before [m/s²] | after [m/s²] | change | min F/F_static before | after "
    "| max travel before [mm] | after [mm] | status |",
    "|---|---:|---:|---:|---:|---:|---:|---:|---|",
]
AGG_HEADER = [
    "| set | CVaR Wk RMS before [m/s²] | after | change | mean before | mean after "
    "| min F/F_static before | after | max travel before [mm] | after [mm] "
    "| feasible before/after |",
    "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
]


def _fmt(x, scale=1.0, digits=3):
    return "n/a" if x is None or not np.isfinite(x) else f"{scale * x:.{digits}f}"


def _label(row, road_names):
    road = road_names[row.get("road", 0)]
    return f"{road}, {3.6 * row['speed']:.0f} km/h, m_B {row['m_B'] / 1e3:.1f} t"


def _row(label, before, after):
    """One member: objective before/after, its change, the constraint metrics, the status."""
    ob, oa = before[KEYS[0]], after[KEYS[0]]
    change = "n/a" if ob is None or oa is None else f"{100 * (oa / ob - 1):+.1f} %"
    cells = [label, _fmt(ob), _fmt(oa), change, _fmt(before[KEYS[1]]), _fmt(after[KEYS[1]]),
             _fmt(before[KEYS[2]], 1e3, 1), _fmt(after[KEYS[2]], 1e3, 1),
             f"{before['status']}/{after['status']}"]  # fmt: skip
    return "| " + " | ".join(cells) + " |"


def _aggregate_row(name, problem, before, after):
    """A set of members: the CVaR and mean objective, the worst constraint metrics, feasibility."""

    def values(rows, key):
        return np.array([np.nan if r[key] is None else r[key] for r in rows], float)

    def feasible(rows):
        c = problem.constraints
        return bool(np.all(values(rows, KEYS[1]) >= c["tire_force_ratio_min"])
                    and np.all(values(rows, KEYS[2]) <= c["suspension_travel_max"]))  # fmt: skip

    def cvar(rows):
        v = jnp.asarray(values(rows, KEYS[0]))
        return float(problem.aggregate_values(v))  # the config's: CVaR

    cb, ca = cvar(before), cvar(after)
    cells = [name, _fmt(cb), _fmt(ca), f"{100 * (ca / cb - 1):+.1f} %",
             _fmt(np.mean(values(before, KEYS[0]))), _fmt(np.mean(values(after, KEYS[0]))),
             _fmt(np.min(values(before, KEYS[1]))), _fmt(np.min(values(after, KEYS[1]))),
             _fmt(np.max(values(before, KEYS[2])), 1e3, 1),
             _fmt(np.max(values(after, KEYS[2])), 1e3, 1),
             f"{feasible(before)}/{feasible(after)}"]  # fmt: skip
    return "| " + " | ".join(cells) + " |"


def _road_rows(held_roads):
    """Per held-out road: (name, {"baseline": rows, "tuned": rows}) in the report's row format."""
    grid = held_roads["members"]
    out = []
    for name, sides in held_roads["roads"].items():
        rows = {}
        for label, m in sides.items():
            rows[label] = [{"speed": grid["speed"][i], "m_B": grid["m_B"][i],
                            **{k: m[k][i] for k in KEYS}, "status": int(m["status"][i])}
                           for i in range(len(grid["speed"]))]  # fmt: skip
        out.append((name, rows))
    return out


def tables(report: dict, held_roads: dict, problem, road_names) -> list[str]:
    """The design, the before/after tables per member (markdown) and the aggregates."""
    b, t = report["baseline"], report["tuned"]
    lines = ["## Design", "",
             "| parameter | lower bound | baseline | tuned | upper bound | tuned/baseline |",
             "|---|---:|---:|---:|---:|---:|"]  # fmt: skip
    for k, bounds in report["params"].items():
        lines.append(f"| {k} | {bounds['lo']:.4g} | {b['design'][k]:.4g} | {t['design'][k]:.4g} "
                     f"| {bounds['hi']:.4g} | {t['design'][k] / b['design'][k]:.3f} |")  # fmt: skip
    n_iter = len(report["loss_history"]) - 1
    lines += ["", f"Best iteration {report['best_iteration']} of {n_iter}.", "",
              "## Tuning members", "", *HEADER]  # fmt: skip
    lines += [_row(_label(rb, road_names), rb, rt) for rb, rt in zip(b["members"], t["members"])]
    sets = [("tuning members", b["members"], t["members"])]
    if report["held_out"]:
        hb, ht = report["held_out"]["baseline"]["members"], report["held_out"]["tuned"]["members"]
        lines += ["", "## Held-out members (tuning roads)", "", *HEADER]
        lines += [_row(_label(rb, road_names), rb, rt) for rb, rt in zip(hb, ht)]
        sets.append(("held-out members", hb, ht))
    lines += ["", "## Held-out roads (tuning and held-out members)", "", *HEADER]
    for name, rows in _road_rows(held_roads):
        pairs = zip(rows["baseline"], rows["tuned"])
        lines += [_row(_label(rb, [name]), rb, rt) for rb, rt in pairs]
        sets.append((f"road {name}", rows["baseline"], rows["tuned"]))
    lines += ["", f"## Aggregates (CVaR: the mean of the worst {100 * problem.cvar_fraction:g} %)",
              "", *AGG_HEADER]  # fmt: skip
    lines += [_aggregate_row(name, problem, before, after) for name, before, after in sets]
    if report["improvement"] is not None:
        lines += ["", "Improvement of the tuned aggregate (`improvement`, 1 - tuned/baseline): "
                      f"{100 * report['improvement']:.2f} %; tuned feasible: {t['feasible']}."]
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/05", help="output directory (default: out/05)")
    parser.add_argument("--config", default=str(CONFIG), help="the jaxhaul tune config")
    parser.add_argument("--iterations", type=int, help="override [tune] iterations")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    config = load_tune_config(args.config)
    if args.iterations is not None:
        config = dataclasses.replace(config, iterations=args.iterations)
    problem = config.problem
    road_names = []
    with open(args.config, "rb") as f:
        tables_raw = tomllib.load(f)["tune"]["roads"]
    for table in tables_raw:  # labels: class and seeds
        parts = table["parts"]
        road_names.append(f"{parts[0]['class']} (seeds {'/'.join(str(p['seed']) for p in parts)})")
    n = len(problem.member_grid()["speed"]) * len(problem.roads)
    print(f"tuning {list(problem.params)} of {config.model}: {problem.aggregate} "
          f"{problem.objective} over {n} members, {config.iterations} iterations", flush=True)
    stamps = []

    def progress(i, loss, design):
        stamps.append(time.perf_counter())
        d = ", ".join(f"{k}={v:.4g}" for k, v in design.items())
        wall = stamps[-1] - t_start
        print(f"  iteration {i:3d}  loss {loss:.5f}  {d}  ({wall:.0f} s)", flush=True)

    result = jh.tune(problem, iterations=config.iterations, learning_rate=config.learning_rate,
                     callback=progress)  # fmt: skip
    t_tuned = time.perf_counter()
    report = result.report()
    print(format_tune_table(report), flush=True)
    print("held-out roads ...", flush=True)
    held = held_out_roads(problem, {"baseline": result.baseline, "tuned": result.tuned})
    t_end = time.perf_counter()
    walls = {
        "total_s": t_end - t_start,
        "to_first_iteration_s": stamps[0] - t_start,  # the baseline's and the gradient's compile
        "iterations_s": stamps[-1] - stamps[0],
        "per_iteration_s": (stamps[-1] - stamps[0]) / max(len(stamps) - 1, 1),
        "held_out_members_s": t_tuned - stamps[-1],
        "held_out_roads_s": t_end - t_tuned,
    }
    paths = plot_tune(report, out)
    paths.append(plot_tune_response(tune_response_runs(problem, report), out))
    walls["plots_s"] = time.perf_counter() - t_end
    walls["total_s"] = time.perf_counter() - t_start
    results = {**report, "held_out_roads": held, "wall_time": walls,
               "config": str(args.config), "iterations": config.iterations}  # fmt: skip
    (out / "results.json").write_text(json.dumps(results, indent=1))
    lines = ["# Spatial dump truck: suspension tuning (experiments/05_dump_truck_tuning.py)", "",
             *tables(report, held, problem, road_names), "",
             "Wall time [s]: " + ", ".join(f"{k} {v:.0f}" for k, v in walls.items()), "",
             *[f"![{p.stem}]({p.name})" for p in paths]]  # fmt: skip
    text = "\n".join(lines) + "\n"
    (out / "summary.md").write_text(text)
    print(text)
    print(f"wrote {out / 'results.json'}, {out / 'summary.md'} and {len(paths)} plots to {out}/")
    if report["tuned"]["objective"] is None:
        return 3
    if not report["improvement"] or report["improvement"] <= 0:
        print("NOTE: the tuning did not improve the aggregate over the baseline")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
