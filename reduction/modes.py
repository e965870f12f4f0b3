"""Free–free eigen-solution of a carbody FE model and its reduction to a :class:`ModalBasis`.

The solver reports the rigid-body modes it finds instead of dropping them silently, returns
mass-normalised vectors (Φᵀ M Φ = I), and the beam reduction applies the sign rule and labels
of :mod:`carbody.reduction.basis`.
"""

from __future__ import annotations

import os
import time
from contextlib import closing, nullcontext
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .basis import ModalBasis, merge_stations

#: Below this many DOFs a dense symmetric solver is faster and more accurate than Lanczos.
DENSE_LIMIT = 400


@dataclass(frozen=True)
class EigenSolution:
    """Result of :func:`solve_free_free`.

    Attributes
    ----------
    f_hz : ndarray, shape (n,)
        Natural frequencies [Hz], ascending; rigid modes first.
    vectors : ndarray, shape (n_dofs, n)
        Mass-normalised eigenvectors (Φᵀ M Φ = I).
    n_rigid : int
        How many leading modes lie below the rigid-body cut-off.
    rigid_cutoff_hz : float
        The cut-off used [Hz].
    seconds : dict
        ``factorisation`` and ``eigen`` wall times [s] of the sparse path (empty for dense).
    """

    f_hz: np.ndarray
    vectors: np.ndarray
    n_rigid: int
    rigid_cutoff_hz: float
    seconds: dict = field(default_factory=dict)

    @property
    def elastic_f_hz(self) -> np.ndarray:
        return self.f_hz[self.n_rigid :]


