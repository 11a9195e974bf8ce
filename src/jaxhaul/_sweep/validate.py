"""Design checks before solving: a design that would be nonsense is flagged, not simulated.

The rules are the config's ([vehicle.params]): every parameter finite, those in
`vehicle.positive_parameters()` (masses, inertias, lengths, tire stiffness) > 0, all others
(stiffness, damping, coefficients) >= 0.
"""

import numpy as np

from .._vehicle.kinds import AnyVehicle

INVALID_PREFIX = "invalid parameters: "


def invalid_reasons(
    cls: type[AnyVehicle], designs: dict[str, np.ndarray]
) -> np.ndarray:
    """Per design: '' if valid, else 'invalid parameters: <name> = <value> (must be ...); ...'."""
    positive = set(cls().positive_parameters())
    n = len(next(iter(designs.values())))
    messages: dict[int, list[str]] = {}
    for name, values in designs.items():
        v = np.asarray(values, dtype=np.float64)
        finite = np.isfinite(v)
        rule = "> 0" if name in positive else ">= 0"
        outside = (v <= 0) if name in positive else (v < 0)
        for i in np.flatnonzero(~finite | outside):
            why = "must be finite" if not finite[i] else f"must be {rule}"
            messages.setdefault(int(i), []).append(f"{name} = {v[i]:.6g} ({why})")
    reasons = np.full(n, "", dtype=object)
    for i, parts in messages.items():
        reasons[i] = INVALID_PREFIX + "; ".join(parts)
    return reasons
