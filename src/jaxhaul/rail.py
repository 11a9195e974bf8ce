"""Rail vehicles and wheel-rail contact (seed 001): wheelsets, tracks, Hertz and Kalker contact,
creep saturation, adhesion, traction, braking, hunting stability and FRA track irregularity
(docs/rail.md, docs/rail_traction.md, docs/rail_contact.md)."""

from ._config.rail import run_rail_simulation as run_rail_simulation
from ._config.stability import run_stability as run_stability
from ._config.traction import run_traction as run_traction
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
from ._rail.irregularity import (
    band_variance as band_variance,
    FRA_CLASSES as FRA_CLASSES,
    fra_psd as fra_psd,
    generate_track as generate_track,
    track_header as track_header,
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
from ._rail.stability import stability_over_speeds as stability_over_speeds
from ._rail.track import (
    PerfectTrack as PerfectTrack,
    read_track_csv as read_track_csv,
    TabulatedTrack as TabulatedTrack,
    write_track_csv as write_track_csv,
)
from ._rail.traction import (
    adhesion_limit as adhesion_limit,
    critical_speed as critical_speed,
    DCSeriesMotor as DCSeriesMotor,
    LocomotiveTraction as LocomotiveTraction,
    max_torque_per_axle as max_torque_per_axle,
    max_torque_per_axle_at_slip as max_torque_per_axle_at_slip,
    motor_operating_point as motor_operating_point,
    power_limit as power_limit,
    tractive_force as tractive_force,
)
from ._rail.train_braking import (
    BRAKING_LIMITS_M as BRAKING_LIMITS_M,
    braking_distance as braking_distance,
    TrainBraking as TrainBraking,
)
from ._rail.wheel_profile import (
    ConicalProfile as ConicalProfile,
    equivalent_conicity as equivalent_conicity,
    flange_force as flange_force,
    load_profile_csv as load_profile_csv,
    rolling_radius_difference as rolling_radius_difference,
    TabulatedProfile as TabulatedProfile,
)
from ._rail.wheelset import Wheelset as Wheelset
