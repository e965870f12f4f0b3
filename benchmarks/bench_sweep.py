"""A 200-case ride study (10 speeds × 10 seeds × 2 designs, 60 s each): 2 local workers vs 1,
on the idle machine and on the machine kept busy by two other processes spinning on its cores.

Targets (idle): under 60 s on 2 cores, and at least 1.8x faster on 2 workers than serially
(both with single-threaded BLAS, as the workers run). The busy machine is reported beside.
"""

from __future__ import annotations

import os
import tempfile
import time

from carbody.analyses.executors import make_executor
from carbody.analyses.study import load_study, run_study

from ._timing import busy, machine


def _timed(kind, workers):
    study = load_study("ride_speed_seed")
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        with make_executor(kind, workers) as ex:
            res = run_study(study, out, executor=ex, progress=False)
        return time.perf_counter() - t0, res


def run() -> dict:
    start = machine()
    t1, r1 = _timed("serial", 1)
    t2, r2 = _timed("local", 2)
    same = all(
        a["rms_carbody_centre"] == b["rms_carbody_centre"] for a, b in zip(r1.rows, r2.rows, strict=True)
    )
    return {
        "ride_study_200": {
            "rows": len(r1.rows),
            "machine": start,
            "cores": os.cpu_count(),
            "serial_s": t1,
            "two_workers_s": t2,
            "speedup": t1 / t2,
            "identical_results": same,
            "target": "2 workers < 60 s, speedup >= 1.8",
            "met": bool(t2 < 60 and t1 / t2 >= 1.8),
        },
        "busy": _busy(),
    }


def _busy() -> dict:
    """The same study with two other processes spinning on the cores."""
    with busy(2):
        start = machine()
        t1, _ = _timed("serial", 1)
        t2, _ = _timed("local", 2)
    return {"machine": start, "serial_s": t1, "two_workers_s": t2, "speedup": t1 / t2}


def report(r: dict) -> str:
    s = r["ride_study_200"]
    return (
        f"ride study {s['rows']} rows, {s['machine']['cpus']} cores, load {s['machine']['load_1min']:.2f}, 1 BLAS "
        f"thread a worker: serial {s['serial_s']:.1f} s, 2 local workers {s['two_workers_s']:.1f} s "
        f"({s['speedup']:.2f}x, identical results: {s['identical_results']}; target < 60 s and >= 1.8x, met: {s['met']})"
        + ("" if s["met"] else "  <-- MISSED")
        + f"\n  busy machine (2 other processes spinning, load {r['busy']['machine']['load_1min']:.2f}): serial "
        f"{r['busy']['serial_s']:.1f} s, 2 local workers {r['busy']['two_workers_s']:.1f} s ({r['busy']['speedup']:.2f}x)"
    )
