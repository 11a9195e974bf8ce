"""The vehicle kinds the runners, result files and metrics take."""

from .adaptive_car import AdaptiveCar
from .base import AbstractRideVehicle

AnyVehicle = AbstractRideVehicle | AdaptiveCar  # ride vehicles, and the constrained seed-002 car
