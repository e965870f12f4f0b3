"""Timing helpers: best-of-N wall time."""

from __future__ import annotations

import time


def best_time(fn, repeat: int = 5, number: int = 1) -> float:
    """Best wall time [s] of ``number`` calls of ``fn`` over ``repeat`` runs (per call)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best
