"""The assembled shell: its panels, sparse K and M, and the floor operators the modes are read with."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .geometry import ShellCarbody, Wall


@dataclass(eq=False)
class Panel:
    """One flat panel of the shell.

    Attributes
    ----------
    mesh : skfem.MeshQuad
        In the panel's own coordinates (a along ``axes[0]``, b along ``axes[1]``) [m].
    axes : tuple of ndarray
        (t1, t2, n): the in-plane unit vectors and the normal, in the carbody frame.
    origin : ndarray
        The panel's (a, b) = (0, 0) point in the carbody frame [m].
    width : float or None
        Extent along t2 [m] (None for a panel of an imported mesh).
    full, reduced : skfem.Basis
        Q9 bases with the full and the reduced (shear) quadrature; set by the assembly.
    xyz : ndarray
        Carbody-frame positions of the panel's nodes [m]; set by the assembly.
    global_nodes : ndarray of int
        Global node of each of the panel's nodes; set by the assembly.
    group : str
        Panel group (``"floor"``, ``"side_walls"``, ...).
    wall : Wall
        The panel's wall (thickness, modulus, bending factor).
    """

    mesh: object
    axes: tuple
    origin: np.ndarray
    width: float | None
    group: str = "wall"
    wall: Wall | None = None
    full: object = None
    reduced: object = None
    xyz: np.ndarray | None = None
    global_nodes: np.ndarray | None = None

    @property
    def basis(self):
        """The full-quadrature basis (probes, VTU output)."""
        return self.full


@dataclass(frozen=True)
class ShellModel:
    """Assembled shell carbody.

    Attributes
    ----------
    stiffness, mass : scipy.sparse.csr_matrix or None
        On 6 DOFs per node, ordered node-major: (Ux, Uy, Uz, Rx, Ry, Rz); None for a model
        assembled without its matrices (``assemble_shell(..., matrices=False)``).
    nodes : ndarray, shape (n_nodes, 3)
        x along the carbody (0…L), y lateral, z up (floor at 0) [m].
    floor_nodes : ndarray of int
        Nodes on the floor panel.
    carbody : ShellCarbody
    mesh_size : float
    density : float
        Wall density used [kg/m³].
    panels : list of Panel
        The flat panels with their bases and global nodes (for probes and VTU output).
    free : ndarray of int or None
        For the half model (the y ≥ 0 side of a symmetric carbody), the DOFs left free by the
        symmetry conditions on y = 0 (U_y = R_x = R_z = 0): its modes are exactly the full
        model's symmetric ones. None for the full model.
    """

    stiffness: sp.csr_matrix
    mass: sp.csr_matrix
    nodes: np.ndarray
    floor_nodes: np.ndarray
    carbody: ShellCarbody
    mesh_size: float
    density: float
    panels: list
    length: float = 0.0
    kind: str = "shell"
    free: np.ndarray | None = None

    @property
    def n_dofs(self) -> int:
        return 6 * self.nodes.shape[0]

    @property
    def half(self) -> bool:
        """Whether this is the half model of a symmetric carbody."""
        return self.free is not None

    @property
    def n_solved(self) -> int:
        """DOFs of the eigen-problem (the free ones of a half model)."""
        return self.n_dofs if self.free is None else int(self.free.size)

    def dof(self, node, component) -> np.ndarray:
        """Global DOF index of ``component`` (0–5: Ux, Uy, Uz, Rx, Ry, Rz) at ``node``."""
        return 6 * np.asarray(node) + component

    def floor_line(self, x, y=0.0) -> sp.csr_matrix:
        """Operator: DOF vector → vertical displacement Uz on the floor at positions ``x`` [m]
        along the carbody and ``y`` [m] across it (default the centre line), exact
        (scikit-fem probes of the floor panel's Q9 field)."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        y = np.broadcast_to(np.asarray(y, dtype=float), x.shape)
        if self.half:  # symmetric modes: the −y side is the mirror of the +y side
            y = np.abs(y)
        if np.any(x < -1e-9) or np.any(x > self.length + 1e-9):
            raise ValueError(f"positions {x.tolist()} m lie outside the carbody [0, {self.length}] m")
        floor = self.panels[0]
        t1, t2, n = floor.axes
        across = (np.column_stack([np.zeros_like(y), y, np.zeros_like(y)]) - floor.origin[None, :]) @ t2
        width = floor.width if floor.width is not None else np.inf  # imported meshes: unchecked
        if np.any(across < -1e-9) or np.any(across > width + 1e-9):
            raise ValueError(f"lateral positions {np.unique(y).tolist()} m lie beyond the floor's edges")
        pts = np.column_stack([np.clip(x, 0, self.length), y, np.full_like(x, floor.origin[2])])
        rel = pts - floor.origin[None, :]
        P = sp.csr_matrix(floor.basis.probes(np.vstack([rel @ t1, rel @ t2])))
        # w on the floor = n·U with n = ±e_z: pick Uz of the panel's global nodes
        cols = self.dof(floor.global_nodes, 2)
        sign = float(np.sign(n[2]))
        return sp.csr_matrix((P.data * sign, cols[P.indices], P.indptr), shape=(x.size, self.n_dofs))
