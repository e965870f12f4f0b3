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


def signal(field: str, values, *, min_size: int = 1):
    """``values`` as a 1-D float array, or ``ValueError`` naming ``field`` unless it is 1-D,
    holds at least ``min_size`` samples and only finite ones.

    Parameters
    ----------
    field : str
        Name for the message.
    values : array_like
        The samples.
    min_size : int
        Fewest samples accepted.
    """
    import numpy as np

    a = np.asarray(values, dtype=float)
    if a.ndim != 1 or a.size < min_size:
        raise ValueError(f"{field} must be a 1-D array of at least {min_size} samples, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{field} holds NaN or infinite values")
    return a
