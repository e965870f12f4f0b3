"""A Ritz (reduced-order) model of a parametric free–free structure about one parameter set.

The structure's K(p) and M(p) are sums of fixed parts with weights that depend on the
parameters (:class:`carbody.fem.shell.parts.ShellParts`). Projected once on the modes solved at
a base point p₀ (rigid-body modes included), they give the modes at nearby parameters from an
r × r eigenproblem instead of a sparse solution: eigenvalues exact at p₀ and, with the modes
in the basis, their first derivatives there too (the Rayleigh quotient is stationary);
away from p₀ the error grows with the change of the modes. A search that moves far re-solves
at its new point and projects again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la

#: Modes below this frequency [Hz] are the rigid-body ones.
RIGID_HZ = 0.5


@dataclass(frozen=True)
class RitzModes:
    """Modes of a Ritz model: ``f_hz`` (n,) [Hz] and the rows asked for of the mass-normalised
    vectors, ``vectors`` (n_rows, n)."""

    f_hz: np.ndarray
    vectors: np.ndarray


class RitzModel:
    """The Ritz model of a parametric structure on a basis ``V``.

    Parameters
    ----------
    parts
        An object with ``projected(V)`` returning parts whose ``matrices(state)`` gives the
        reduced (K, M) for a parameter state (e.g. a carbody).
    V : ndarray, shape (n_dofs, r)
        The basis: the modes at the base point, rigid-body modes included.
    rows : array of int
        The DOFs whose values the modes are returned at (e.g. the sensors').
    """

    def __init__(self, parts, V, rows):
        self.reduced = parts.projected(V)
        self.V_rows = np.asarray(V)[np.asarray(rows)]

    def modes(self, state, n: int) -> RitzModes:
        """The lowest ``n`` elastic modes at ``state``."""
        K, M = self.reduced.matrices(state)
        K = 0.5 * (K + K.T)
        M = 0.5 * (M + M.T)
        lam, q = la.eigh(K, M)
        f = np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)
        elastic = np.flatnonzero(f > RIGID_HZ)[:n]
        return RitzModes(f[elastic], self.V_rows @ q[:, elastic])
