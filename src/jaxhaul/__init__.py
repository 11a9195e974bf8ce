"""jaxhaul: differentiable, batched Lagrangian simulation of mining and road vehicles.

The names here follow the pipeline from a design to a result: mechanics (Lagrangian systems),
forces, roads, vehicles, simulation, sweeps, analyses, optimisation (tune, calibrate, bound) and
configs. The rest is in submodules by kind:

- `jaxhaul.mechanics`: the mechanics stage in full (normal forms, constraints, virtual work);
- `jaxhaul.metrics`: the ride metrics one by one and ISO 2631-1 weighting;
- `jaxhaul.fleet`: the underground fleet (seed 003): stops, turns, ramps, articulated LHDs;
- `jaxhaul.rail`: rail vehicles and wheel-rail contact (seed 001);
- `jaxhaul.described`: vehicles assembled from a description (seed 001's generalised model);
- `jaxhaul.config`: every command's config loader and run, and the checks of its tables;
- `jaxhaul.cli`: the `jaxhaul` command from Python (`main(argv)`) and the tables it prints;
- `jaxhaul.presets`, `jaxhaul.plotting`, `jaxhaul.testing`.

`import jaxhaul` sets no process-wide XLA option: the library's programs carry their own
compiler options (`COMPILER_OPTIONS`; pass them to your own `jax.jit` around jaxhaul calls).
It does turn on float64 (`jax_enable_x64`), as engineering results need; set JAXHAUL_X64=0
before the import to opt out.
"""

import importlib as _importlib
import os as _os
import warnings as _warnings

import jax as _jax

from ._compile import COMPILER_OPTIONS as COMPILER_OPTIONS

if _os.environ.get("JAXHAUL_X64", "1") != "0":
    _jax.config.update("jax_enable_x64", True)

# mechanics: what a user's own vehicle needs (the rest: jaxhaul.mechanics)
from ._mechanics.constraints import AbstractConstrainedSystem as AbstractConstrainedSystem
from ._mechanics.euler_lagrange import (
    accelerations as accelerations,
    mass_matrix as mass_matrix,
    normal_form as normal_form,
    total_energy as total_energy,
    vector_field as vector_field,
)
from ._mechanics.suspend import SuspendedSystem as SuspendedSystem, suspend as suspend
from ._mechanics.system import AbstractLagrangianSystem as AbstractLagrangianSystem
from ._mechanics.virtual_work import virtual_work as virtual_work

# forces
from ._force.tire import tire_force as tire_force

# roads
from ._road.base import (
    AbstractProfile as AbstractProfile,
    FlatProfile as FlatProfile,
    make_road as make_road,
    Road as Road,
    slope as slope,
)
from ._road.iso8608 import (
    ISO8608_GD_N0 as ISO8608_GD_N0,
    iso8608_profile as iso8608_profile,
    iso8608_psd as iso8608_psd,
    iso8608_variance as iso8608_variance,
    ISO8608Profile as ISO8608Profile,
)
from ._road.profiles import (
    CosineBump as CosineBump,
    Harmonic as Harmonic,
    SumProfile as SumProfile,
    TableProfile as TableProfile,
)
from ._road.table import read_profile_table as read_profile_table

# vehicles (ride models; the registry of every model kind)
from ._models import MODELS as MODELS, parameter_defaults as parameter_defaults
from ._vehicle.adaptive_car import (
    AdaptiveCar as AdaptiveCar,
    AdaptiveCarSystem as AdaptiveCarSystem,
)
from ._vehicle.base import (
    AbstractRideVehicle as AbstractRideVehicle,
    AbstractTruck as AbstractTruck,
    GRAVITY as GRAVITY,
)
from ._vehicle.planar_truck import PlanarDumpTruck as PlanarDumpTruck
from ._vehicle.quarter_bench import QuarterBench as QuarterBench
from ._vehicle.quarter_car import QuarterCar as QuarterCar
from ._vehicle.ride_system import RideSystem as RideSystem
from ._vehicle.spatial_truck import SpatialDumpTruck as SpatialDumpTruck

# simulate: the one integrator, ride runs, results
from ._simulate.car import (
    simulate_car as simulate_car,
    simulate_car_ride as simulate_car_ride,
)
from ._simulate.dataset import to_dataset as to_dataset, write_dataset as write_dataset
from ._simulate.equilibrium import (
    Equilibrium as Equilibrium,
    static_equilibrium as static_equilibrium,
)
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
from ._simulate.status import status_reason as status_reason

# sweep: the design axis
from ._sweep.config import load_sweep as load_sweep, SweepConfig as SweepConfig
from ._sweep.plan import plan_designs as plan_designs
from ._sweep.run import run_sweep as run_sweep, sweep_designs as sweep_designs

