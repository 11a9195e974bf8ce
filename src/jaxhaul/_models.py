"""The registry of model names (interface contract) and their vehicle classes."""

import dataclasses

from ._vehicle.adaptive_car import AdaptiveCar
from ._vehicle.kinds import AnyVehicle
from ._vehicle.planar_truck import PlanarDumpTruck
from ._vehicle.quarter_bench import QuarterBench
from ._vehicle.quarter_car import QuarterCar
from ._vehicle.spatial_truck import SpatialDumpTruck

MODELS: dict[str, type[AnyVehicle]] = {
    "quarter-car": QuarterCar,
    "planar-dump-truck": PlanarDumpTruck,
    "spatial-dump-truck": SpatialDumpTruck,
    "quarter-bench": QuarterBench,
    "adaptive-car": AdaptiveCar,  # constrained (drivetrain, no slip): simulated by simulate_car
}
BENCH_MODELS = ("quarter-bench",)  # `jaxhaul bench`; simulate and sweep at one support motion

CAR_MODELS = ("adaptive-car",)  # simulate and sweep; no linear analyses (modes) yet

STRUCTURAL_FIELDS = ("tire_contact", "kinematics", "damper_law")


def parameter_defaults(cls: type[AnyVehicle]) -> dict[str, float]:
    """Design parameters of a vehicle class and their documented defaults (SI)."""
    return {
        f.name: float(f.default)
        for f in dataclasses.fields(cls)
        if f.name not in STRUCTURAL_FIELDS and f.default is not dataclasses.MISSING
    }


def model_name(vehicle: AnyVehicle) -> str:
    for name, cls in MODELS.items():
        if type(vehicle) is cls:
            return name
    raise ValueError(f"not a registered model: {type(vehicle).__name__}")
