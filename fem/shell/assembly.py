"""Assembly of a shell carbody: every panel's element matrices scattered onto merged 6-DOF nodes,
the smeared mass, the half model's symmetry conditions, and shells from imported meshes."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementQuad2, MeshQuad

from ..inputs import positive
from .forms import FULL, REDUCED, _panel_components
from .geometry import ShellCarbody, Wall
from .meshing import _across, _axial_lines, _panels
from .model import Panel, ShellModel


def assembly_threads(n_panels: int) -> int:
    """Threads the panels are assembled on: one a panel, at most one a core and 4 (each panel
    in flight holds its element values).

    Parameters
    ----------
    n_panels : int
        Panels to assemble.
    """
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return max(1, min(n_panels, cores, 4))


def _panel_basis(p) -> None:
    """The panel's scikit-fem bases (full and reduced quadrature) and its nodes in 3-D."""
    p.full = Basis(p.mesh, ElementQuad2(), intorder=FULL)
    p.reduced = Basis(p.mesh, ElementQuad2(), intorder=REDUCED)
    loc = p.full.doflocs  # (2, n_s): local (a, b) coordinates
    t1, t2, _ = p.axes
    p.xyz = p.origin[None, :] + loc[0][:, None] * t1[None, :] + loc[1][:, None] * t2[None, :]


def _assemble_panels(panels, rho: float, scale: float, matrices: bool = True):
    """K, M and the merged global nodes of a list of flat panels (each with its ``wall``; each
    gets ``global_nodes``); without ``matrices``, K and M are None."""
    with ThreadPoolExecutor(assembly_threads(len(panels))) as pool:
        list(pool.map(_panel_basis, panels))
    allc = np.vstack([p.xyz for p in panels])
    key = np.round(allc / (1e-6 * max(1.0, scale)))
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    nodes = allc[first]
    n_nodes = nodes.shape[0]
    start = 0
    for p in panels:
        ns = p.xyz.shape[0]
        p.global_nodes = inverse.ravel()[start : start + ns]
        start += ns
    if not matrices:
        return None, None, nodes
    K, M = panel_sum(panels, rho, n_nodes)
    # K and M are symmetric to the bit by construction (every block pair is an exact transpose
    # pair, T is applied symmetrically, and the panels are summed in one order; a test checks it)
    return K, M, nodes


def panel_csr(p, rho: float, n_nodes: int):
    """(K, M) of one panel in CSR on 6 DOFs per node (node-major), from its components
    (:func:`carbody.fem.shell.forms._panel_components`).

    Parameters
    ----------
    p : Panel
        With its bases and ``global_nodes``.
    rho : float
        Density [kg/m³] of the mass matrix.
    n_nodes : int
        Global nodes.
    """
    rows, cols, k, m = _panel_components(p, rho)
    return component_csr(rows, cols, k, n_nodes), component_csr(rows, cols, m, n_nodes)


def panel_sum(panels, rho: float, n_nodes: int):
    """(K, M) in CSR on 6 DOFs per node (node-major), summed over panels.

    The panels are assembled on threads (:func:`assembly_threads`; scikit-fem's and NumPy's
    array work releases the interpreter lock: 976k DOFs, 2 cores, 6.5 s against 4.4 s), the
    largest first, and summed in the given order, so the sums do not depend on the threads.

    Parameters
    ----------
    panels : sequence of Panel
        With bases and ``global_nodes`` (as :func:`_assemble_panels` leaves them).
    rho : float
        Density [kg/m³] of the mass matrix.
    n_nodes : int
        Global nodes.
    """
    order = sorted(range(len(panels)), key=lambda i: -panels[i].full.nelems)
    with ThreadPoolExecutor(assembly_threads(len(panels))) as pool:
        done = dict(zip(order, pool.map(lambda i: panel_csr(panels[i], rho, n_nodes), order), strict=True))
    K = M = None
    for i in range(len(panels)):
        Kp, Mp = done.pop(i)  # each panel's pair is let go once summed
        K, M = (Kp, Mp) if K is None else (K + Kp, M + Mp)
    return K, M


