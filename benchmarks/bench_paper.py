"""`carbody paper` end to end (target: under 30 s on 2 cores)."""

from __future__ import annotations

import tempfile
import time


def run() -> dict:
    from cases.paper import reproduce

    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        reproduce(out, progress=False)
        t = time.perf_counter() - t0
    return {"paper": {"seconds": t, "target": "< 30 s", "met": bool(t < 30)}}


def report(results: dict) -> str:
    r = results["paper"]
    return f"carbody paper end to end: {r['seconds']:.2f} s (target < 30 s, met: {r['met']})"
