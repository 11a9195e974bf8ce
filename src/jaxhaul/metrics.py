"""Ride metrics one by one (`jaxhaul.ride_metrics` computes them all for a run) and ISO 2631-1
frequency weighting of whole-body vibration (docs/metrics.md)."""

from ._analysis.iso2631 import (
    vibration_dose_value as vibration_dose_value,
    WD as WD,
    weighted_rms as weighted_rms,
    weighted_signal as weighted_signal,
    Weighting as Weighting,
    weighting_factor as weighting_factor,
    weighting_response as weighting_response,
    WK as WK,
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