def solve_free_free(
    stiffness,
    mass,
    n_elastic: int,
    *,
    expected_rigid: int | None = None,
    rigid_cutoff_hz: float = 0.5,
    shift_hz: float = 1.0,
    solver: str = "auto",
    tol: float = 1e-7,
    rigid=None,
    dofs_per_node: int = 1,
) -> EigenSolution:
    """Lowest modes of an unsupported structure, rigid-body modes included and counted.

    Parameters
    ----------
    stiffness, mass : sparse or dense (n_dofs, n_dofs)
        K and M of the free–free model (K singular).
    n_elastic : int
        Number of elastic modes wanted above the rigid ones.
    expected_rigid : int, optional
        If given, a different count of modes below ``rigid_cutoff_hz`` raises ``ValueError``
        (e.g. 2 for a planar beam: bounce and pitch; 6 for a 3D model).
    rigid_cutoff_hz : float
        Modes below this frequency [Hz] count as rigid. Numerically, rigid modes of a well
        conditioned model sit below 1e-3 Hz; over-refined beams push them to ~0.1 Hz, while
        carbody elastic modes start above 5 Hz.
    shift_hz : float
        Shift-invert point −(2π·shift_hz)² for the sparse Lanczos path [Hz].
    solver : {"auto", "pardiso", "superlu"}
        Factorisation of K − σM on the sparse path (see :mod:`carbody.reduction.solvers`).
    tol : float
        Lanczos tolerance of the sparse path: ARPACK stops when every Ritz residual of the
        shift-inverted operator is below ``tol`` times its Ritz value. The error of an
        eigenvalue is of the order of that residual squared over its gap, the error angle of a
        mode of the residual over the gap: 1e-7 leaves both at round-off on the carbody shells
        (frequencies within 2e-15 and MAC within 2e-14 of a 1e-12 solution, full and half box
        at 250k DOFs) and spares ARPACK its last restart (53 solves instead of 64 for 20
        elastic modes, 31 instead of 38 for 10).
    rigid : ndarray, shape (n_dofs, r), optional
        Known rigid-body modes (null vectors of K, e.g. from the node coordinates). The sparse
        path then runs Lanczos in their M-orthogonal complement (r fewer modes to find) and
        returns them M-orthonormalised at 0 Hz; a further mode below the cut-off (a mechanism)
        is still found and counted. Vectors that K does not annihilate are refused.
    dofs_per_node : int
        Node-major DOFs per node: PARDISO then factors in blocks of this size (see
        :class:`carbody.reduction.solvers.PardisoFactor`).

    Returns
    -------
    EigenSolution
    """
    n_dofs = stiffness.shape[0]
    if int(n_elastic) != n_elastic or n_elastic < 1:
        raise ValueError(f"n_elastic must be a positive integer, got {n_elastic!r}")
    n_rigid_max = expected_rigid if expected_rigid is not None else 6
    n_want = int(n_elastic) + n_rigid_max
    if n_want >= n_dofs:
        raise ValueError(
            f"{n_elastic} elastic modes asked of a model with only {n_dofs} DOFs: refine the mesh"
        )
    seconds = {}
    if n_dofs <= DENSE_LIMIT:
        Kd = stiffness.toarray() if sp.issparse(stiffness) else np.asarray(stiffness)
        Md = mass.toarray() if sp.issparse(mass) else np.asarray(mass)
        lam, vec = la.eigh(Kd, Md, subset_by_index=(0, n_want - 1))
    else:
        from .budget import release_freed_memory
        from .solvers import factorize_shifted

        sigma = -((2 * np.pi * shift_hz) ** 2)
        K, M = sp.csr_matrix(stiffness), sp.csr_matrix(mass)
        t0 = time.perf_counter()
        release_freed_memory()  # the assembly's temporaries ...
        factor = factorize_shifted(K, M, sigma, solver, block=dofs_per_node)
        release_freed_memory()  # ... and the shifted matrix's, before Lanczos allocates its basis
        seconds["factorisation"] = time.perf_counter() - t0
        # a seeded start vector: ARPACK's own advances with every call in a process, so the
        # same model would give round-off-different modes depending on what was solved before
        v0 = np.random.default_rng(0).standard_normal(n_dofs)
        with _lanczos_threads():
            lam, vec = _lanczos(K, M, sigma, factor, n_want, tol, v0, rigid)
        order = np.argsort(lam, kind="stable")
        lam, vec = lam[order], vec[:, order]
        # Lanczos vectors are M-orthonormal only to solver tolerance: renormalise
        mvec = mass @ vec
        norms = np.sqrt(np.einsum("ij,ij->j", vec, mvec))
        del mvec  # one mode block less at the peak of a large model
        vec /= norms
        seconds["eigen"] = time.perf_counter() - t0 - seconds["factorisation"]
    f = np.sqrt(np.abs(lam)) / (2 * np.pi)
    n_rigid = int(np.count_nonzero(f < rigid_cutoff_hz))
    if expected_rigid is not None and n_rigid != expected_rigid:
        raise ValueError(
            f"found {n_rigid} modes below the rigid cut-off {rigid_cutoff_hz} Hz, expected "
            f"{expected_rigid} rigid-body modes (lowest frequencies: {np.round(f[:8], 4).tolist()} "
            "Hz): the model is constrained, has a mechanism, or is over-refined"
        )
    keep = n_rigid + int(n_elastic)
    if keep > f.size:
        raise ValueError(f"only {f.size - n_rigid} elastic modes could be computed")
    return EigenSolution(f[:keep], vec[:, :keep], n_rigid, float(rigid_cutoff_hz), seconds)


