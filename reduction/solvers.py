"""Sparse factorisations for the shift-invert eigen-solution of large carbody models.

The shifted matrix K − σM (σ < 0) of a free–free structure is symmetric positive definite.
Measured on this project's 85k-DOF shell carbody (2 cores): SciPy's SuperLU (COLAMD) needs about
50 s for the factorisation and the Lanczos solves, the symmetric MMD ordering longer still;
Intel MKL PARDISO (through ``pypardiso``, installed with the package where MKL wheels exist)
with METIS ordering and no iterative refinement does it in a few seconds.

Measured in one run (``python -m benchmarks solvers``; 26 modes by shift-invert Lanczos, 2
cores): at 21k DOFs PARDISO through its solve phase 1.7 s, through pypardiso's public
``solve`` 2.9 s (it hashes the matrix and converts its indices on every call), SuperLU 4.7 s;
at 85k DOFs 5.8 s, 10.8 s and about 47 s. MUMPS (python-mumps 0.0.2, METIS; measured in a
NumPy 1.26 environment) took 1.5 s and 6.2 s — but the only wheel of python-mumps is built
against NumPy 1.x and does not import beside NumPy 2, so it cannot serve here. PARDISO therefore stays, called through its solve phase with index arrays
prepared once (:class:`PardisoFactor`); pypardiso is pinned to 0.4.x, where that handle
exists, and where it is missing the public API is used (:class:`PardisoPublicFactor`). Where
PARDISO is missing altogether, SuperLU is the fallback, and the choice is reported.
"""

from __future__ import annotations

import ctypes
import os

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


class SuperLUFactor:
    """``scipy.sparse.linalg.splu`` of a square sparse matrix."""

    name = "superlu"

    def __init__(self, A):
        self._lu = spla.splu(sp.csc_matrix(A))

    def solve(self, b):
        return self._lu.solve(np.asarray(b, dtype=float))


def _upper(A) -> sp.csr_matrix:
    """The upper triangle of ``A`` in CSR with sorted indices (what PARDISO's mtype 2 reads)."""
    up = sp.triu(sp.csr_matrix(A), format="csr")
    up.sort_indices()
    return up


def block_upper(A, block: int) -> sp.bsr_matrix:
    """The upper block triangle of the square sparse ``A`` in BSR with ``block`` × ``block``
    blocks and sorted block indices (the diagonal blocks whole): what PARDISO's BSR input of a
    symmetric matrix reads."""
    A = sp.csr_matrix(A)
    n = A.shape[0]
    if n % block:
        raise ValueError(f"a matrix of {n} rows has no blocks of {block}")
    rows = np.repeat(np.arange(n), np.diff(A.indptr))
    keep = A.indices // block >= rows // block
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows[keep], minlength=n))])
    up = sp.csr_matrix((A.data[keep], A.indices[keep], indptr), shape=A.shape)
    B = up.tobsr(blocksize=(block, block))
    B.sort_indices()
    return B


