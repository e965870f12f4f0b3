"""Input checks of the FE models: messages name the field, the value and the unit.

``coupling.checks.positive`` is the same rule for the vehicle model; it cannot be shared
because coupling never imports fem (and fem is upstream of everything else).
"""

from __future__ import annotations

import math


def positive(field: str, value, unit: str) -> float:
    """``value`` as float, or ``ValueError`` naming ``field`` and ``unit`` unless finite and > 0.

    Parameters
    ----------
    field : str
        Name for the message.
    value : float
        The value to check.
    unit : str
        Its unit, for the message.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a number of {unit}, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{field} must be a positive finite number of {unit}, got {value!r}")
    return v
