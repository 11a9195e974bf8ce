"""Figures for people: the seed-000 time-history set, frequency responses, the bench, the family
analyses (tuning, Lipschitz, bound, calibration) and the fleet's stopping distances (matplotlib).

The only part of jaxhaul that imports matplotlib; object-oriented API only (no pyplot): functions
take or return Axes and Figures and never call show().
"""

from ._bench import plot_bench as plot_bench
from ._bench import plot_bench_sweep as plot_bench_sweep
from ._bench import plot_bench_traces as plot_bench_traces
from ._families import member_label as member_label
from ._families import plot_bound as plot_bound
from ._families import plot_calibration as plot_calibration
from ._families import plot_lipschitz as plot_lipschitz
from ._families import plot_tune as plot_tune
from ._families import plot_tune_response as plot_tune_response
from ._fleet import plot_stop as plot_stop
from ._rail import plot_rail_run as plot_rail_run, plot_stability as plot_stability
from ._traction import plot_traction as plot_traction
from ._ramp import plot_ramp as plot_ramp
from ._turn import plot_turn as plot_turn
from ._frequency import plot_frequency_responses as plot_frequency_responses
from ._frequency import plot_frf_set as plot_frf_set
from ._time_histories import (
    available_figures as available_figures,
    make_figures as make_figures,
    plot_accelerations as plot_accelerations,
    plot_body_acceleration as plot_body_acceleration,
    plot_body_angles as plot_body_angles,
    plot_body_heave as plot_body_heave,
    plot_coordinates as plot_coordinates,
    plot_longitudinal_acceleration as plot_longitudinal_acceleration,
    plot_power as plot_power,
    plot_run as plot_run,
    plot_tire_forces as plot_tire_forces,
    plot_constraint_forces as plot_constraint_forces,
)
