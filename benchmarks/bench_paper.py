"""`carbody paper` on the shipped default case, as a user runs it (a new process, imports
included): with an empty cache (modes and the H∞ table computed) and with a warm one, beside the
same run with the H∞ table and the figures done one after the other in one process (the
obvious alternative, measured in the same run).

Targets: under 10 s cold and under 6 s warm on 2 cores.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

from ._timing import machine


def _command(out, cache, serial=False) -> float:
    # serial: one process for everything (the H∞ table and the figures one after the other)
    env = {**os.environ, "CARBODY_CACHE_DIR": cache, "CARBODY_PARALLEL": "0" if serial else "1"}
    code = "from carbody.cli import console; console()"  # what the installed `carbody` runs
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", code, "paper", "--quiet", "--out", out],
        env=env,
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - t0


def run() -> dict:
    start = machine()
    with tempfile.TemporaryDirectory() as d:
        cold = _command(f"{d}/cold", f"{d}/cache")
        warm = _command(f"{d}/warm", f"{d}/cache")
        serial_cold = _command(f"{d}/serial", f"{d}/cache-serial", serial=True)
    return {
        "paper": {
            "machine": start,
            "cold_s": cold,
            "warm_s": warm,
            "serial_cold_s": serial_cold,
            "serial_over_cold": serial_cold / cold,
            "serial_over_warm": serial_cold / warm,
            "targets": "cold < 10 s, warm < 6 s",
            "met": bool(cold < 10 and warm < 6),
        }
    }


def report(results: dict) -> str:
    r = results["paper"]
    m = r["machine"]
    return (
        f"carbody paper, {m['cpus']} cores, load {m['load_1min']:.2f}: empty cache {r['cold_s']:.2f} s, warm "
        f"{r['warm_s']:.2f} s; all in series in one process {r['serial_cold_s']:.2f} s "
        f"({r['serial_over_cold']:.2f}x cold, {r['serial_over_warm']:.2f}x warm); targets {r['targets']}, "
        f"met: {r['met']}" + ("" if r["met"] else "  <-- MISSED")
    )
