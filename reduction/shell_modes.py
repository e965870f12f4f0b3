"""Modal reduction of a 3-D (shell) carbody to a :class:`ModalBasis` for the vehicle model."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .basis import ModalBasis, merge_stations
from .budget import check_fits
from .identify import ModeIdentification, identify_modes
from .modes import EigenSolution, sign_rule, solve_free_free
from .solvers import pardiso_available


@dataclass(frozen=True)
class ShellModes:
    """Eigen-solution of a 3-D carbody and its identification; ``timings`` [s]:
    ``factorisation``, ``eigen`` and ``identification``."""

    solution: EigenSolution
    identification: ModeIdentification
    seconds: float
    timings: dict = field(default_factory=dict)

    @property
    def elastic_vectors(self) -> np.ndarray:
        return self.solution.vectors[:, self.solution.n_rigid :]


#: Peak memory of a shell's assembly and modal solution, bytes = BASE + PER_DOF · DOFs (the DOFs
#: solved), fitted to the peaks ``python -m benchmarks shell_scale`` measures with PARDISO in
#: node blocks (box carbody, full model 20 modes, half model 10; each size a fresh process):
#: 0.17 GB at 16k DOFs, 0.25 at 32k, 0.52 at 89k, 1.30 at 254k, 2.39 at 488k (half), 4.91 at
#: 976k, and the shipped carbody with openings 4.55 at 951k; the estimate is within +7 % / −2 %
#: of each. SuperLU's factor takes about 4 times PARDISO's (1.6 GB against 0.48 GB at 85k).
SHELL_MEMORY_BASE = 0.1e9
SHELL_MEMORY_PER_DOF = {"pardiso": 4.85e3, "superlu": 2.0e4}


def shell_memory_bytes(n_dofs: int) -> float:
    """Estimated peak memory [bytes] of assembling and solving a shell of ``n_dofs`` DOFs with
    the factorisation this installation uses (see :data:`SHELL_MEMORY_PER_DOF`)."""
    per_dof = SHELL_MEMORY_PER_DOF["pardiso" if pardiso_available() else "superlu"]
    return SHELL_MEMORY_BASE + per_dof * float(n_dofs)


def rigid_modes(nodes, symmetric_only: bool = False) -> np.ndarray:
    """Rigid-body modes of a 6-DOF-per-node model (node-major U_x U_y U_z R_x R_y R_z) from its
    ``nodes`` (n, 3) [m]: the three translations and the three rotations about the centroid;
    ``symmetric_only``: those symmetric about y = 0 (x and z translation, rotation about y)."""
    nodes = np.asarray(nodes, dtype=float)
    r = nodes - nodes.mean(axis=0)
    n = nodes.shape[0]
    out = []
    axes = (0, 2) if symmetric_only else (0, 1, 2)
    for i in axes:
        v = np.zeros((n, 6))
        v[:, i] = 1.0
        out.append(v.ravel())
    for i in (1,) if symmetric_only else (0, 1, 2):
        theta = np.eye(3)[i]
        v = np.zeros((n, 6))
        v[:, :3] = np.cross(theta, r)
        v[:, 3:] = theta
        out.append(v.ravel())
    return np.column_stack(out)


def held(K, M, free):
    """K and M with every DOF outside ``free`` held at zero, on the same DOFs: their rows and
    columns cleared, K's diagonal there set to the mean free diagonal and M's left zero.

    A held DOF is then decoupled with an infinite eigenvalue, which a shift-invert iteration
    never finds ((K − σM)⁻¹M is zero on it), so the modes are those of the free DOFs alone
    while the matrices keep whole 6-DOF node blocks for the factorisation. The diagonal of
    each held DOF must be in K's pattern (it is wherever an element touches the node)."""
    K, M = sp.csr_matrix(K), sp.csr_matrix(M)
    keep = np.zeros(K.shape[0], dtype=bool)
    keep[free] = True
    out = []
    for A in (K, M):
        rows = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr))
        data = np.where(keep[rows] & keep[A.indices], A.data, 0.0)
        out.append((rows, data, A))
    rows, data, _ = out[0]
    diag = (rows == K.indices) & ~keep[rows]
    if np.count_nonzero(diag) != np.count_nonzero(~keep):
        raise ValueError("a held DOF has no diagonal entry in the stiffness pattern")
    data[diag] = np.mean(np.abs(K.diagonal()[keep]))
    return tuple(sp.csr_matrix((d, A.indices, A.indptr), shape=A.shape) for _, d, A in out)