def component_csr(rows, cols, comps: dict, n_nodes: int) -> sp.csr_matrix:
    """The CSR matrix (6 DOFs per node, node-major, sorted indices) of one panel.

    Parameters
    ----------
    rows, cols : ndarray of int
        The panel's node pairs (global nodes), each pair once.
    comps : dict
        {(a, b): values on the node pairs} of the component pairs present.
    n_nodes : int
        Global nodes.

    Built in place of a triplet conversion: the node pairs are sorted once, and the DOF row
    (r, a) is then the pairs of node row r, each with the components b of (a, b), in order —
    gathered from one array per a without sorting the DOF entries themselves."""
    order = np.lexsort((cols, rows))
    rows, cols = rows[order], cols[order]
    node_rows, starts, counts = np.unique(rows, return_index=True, return_counts=True)
    S = [np.array([b for b in range(6) if (a, b) in comps], dtype=np.int64) for a in range(6)]
    width = np.array([s.size for s in S])
    # per a, the (pair, b) values and columns, pair-major: a DOF row is one contiguous run
    vals = [
        np.stack([comps[(a, b)][order] for b in S[a]], axis=1).ravel() if S[a].size else np.empty(0)
        for a in range(6)
    ]
    idx = [(6 * cols[:, None] + S[a][None, :]).ravel() for a in range(6)]
    base = np.concatenate([[0], np.cumsum([v.size for v in vals])])
    src = base[None, :-1] + starts[:, None] * width[None, :]  # (node row, a): where the run starts
    length_flat = (counts[:, None] * width[None, :]).ravel()
    dst = np.concatenate([[0], np.cumsum(length_flat)[:-1]])
    gather = np.arange(int(length_flat.sum())) + np.repeat(src.ravel() - dst, length_flat)
    n = 6 * n_nodes
    row_length = np.zeros(n, dtype=np.int64)
    row_length[(6 * node_rows[:, None] + np.arange(6)[None, :]).ravel()] = length_flat
    indptr = np.concatenate([[0], np.cumsum(row_length)])
    out = sp.csr_matrix(
        (np.concatenate(vals)[gather], np.concatenate(idx)[gather].astype(np.int32), indptr), shape=(n, n)
    )
    out.has_sorted_indices = True
    return out


#: The most DOFs a generated shell may have: the assembly alone peaks at about 2.5 kB per DOF.
MAX_SHELL_DOFS = 4_000_000


def estimated_dofs(carbody: ShellCarbody, mesh_size: float) -> int:
    """DOFs of the shell :func:`assemble_shell` would build, counted from the geometry (no mesh).

    Parameters
    ----------
    carbody : ShellCarbody
    mesh_size : float
        Element size [m].
    """
    h = positive("mesh_size", mesh_size, "m")
    nx = _axial_lines(carbody, h).size - 1
    across = [
        _across(carbody, a, b, g, h).size - 1
        for (a, b), g in zip(carbody.section.edges, carbody.section.groups, strict=True)
    ]
    # Q9 panels: (2 nx + 1)(2 ns + 1) nodes each; shared edge nodes counted once (openings
    # remove some: an upper bound then)
    nodes = sum((2 * nx + 1) * (2 * ns) for ns in across)
    return 6 * nodes


def assemble_shell(
    carbody: ShellCarbody, mesh_size: float, *, half: bool = False, matrices: bool = True
) -> ShellModel:
    """Assemble K and M of the shell carbody with panels of about ``mesh_size`` [m] elements.

    ``half``: only the y ≥ 0 side of a symmetric carbody with symmetry conditions on y = 0,
    whose modes are the full model's symmetric ones (vertical bending among them) at about
    half the DOFs; the mesh is the full model's own half (its floor and roof always have a
    mesh line on y = 0). A mesh whose DOF count (estimated first) exceeds
    :data:`MAX_SHELL_DOFS` is refused. Without ``matrices`` the model has its mesh, nodes
    and panels but no K and M (None): the full model of a symmetric carbody whose modes come
    from its half (:func:`carbody.reduction.shell_modes.solve_shell_by_halves`) needs no more,
    and its assembly is most of the time and memory of building it.
    """
    h = positive("mesh_size", mesh_size, "m")
    if half and not carbody.symmetric:
        raise ValueError(
            "the half model needs a carbody symmetric about y = 0: an opening on one side breaks it"
        )
    n_est = estimated_dofs(carbody, h) // (2 if half else 1)
    if n_est > MAX_SHELL_DOFS:
        raise ValueError(
            f"mesh_size = {h} m gives about {n_est:,} DOFs, above the {MAX_SHELL_DOFS:,} a shell may have: "
            "use a larger mesh size"
        )
    panels = _panels(carbody, h, half)
    K, M, nodes = _assemble_panels(panels, 1.0, carbody.length, matrices)  # M is linear in ρ: scaled below
    rho = carbody.wall.density
    if carbody.mass is not None:  # smeared: the walls left after the openings carry the mass
        rho = carbody.mass / (
            (2 if half else 1) * sum(p.wall.thickness * float(np.sum(p.full.dx)) for p in panels)
        )
    M = None if M is None else M * rho
    free = None
    if half:
        on_plane = np.flatnonzero(np.abs(nodes[:, 1]) < 1e-9 * carbody.length)
        fixed = np.concatenate([6 * on_plane + c for c in (1, 3, 5)])  # U_y, R_x, R_z
        free = np.setdiff1d(np.arange(6 * nodes.shape[0]), fixed)
    floor_nodes = np.unique(panels[0].global_nodes)
    if carbody.lumped and matrices:
        M = M.tolil()
        on_line = floor_nodes[np.abs(nodes[floor_nodes, 1]) < 1e-9]
        share = 0.5 if half else 1.0  # a mass on the plane of symmetry: half of it on each side
        for x, m in carbody.lumped:
            dist = np.abs(nodes[on_line, 0] - x)
            near = on_line[dist <= dist.min() + 1e-9]
            for nd in near:
                for c in range(3):
                    M[6 * nd + c, 6 * nd + c] += share * m / near.size
        M = M.tocsr()
    return ShellModel(
        K, M, nodes, floor_nodes, carbody, h, float(rho), panels, length=carbody.length, free=free
    )


