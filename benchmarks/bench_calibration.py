"""`carbody calibrate` on a shipped set: 5 parameters, 5 FRF-peak targets (target: under 5 s),
beside one model evaluation (the cost of one residual vector)."""

from __future__ import annotations

import time
from importlib import resources

import numpy as np


def run() -> dict:
    from cases.calibration import Calibration

    cal = Calibration(resources.files("cases") / "calibrations" / "paper_set_a.toml")
    t0 = time.perf_counter()
    for _ in range(5):
        cal.residuals(np.log(cal.start))
    one = (time.perf_counter() - t0) / 5
    result = cal.fit()
    return {
        "calibration": {
            "seconds": result.seconds,
            "evaluations": result.evaluations,
            "one_evaluation_ms": 1e3 * one,
            "largest_residual": max(abs(t["residual_rel"]) for t in result.targets),
            "target": "< 5 s",
            "met": bool(result.seconds < 5),
        }
    }


def report(results: dict) -> str:
    r = results["calibration"]
    return (
        f"calibration 5 parameters x 5 FRF peaks: {r['seconds']:.2f} s, {r['evaluations']} evaluations of "
        f"{r['one_evaluation_ms']:.1f} ms ({r['seconds'] / (r['evaluations'] * r['one_evaluation_ms'] / 1e3):.2f}x their sum), "
        f"largest residual {r['largest_residual']:.1e}; target < 5 s, met: {r['met']}"
    )
