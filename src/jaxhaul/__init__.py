"""jaxhaul: differentiable, batched Lagrangian simulation of mining and road vehicles."""

import os as _os

import jax as _jax
import jaxlib as _jaxlib


def _configure_xla() -> None:
    # jaxlib 0.10 hands the small reductions inside forward-mode energy derivatives to YNNPACK
    # fusions, which made the autodiff right-hand side 2.6x slower on B1 (benchmarks/README.md).
    # The flag must be set before the backend starts, and is only known to this jaxlib series.
    # JAXHAUL_XLA_DEFAULTS=1 keeps XLA's defaults.
    if _os.environ.get("JAXHAUL_XLA_DEFAULTS") == "1" or not _jaxlib.__version__.startswith("0.10."):
        return
    flags = _os.environ.get("XLA_FLAGS", "")
    if "xla_cpu_experimental_ynn_fusion_type" not in flags:
        flag = "--xla_cpu_experimental_ynn_fusion_type=-reduce"
        _os.environ["XLA_FLAGS"] = f"{flags} {flag}".strip()


_configure_xla()

# Engineering results are float64 by default (set JAXHAUL_X64=0 to opt out before import).
if _os.environ.get("JAXHAUL_X64", "1") != "0":
    _jax.config.update("jax_enable_x64", True)

from ._analysis.frequency_response import (
    frequency_response as frequency_response,
    FrequencyResponse as FrequencyResponse,
    harmonic_steady_state_amplitude as harmonic_steady_state_amplitude,
    linear_response as linear_response,
    road_inputs as road_inputs,
)
from ._analysis.iso2631 import (
    vibration_dose_value as vibration_dose_value,
    WD as ISO2631_WD,
    weighted_rms as weighted_rms,
    weighted_signal as weighted_signal,
    Weighting as Weighting,
    weighting_factor as weighting_factor,
    weighting_response as weighting_response,
    WK as ISO2631_WK,
)
from ._analysis.lipschitz import (
    lipschitz_constants as lipschitz_constants,
    LipschitzResult as LipschitzResult,
)
from ._analysis.generalize import (
    adapt_designs as adapt_designs,
    check_bound as check_bound,
    designs_evaluator as designs_evaluator,
    gronwall_factor as gronwall_factor,
    metric_bound as metric_bound,
    MetricBound as MetricBound,
)
from ._analysis.calibrate import (
    calibrate as calibrate,
    CalibrationProblem as CalibrationProblem,
    CalibrationResult as CalibrationResult,
)
from ._analysis.tune import (
    TuneProblem as TuneProblem,
    TuneResult as TuneResult,
    tune as tune,
)
from ._analysis.linearize import (
    linear_ride_system as linear_ride_system,
    linearize as linearize,
    linearize_ride as linearize_ride,
    Linearization as Linearization,
)
from ._analysis.loads import (
    EquilibriumError as EquilibriumError,
    ride_equilibrium as ride_equilibrium,
    RideEquilibrium as RideEquilibrium,
)
from ._analysis.metrics import (
    any_liftoff_time as any_liftoff_time,
    dissipated_energy as dissipated_energy,
    dynamic_load_coefficient as dynamic_load_coefficient,
    liftoff_count as liftoff_count,
    liftoff_time as liftoff_time,
    mean_power as mean_power,
    peak as peak,
    ride_metrics as ride_metrics,
    rms as rms,
    suspension_travel as suspension_travel,
)
from ._analysis.modes import (
    format_modes_table as format_modes_table,
    Modes as Modes,
    modes as modes,
    modes_report as modes_report,
    natural_frequencies_hz as natural_frequencies_hz,
    ride_modes as ride_modes,
    RideModes as RideModes,
    undamped_modes as undamped_modes,
)
from ._force.tire import tire_force as tire_force
from ._mechanics.constraints import (
    AbstractConstrainedSystem as AbstractConstrainedSystem,
    constrained_accelerations as constrained_accelerations,
    constrained_normal_form as constrained_normal_form,
    ConstrainedNormalForm as ConstrainedNormalForm,
    constraint_forces as constraint_forces,
    constraint_residual as constraint_residual,
    project_velocities as project_velocities,
)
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
from ._road.base import FlatProfile as FlatProfile
from ._road.profiles import (
    CosineBump as CosineBump,
    Harmonic as Harmonic,
    SumProfile as SumProfile,
    TableProfile as TableProfile,
)
from ._road.table import read_profile_table as read_profile_table
from ._simulate.equilibrium import Equilibrium as Equilibrium, static_equilibrium as static_equilibrium
from ._analysis.bench import bench_run as bench_run, bench_sweep as bench_sweep
from ._simulate.car import simulate_car as simulate_car
from ._simulate.fused_rk import FusedERK as FusedERK
from ._simulate.integrate import (
    integrate as integrate,
    integrate_shared as integrate_shared,
    Trajectory as Trajectory,
)
from ._simulate.ride import (
    initial_state as initial_state,
    ride_system as ride_system,
    RideSolution as RideSolution,
    simulate_ride as simulate_ride,
    simulate_ride_batch as simulate_ride_batch,
    simulate_ride_shared as simulate_ride_shared,
)
from ._simulate.settings import Scenario as Scenario, SolverSettings as SolverSettings
from ._simulate.status import reason as status_reason
from ._vehicle.adaptive_car import AdaptiveCar as AdaptiveCar, AdaptiveCarSystem as AdaptiveCarSystem
from ._vehicle.base import AbstractRideVehicle as AbstractRideVehicle, AbstractTruck as AbstractTruck
from ._vehicle.base import GRAVITY as GRAVITY
from ._vehicle.planar_truck import PlanarDumpTruck as PlanarDumpTruck
from ._vehicle.quarter_bench import QuarterBench as QuarterBench
from ._vehicle.quarter_car import QuarterCar as QuarterCar
from ._vehicle.ride_system import RideSystem as RideSystem
from ._vehicle.spatial_truck import SpatialDumpTruck as SpatialDumpTruck

