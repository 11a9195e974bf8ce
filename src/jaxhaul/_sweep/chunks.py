"""One chunk of designs: a fixed-size batch through one compiled function, failures as data.

Every chunk has the same shape (`chunk_size` rows), so `solve_rows` compiles once per sweep and
is reused for every chunk (and by later sweeps of the same model, parameters and shapes). Rows
that must not be solved (invalid designs, and the padding of a last, short chunk) are replaced by
a copy of the chunk's first valid design (the base design if it has none): a copy never extends
the chunk's batched solver loop, and designs in a vmapped batch do not interact, so the valid
designs come out bit-identical to a sweep without the others.
"""

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np

from .._compile import filter_jit
from .._analysis.metrics import NAN_MEANS_NONE, ride_metrics
from .._road.base import Road
from .._simulate.car import simulate_vehicle
from .._simulate.ride import simulate_ride_shared
from .._vehicle.adaptive_car import AdaptiveCar
from .._simulate.settings import Scenario, SolverSettings
from .._simulate.status import INVALID_PARAMETERS, NON_FINITE, OK
from .._simulate.status import status_reason
from .._vehicle.kinds import AnyVehicle
from .plan import ROAD_VARIANT
from .schema import METRIC_NAMES

_reason = functools.lru_cache(status_reason)
TRACES = {"solve_rows": 0}  # times `solve_rows` was traced (compiled): one per distinct shape


@filter_jit
def solve_rows(
    base: AnyVehicle,
    names: tuple[str, ...],
    rows,
    road: Road,
    scenario: Scenario,
    settings: SolverSettings,
    histories: tuple[str, ...],
):
    """(status, num_steps, metrics, histories) for each row of `rows` (n, len(names)), with
    `settings.batch_steps` "independent" (vmap of single runs) or "shared" (one system)."""
    TRACES["solve_rows"] += 1

    # a `road_variant` column picks each design's road from the stacked variants
    variant = names.index(ROAD_VARIANT) if ROAD_VARIANT in names else None
    fields = [(i, n) for i, n in enumerate(names) if i != variant]

    def vehicle_of(row):
        return dataclasses.replace(base, **{n: row[i] for i, n in fields})

    def road_of(row):
        if variant is None:
            return road
        k = row[variant].astype(jnp.int32)
        return jax.tree_util.tree_map(lambda a: a[k], road)

    def outputs(row, sol):
        saved = {h: getattr(sol, h) for h in histories}
        return sol.status, sol.num_steps, ride_metrics(sol, vehicle_of(row)), saved

    if settings.batch_steps == "shared" and not isinstance(base, AdaptiveCar):
        sols = simulate_ride_shared(vehicle_of, rows, road, scenario, settings)
        return jax.vmap(outputs)(rows, sols)
    return jax.vmap(
        lambda row: outputs(row, simulate_vehicle(vehicle_of(row), road_of(row), scenario,
                                                  settings))  # fmt: skip
    )(rows)


def _independent(settings: SolverSettings) -> SolverSettings:
    return dataclasses.replace(settings, batch_steps="independent")


_CHUNK_FAILURES = frozenset(range(1, 20))  # diffrax result codes: a shared solve failed as a whole


def fill_rows(values: np.ndarray, valid: np.ndarray, base_row: np.ndarray, size: int) -> np.ndarray:
    """`size` rows: the valid rows of `values`, every other row a copy of a valid design."""
    first = np.flatnonzero(valid)
    placeholder = values[first[0]] if first.size else base_row
    rows = np.broadcast_to(placeholder, (size, values.shape[1])).copy()
    rows[: len(values)][valid] = values[valid]
    return rows


def shard_rows(rows: np.ndarray, devices) -> jax.Array | np.ndarray:
    """Split the chunk's rows over the local devices (a 1-D `design` mesh); designs do not
    interact, so XLA partitions the vmapped solve with no communication. One device: as is."""
    if len(devices) < 2:
        return rows
    mesh = jax.sharding.Mesh(np.array(devices), ("design",))
    sharding = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("design"))
    return jax.device_put(rows, sharding)


def solve_chunk(
    base: AnyVehicle,
    names: tuple[str, ...],
    values: np.ndarray,
    invalid: np.ndarray,
    size: int,
    road: Road,
    scenario: Scenario,
    settings: SolverSettings,
    histories: tuple[str, ...],
) -> dict[str, np.ndarray]:
    """Results of the designs `values` (n <= size rows): status, reason, num_steps, metrics and
    histories, one row per design. `invalid`: per design '' or the reason it is not solved."""
    n = len(values)
    valid = invalid == ""
    base_row = np.array([0.0 if name == ROAD_VARIANT else float(getattr(base, name))
                         for name in names])  # fmt: skip
    devices = jax.local_devices()
    padded = -(-size // len(devices)) * len(devices)  # whole rows per device
    rows = shard_rows(fill_rows(values, valid, base_row, padded), devices)
    out = solve_rows(base, names, rows, road, scenario, settings, histories)
    status, steps, metrics, saved = jax.tree_util.tree_map(lambda x: np.asarray(x)[:n], out)
    if settings.batch_steps == "shared" and np.isin(status[valid], list(_CHUNK_FAILURES)).any():
        # one design (too stiff, say) made the shared steps fail: every design its own steps
        out = solve_rows(base, names, rows, road, scenario, _independent(settings), histories)
        status, steps, metrics, saved = jax.tree_util.tree_map(lambda x: np.asarray(x)[:n], out)
    status = np.where(valid, status, INVALID_PARAMETERS).astype(np.int32)
    metrics = {k: np.asarray(metrics[k], dtype=np.float64) for k in METRIC_NAMES}
    # a NaN onset says the design never lifted off; any other non-finite metric is a failure
    finite = np.all([np.isfinite(m) for k, m in metrics.items() if k not in NAN_MEANS_NONE], axis=0)
    status = np.where((status == OK) & ~finite, NON_FINITE, status).astype(np.int32)
    failed = status != OK
    result = {
        "status": status,
        "reason": np.array([invalid[i] or _reason(int(s)) for i, s in enumerate(status)],
                           dtype=object),  # fmt: skip
        "num_steps": np.where(valid, steps, 0).astype(np.int64),
    }
    for k, m in metrics.items():
        result[k] = np.where(failed, np.nan, m)
    for k, h in saved.items():  # a failed solve keeps its (partial) histories, for diagnosis
        result[k] = np.where(valid[:, None, None], h, np.nan)
    return result
