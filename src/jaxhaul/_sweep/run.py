"""Run a sweep: designs in fixed-size chunks through one compiled function, resumable on file.

`run_sweep(config)` runs a [sweep] config; `sweep_designs(config, designs)` runs an explicit
design table on a base config. Both write to `out_path` after every chunk (netCDF, atomic) and
resume from it: designs already in the file are not recomputed, and a file written by another
config is refused unless `restart=True`.
"""

import dataclasses
import json
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from tqdm import tqdm

from .._config import ConfigError, RunConfig
from .._models import parameter_labels, resolve_model
from .._simulate.dataset import design_attributes
from .chunks import solve_chunk
from .config import (
    base_parameters,
    check_parameter,
    HISTORY_VARIABLES,
    load_sweep,
    parse_sweep_config,
    SweepConfig,
)
from .identity import canonical_json, changed_sections, config_hash, design_hash, sweep_identity
from .plan import ROAD_VARIANT
from .schema import make_layout, PENDING
from .storage import FileStore, MemoryStore, read_state, verify_chunks
from .validate import invalid_reasons

# Memory for one chunk's saved outputs and solver buffers. A constant, not the machine's free
# memory, so the default chunk size (and with it the result file) depends on the config only.
CHUNK_MEMORY_BYTES = 256 * 2**20
MAX_CHUNK_SIZE = 1024
_WORK_FACTOR = 4  # solver stages, metric intermediates and vmap copies per saved float


