"""Assemble and solve a generated shell carbody: its half model, or its full model, which a
carbody symmetric about y = 0 solves exactly as its two halves
(:func:`carbody.reduction.shell_modes.solve_shell_by_halves`: 976k DOFs, 2 cores, 3.4 GB
instead of 4.9 GB and about 10 % faster than the whole at once)."""

from __future__ import annotations

from carbody.fem.shell import assemble_shell
from carbody.reduction.shell_modes import solve_shell, solve_shell_by_halves


def solve_generated_shell(carbody, mesh_size: float, half: bool, n_elastic: int):
    """(model, ShellModes) of ``carbody`` meshed at ``mesh_size`` [m]: the half model
    (``half``), or the full model with its ``n_elastic`` lowest elastic modes, found by its
    two halves where the carbody is symmetric."""
    model = assemble_shell(carbody, mesh_size, half=half)
    if half or not carbody.symmetric:
        return model, solve_shell(model, n_elastic)
    return model, solve_shell_by_halves(model, assemble_shell(carbody, mesh_size, half=True), n_elastic)