class PardisoFactor:
    """MKL PARDISO Cholesky-type factorisation of a symmetric positive definite sparse matrix.

    Parameters
    ----------
    A : sparse matrix
        Symmetric positive definite (only its upper triangle is used).
    upper : bool
        ``A`` is already its upper triangle: in CSR with sorted indices, or (``block`` > 1)
        its upper block triangle as :func:`block_upper` gives it.
    block : int
        Unknowns per node: above 1, PARDISO is given the matrix in blocks of this size (BSR),
        and orders the node graph instead of the DOF graph. Box shell, 976k DOFs, 2 cores:
        analysis 0.4 s instead of 6.6 s, numerical factorisation 11.4 s as before, the factor's
        memory about the same (3.1 GB against 2.9 GB), a single solve 0.22 s against 0.18 s
        (the box's flat panels leave zeros inside the blocks that the DOF-by-DOF factor skips);
        the shipped carbody with openings and cant rails, 951k DOFs: factorisation 9.7 s
        against 18.8 s, the whole run 1.14× faster.
    """

    name = "pardiso"

    def __init__(self, A, upper: bool = False, block: int = 1):
        if not _pardiso_probe()[1]:
            raise RuntimeError("PARDISO's solve phase is not reachable through this pypardiso")
        library = _PARDISO["solver"]  # the MKL entry point, found once; the state is this factor's
        self._pardiso, (self._pt_ctype, pt_dtype) = library._mkl_pardiso, library._pt_type
        self._pt = np.zeros(64, dtype=pt_dtype)  # PARDISO's handle of this factorisation
        self._iparm = iparm = np.zeros(64, dtype=np.int32)
        self._perm = np.zeros(0, dtype=np.int32)
        self.n = A.shape[0]
        if block > 1:
            up = A if upper else block_upper(A, block)
            self._n_eq = self.n // block
            iparm[36] = block  # BSR; zero-based, so PARDISO reads each block row-major, as SciPy stores it
        else:
            up = A if upper else _upper(A)
            self._n_eq = self.n
        # zero-based indices: SciPy's arrays are handed over as they are, not copied (a
        # million-DOF shell's upper block triangle is 0.4 GB, held beside the factor)
        self._data = np.ascontiguousarray(up.data, dtype=np.float64)
        self._ia = np.ascontiguousarray(up.indptr, dtype=np.int32)
        self._ja = np.ascontiguousarray(up.indices, dtype=np.int32)
        iparm[0] = 1  # iparm supplied
        iparm[1] = (
            3  # METIS nested-dissection ordering, its parallel version (the analysis: −20 % at 350k DOFs)
        )
        iparm[7] = 0  # no iterative refinement steps
        iparm[9] = 8  # pivot perturbation 1e-8
        iparm[34] = 1  # zero-based indices
        if reproducible_factorisations():
            # MKL's conditional numerical reproducibility on this many threads; the parallel
            # METIS would rule it out (it schedules its threads dynamically)
            iparm[1] = 2
            iparm[33] = max(1, int(_PARDISO["solver"].libmkl.MKL_Get_Max_Threads()))
        self._call(12, np.zeros((self.n, 1)))

    def _call(self, phase, b):
        b = np.asfortranarray(b, dtype=np.float64)
        x = np.zeros_like(b)
        err = ctypes.c_int32(0)
        i32 = ctypes.POINTER(ctypes.c_int32)
        f64 = ctypes.POINTER(ctypes.c_double)
        self._pardiso(
            self._pt.ctypes.data_as(ctypes.POINTER(self._pt_ctype)),
            ctypes.byref(ctypes.c_int32(1)),
            ctypes.byref(ctypes.c_int32(1)),
            ctypes.byref(ctypes.c_int32(2)),  # real symmetric positive definite
            ctypes.byref(ctypes.c_int32(phase)),
            ctypes.byref(ctypes.c_int32(self._n_eq)),
            self._data.ctypes.data_as(f64),
            self._ia.ctypes.data_as(i32),
            self._ja.ctypes.data_as(i32),
            self._perm.ctypes.data_as(i32),
            ctypes.byref(ctypes.c_int32(b.shape[1])),
            self._iparm.ctypes.data_as(i32),
            ctypes.byref(ctypes.c_int32(0)),
            b.ctypes.data_as(f64),
            x.ctypes.data_as(f64),
            ctypes.byref(err),
        )
        if err.value != 0:
            raise RuntimeError(f"PARDISO failed in phase {phase} with error {err.value}")
        return x

    def solve(self, b):
        b = np.asarray(b, dtype=float)
        x = self._call(33, b.reshape(self.n, -1))
        return x.reshape(b.shape)

    def __del__(self):
        try:
            self._call(-1, np.zeros((self.n, 1)))  # release the factor's memory
        except Exception:
            pass


class PardisoPublicFactor:
    """PARDISO through pypardiso's public API only (``factorize`` once, ``solve`` per call).

    Parameters
    ----------
    A : sparse matrix
        Symmetric positive definite (only its upper triangle is used).
    upper : bool
        ``A`` is already its upper triangle in CSR with sorted indices.
    """

    name = "pardiso"

    def __init__(self, A, upper: bool = False):
        from pypardiso import PyPardisoSolver

        self._ps = PyPardisoSolver(mtype=2)
        for i, v in ((2, 2), (8, 0), (10, 8)):  # METIS, no refinement, pivot perturbation 1e-8
            self._ps.set_iparm(i, v)
        if reproducible_factorisations():  # see PardisoFactor (pypardiso counts from 1)
            self._ps.set_iparm(34, max(1, int(self._ps.libmkl.MKL_Get_Max_Threads())))
        self._A = A if upper else _upper(A)
        self._ps.factorize(self._A)

    def solve(self, b):
        return self._ps.solve(self._A, np.asarray(b, dtype=float))