# analysis: pure functions of systems and runs
from ._analysis.bench import (
    bench_run as bench_run,
    bench_settle_time as bench_settle_time,
    bench_sweep as bench_sweep,
)
from ._analysis.frequency_response import (
    frequency_response as frequency_response,
    FrequencyResponse as FrequencyResponse,
    harmonic_steady_state_amplitude as harmonic_steady_state_amplitude,
    linear_response as linear_response,
    road_inputs as road_inputs,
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
from ._analysis.metrics import ride_metrics as ride_metrics
from ._analysis.modes import (
    Modes as Modes,
    modes as modes,
    modes_report as modes_report,
    natural_frequencies_hz as natural_frequencies_hz,
    ride_modes as ride_modes,
    RideModes as RideModes,
    undamped_modes as undamped_modes,
)

# optimize: tune, calibrate, and whether sampled designs generalise to the family
from ._analysis.calibrate import (
    calibrate as calibrate,
    CalibrationProblem as CalibrationProblem,
    CalibrationResult as CalibrationResult,
)
from ._analysis.generalize import (
    adapt_designs as adapt_designs,
    check_bound as check_bound,
    designs_evaluator as designs_evaluator,
    evaluate_designs as evaluate_designs,
    gronwall_factor as gronwall_factor,
    metric_bound as metric_bound,
    MetricBound as MetricBound,
)
from ._analysis.lipschitz import (
    lipschitz_constants as lipschitz_constants,
    LipschitzResult as LipschitzResult,
)
from ._analysis.tune import TuneProblem as TuneProblem, TuneResult as TuneResult, tune as tune

# config: TOML to objects (every command's loader: jaxhaul.config)
from ._config import ConfigError as ConfigError, load_config as load_config
from ._config import parse_config as parse_config
from ._config.run_ride import run_config as run_config

__version__ = "0.1.0"

# public submodules, each loaded on first use; `from jaxhaul import *` leaves out the command
# line and the two that import matplotlib or pytest
_SUBMODULES = ("cli", "config", "described", "fleet", "mechanics", "metrics", "plotting",
               "presets", "rail", "testing")  # fmt: skip
__all__ = sorted(
    {n for n in globals() if not n.startswith("_")}
    | {m for m in _SUBMODULES if m not in ("cli", "plotting", "testing")}
)

# Names that were here before the API was grouped by layer: still found, with a warning that
# says where they live now (the value: the submodule and its name there, or a private home).
_MOVED = {
    **{n: ("metrics", n) for n in (
        "any_liftoff_time", "dissipated_energy", "dynamic_load_coefficient", "liftoff_count",
        "liftoff_time", "mean_power", "peak", "rms", "suspension_travel", "vibration_dose_value",
        "weighted_rms", "weighted_signal", "Weighting", "weighting_factor", "weighting_response")},
    "ISO2631_WD": ("metrics", "WD"),
    "ISO2631_WK": ("metrics", "WK"),
    **{n: ("fleet", n) for n in (
        "ArticulatedNoSlip", "ArticulatedVehicle", "steady_turn_articulated", "drivetrain",
        "equivalent_mass", "LongitudinalPowertrain", "ramp_speed_model", "RigidVehicle",
        "run_ramp", "run_stop", "run_turn", "LongitudinalMachine", "msha_limit_m", "stop_batch",
        "steady_turn", "fleet_names", "fleet_vehicle")},
    **{n: ("rail", n) for n in (
        "ConstantAdhesion", "CurtiusKniffler", "MINE_ADHESION_RANGES", "effective_modulus",
        "ellipe", "ellipk", "hertz_contact", "hertz_ellipse", "HertzContact",
        "creep_coefficients", "KALKER_TABLE", "kalker_coefficients", "polach", "polach_friction",
        "shen_hedrick_elkins", "ConicalProfile", "equivalent_conicity", "flange_force",
        "load_profile_csv", "rolling_radius_difference", "TabulatedProfile", "adhesion_limit",
        "DCSeriesMotor", "LocomotiveTraction", "max_torque_per_axle",
        "max_torque_per_axle_at_slip", "motor_operating_point", "power_limit", "tractive_force",
        "run_traction", "PerfectTrack", "read_track_csv", "TabulatedTrack", "write_track_csv",
        "BRAKING_LIMITS_M", "TrainBraking", "stability_over_speeds", "run_stability",
        "Wheelset")},
    "traction_critical_speed": ("rail", "critical_speed"),
    "train_braking_distance": ("rail", "braking_distance"),
    **{n: ("described", n) for n in (
        "DescriptionError", "mine_locomotive_description", "described_rail_vehicle",
        "described_vehicle", "submodel", "SUBMODELS")},
    **{n: ("mechanics", n) for n in (
        "constrained_accelerations", "constrained_normal_form", "ConstrainedNormalForm",
        "constraint_forces", "constraint_residual", "project_velocities",
        "generalized_force_balance", "NormalForm", "deflection_jacobians", "deflection_rate")},
    "RunConfig": ("config", "RunConfig"),
    "parse_sweep_config": ("config", "parse_sweep_config"),
    "format_modes_table": ("cli", "format_modes_table"),
    "ParamSpec": ("_sweep.plan", "ParamSpec"),
    "SweepSpec": ("_sweep.plan", "SweepSpec"),
}


def __getattr__(name: str):
    if name in _SUBMODULES:
        return _importlib.import_module(f"{__name__}.{name}")
    if name in _MOVED:
        module, new = _MOVED[name]
        where = (f"jaxhaul.{module}.{new}" if not module.startswith("_")
                 else "no longer public (the CLI's or a config's own type)")  # fmt: skip
        _warnings.warn(f"jaxhaul.{name} moved: {where}", DeprecationWarning, stacklevel=2)
        return getattr(_importlib.import_module(f"{__name__}.{module}"), new)
    raise AttributeError(f"module 'jaxhaul' has no attribute {name!r}")


def __dir__():
    return __all__
