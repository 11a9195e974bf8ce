"""The variables of a sweep result, one row per design: the same layout in memory and on file.

Per design (dim `design`): `status` (int32, 0 = ok, -1 = not run yet), `reason` (text, '' when
ok), `num_steps`, every `ride_metrics` value (float64, NaN for a failed design; units in attrs),
and the requested time histories with dims (design, time, coordinate | tire | suspension).
The swept parameters are coordinates on `design`.
"""

import dataclasses

import numpy as np

from .._analysis.metrics import METRIC_UNITS, metric_attributes
from .._simulate.dataset import (
    HISTORIES, LABELS, coordinate_units, design_constants, history_attributes,
)  # fmt: skip
from .._vehicle.kinds import AnyVehicle

PENDING = -1
PENDING_REASON = "not run yet"

@dataclasses.dataclass(frozen=True)
class Field:
    """One result variable: dims (leading `design`), numpy dtype ("str" for text), fill, attrs."""

    name: str
    dims: tuple[str, ...]
    dtype: str
    fill: object
    attrs: dict


@dataclasses.dataclass(frozen=True)
class Layout:
    """Everything needed to lay out a result: designs, variables, labels and global attributes."""

    params: dict[str, np.ndarray]
    param_attrs: dict[str, dict]
    fields: tuple[Field, ...]
    labels: dict[str, tuple[np.ndarray, dict]]
    attrs: dict
    # coordinate variables along a label dim: name -> (dim, values, attrs)
    label_coordinates: dict[str, tuple[str, np.ndarray, dict]] = dataclasses.field(
        default_factory=dict)
    # scalar variables (the base design's parameters): name -> (value, attrs)
    constants: dict[str, tuple[float, dict]] = dataclasses.field(default_factory=dict)

    @property
    def n_designs(self) -> int:
        return len(next(iter(self.params.values())))

    def shape(self, field: Field) -> tuple[int, ...]:
        sizes = {"design": self.n_designs} | {k: len(v) for k, (v, _) in self.labels.items()}
        return tuple(sizes[d] for d in field.dims)


METRIC_NAMES = tuple(METRIC_UNITS)


def make_layout(
    vehicle: AnyVehicle,
    ts: np.ndarray,
    params: dict[str, np.ndarray],
    param_attrs: dict[str, dict],
    histories: tuple[str, ...],
    attrs: dict,
) -> Layout:
    """The result layout of a sweep of `vehicle`'s model saving `histories` at times `ts`."""
    fields = [
        Field("status", ("design",), "int32", PENDING,
              {"units": "1", "long_name": "0 = ok, else see reason (-1: not run yet)"}),
        Field("reason", ("design",), "str", PENDING_REASON,
              {"units": "1", "long_name": "why a design failed"}),
        Field("num_steps", ("design",), "int64", 0, LABELS["num_steps"]),
        Field("checksum", ("design",), "int64", 0,
              {"units": "1", "long_name": "CRC-32 of the design's chunk as stored (checked on "
                                          "resume; 0: not run yet)"}),
    ]  # fmt: skip
    for name in METRIC_NAMES:
        fields.append(Field(name, ("design",), "float64", np.nan, metric_attributes(name)))
    labels = {}
    names = {"coordinate": vehicle.coordinate_names, "tire": vehicle.tire_names,
             "suspension": vehicle.suspension_names}  # fmt: skip
    if histories:
        labels["time"] = (np.asarray(ts, dtype=np.float64), LABELS["time"])
    for name in histories:
        dim = HISTORIES[name][0]
        if dim not in labels:
            labels[dim] = (np.array(names[dim], dtype=object), LABELS[dim])
        fields.append(Field(name, ("design", "time", dim), "float64", np.nan,
                            history_attributes(name, vehicle)))  # fmt: skip
    unit_labels = {}
    if "coordinate" in labels:  # the unit of each coordinate, in label order
        attrs = attrs | {"coordinate_units": " ".join(vehicle.coordinate_units)}
        unit_labels = {k: ("coordinate", np.array(v, dtype=object), LABELS[k])
                       for k, v in coordinate_units(vehicle).items()}  # fmt: skip
    constants = design_constants(vehicle, params)
    return Layout(params, param_attrs, tuple(fields), labels, attrs, unit_labels, constants)
