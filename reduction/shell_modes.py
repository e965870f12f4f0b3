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
#: node blocks (box carbody, full model 20 modes solved at once, half model 10; each size a
#: fresh process): 0.18 GB at 16k DOFs, 0.32 at 45k, 0.70 at 127k, 1.24 at 250k, 2.39 at 488k
#: (half), 4.84 at 976k, and the shipped carbody with openings 4.48 at 951k; the estimate is
#: within +6 % / −0 % of each. SuperLU's factor takes about 4 times PARDISO's (1.6 GB against
#: 0.48 GB at 85k).
SHELL_MEMORY_BASE = 0.1e9
SHELL_MEMORY_PER_DOF = {"pardiso": 4.85e3, "superlu": 2.0e4}
#: What a full model solved by its halves holds beside a half's solution: its modes on the
#: whole, bytes per full-model DOF (its K and M are not assembled; 976k-DOF box: 2.67 GB
#: measured, 0.36 GB at 89k).
SHELL_MEMORY_WHOLE_PER_DOF = 0.2e3


def shell_memory_bytes(n_dofs: int, by_halves: bool = False) -> float:
    """Estimated peak memory [bytes] of assembling and solving a shell of ``n_dofs`` DOFs with
    the factorisation this installation uses (see :data:`SHELL_MEMORY_PER_DOF`).

    Parameters
    ----------
    n_dofs : int
        DOFs solved (a full model's, also when ``by_halves``).
    by_halves : bool
        The full model of a symmetric carbody solved as its two halves
        (:func:`solve_shell_by_halves`): one half's solution at a time, beside the whole
        model's modes.
    """
    per_dof = SHELL_MEMORY_PER_DOF["pardiso" if pardiso_available() else "superlu"]
    if by_halves:
        return SHELL_MEMORY_BASE + per_dof * 0.5 * float(n_dofs) + SHELL_MEMORY_WHOLE_PER_DOF * float(n_dofs)
    return SHELL_MEMORY_BASE + per_dof * float(n_dofs)


#: The reflection y → −y on a node's 6 DOFs (U_x U_y U_z R_x R_y R_z): U_y changes sign, and so
#: do the rotations about x and z (a rotation is a pseudovector).
MIRROR = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
#: DOFs a half model holds on y = 0 for the full model's symmetric and antisymmetric modes.
HELD_ON_PLANE = {"symmetric": (1, 3, 5), "antisymmetric": (0, 2, 4)}


def rigid_modes(nodes, symmetric_only: bool = False, *, side: str | None = None) -> np.ndarray:
    """Rigid-body modes of a 6-DOF-per-node model (node-major U_x U_y U_z R_x R_y R_z) from its
    ``nodes`` (n, 3) [m]: the three translations and the three rotations about the centroid;
    ``symmetric_only`` (or ``side="symmetric"``): those symmetric about y = 0 (x and z
    translation, rotation about y); ``side="antisymmetric"``: the others (y translation,
    rotations about x and z through a point of y = 0)."""
    if side is None:
        side = "symmetric" if symmetric_only else "all"
    if side not in ("all", "symmetric", "antisymmetric"):
        raise ValueError(f"side must be 'all', 'symmetric' or 'antisymmetric', got {side!r}")
    nodes = np.asarray(nodes, dtype=float)
    centre = nodes.mean(axis=0)
    if side != "all":  # a mirror mode turns about an axis in the plane of symmetry
        centre[1] = 0.0
    r = nodes - centre
    n = nodes.shape[0]
    out = []
    translations = {"all": (0, 1, 2), "symmetric": (0, 2), "antisymmetric": (1,)}[side]
    rotations = {"all": (0, 1, 2), "symmetric": (1,), "antisymmetric": (0, 2)}[side]
    for i in translations:
        v = np.zeros((n, 6))
        v[:, i] = 1.0
        out.append(v.ravel())
    for i in rotations:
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
    gone = np.flatnonzero(~keep)
    # the held columns cleared over the whole pattern, the held rows (a plane's few DOFs) by
    # their own runs: no row index per entry (488k-DOF half: 0.21 s against 0.33-0.95 s)
    out = []
    for A in (K, M):
        data = A.data * keep[A.indices]
        lens = A.indptr[gone + 1] - A.indptr[gone]
        runs = np.repeat(A.indptr[gone] - np.cumsum(lens) + lens, lens) + np.arange(lens.sum())
        data[runs] = 0.0
        out.append((A, data, runs, lens))
    _, data, runs, lens = out[0]
    diag = runs[K.indices[runs] == np.repeat(gone, lens)]
    if diag.size != gone.size:
        raise ValueError("a held DOF has no diagonal entry in the stiffness pattern")
    data[diag] = np.mean(np.abs(K.diagonal()[keep]))
    return tuple(sp.csr_matrix((d, A.indices, A.indptr), shape=A.shape) for A, d, _, _ in out)