__version__ = "0.1.0"

from ._config import ConfigError as ConfigError, load_config as load_config
from ._config import parse_config as parse_config, RunConfig as RunConfig
from ._models import MODELS as MODELS, parameter_defaults as parameter_defaults
from ._config.run_ride import run_config as run_config
from ._sweep.config import load_sweep as load_sweep, parse_sweep_config as parse_sweep_config
from ._sweep.config import ParamSpec as ParamSpec, SweepConfig as SweepConfig, SweepSpec as SweepSpec
from ._sweep.plan import plan_designs as plan_designs
from ._sweep.run import run_sweep as run_sweep, sweep_designs as sweep_designs
from ._simulate.dataset import to_dataset as to_dataset, write_dataset as write_dataset

# The underground fleet (seed 003; docs/underground_fleet.md, docs/underground_handling.md)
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
from ._config.runs import run_ramp as run_ramp, run_stop as run_stop, run_turn as run_turn
from ._fleet.stopping import (
    LongitudinalMachine as LongitudinalMachine,
    msha_limit_m as msha_limit_m,
    stop_batch as stop_batch,
)
from ._fleet.turning import steady_turn as steady_turn
from ._fleet.vehicle import fleet_names as fleet_names, fleet_vehicle as fleet_vehicle

# Rail (seed 001; docs/rail.md, docs/rail_traction.md, docs/rail_contact.md)
from ._rail.adhesion import (
    ConstantAdhesion as ConstantAdhesion,
    CurtiusKniffler as CurtiusKniffler,
    MINE_ADHESION_RANGES as MINE_ADHESION_RANGES,
)
from ._rail.hertz import (
    effective_modulus as effective_modulus,
    ellipe as ellipe,
    ellipk as ellipk,
    hertz_contact as hertz_contact,
    hertz_ellipse as hertz_ellipse,
    HertzContact as HertzContact,
)
from ._rail.kalker import (
    creep_coefficients as creep_coefficients,
    KALKER_TABLE as KALKER_TABLE,
    kalker_coefficients as kalker_coefficients,
)
from ._rail.saturation import (
    polach as polach,
    polach_friction as polach_friction,
    shen_hedrick_elkins as shen_hedrick_elkins,
)
from ._rail.wheel_profile import (
    ConicalProfile as ConicalProfile,
    equivalent_conicity as equivalent_conicity,
    flange_force as flange_force,
    load_profile_csv as load_profile_csv,
    rolling_radius_difference as rolling_radius_difference,
    TabulatedProfile as TabulatedProfile,
)
from ._rail.traction import (
    adhesion_limit as adhesion_limit,
    critical_speed as traction_critical_speed,
    DCSeriesMotor as DCSeriesMotor,
    LocomotiveTraction as LocomotiveTraction,
    max_torque_per_axle as max_torque_per_axle,
    max_torque_per_axle_at_slip as max_torque_per_axle_at_slip,
    motor_operating_point as motor_operating_point,
    power_limit as power_limit,
    tractive_force as tractive_force,
)
from ._config.traction import run_traction as run_traction
from ._rail.track import (
    PerfectTrack as PerfectTrack,
    read_track_csv as read_track_csv,
    TabulatedTrack as TabulatedTrack,
    write_track_csv as write_track_csv,
)
from ._rail.train_braking import (
    BRAKING_LIMITS_M as BRAKING_LIMITS_M,
    braking_distance as train_braking_distance,
    TrainBraking as TrainBraking,
)
from ._general.description import DescriptionError as DescriptionError
from ._general.locomotive import mine_locomotive_description as mine_locomotive_description
from ._general.rail_vehicle import described_rail_vehicle as described_rail_vehicle
from ._general.road_vehicle import described_vehicle as described_vehicle
from ._general.submodels import submodel as submodel, SUBMODELS as SUBMODELS
from ._rail.stability import stability_over_speeds as stability_over_speeds
from ._config.stability import run_stability as run_stability
from ._rail.wheelset import Wheelset as Wheelset
