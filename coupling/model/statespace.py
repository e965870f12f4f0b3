"""First-order form of the vehicle model, with the massless Maxwell nodes as first-order states.

Partition the DOFs into massive (a) and massless (b) ones. The massless rows carry no input and
no inertia::

    C_ba ẋ + C_bb ṗ + K_ba x + K_bb p = 0   →   ṗ = −C_bb⁻¹ (C_ba v + K_ba x + K_bb p)

so the state s = [x, v, p] (positions and velocities of the massive DOFs, positions of the
massless ones) obeys ṡ = A s + B₀ u + B₁ u̇ with u the four wheelset displacements.
The eigen-decomposition A = V Λ V⁻¹ is computed once and reused for every frequency sweep.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True, eq=False)
class StateSpace:
    """ṡ = A s + B0 u + B1 u̇ with s = [x, v, p].

    Attributes
    ----------
    A : ndarray, shape (ns, ns)
    B0, B1 : ndarray, shape (ns, 4)
    position : ndarray, shape (n_dofs, ns)
        Maps the state to the full DOF vector q (massive and massless, in model order).
    velocity_rows : ndarray of int
        State rows holding the velocities of the massive DOFs.
    massive : ndarray of int
        Model DOF indices of the massive DOFs (the order of x and v).
    """

    A: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    position: np.ndarray
    velocity_rows: np.ndarray
    massive: np.ndarray

    @classmethod
    def from_model(cls, model) -> StateSpace:
        a = np.flatnonzero(~model.massless)
        b = np.flatnonzero(model.massless)
        na, nb = a.size, b.size
        M, C, K = model.M, model.C, model.K
        if np.any(model.Kw[b]) or np.any(model.Cw[b]):
            raise ValueError("massless DOFs must not carry wheelset inputs")
        Maa = M[np.ix_(a, a)]
        Caa, Cab, Cba, Cbb = (C[np.ix_(r, c)] for r in (a, b) for c in (a, b))
        Kaa, Kab, Kba, Kbb = (K[np.ix_(r, c)] for r in (a, b) for c in (a, b))
        if nb:
            # ṗ = G_x x + G_v v + G_p p
            Gx = -np.linalg.solve(Cbb, Kba)
            Gv = -np.linalg.solve(Cbb, Cba)
            Gp = -np.linalg.solve(Cbb, Kbb)
        else:
            Gx = np.zeros((0, na))
            Gv = np.zeros((0, na))
            Gp = np.zeros((0, 0))
        # M v̇ = −K_aa x − C_aa v − K_ab p − C_ab ṗ + K_w u + C_w u̇
        Fx = -(Kaa + Cab @ Gx)
        Fv = -(Caa + Cab @ Gv)
        Fp = -(Kab + Cab @ Gp)
        Minv = np.linalg.inv(Maa)
        ns = 2 * na + nb
        A = np.zeros((ns, ns))
        A[:na, na : 2 * na] = np.eye(na)
        A[na : 2 * na, :na] = Minv @ Fx
        A[na : 2 * na, na : 2 * na] = Minv @ Fv
        A[na : 2 * na, 2 * na :] = Minv @ Fp
        A[2 * na :, :na] = Gx
        A[2 * na :, na : 2 * na] = Gv
        A[2 * na :, 2 * na :] = Gp
        B0 = np.zeros((ns, 4))
        B1 = np.zeros((ns, 4))
        B0[na : 2 * na] = Minv @ model.Kw[a]
        B1[na : 2 * na] = Minv @ model.Cw[a]
        P = np.zeros((model.n_dofs, ns))
        P[a, np.arange(na)] = 1.0
        P[b, 2 * na + np.arange(nb)] = 1.0
        return cls(A, B0, B1, P, na + np.arange(na), a)

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @cached_property
    def eigen(self):
        """(λ, V, V⁻¹) of A, computed once."""
        lam, V = np.linalg.eig(self.A)
        return lam, V, np.linalg.inv(V)
