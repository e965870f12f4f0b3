"""The facet-shell element: scikit-fem scalar forms on one flat panel, combined into six fields.

Each flat panel (a wall of the extruded section, or an end wall) is a ``MeshQuad`` in its own
plane with the 9-node ``ElementQuad2``. On it, six scalar fields: membrane displacements
(u₁, u₂), deflection w, rotations (ψ₁, ψ₂) of a Reissner–Mindlin plate, and a drilling rotation
r₃. Energies:

* membrane, plane stress: ½∫ εᵀ C_m ε, C_m = E t/(1−ν²)[1 ν 0; ν 1 0; 0 0 (1−ν)/2];
* plate bending: the same with C_b = b · E t³/(12(1−ν²)) on κ = (ψ₁,₁, ψ₂,₂, ψ₁,₂ + ψ₂,₁); the factor
  b sets the wall's bending stiffness apart from its membrane stiffness (an equivalent sandwich or
  extrusion wall);
* transverse shear ½∫ κ_s G t |∇w + ψ|², κ_s = 5/6, integrated with 2×2 points (selective
  reduced integration: full 3×3 integration locks in thin walls);
* drilling ½∫ α G t (r₃ − ½(u₂,₁ − u₁,₂))², α = 0.01: a penalty against the membrane's own
  rotation, invariant under rigid-body motion (a plain spring on r₃ is not, and gives spurious
  near-zero modes);
* mass ρt on the translations and ρt³/12 on the rotations.

Local fields map to 6-DOF global nodes (U, R) by u₁ = t₁·U, u₂ = t₂·U, w = n·U, ψ₁ = t₂·R,
ψ₂ = −t₁·R, r₃ = n·R; panels share the nodes of common edges (merged by rounded coordinates).
The seven scalar matrices per panel come from scikit-fem (its fast scalar path); the 6-field
combination, the transformation and the scatter are sparse-matrix products, so the generic
vector-form assembly (slow for 6 fields × 9 nodes) is never needed.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import Basis, BilinearForm, ElementQuad2, MeshQuad, asm

from ..inputs import positive
from .geometry import Wall
from .meshing import _divisions

KAPPA_S = 5 / 6
DRILL = 0.01
FULL, REDUCED = 4, 3  # scikit-fem intorder: 3×3 and 2×2 Gauss points on quads


# --- scalar forms -------------------------------------------------------------------------------


@BilinearForm
def _m0(u, v, w):
    return u * v


def _dd(i, j):
    @BilinearForm
    def form(u, v, w):
        return u.grad[i] * v.grad[j]

    return form


def _ev(i):
    @BilinearForm
    def form(u, v, w):  # trial derivative × test value
        return u.grad[i] * v

    return form


_D = [[_dd(i, j) for j in range(2)] for i in range(2)]
_E = [_ev(i) for i in range(2)]


def _scalar_matrices(basis, mixed: bool = True):
    """Element triplets (scikit-fem ``COOData``) of the scalar forms on ``basis``: M0, D[i][j]
    (∂ᵢ trial, ∂ⱼ test), E[i] (∂ᵢ trial × test value); ``mixed=False`` leaves out D[0][1] and
    D[1][0] (None), which the transverse shear does not use."""
    M0 = _m0.coo_data(basis)
    D = [[_D[i][j].coo_data(basis) if mixed or i == j else None for j in range(2)] for i in range(2)]
    E = [_E[i].coo_data(basis) for i in range(2)]
    return M0, D, E


class _Pattern:
    """The sparsity pattern of a panel's scalar matrices and each form's data on it.

    Every form on one Q9 basis yields its element triplets (scikit-fem ``coo_data``) in the
    same order, whatever the quadrature; summing them once into the pattern (a ``bincount``)
    makes combinations of forms sums of data arrays rather than sparse-matrix additions."""

    def __init__(self, coo):
        n = int(coo.shape[0])
        keys = coo.indices[0].astype(np.int64) * n + coo.indices[1]
        uniq, self._inverse = np.unique(keys, return_inverse=True)
        self._inverse = self._inverse.ravel()
        self._order = coo.indices.copy()
        self.rows, self.indices = uniq // n, uniq % n
        self.shape = (n, n)
        self._transpose = np.searchsorted(uniq, self.indices * n + self.rows)  # the pattern is symmetric

    def data(self, coo, transpose=False) -> np.ndarray:
        if coo.indices.shape != self._order.shape or not np.array_equal(coo.indices, self._order):
            raise ValueError("scalar panel forms with different element triplets")
        out = np.bincount(self._inverse, weights=coo.data, minlength=self.rows.size)
        return out[self._transpose] if transpose else out

    def matrix(self, data) -> sp.csr_matrix:
        return sp.csr_matrix((data, (self.rows, self.indices)), shape=self.shape)


def _panel_blocks(full, reduced, wall: Wall):
    """(pattern, {(i, j): data}, M0 data) of one panel: the 6-field stiffness block (i, j)
    (fields u1 u2 w ψ1 ψ2 r3) as data on the scalar pattern, and the scalar mass matrix."""
    E_, nu, t = wall.youngs_modulus, wall.poisson_ratio, wall.thickness
    G = wall.shear_modulus
    M0, D, E = _scalar_matrices(full)
    M0r, Dr, Er = _scalar_matrices(reduced, mixed=False)  # the shear needs ∂ᵢ∂ᵢ only
    pat = _Pattern(M0)
    m0, mr0 = pat.data(M0), pat.data(M0r)
    d = [[pat.data(D[i][j]) for j in range(2)] for i in range(2)]
    dr = [pat.data(Dr[i][i]) for i in range(2)]
    e = [pat.data(x) for x in E]
    er = [pat.data(x) for x in Er]
    f = [pat.data(x, transpose=True) for x in E]  # trial value × test derivative
    fr = [pat.data(x, transpose=True) for x in Er]
    cm = E_ * t / (1 - nu**2)
    cb = wall.bending_factor * E_ * t**3 / (12 * (1 - nu**2))
    cs = KAPPA_S * G * t
    cd = DRILL * G * t
    h = (1 - nu) / 2
    blocks = {}

    def add(i, j, x):
        blocks[(i, j)] = x if (i, j) not in blocks else blocks[(i, j)] + x

    for c, (a, b) in ((cm, (0, 1)), (cb, (3, 4))):  # membrane on (u1, u2), bending on (ψ1, ψ2)
        add(a, a, c * (d[0][0] + h * d[1][1]))
        add(a, b, c * (nu * d[1][0] + h * d[0][1]))
        add(b, a, c * (nu * d[0][1] + h * d[1][0]))
        add(b, b, c * (d[1][1] + h * d[0][0]))
    # transverse shear (reduced): γ = ∇w + ψ
    add(2, 2, cs * (dr[0] + dr[1]))
    add(2, 3, cs * fr[0])
    add(2, 4, cs * fr[1])
    add(3, 2, cs * er[0])
    add(4, 2, cs * er[1])
    add(3, 3, cs * mr0)
    add(4, 4, cs * mr0)
    # drilling: (r3 − ½(u2,1 − u1,2))²
    add(5, 5, cd * m0)
    add(5, 1, -0.5 * cd * e[0])
    add(5, 0, 0.5 * cd * e[1])
    add(1, 5, -0.5 * cd * f[0])
    add(0, 5, 0.5 * cd * f[1])
    add(1, 1, 0.25 * cd * d[0][0])
    add(0, 0, 0.25 * cd * d[1][1])
    add(1, 0, -0.25 * cd * d[1][0])
    add(0, 1, -0.25 * cd * d[0][1])
    return pat, blocks, m0


def _panel_matrices(full, reduced, wall: Wall, rho: float):
    """Local 6-field stiffness and mass of one panel (fields: u1 u2 w ψ1 ψ2 r3), field-major."""
    pat, blocks, m0 = _panel_blocks(full, reduced, wall)
    K = sp.bmat(
        [[pat.matrix(blocks[(i, j)]) if (i, j) in blocks else None for j in range(6)] for i in range(6)],
        format="csr",
    )
    t = wall.thickness
    mt, mr = rho * t, rho * t**3 / 12
    M0 = pat.matrix(m0)
    M = sp.block_diag([mt * M0, mt * M0, mt * M0, mr * M0, mr * M0, mr * M0], format="csr")
    return K, M


def _local_to_global(axes) -> np.ndarray:
    """T (6 × 6): the local fields (u1 u2 w ψ1 ψ2 r3) of a node from its global DOFs (U, R)."""
    t1, t2, n = axes
    T = np.zeros((6, 6))
    T[0, :3], T[1, :3], T[2, :3] = t1, t2, n
    T[3, 3:], T[4, 3:], T[5, 3:] = t2, -t1, n
    return T


def _panel_components(p, rho: float):
    """One panel in global DOFs, per component pair: (row nodes, column nodes, {(a, b): K
    values}, {(a, a): M values}) on the panel's scalar pattern (global node numbers), with
    K_ab = Σ T_fa K_fg T_gb and M_ab = δ_ab m_a M0 (T is orthonormal); component pairs that
    T leaves at zero are absent."""
    pat, blocks, m0 = _panel_blocks(p.full, p.reduced, p.wall)
    T = _local_to_global(p.axes)
    k = {}
    for a in range(6):
        for b in range(6):
            terms = [(T[i, a] * T[j, b], x) for (i, j), x in blocks.items() if T[i, a] * T[j, b] != 0.0]
            if terms:
                k[(a, b)] = sum(c * x for c, x in terms)
    t = p.wall.thickness
    m = {(a, a): rho * (t if a < 3 else t**3 / 12) * m0 for a in range(6)}
    return p.global_nodes[pat.rows], p.global_nodes[pat.indices], k, m


def _transformation(axes, global_nodes, n_nodes):
    """Sparse T with local fields (field-major, 6 × n_s) = T · global DOFs (node-major): the
    node matrix of :func:`_local_to_global` for every node of a panel."""
    T6 = _local_to_global(axes)
    ns = global_nodes.size
    rows, cols, vals = [], [], []
    for f, c in zip(*np.nonzero(T6), strict=True):
        rows.append(f * ns + np.arange(ns))
        cols.append(6 * global_nodes + c)
        vals.append(np.full(ns, T6[f, c]))
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(6 * ns, 6 * n_nodes)
    )


def assemble_plate(a, b, mesh_size, wall: Wall, density: float):
    """A flat rectangular plate [0, a] × [0, b] [m] in the x–y plane with the shell element and
    elements of about ``mesh_size`` [m], ``wall`` properties and ``density`` [kg/m³], for
    verification. Returns (K, M, nodes, boundary nodes) on 6 DOFs per node."""
    positive("plate a", a, "m")
    positive("plate b", b, "m")
    mesh = MeshQuad.init_tensor(
        np.linspace(0, a, _divisions(a, mesh_size) + 1), np.linspace(0, b, _divisions(b, mesh_size) + 1)
    )
    full = Basis(mesh, ElementQuad2(), intorder=FULL)
    reduced = Basis(mesh, ElementQuad2(), intorder=REDUCED)
    Kl, Ml = _panel_matrices(full, reduced, wall, density)
    n = full.N
    axes = (np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]))
    T = _transformation(axes, np.arange(n), n)
    K, M = (T.T @ Kl @ T).tocsr(), (T.T @ Ml @ T).tocsr()
    xy = full.doflocs
    nodes = np.column_stack([xy[0], xy[1], np.zeros(n)])
    edge = np.flatnonzero(
        (np.abs(xy[0]) < 1e-9)
        | (np.abs(xy[0] - a) < 1e-9)
        | (np.abs(xy[1]) < 1e-9)
        | (np.abs(xy[1] - b) < 1e-9)
    )
    return K, M, nodes, edge


def panel_matrices_generic(mesh, wall: Wall, density: float):
    """Reference assembly of one panel through scikit-fem's generic vector path: one
    ``ElementVector(ElementQuad2(), 6)`` form for membrane, bending and drilling (3×3 points) and
    one for transverse shear (2×2). Same physics as the fast path; used to check it and to
    measure what the fast path saves. ``mesh`` is the panel's ``MeshQuad``, ``wall`` and
    ``density`` [kg/m³] as for the fast path. Returns (K, M, n_scalar_dofs) in the fast path's
    field-major order."""
    from skfem import ElementVector

    E_, nu, t = wall.youngs_modulus, wall.poisson_ratio, wall.thickness
    G = wall.shear_modulus
    cm, cb = E_ * t / (1 - nu**2), wall.bending_factor * E_ * t**3 / (12 * (1 - nu**2))
    cs, cd = KAPPA_S * G * t, DRILL * G * t
    h = (1 - nu) / 2
    el = ElementVector(ElementQuad2(), 6)
    full = Basis(mesh, el, intorder=FULL)
    reduced = Basis(mesh, el, intorder=REDUCED)

    def plane(c, g1, g2, q1, q2):  # plane-stress energy of the 2-vector with gradients g, test q
        return c * (
            g1[0] * q1[0]
            + nu * g2[1] * q1[0]
            + nu * g1[0] * q2[1]
            + g2[1] * q2[1]
            + h * (g1[1] + g2[0]) * (q1[1] + q2[0])
        )

    @BilinearForm
    def k_full(u, v, w):
        gu, gv = u.grad, v.grad
        mem = plane(cm, gu[0], gu[1], gv[0], gv[1])
        bend = plane(cb, gu[3], gu[4], gv[3], gv[4])
        du = u[5] - 0.5 * (gu[1][0] - gu[0][1])
        dv = v[5] - 0.5 * (gv[1][0] - gv[0][1])
        return mem + bend + cd * du * dv

    @BilinearForm
    def k_shear(u, v, w):
        gu, gv = u.grad, v.grad
        return cs * ((gu[2][0] + u[3]) * (gv[2][0] + v[3]) + (gu[2][1] + u[4]) * (gv[2][1] + v[4]))

    mt, mr = density * t, density * t**3 / 12

    @BilinearForm
    def mass(u, v, w):
        tr = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
        rot = u[3] * v[3] + u[4] * v[4] + u[5] * v[5]
        return mt * tr + mr * rot

    K = asm(k_full, full) + asm(k_shear, reduced)
    M = asm(mass, full)
    # ElementVector interleaves the components per scalar DOF; reorder to field-major
    n = full.N // 6
    order = np.concatenate([np.arange(f, full.N, 6) for f in range(6)])
    return K[order][:, order].tocsr(), M[order][:, order].tocsr(), n
