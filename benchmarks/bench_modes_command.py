"""``carbody modes paper_set_a --model shell --mesh-size 0.09`` (the half model, 488k DOFs):
the whole command (a fresh process: imports, assembly, the solve, the two coarser solves of the
discretisation estimate, the NPZ, UFF and VTU files and the mode picture) against its solve
measured inside the same run, and against the command with ``CARBODY_PARALLEL=0`` (the
estimate's solves after the solve instead of beside it).

Target: the command within 1.3x of its solve.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET = 1.3
MESH = 0.09


COMMAND = [
    "-m",
    "carbody.cli",
    "modes",
    "paper_set_a",
    "--model",
    "shell",
    "--mesh-size",
    str(MESH),
    "--quiet",
]


def _command(parallel: str) -> tuple[float, str]:
    import os

    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        out = subprocess.run(
            [sys.executable, *COMMAND, "--out", str(Path(d) / "m")],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ, "CARBODY_PARALLEL": parallel},
        ).stdout
        return time.perf_counter() - t0, out


def run() -> dict:
    from benchmarks._timing import machine

    start = machine()
    serial_wall, _ = _command("0")  # the alternative: the error estimate's solves after the solve
    wall, out = _command("1")
    m = re.search(
        r"(\d+) DOFs, ([\d.]+) s \(its solve ([\d.]+) s; the error estimate's coarser shells ([\d.]+) s more, "
        r"(?:computed beside it|after it)\); files ([\d.]+) s",
        out,
    )
    dofs, modes_s, solve_s, estimate_s, files_s = (float(x) for x in m.groups())
    return {
        "machine": start,
        "mesh_size_m": MESH,
        "dofs": int(dofs),
        "command_s": wall,
        "command_serial_s": serial_wall,
        "modes_s": modes_s,
        "solve_s": solve_s,
        "estimate_s": estimate_s,
        "files_s": files_s,
        "ratio_to_solve": wall / solve_s,
        "target": f"the command within {TARGET}x of its solve",
        "met": bool(wall <= TARGET * solve_s),
    }


def report(r: dict) -> str:
    return (
        f"carbody modes, half shell {r['dofs']:,} DOFs (mesh {r['mesh_size_m']} m): command {r['command_s']:.1f} s, its solve "
        f"{r['solve_s']:.1f} s, then {r['estimate_s']:.1f} s more for the error estimate's coarser solves, files {r['files_s']:.1f} s; "
        f"{r['ratio_to_solve']:.2f}x its solve; the command with CARBODY_PARALLEL=0 {r['command_serial_s']:.1f} s "
        f"({r['command_serial_s'] / r['command_s']:.2f}x); target {r['target']}, "
        f"met: {r['met']}" + ("" if r["met"] else "  <-- MISSED")
    )