def panels_from_mesh(mesh):
    """Flat panels from a ``meshio.Mesh`` of quadrilaterals (e.g. a Gmsh mesh of the carbody
    walls): elements are grouped by their plane, each group is projected onto its plane and
    becomes one scikit-fem ``MeshQuad``. The carbody axis is x; the floor is the lowest
    horizontal panel."""
    quads = [c.data[:, :4] for c in mesh.cells if c.type in ("quad", "quad8", "quad9")]
    if not quads:
        raise ValueError("the mesh has no quadrilateral cells (quad, quad8 or quad9)")
    quads = np.vstack(quads)
    pts = np.asarray(mesh.points, dtype=float)
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(len(pts))])
    pts = pts - np.array([pts[:, 0].min(), 0.0, 0.0])  # x from the carbody's end
    P = pts[quads]  # (n_el, 4, 3)
    n = np.cross(P[:, 2] - P[:, 0], P[:, 3] - P[:, 1])
    n /= np.linalg.norm(n, axis=1)[:, None]
    flip = np.sign(n[np.arange(len(n)), np.argmax(np.abs(n) > 1e-6, axis=1)])
    n *= flip[:, None]  # one orientation per plane
    d = np.einsum("ij,ij->i", n, P[:, 0])
    scale = np.ptp(pts, axis=0).max()
    key = np.column_stack([np.round(n, 6), np.round(d / scale, 6)])
    _, group = np.unique(key, axis=0, return_inverse=True)
    panels = []
    for g in np.unique(group):
        el = np.flatnonzero(group.ravel() == g)
        normal = n[el[0]]
        e = np.array([1.0, 0, 0]) if abs(normal[0]) < 0.9 else np.array([0, 1.0, 0])
        t1 = e - (e @ normal) * normal
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(normal, t1)
        used, local_t = np.unique(quads[el], return_inverse=True)
        origin = pts[used[0]]
        loc = np.vstack([(pts[used] - origin) @ t1, (pts[used] - origin) @ t2])
        t = local_t.reshape(-1, 4).T.copy()
        # counter-clockwise in the panel's own coordinates (positive Jacobian)
        a = loc[:, t]
        area = (a[0, 1] - a[0, 0]) * (a[1, 3] - a[1, 0]) - (a[1, 1] - a[1, 0]) * (a[0, 3] - a[0, 0])
        t[:, area < 0] = t[::-1][:, area < 0]
        panels.append(Panel(MeshQuad(loc, t), (t1, t2, np.cross(t1, t2)), origin, None))
    return panels


def assemble_shell_mesh(mesh, wall: Wall, *, mass=None) -> ShellModel:
    """Shell carbody from an imported quadrilateral mesh (x along the carbody from any origin,
    moved to start at 0; z up; the corner nodes of quad8/quad9 cells define the elements).

    ``mass`` [kg] smears that total over the walls; otherwise ``wall.density`` is used.
    """
    panels = panels_from_mesh(mesh)
    for p in panels:
        p.wall = wall
    length = float(np.ptp(np.asarray(mesh.points, dtype=float)[:, 0]))
    K, M, nodes = _assemble_panels(panels, 1.0, length)
    area = sum(float(np.sum(p.full.dx)) for p in panels)
    if mass is not None:
        rho = positive("mass", mass, "kg") / (wall.thickness * area)
    elif wall.density is not None:
        rho = wall.density
    else:
        raise ValueError("give the carbody mass or the wall density")
    M = M * rho  # assembled with unit density
    horizontal = [i for i, p in enumerate(panels) if abs(p.axes[2][2]) > 0.999]
    if not horizontal:
        raise ValueError("the mesh has no horizontal panel to serve as the floor")
    floor = min(horizontal, key=lambda i: panels[i].origin[2])
    panels.insert(0, panels.pop(floor))
    sizes = [np.sqrt(np.min(p.full.dx.sum(axis=1))) for p in panels]
    return ShellModel(
        K,
        M.tocsr(),
        nodes,
        np.unique(panels[0].global_nodes),
        None,
        float(np.min(sizes)),
        float(rho),
        panels,
        length=length,
    )