def _lanczos_threads():
    """ARPACK's own BLAS (OpenBLAS) on one thread while the factorisation's library (PARDISO's
    MKL) keeps its threads: the two pools otherwise fight for the cores at every Lanczos step,
    the factor's solves included (shell, 500k DOFs, 2 cores: 15.2 s against 9.4 s, the same
    modes to 1e-15). Only OpenBLAS is limited: a ``user_api="blas"`` limit would take MKL's
    threads from PARDISO too."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController().select(internal_api="openblas").limit(limits=1)


#: Rows from which the mass products of the Lanczos iteration are split over the cores.
SPLIT_PRODUCT_ROWS = 100_000


class RowSplitProduct(spla.LinearOperator):
    """``A @ x`` for a CSR matrix, its row blocks multiplied on threads (SciPy's sparse product
    runs on one core and lets the others go while it runs): each row is summed as in ``A @ x``,
    so the products are ``A``'s to the bit. Half shell model, 488k DOFs, 2 cores: the mass
    product 5.7 ms against 9.2 ms alone; three of them at every Lanczos step, 12 modes: the
    eigen-solution 7.6 s against 8.2 s (means of 3 alternating runs).

    Parameters
    ----------
    A : sparse matrix, square
        The matrix (CSR).
    parts : int
        Row blocks, one a thread.

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> A = sp.random(50, 50, density=0.2, random_state=1, format="csr")
    >>> x = np.arange(50.0)
    >>> P = RowSplitProduct(A, 2)
    >>> bool(np.array_equal(P @ x, A @ x))
    True
    >>> P.close()
    """

    def __init__(self, A, parts: int):
        from concurrent.futures import ThreadPoolExecutor

        A = sp.csr_matrix(A)
        super().__init__(float, A.shape)
        cuts = np.linspace(0, A.shape[0], max(1, int(parts)) + 1).astype(int)
        self.blocks = [A[a:b] for a, b in pairwise(cuts)]
        self._pool = ThreadPoolExecutor(len(self.blocks))

    def _matvec(self, x):
        # a vector by SciPy's vector kernel, a block by its block kernel: each as ``A @ x`` sums
        return np.concatenate(list(self._pool.map(lambda B: B @ np.ravel(x), self.blocks)))

    def _matmat(self, X):
        return np.vstack(list(self._pool.map(lambda B: B @ X, self.blocks)))

    def close(self) -> None:
        """End the threads (the operator multiplies no more)."""
        self._pool.shutdown()


def _mass_product(M):
    """A context giving M as the Lanczos iteration multiplies by it: split over the cores (at
    most 4) for a large model (:class:`RowSplitProduct`, its threads ended on leaving), as it
    is for a small one."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    if M.shape[0] < SPLIT_PRODUCT_ROWS or cores < 2:
        return nullcontext(M)
    return closing(RowSplitProduct(M, min(cores, 4)))


def _lanczos(K, M, sigma, factor, n_want, tol, v0, rigid):
    """(eigenvalues, vectors) nearest ``sigma`` by shift-invert Lanczos (ARPACK) on ``factor``
    of K − σM; with ``rigid`` modes given, in their M-orthogonal complement (and returned at 0)."""
    if rigid is None:
        op = spla.LinearOperator(K.shape, matvec=factor.solve, dtype=float)
        with _mass_product(M) as Mp:
            return spla.eigsh(K, k=n_want, M=Mp, sigma=sigma, which="LM", OPinv=op, tol=tol, v0=v0)
    R = _rigid_basis(K, M, rigid)
    MR = M @ R

    def solve_deflated(b):  # (K − σM)⁻¹ b with its rigid part removed (M-orthogonally)
        x = factor.solve(b)
        return x - R @ (MR.T @ x)

    op = spla.LinearOperator(K.shape, matvec=solve_deflated, dtype=float)
    v0 = v0 - R @ (MR.T @ v0)
    with _mass_product(M) as Mp:
        lam, vec = spla.eigsh(
            K, k=n_want - R.shape[1], M=Mp, sigma=sigma, which="LM", OPinv=op, tol=tol, v0=v0
        )
    return np.concatenate([np.zeros(R.shape[1]), lam]), np.hstack([R, vec])


def _rigid_basis(K, M, rigid) -> np.ndarray:
    """The given rigid-body modes, checked to be null vectors of K and M-orthonormalised."""
    R = np.asarray(rigid, dtype=float)
    if R.ndim != 2 or R.shape[0] != K.shape[0]:
        raise ValueError(f"rigid modes must be an array (n_dofs, r) with n_dofs = {K.shape[0]}")
    kr = np.abs(K @ R).max()
    scale = np.abs(K.data).max() * np.abs(R).max()  # K is CSR here: no |K| matrix built
    if not kr <= 1e-9 * scale:
        raise ValueError(
            f"the given rigid-body modes are not null vectors of K (|K R| = {kr:.3g} against {scale:.3g})"
        )
    G = R.T @ (M @ R)
    L = np.linalg.cholesky(0.5 * (G + G.T))
    return np.linalg.solve(L, R.T).T  # R L⁻ᵀ: Rᵀ M R = I