def solve_shell(model, n_elastic=20, *, solver="auto", node_blocks=True) -> ShellModes:
    """Lowest ``n_elastic`` elastic modes of the shell ``model`` and their labels; ``solver`` as
    in :func:`carbody.reduction.modes.solve_free_free`; ``node_blocks``: PARDISO factors in
    6-DOF node blocks (False: DOF by DOF, the same modes; a reference for tests and benchmarks).

    The full model must show exactly 6 rigid modes; a half model (``model.free`` set: the
    symmetry conditions on y = 0) exactly 3 (x and z translation, pitch), and its vectors are
    returned on every DOF (zero where the conditions hold)."""
    import time

    n = model.n_solved
    check_fits(
        f"the modal solution of a {n:,}-DOF shell",
        shell_memory_bytes(n),
        "coarsen the mesh (a larger mesh size)",
    )
    t0 = time.perf_counter()
    K, M = model.stiffness, model.mass
    if model.half:
        K, M = held(K, M, model.free)
    # the rigid-body modes are known from the nodes: Lanczos looks for the elastic ones only
    R = rigid_modes(model.nodes, symmetric_only=model.half)
    sol = solve_free_free(
        K,
        M,
        n_elastic,
        expected_rigid=3 if model.half else 6,
        solver=solver,
        rigid=R,
        dofs_per_node=6 if node_blocks else 1,
    )
    t1 = time.perf_counter()
    ident = identify_modes(
        model.nodes,
        model.mass.diagonal(),
        sol.vectors[:, sol.n_rigid :],
        sol.elastic_f_hz,
        model.length,
    )
    timings = {**sol.seconds, "identification": time.perf_counter() - t1}
    return ShellModes(sol, ident, time.perf_counter() - t0, timings)


def shell_modal_basis(
    model, modes: ShellModes, *, points=None, select=None, damping_ratio=0.02, offsets=None
) -> ModalBasis:
    """Vertical floor-centre-line displacements of chosen shell modes as a :class:`ModalBasis`.

    Parameters
    ----------
    model : carbody.fem.shell.ShellModel
    modes : ShellModes
    points : dict of str to float, optional
        Named positions ξ [m] from the carbody centre (secondary seats, mounts, outputs).
    select : sequence of int, optional
        Elastic mode indices to keep (e.g. local floor modes as well); default every mode
        labelled ``VERT-BEND-n``. Without one, the carbody has no vertical bending mode and
        this is an error that lists the ranked candidates.
    damping_ratio : float
        Modal damping of the kept modes [-].
    offsets : dict of str to float, optional
        Lateral offsets y [m] of named points that are left/right pairs (secondary springs,
        mounts): their values are the mean of the floor's vertical displacement at ±y.
    """
    ident = modes.identification
    L = model.length
    if select is None:
        select = [k for k, lab in enumerate(ident.labels) if lab.startswith("VERT-BEND")]
        if not select:
            raise ValueError(
                f"the shell model (mesh size {model.mesh_size} m) shows no vertical bending mode: {ident.verdict()}"
            )
    select = list(select)
    points = dict(points or {})
    floor = model.nodes[model.floor_nodes]
    line_x = np.unique(np.round(floor[np.abs(floor[:, 1]) < 1e-9, 0], 9))
    xi = merge_stations(line_x - L / 2, points, L)
    W = model.floor_line(np.clip(xi + L / 2, 0, L)) @ modes.elastic_vectors[:, select]
    centre = model.floor_line([L / 2]) @ modes.elastic_vectors[:, select]
    lead = model.floor_line([L]) @ modes.elastic_vectors[:, select]
    sym = np.sum(W * W[::-1], axis=0) / np.sum(W**2, axis=0)  # stations are symmetric about ξ = 0
    sign = sign_rule(centre[0], lead[0], sym)
    W = W * sign
    pairs = {}
    for name, y in (offsets or {}).items():
        if name in points and y > 0:
            x = np.array([points[name] + L / 2])
            pair = 0.5 * (model.floor_line(x, y) + model.floor_line(x, -y))
            pairs[name] = (pair @ modes.elastic_vectors[:, select])[0] * sign
    labels = []
    for k in select:
        lab = ident.labels[k]
        labels.append(lab if lab.startswith("VERT-BEND") else f"{lab}-{k + 1}")
    return ModalBasis(
        f_hz=ident.f_hz[select],
        xi=xi,
        shapes=W,
        # a half model's vectors are unit-mass on the half: the whole carbody's mode has twice it
        modal_mass=np.full(len(select), 2.0 if model.half else 1.0),
        damping_ratio=damping_ratio,
        labels=tuple(labels),
        length=L,
        points=points,
        point_values=pairs,
        source={
            "model": "shell",
            "lateral_offsets_m": {k: float(v) for k, v in (offsets or {}).items() if k in pairs},
            "mesh_size_m": model.mesh_size,
            "n_dofs": int(model.n_solved),
            "half_model": bool(model.half),
            "modes": [int(k) for k in select],
            "identification": ident.verdict(),
            "solve_seconds": modes.seconds,
        },
    )
