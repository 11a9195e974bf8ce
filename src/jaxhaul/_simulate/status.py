"""Per-run status codes: 0 is success; every failure has a code and a reason."""

import functools

import diffrax as dfx
import numpy as np

OK = 0
NO_EQUILIBRIUM = 20
NON_FINITE = 21
MASS_NOT_SPD = 22
INVALID_PARAMETERS = 30

_OWN = {
    OK: "",
    NO_EQUILIBRIUM: "no static equilibrium found at the start (Newton did not converge)",
    NON_FINITE: "non-finite (NaN or inf) values in the solution",
    MASS_NOT_SPD: "mass matrix not positive definite (masses and inertias must be > 0)",
    INVALID_PARAMETERS: "invalid parameters",
}


@functools.cache
def _diffrax_reasons() -> dict[int, str]:
    items = dfx.RESULTS._name_to_item
    reasons = {}
    for name, item in items.items():
        code = int(item._value)
        if code:
            message = dfx.RESULTS._index_to_message[code].split("\n")[0].strip()
            reasons[code] = f"solver: {name.replace('_', ' ')}" + (f" ({message})" if message else "")
    return reasons


def status_reason(code: int) -> str:
    """Human-readable reason of a status code ('' for success)."""
    code = int(code)
    if code in _OWN:
        return _OWN[code]
    return _diffrax_reasons().get(code, f"unknown status {code}")


def status_reasons(codes) -> np.ndarray:
    """Vectorised `status_reason` over an array of codes."""
    why = [status_reason(int(c)) for c in np.ravel(codes)]
    return np.array(why, dtype=object).reshape(np.shape(codes))
