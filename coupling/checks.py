"""Input checks shared by the description objects: messages name the field, value and unit."""

from __future__ import annotations

import math


def positive(field: str, value, unit: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as float, or raise ``ValueError`` naming ``field`` and ``unit`` unless it
    is finite and > 0 (>= 0 with ``allow_zero``)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a number of {unit}, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        need = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{field} must be a {need} finite number of {unit}, got {value!r}")
    return v


def finite(field: str, value, unit: str) -> float:
    """Return ``value`` as float, or raise ``ValueError`` naming ``field`` and ``unit`` unless it
    is finite."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a number of {unit}, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{field} must be a finite number of {unit}, got {value!r}")
    return v