def default_chunk_size(n_time: int, n_dof: int, n_tire: int, n_suspension: int) -> int:
    """Designs per chunk so that one chunk's arrays fit CHUNK_MEMORY_BYTES (1 to 1024)."""
    floats = n_time * (3 * n_dof + 4 * n_tire + 2 * n_suspension + 1) + 64 * n_dof
    per_design = 8 * floats * _WORK_FACTOR
    return int(min(MAX_CHUNK_SIZE, max(1, CHUNK_MEMORY_BYTES // per_design)))


def _histories(save_histories: bool | Sequence[str]) -> tuple[str, ...]:
    if isinstance(save_histories, bool):
        return ("q", "tire_force") if save_histories else ()
    unknown = [h for h in save_histories if h not in HISTORY_VARIABLES]
    if unknown:
        raise ConfigError(f"save_histories: unknown {unknown}; choose from {HISTORY_VARIABLES}")
    return tuple(dict.fromkeys(save_histories))


def _design_table(config: RunConfig, designs: Mapping, roads=None) -> dict[str, np.ndarray]:
    base = base_parameters(config)
    if not designs:
        raise ConfigError("a sweep needs at least one swept parameter")
    table = {}
    for name, values in designs.items():
        if not (name == ROAD_VARIANT and roads is not None):
            check_parameter(name, base, "designs:")
        a = np.asarray(values, dtype=np.float64)
        if a.ndim != 1 or a.size == 0:
            raise ConfigError(f"designs[{name!r}] must be a 1-D array of values; "
                              f"got shape {a.shape}")  # fmt: skip
        table[name] = np.ascontiguousarray(a)
    if len({len(a) for a in table.values()}) > 1:
        raise ConfigError(f"designs: every parameter needs one value per design; got lengths "
                          f"{ {k: len(a) for k, a in table.items()} }")  # fmt: skip
    return table


def run_sweep(
    config: SweepConfig | dict | str | os.PathLike,
    out_path: str | os.PathLike | None = None,
    *,
    chunk_size: int | None = None,
    progress: bool = True,
    restart: bool = False,
    client=None,
) -> xr.Dataset:
    """Run a config with a [sweep] table: a SweepConfig (`load_sweep`), a config dict or a TOML
    path. The design table comes from the [sweep] plan; everything else as `sweep_designs`."""
    if isinstance(config, dict):
        config = parse_sweep_config(config)
    elif not isinstance(config, SweepConfig):
        config = load_sweep(config)
    spec = config.spec
    param_attrs = {
        p.name: {"long_name": f"swept parameter {p.name}", "sweep_kind": p.kind,
                 "sweep_bounds": f"[{p.lo!r}, {p.hi!r}]", "sweep_spacing": p.spacing}
        for p in spec.params
    }  # fmt: skip
    attrs = {"plan": spec.plan}
    if spec.samples is not None:
        attrs |= {"samples": spec.samples, "seed": spec.seed}
    sweep = spec.as_dict()
    if config.roads is not None:
        sweep |= {"road": list(config.roads.labels)}
        param_attrs[ROAD_VARIANT] = {"units": "1", "long_name": "road variant of [sweep.road] "
                                                                "(see road_class, road_seed)"}
    return _sweep(config.run, config.designs, sweep, spec.save_histories, param_attrs,
                  attrs, out_path, chunk_size, progress, restart, client, config.roads)


def sweep_designs(
    config: RunConfig,
    designs: Mapping[str, Sequence[float] | np.ndarray],
    *,
    save_histories: bool | Sequence[str] = False,
    out_path: str | os.PathLike | None = None,
    chunk_size: int | None = None,
    progress: bool = True,
    restart: bool = False,
    client=None,
) -> xr.Dataset:
    """Simulate an explicit design table on a base config; one Dataset row per design.

    **Arguments:**

    - `config`: a single-design RunConfig (`jh.parse_config`, `jh.load_config`): the base
      vehicle, road, scenario and solver.
    - `designs`: parameter name -> one value per design (equal lengths).
    - `save_histories`: True for `q` and `tire_force` per design, or a list of RideSolution
      fields (dims design, time, ...).
    - `out_path`: a netCDF file written after every chunk (atomic) and resumed from if it exists
      (same config and designs); None keeps the results in memory.
    - `chunk_size`: designs per compiled batch (default: sized to memory, at most 1024; a resumed
      file keeps its own).
    - `progress`: a tqdm bar on stderr (designs, designs/s, ETA).
    - `restart`: overwrite an `out_path` written by another config instead of refusing.
    - `client`: a `dask.distributed.Client`: chunks become tasks on its workers (each retried
      twice if a worker fails), and are written here as they finish, in any order.

    **Returns:** an xarray Dataset with dim `design` and the swept parameters as coordinates:
    `status` (0 ok), `reason`, `num_steps`, the `ride_metrics` (NaN where a design failed) and the
    histories. From a file it is opened lazily (`.load()` reads it into memory).
    """
    attrs = {"plan": "table"}
    param_attrs = {name: {"long_name": f"swept parameter {name}"} for name in designs}
    histories = _histories(save_histories)
    return _sweep(config, designs, {"plan": "table"}, histories, param_attrs, attrs, out_path,
                  chunk_size, progress, restart, client)  # fmt: skip


def _sweep(run, designs, sweep, histories, param_attrs, attrs, out_path, chunk_size, progress,
           restart, client=None, roads=None) -> xr.Dataset:  # fmt: skip
    if run.n_designs is not None:
        raise ConfigError("a sweep's base config must hold one design ([vehicle.params] single "
                          "values); the swept values go in the design table")  # fmt: skip
    if chunk_size is not None and (
        isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1
    ):
        raise ConfigError(f"chunk_size must be a positive integer; got {chunk_size!r}")
    table = _design_table(run, designs, roads)
    identity = sweep_identity(run, base_parameters(run), sweep, histories)
    vehicle, n = run.vehicle, len(next(iter(table.values())))
    param_attrs = {k: a | parameter_labels(type(vehicle), k) for k, a in param_attrs.items()}
    hashes = {"config_hash": config_hash(identity), "design_hash": design_hash(table)}
    path = None if out_path is None else Path(out_path)
    resume = path is not None and path.exists() and not restart
    if resume:
        size = _check_existing(path, identity, hashes, chunk_size, n, progress)
    else:
        counts = (len(vehicle.coordinate_names), len(vehicle.tire_names),
                  len(vehicle.suspension_names))  # fmt: skip
        size = min(n, chunk_size or default_chunk_size(run.scenario.n_saves, *counts))
    file_attrs = {
        "producer": "jaxhaul sweep", "Conventions": "CF-1.10", "model": type(vehicle).__name__,
        "model_name": run.model,
        "tire_contact": vehicle.tire_contact, "kinematics": vehicle.kinematics,
        "n_designs": n, "chunk_size": size, "sweep_config": canonical_json(identity),
    } | hashes | design_attributes(vehicle) | attrs  # fmt: skip
    layout = make_layout(vehicle, np.asarray(run.scenario.save_times()), table, param_attrs,
                         histories, file_attrs)  # fmt: skip
    if roads is not None:  # each design's road, by its variant's labels
        index = table[ROAD_VARIANT].astype(int)
        layout = dataclasses.replace(layout, label_coordinates=layout.label_coordinates | {
            "road_class": ("design", np.array([roads.labels[i]["class"] for i in index],
                                              dtype=object),
                           {"units": "1", "long_name": "ISO 8608 road class"}),
            "road_seed": ("design", np.array([roads.labels[i]["seed"] for i in index]),
                          {"units": "1", "long_name": "seed of the road's random phases"}),
        })  # fmt: skip
    if path is None:
        store = MemoryStore(layout)
    elif resume:
        store = FileStore(path, layout, _damaged(path, layout, size, n))
    else:
        store = FileStore.create(path, layout)
    _run_chunks(run, table, store, size, histories, progress, client,
                None if roads is None else roads.roads)  # fmt: skip
    return store.dataset()


def _damaged(path: Path, layout, size: int, n: int) -> np.ndarray:
    """Designs of an existing result file to solve again: those of every chunk marked done
    whose values no longer match their checksum (`storage.verify_chunks`). A file that cannot
    be read whole, or has no checksums, is refused."""
    done = read_state(path)[1] != PENDING
    try:
        bad = verify_chunks(path, layout, size, done)
    except KeyError as e:
        raise _refuse(path, "has no checksums to verify its designs by (written by an earlier "
                            "jaxhaul)") from e  # fmt: skip
    except (OSError, RuntimeError, IndexError, ValueError) as e:
        raise _refuse(path, f"cannot be read back whole ({type(e).__name__}: {e})") from e
    redo = np.zeros(n, dtype=bool)
    for start in bad:
        redo[start : start + size] = True
    if bad:
        print(f"warning: {path}: {int(redo.sum())} design(s) in {len(bad)} chunk(s) (from "
              f"design {bad[0]}) no longer read back as written (checksum): solving them "
              f"again", file=sys.stderr)  # fmt: skip
    return redo


def _refuse(path: Path, why: str) -> ConfigError:
    return ConfigError(f"{path} {why}; pass --restart (restart=True) to start over and overwrite "
                       f"it, or choose another --out")  # fmt: skip


def _check_existing(path: Path, identity: dict, hashes: dict, chunk_size, n: int, progress) -> int:
    """The chunk size of an existing result file of this very sweep; ConfigError otherwise."""
    try:
        attrs, status = read_state(path)
    except OSError as e:
        raise _refuse(path, f"exists and is not a readable netCDF file ({e})") from e
    if "config_hash" not in attrs or "sweep_config" not in attrs:
        raise _refuse(path, "exists and is not a jaxhaul sweep result")
    if attrs["config_hash"] != hashes["config_hash"]:
        changed = changed_sections(json.loads(attrs["sweep_config"]), identity)
        raise _refuse(path, f"holds a sweep of a different config (changed: {', '.join(changed)})")
    if attrs["design_hash"] != hashes["design_hash"]:
        raise _refuse(path, "holds a sweep over different design values")
    size = int(attrs["chunk_size"])
    if chunk_size is not None and min(chunk_size, n) != size:
        raise ConfigError(f"{path} was written with chunk size {size}; resume it with "
                          f"--chunk-size {size} (or none), or pass --restart")  # fmt: skip
    if progress:
        print(f"resuming {path}: {int(np.sum(status != PENDING))}/{n} designs done", file=sys.stderr)
    return size


def _run_chunks(run: RunConfig, table, store, size: int, histories, progress: bool,
                client=None, roads=None) -> None:  # fmt: skip
    """`roads`: the stacked road variants that the table's `road_variant` column picks from
    (None: the run's road for every design)."""
    names = tuple(table)
    values = np.stack([table[k] for k in names], axis=1)
    n = len(values)
    invalid = invalid_reasons(resolve_model(run.model),
                              {k: v for k, v in table.items() if k != ROAD_VARIANT})  # fmt: skip
    done = store.done()
    starts = [s for s in range(0, n, size) if not done[s : s + size].all()]
    bar = tqdm(total=n, initial=int(done.sum()), unit="design", desc="sweep", file=sys.stderr,
               disable=not progress, smoothing=0.1, dynamic_ncols=True)  # fmt: skip

    def arguments(start):
        stop = min(start + size, n)
        return (run.vehicle, names, values[start:stop], invalid[start:stop], size,
                run.road if roads is None else roads, run.scenario, run.settings,
                histories)  # fmt: skip

    with bar:
        if starts:
            bar.set_postfix_str("compiling")
        for start, chunk in _solved_chunks(starts, arguments, client):
            store.write(start, chunk)
            bar.set_postfix_str("")
            bar.update(len(chunk["status"]))


def _solved_chunks(starts, arguments, client):
    """(start, results) per chunk: here in order, or on a Dask cluster as tasks finish."""
    if client is None:
        for start in starts:
            yield start, solve_chunk(*arguments(start))
        return
    from distributed import as_completed

    futures = {client.submit(solve_chunk, *arguments(start), retries=2, pure=False): start
               for start in starts}  # fmt: skip
    for future in as_completed(futures):
        yield futures[future], future.result()
