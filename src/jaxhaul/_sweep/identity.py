"""What a sweep's result file depends on, as canonical JSON and SHA-256 hashes.

A result file stores `sweep_config` (the JSON below), `config_hash` (its hash) and `design_hash`
(the hash of the design table); a run against an existing file resumes it only when both match.
Nothing run-dependent (time, host, paths) goes in, so a resumed file equals an uninterrupted one.
"""

import dataclasses
import hashlib
import json

import jax
import numpy as np

from .._config import RunConfig


def _road_digest(road) -> str:
    h = hashlib.sha256()
    for leaf in jax.tree_util.tree_leaves(road):
        a = np.ascontiguousarray(np.asarray(leaf, dtype=np.float64))
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _plain(module) -> dict:
    out = {}
    for f in dataclasses.fields(module):
        value = getattr(module, f.name)
        out[f.name] = value if isinstance(value, str | int | type(None)) else float(value)
    return out


def sweep_identity(
    run: RunConfig, base: dict[str, float], sweep: dict, histories: tuple[str, ...]
) -> dict:
    """Everything the results depend on, except the design values (see `design_hash`)."""
    return {
        "model": run.model,
        "base_params": base,
        "tire_contact": run.vehicle.tire_contact,
        "kinematics": run.vehicle.kinematics,
        "road": json.loads(json.dumps(run.raw.get("road", {"type": "flat"}), default=str)),
        "road_digest": _road_digest(run.road),
        "scenario": _plain(run.scenario),
        "solver": _plain(run.settings),
        "sweep": json.loads(json.dumps(sweep, default=str)),
        "save_histories": list(histories),
    }


def canonical_json(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def config_hash(identity: dict) -> str:
    return hashlib.sha256(canonical_json(identity).encode()).hexdigest()


def design_hash(designs: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name, values in designs.items():
        h.update(name.encode() + b"\0")
        h.update(np.ascontiguousarray(values, dtype="<f8").tobytes())
    return h.hexdigest()


def changed_sections(old: dict, new: dict) -> list[str]:
    """Top-level keys whose values differ (for the refusal message)."""
    keys = sorted(set(old) | set(new))
    return [k for k in keys if canonical_json(old.get(k)) != canonical_json(new.get(k))]