def solve_shell(model, n_elastic=20, *, solver="auto", node_blocks=True) -> ShellModes:
    """Lowest ``n_elastic`` elastic modes of the shell ``model`` and their labels; ``solver`` as
    in :func:`carbody.reduction.modes.solve_free_free`; ``node_blocks``: PARDISO factors in
    6-DOF node blocks (False: DOF by DOF, the same modes; a reference for tests and benchmarks).

    The full model must show exactly 6 rigid modes; a half model (``model.free`` set: the
    symmetry conditions on y = 0) exactly 3 (x and z translation, pitch), and its vectors are
    returned on every DOF (zero where the conditions hold)."""
    import time

    if model.stiffness is None:
        raise ValueError(
            "this shell model was built without its matrices (for its mesh alone): assemble it with "
            "matrices=True to solve it, or solve its half model's carbody by solve_shell_by_halves"
        )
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


def mirror_nodes(full_nodes, half_nodes, length: float) -> tuple[np.ndarray, np.ndarray]:
    """For each node of a full model, the node of its half model (the y ≥ 0 side) at the same
    place or at its mirror image, and whether it is the image (y < 0).

    Parameters
    ----------
    full_nodes, half_nodes : ndarray, shape (n, 3)
        Node coordinates [m] of the full and the half model.
    length : float
        Carbody length [m]: nodes match to 1e-6·max(1, length), the assembly's own tolerance.
        A node without its match in the half model is refused.
    """
    tol = 1e-6 * max(1.0, float(length))
    full = np.asarray(full_nodes, dtype=float)
    mirrored = full[:, 1] < 0.0
    image = np.column_stack([full[:, 0], np.abs(full[:, 1]), full[:, 2]])
    keys = np.round(np.vstack([np.asarray(half_nodes, dtype=float), image]) / tol).astype(np.int64)
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    n_half = len(half_nodes)
    where = np.full(inverse.max() + 1, -1)
    where[inverse[:n_half]] = np.arange(n_half)
    node = where[inverse[n_half:]]
    if np.any(node < 0):
        raise ValueError(
            f"{np.count_nonzero(node < 0)} nodes of the full model have no mirror in the half model: "
            "the two are not the same symmetric carbody and mesh"
        )
    return node, mirrored


def mirrored_mass_diagonal(half, node) -> np.ndarray:
    """The full model's mass diagonal from its half model's: each full node takes its half
    node's (``node`` as :func:`mirror_nodes` gives it), a node on y = 0 twice it (the panels of
    both sides meet there, and a mass on the plane is shared half and half).

    Parameters
    ----------
    half : ShellModel
        The half model.
    node : ndarray of int
        The half node of every full node.
    """
    d = half.mass.diagonal().reshape(-1, 6)
    on_plane = np.abs(half.nodes[:, 1]) < 1e-9 * max(1.0, half.length)
    return (d * np.where(on_plane, 2.0, 1.0)[:, None])[node].ravel()


#: Modes each side's first solve finds beyond half of those asked for.
SIDE_MARGIN = 2