def symmetry_index(w_plus: np.ndarray, w_minus: np.ndarray) -> np.ndarray:
    """Σ w(ξ) w(−ξ) / Σ w² per column, from shapes ``w_plus`` at ξ and ``w_minus`` at −ξ: +1 for
    symmetric, −1 for antisymmetric shapes."""
    num = np.sum(w_plus * w_minus, axis=0)
    den = np.sum(w_plus**2, axis=0)
    return num / np.where(den > 0, den, 1.0)


def sign_rule(values_centre, values_lead, sym_index) -> np.ndarray:
    """Sign (+1/−1) per mode that makes symmetric modes (``sym_index`` > 0) positive at the
    centre (``values_centre``) and the others positive at the leading end (``values_lead``)."""
    ref = np.where(np.asarray(sym_index) > 0, values_centre, values_lead)
    return np.where(ref < 0, -1.0, 1.0)


def beam_modal_basis(
    model,
    n_modes: int = 4,
    *,
    points: dict | None = None,
    damping_ratio: float = 0.02,
    include_rigid: bool = False,
) -> ModalBasis:
    """Free–free vertical bending modes of an FE beam as a :class:`ModalBasis`.

    Parameters
    ----------
    model : carbody.fem.beam.BeamModel, carbody.fem.timoshenko.TimoshenkoModel or compatible
        Anything with ``stiffness``, ``mass`` (sparse), ``nodes`` (x [m] in [0, L]),
        ``beam.length`` and ``interpolation(x, derivative)``.
    n_modes : int
        Elastic modes to keep.
    points : dict of str to float, optional
        Named positions ξ [m] (from the carbody centre) to sample exactly.
    damping_ratio : float
        Modal damping ratio assigned to every elastic mode [-].
    include_rigid : bool
        Keep the two rigid modes (labelled ``RIGID-1``, ``RIGID-2``) in the basis.

    Returns
    -------
    ModalBasis
        Mass-normalised (modal mass 1 kg), stations at the FE nodes plus the named points,
        with slopes, labelled ``VERT-BEND-n``.
    """
    L = float(model.beam.length)
    points = dict(points or {})
    sol = solve_free_free(model.stiffness, model.mass, n_modes, expected_rigid=2)
    xi = merge_stations(model.nodes - L / 2, points, L)
    x = np.clip(xi + L / 2, 0.0, L)
    W = model.interpolation(x) @ sol.vectors
    S = model.interpolation(x, derivative=1) @ sol.vectors
    probe = np.linspace(0.0, L / 2, 51)
    sym = symmetry_index(
        model.interpolation(L / 2 + probe) @ sol.vectors,
        model.interpolation(L / 2 - probe) @ sol.vectors,
    )
    ends = model.interpolation(np.array([L / 2, L])) @ sol.vectors
    sign = sign_rule(ends[0], ends[1], sym)
    labels = [f"RIGID-{k + 1}" for k in range(sol.n_rigid)]
    labels += [f"VERT-BEND-{k + 1}" for k in range(sol.f_hz.size - sol.n_rigid)]
    zeta = np.where(np.arange(sol.f_hz.size) < sol.n_rigid, 0.0, damping_ratio)
    basis = ModalBasis(
        f_hz=np.where(np.arange(sol.f_hz.size) < sol.n_rigid, 0.0, sol.f_hz),
        xi=xi,
        shapes=W * sign,
        slopes=S * sign,
        modal_mass=np.ones(sol.f_hz.size),
        damping_ratio=zeta,
        labels=tuple(labels),
        length=L,
        points={k: float(v) for k, v in points.items()},
        source={
            "model": getattr(model, "kind", "euler-bernoulli-fe"),
            "element": "ElementLineP2 x2 (w, theta)"
            if getattr(model, "kind", "") == "timoshenko-fe"
            else "ElementLineHermite",
            "n_elements": int(len(model.nodes) - 1),
            "element_size_m": float(np.max(np.diff(model.nodes))),
            "n_dofs": int(model.stiffness.shape[0]),
            "rigid_modes_found": sol.n_rigid,
            "rigid_f_hz": sol.f_hz[: sol.n_rigid].tolist(),
        },
    )
    return basis if include_rigid else basis.elastic()