def reproducible_factorisations() -> bool:
    """``CARBODY_REPRODUCIBLE``: ``1`` factors with PARDISO in MKL's conditional numerical
    reproducibility mode, so a shell solve gives the same bits from run to run on one machine
    and thread count; ``0`` (the default) lets PARDISO's threads sum in the order they finish,
    which moves the modes by round-off from one run to the next (frequencies about 1e-14) and is
    faster: 488k-DOF half model, 12 modes, factorisation 4.7-5.8 s against 5.9-6.2 s and
    eigen-solution 8.0-9.9 s against 11.9-12.1 s."""
    text = os.environ.get("CARBODY_REPRODUCIBLE", "0")
    if text not in ("0", "1"):
        raise ValueError(
            f"CARBODY_REPRODUCIBLE = {text!r}: give 1 (the same bits from run to run) or 0 (the default)"
        )
    return text == "1"


_PARDISO = {}


def _point_pypardiso_at_mkl():
    """Name the MKL runtime beside this Python to pypardiso (``PYPARDISO_MKL_RT``), unless the
    environment already names one: without it, every pypardiso solver, the one its import
    makes among them, asks ``ctypes.util.find_library`` and then walks the installation's
    ``lib`` tree (about 0.3 s each; importing pypardiso took 0.69 s and a second solver 0.27 s
    more, against 0.34 s for the import with the library named)."""
    import glob
    import sys

    if "PYPARDISO_MKL_RT" in os.environ:
        return
    for path in sorted(glob.glob(os.path.join(sys.prefix, "lib", "libmkl_rt.so*")), key=len):
        try:
            ctypes.CDLL(path)  # loads (once per process): a library that does not is not named
        except OSError:
            continue
        os.environ["PYPARDISO_MKL_RT"] = path
        return


def _pardiso_probe():
    """(available, has the solve-phase handle), found once: the solver pypardiso's import makes
    (``pypardiso.ps``) is kept (``_PARDISO["solver"]``) for its MKL entry point, which every
    :class:`PardisoFactor` calls with its own state."""
    if "probe" not in _PARDISO:
        try:
            _point_pypardiso_at_mkl()
            import pypardiso

            solver = pypardiso.ps
            handle = hasattr(solver, "_mkl_pardiso")
            _PARDISO["probe"] = (True, handle)
            if handle:
                _PARDISO["solver"] = solver
        except Exception:
            _PARDISO["probe"] = (False, False)
    return _PARDISO["probe"]


def pardiso_available() -> bool:
    """True where pypardiso and its MKL library load."""
    return _pardiso_probe()[0]


def factorize_shifted(K, M, sigma: float, method: str = "auto", block: int = 1):
    """Factor K − σM (symmetric positive definite for σ below the lowest eigenvalue) as
    :func:`factorize` does, forming only what the method reads: PARDISO gets the upper
    triangle built directly (the full shifted matrix of a million-DOF shell is half a GB the
    factorisation need not hold beside it).

    Parameters
    ----------
    K, M : sparse matrix
        Stiffness and mass, symmetric.
    sigma : float
        The shift σ [(rad/s)²].
    method : {"auto", "pardiso", "superlu"}
    block : int
        Unknowns per node (PARDISO then factors in blocks, see :class:`PardisoFactor`); the
        DOFs must be node-major.
    """
    if method not in ("auto", "pardiso", "superlu"):
        raise ValueError(f"solver must be 'auto', 'pardiso' or 'superlu', got {method!r}")
    if method == "superlu" or (method == "auto" and not pardiso_available()):
        return SuperLUFactor(sp.csr_matrix(K) - sigma * sp.csr_matrix(M))
    if block > 1 and _pardiso_probe()[1]:
        return PardisoFactor(
            block_upper(sp.csr_matrix(K) - sigma * sp.csr_matrix(M), block), upper=True, block=block
        )
    up = sp.triu(K, format="csr") - sigma * sp.triu(M, format="csr")
    up.sort_indices()
    return PardisoFactor(up, upper=True) if _pardiso_probe()[1] else PardisoPublicFactor(up, upper=True)


def factorize(A, method: str = "auto"):
    """Factor a symmetric positive definite sparse matrix ``A`` with ``method`` ``"pardiso"``,
    ``"superlu"`` or ``"auto"`` (PARDISO where available). Returns an object with ``solve(b)`` and ``name``."""
    if method not in ("auto", "pardiso", "superlu"):
        raise ValueError(f"solver must be 'auto', 'pardiso' or 'superlu', got {method!r}")
    if method == "superlu" or (method == "auto" and not pardiso_available()):
        return SuperLUFactor(A)
    return PardisoFactor(A) if _pardiso_probe()[1] else PardisoPublicFactor(A)
