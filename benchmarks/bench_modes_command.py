"""``carbody modes paper_set_a --model shell --mesh-size 0.09`` (the half model, 488k DOFs):
the whole command (a fresh process: imports, assembly, the solve, the two coarser solves of the
discretisation estimate, the NPZ, UFF and VTU files and the mode picture) against its solve
measured inside the same run.

Target: the command within 1.3x of its solve. Beside it, the ratio to the shell's assembly
and solve together (the coarser shells of the estimate, the files and the start left over).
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


def run() -> dict:
    from benchmarks._timing import machine

    start = machine()
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        out = subprocess.run(
            [sys.executable, *COMMAND, "--out", str(Path(d) / "m")],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        wall = time.perf_counter() - t0
    m = re.search(
        r"(\d+) DOFs, ([\d.]+) s \(its solve ([\d.]+) s; the error estimate's coarser shells ([\d.]+) s more\); "
        r"files ([\d.]+) s",
        out,
    )
    dofs, modes_s, solve_s, estimate_s, files_s = (float(x) for x in m.groups())
    return {
        "machine": start,
        "mesh_size_m": MESH,
        "dofs": int(dofs),
        "command_s": wall,
        "modes_s": modes_s,
        "solve_s": solve_s,
        "estimate_s": estimate_s,
        "files_s": files_s,
        "ratio_to_solve": wall / solve_s,
        # the shell's assembly and solve, the estimate's coarser shells left out
        "ratio_to_assembly_and_solve": wall / (modes_s - estimate_s),
        "target": f"the command within {TARGET}x of its solve",
        "met": bool(wall <= TARGET * solve_s),
    }


def report(r: dict) -> str:
    return (
        f"carbody modes, half shell {r['dofs']:,} DOFs (mesh {r['mesh_size_m']} m): command {r['command_s']:.1f} s, its solve "
        f"{r['solve_s']:.1f} s, {r['estimate_s']:.1f} s more for the error estimate's coarser solves, files {r['files_s']:.1f} s; "
        f"{r['ratio_to_solve']:.2f}x its solve ({r['ratio_to_assembly_and_solve']:.2f}x its assembly and solve); "
        f"target {r['target']}, "
        f"met: {r['met']}" + ("" if r["met"] else "  <-- MISSED")
    )