def solve_shell_by_halves(full, half, n_elastic=20, *, solver="auto", node_blocks=True) -> ShellModes:
    """The full model's lowest ``n_elastic`` elastic modes from its half model, exactly: a
    carbody symmetric about y = 0 has symmetric and antisymmetric modes only, the half model
    with U_y = R_x = R_z = 0 on the plane gives the first, with U_x = U_z = R_y = 0 the second,
    and each mode is mirrored onto the full model's DOFs and mass-normalised on them.

    Each side first finds half the modes and :data:`SIDE_MARGIN` more; a side is solved again
    for more while fewer than ``n_elastic`` modes lie below the highest frequency both sides
    have reached. Two solves of half the DOFs cost less than one of the whole (976k-DOF box:
    see ``python -m benchmarks shell_scale``) and hold a factor of half the size.

    Parameters
    ----------
    full, half : ShellModel
        The same symmetric carbody and mesh, whole and as its y ≥ 0 half (``half.free`` set);
        the full model's matrices are not read (it may be built without them).
    n_elastic : int
        Elastic modes wanted.
    solver, node_blocks
        As in :func:`solve_shell`.

    Returns
    -------
    ShellModes
        On the full model's DOFs, with its 6 rigid modes, labelled on the full model;
        ``timings`` add both sides' factorisations and eigen-solutions.
    """
    import time

    if full.half or not half.half:
        raise ValueError("solve_shell_by_halves takes the full model and its half model, in that order")
    if isinstance(n_elastic, bool) or int(n_elastic) != n_elastic or n_elastic < 1:
        raise ValueError(f"n_elastic must be a positive integer, got {n_elastic!r}")
    check_fits(
        f"the modal solution of a {full.n_dofs:,}-DOF shell by its halves",
        shell_memory_bytes(full.n_dofs, by_halves=True),
        "coarsen the mesh (a larger mesh size)",
    )
    t0 = time.perf_counter()
    node, mirrored = mirror_nodes(full.nodes, half.nodes, full.length)
    on_plane = np.flatnonzero(np.abs(half.nodes[:, 1]) < 1e-9 * max(1.0, full.length))
    every = np.arange(half.n_dofs)
    want = {side: min(n_elastic, -(-n_elastic // 2) + SIDE_MARGIN) for side in HELD_ON_PLANE}
    sols, timings = {}, {"factorisation": 0.0, "eigen": 0.0}
    while True:
        for side, held_dofs in HELD_ON_PLANE.items():
            if side in sols and sols[side].elastic_f_hz.size == want[side]:
                continue
            free = np.setdiff1d(every, np.concatenate([6 * on_plane + c for c in held_dofs]))
            K, M = held(half.stiffness, half.mass, free)
            sols[side] = solve_free_free(
                K,
                M,
                want[side],
                expected_rigid=3,
                solver=solver,
                rigid=rigid_modes(half.nodes, side=side),
                dofs_per_node=6 if node_blocks else 1,
            )
            del K, M
            for key in timings:
                timings[key] += sols[side].seconds.get(key, 0.0)
        # the modes known to be complete: below the highest frequency a side with modes left unfound reached
        reached = [s.elastic_f_hz[-1] for side, s in sols.items() if want[side] < n_elastic]
        bound = min(reached, default=np.inf)
        known = sum(int(np.count_nonzero(s.elastic_f_hz <= bound)) for s in sols.values())
        if known >= n_elastic:
            break
        short = min(
            (side for side in sols if want[side] < n_elastic), key=lambda sd: sols[sd].elastic_f_hz[-1]
        )
        want[short] = min(n_elastic, want[short] + max(1, n_elastic - known + SIDE_MARGIN))
    t1 = time.perf_counter()
    vectors, f, rigid = [], [], []
    for side, sol in sols.items():
        sign = np.where(mirrored[:, None], MIRROR if side == "symmetric" else -MIRROR, 1.0)
        V = (sol.vectors.reshape(half.nodes.shape[0], 6, -1)[node] * sign[:, :, None]).reshape(
            full.n_dofs, -1
        )
        vectors.append(V)
        f.append(sol.f_hz)
        rigid.append(np.arange(sol.f_hz.size) < sol.n_rigid)
    V, f, rigid = np.hstack(vectors), np.concatenate(f), np.concatenate(rigid)
    order = np.concatenate(
        [np.flatnonzero(rigid), np.flatnonzero(~rigid)[np.argsort(f[~rigid], kind="stable")]]
    )
    keep = order[: int(rigid.sum()) + n_elastic]
    # each side's modes are unit-mass on the half, and the whole carbody carries twice the
    # half's mass in every mirrored pair of DOFs (on y = 0, both sides' panels): the mirrored
    # mode has twice the modal mass
    V, f = V[:, keep] / np.sqrt(2.0), f[keep]
    cutoff = next(iter(sols.values())).rigid_cutoff_hz
    timings["eigen"] += time.perf_counter() - t1  # mirroring and normalising
    sol = EigenSolution(f, V, int(rigid.sum()), cutoff, dict(timings))
    t2 = time.perf_counter()
    ident = identify_modes(
        full.nodes, mirrored_mass_diagonal(half, node), V[:, sol.n_rigid :], sol.elastic_f_hz, full.length
    )
    timings["identification"] = time.perf_counter() - t2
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
