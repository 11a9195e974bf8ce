"""The underground fleet (seed 003): rigid and articulated mining vehicles, their stops, steady
turns and ramp climbs (docs/underground_fleet.md, docs/underground_handling.md,
docs/underground_powertrain.md, docs/articulated_vehicle.md)."""

from ._config.runs import run_ramp as run_ramp, run_stop as run_stop, run_turn as run_turn
from ._fleet.articulated import (
    ArticulatedNoSlip as ArticulatedNoSlip,
    ArticulatedVehicle as ArticulatedVehicle,
    steady_turn_articulated as steady_turn_articulated,
)
from ._fleet.powertrain import (
    drivetrain as drivetrain,
    equivalent_mass as equivalent_mass,
    LongitudinalPowertrain as LongitudinalPowertrain,
    ramp_speed_model as ramp_speed_model,
)
from ._fleet.rigid import RigidVehicle as RigidVehicle
from ._fleet.stopping import (
    LongitudinalMachine as LongitudinalMachine,
    msha_limit_m as msha_limit_m,
    stop_batch as stop_batch,
)
from ._fleet.turning import steady_turn as steady_turn
from ._fleet.vehicle import fleet_names as fleet_names, fleet_vehicle as fleet_vehicle
