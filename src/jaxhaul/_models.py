"""The registry of model names (interface contract) and their vehicle classes."""

import dataclasses

from ._vehicle.base import AbstractRideVehicle
from ._vehicle.planar_truck import PlanarDumpTruck
from ._vehicle.quarter_bench import QuarterBench
from ._vehicle.quarter_car import QuarterCar
from ._vehicle.spatial_truck import SpatialDumpTruck

MODELS: dict[str, type[AbstractRideVehicle]] = {
    "quarter-car": QuarterCar,
    "planar-dump-truck": PlanarDumpTruck,
    "spatial-dump-truck": SpatialDumpTruck,
    "quarter-bench": QuarterBench,
}
BENCH_MODELS = ("quarter-bench",)  # run by `jaxhaul bench`, not `simulate` or `sweep`

STRUCTURAL_FIELDS = ("tire_contact", "kinematics", "damper_law")


def parameter_defaults(cls: type[AbstractRideVehicle]) -> dict[str, float]:
    """Design parameters of a vehicle class and their documented defaults (SI)."""
    return {
        f.name: float(f.default)
        for f in dataclasses.fields(cls)
        if f.name not in STRUCTURAL_FIELDS and f.default is not dataclasses.MISSING
    }


def model_name(vehicle: AbstractRideVehicle) -> str:
    for name, cls in MODELS.items():
        if type(vehicle) is cls:
            return name
    raise ValueError(f"not a registered model: {type(vehicle).__name__}")
