"""jaxhaul: differentiable, batched Lagrangian simulation of mining and road vehicles."""

import jax as _jax

# Engineering results are float64 by default (set JAXHAUL_X64=0 to opt out before import).
import os as _os

if _os.environ.get("JAXHAUL_X64", "1") != "0":
    _jax.config.update("jax_enable_x64", True)

from ._force.tire import tire_force as tire_force
from ._mechanics.euler_lagrange import (
    accelerations as accelerations,
    generalized_force_balance as generalized_force_balance,
    mass_matrix as mass_matrix,
    normal_form as normal_form,
    NormalForm as NormalForm,
    total_energy as total_energy,
    vector_field as vector_field,
)
from ._mechanics.suspend import SuspendedSystem as SuspendedSystem, suspend as suspend
from ._mechanics.system import AbstractLagrangianSystem as AbstractLagrangianSystem
from ._mechanics.virtual_work import (
    deflection_jacobians as deflection_jacobians,
    deflection_rate as deflection_rate,
    virtual_work as virtual_work,
)
from ._road.base import AbstractProfile as AbstractProfile, make_road as make_road, Road as Road
from ._road.base import slope as slope
from ._road.iso8608 import (
    ISO8608_GD_N0 as ISO8608_GD_N0,
    iso8608_profile as iso8608_profile,
    iso8608_psd as iso8608_psd,
    iso8608_variance as iso8608_variance,
    ISO8608Profile as ISO8608Profile,
)
from ._road.profiles import (
    CosineBump as CosineBump,
    FlatProfile as FlatProfile,
    Harmonic as Harmonic,
    SumProfile as SumProfile,
    TableProfile as TableProfile,
)
from ._road.table import read_profile_table as read_profile_table
from ._simulate.equilibrium import Equilibrium as Equilibrium, static_equilibrium as static_equilibrium
from ._simulate.integrate import integrate as integrate, Trajectory as Trajectory
from ._simulate.ride import (
    initial_state as initial_state,
    ride_system as ride_system,
    RideSolution as RideSolution,
    simulate_ride as simulate_ride,
    simulate_ride_batch as simulate_ride_batch,
)
from ._simulate.settings import Scenario as Scenario, SolverSettings as SolverSettings
from ._simulate.status import reason as status_reason
from ._vehicle.base import AbstractRideVehicle as AbstractRideVehicle, AbstractTruck as AbstractTruck
from ._vehicle.base import GRAVITY as GRAVITY
from ._vehicle.planar_truck import PlanarDumpTruck as PlanarDumpTruck
from ._vehicle.quarter_car import QuarterCar as QuarterCar
from ._vehicle.ride_system import RideSystem as RideSystem
from ._vehicle.spatial_truck import SpatialDumpTruck as SpatialDumpTruck

__version__ = "0.1.0"

from ._config import ConfigError as ConfigError, load_config as load_config
from ._config import parse_config as parse_config, RunConfig as RunConfig
from ._models import MODELS as MODELS, parameter_defaults as parameter_defaults
from ._run import run_config as run_config
from ._simulate.dataset import to_dataset as to_dataset, write_dataset as write_dataset
