"""Mode identification for 3-D carbody models (shells, solids) and MAC matrices.

For every mode, three measures:

1. kinetic-energy direction fractions KE_x, KE_y, KE_z (nodal translational masses);
2. a mass-weighted least-squares fit of rigid cross-section motion (3 translations, 3 rotations)
   at every axial station: the *beam fraction* is the share of kinetic energy the fitted plane
   sections carry, the *torsion share* the part of that in rotation about the carbody axis;
3. the MAC between the station-wise vertical (and lateral) displacement of the fitted sections
   and the free–free Euler–Bernoulli bending shapes.

Labels: ``VERT-BEND-n`` (beam fraction > 0.8, KE_z > 0.6, MAC with bending shape n > 0.9),
``LAT-BEND-n`` (the same with y), ``TORSION-n`` (the sections' rotation about the carbody axis
carries more than half of the mode's kinetic energy, and the twist along the carbody has a MAC
> 0.9 with the free–free torsion shape cos(nπx/L)), ``AXIAL-n`` (beam fraction > 0.8, KE_x > 0.6
and the sections' axial motion with a MAC > 0.9 with the free–free rod shape cos(nπx/L): the
carbody stretching as a bar), else ``LOCAL``. Torsion is judged by the
section rotation alone: a thin-walled tube warps axially as it twists, which no plane section
follows, so its beam fraction can lie below 0.8 while the rotation still carries the mode. Every mode also gets a score KE_z · beam · MAC₁ for first vertical bending; when no
mode passes, the first vertical bending is reported as refused with its ranked candidates, and a
vertical bending split over two modes (both MAC₁ > 0.9, scores adding up) is named as such —
never silently mislabelled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .analytical import free_free_roots, shape_and_slope

BEAM_MIN, KE_MIN, MAC_MIN, TORSION_MIN = 0.8, 0.6, 0.9, 0.5


def mac(a, b) -> np.ndarray:
    """Modal assurance criterion matrix between the columns of ``a`` and ``b``."""
    a = np.asarray(a)
    b = np.asarray(b)
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    return num / np.where(den > 0, den, 1.0)


def beam_bending_shapes(x, length, n=3) -> np.ndarray:
    """Free–free Euler–Bernoulli bending shapes Y_1..Y_n at positions ``x`` [m] in [0, ``length``],
    shape (len(x), n)."""
    s = np.clip(np.asarray(x, dtype=float) / length, 0, 1)
    return np.column_stack([shape_and_slope(b, s)[0] for b in free_free_roots(n)])


def torsion_shapes(x, length, n=3) -> np.ndarray:
    """Free–free uniform torsion shapes cos(kπx/L), k = 1..n, at ``x`` [m] in [0, ``length``]
    (also the axial shapes of a free–free uniform bar)."""
    s = np.clip(np.asarray(x, dtype=float) / length, 0, 1)
    return np.column_stack([np.cos(k * np.pi * s) for k in range(1, n + 1)])


@dataclass(frozen=True)
class ModeIdentification:
    """Per-mode measures and labels (see the module docstring).

    Attributes
    ----------
    f_hz : ndarray
    labels : tuple of str
    ke : ndarray, shape (n_modes, 3)
        Kinetic-energy fractions in x, y, z.
    beam_fraction, torsion_share : ndarray
    mac_vertical, mac_lateral : ndarray, shape (n_modes, n_shapes)
        MAC of the station-wise vertical / lateral motion with the beam bending shapes.
    score_vert1 : ndarray
        KE_z · beam fraction · MAC with the first bending shape.
    stations : ndarray
        Axial positions of the stations [m].
    w_station : ndarray, shape (n_stations, n_modes)
        Vertical displacement of the fitted sections at the section centroid.
    twist_share : ndarray, optional
        Share of each mode's kinetic energy carried by the sections' rotation about the axis.
    mac_torsion : ndarray, shape (n_modes, n_shapes), optional
        MAC of the station-wise twist with the free–free torsion shapes.
    mac_axial : ndarray, shape (n_modes, n_shapes), optional
        MAC of the station-wise axial motion with the free–free bar shapes.
    """

    f_hz: np.ndarray
    labels: tuple
    ke: np.ndarray
    beam_fraction: np.ndarray
    torsion_share: np.ndarray
    mac_vertical: np.ndarray
    mac_lateral: np.ndarray
    score_vert1: np.ndarray
    stations: np.ndarray
    w_station: np.ndarray
    twist_share: np.ndarray | None = None
    mac_torsion: np.ndarray | None = None
    mac_axial: np.ndarray | None = None

    def find(self, label: str) -> list[int]:
        return [k for k, lab in enumerate(self.labels) if lab == label]

    def candidates(self, n=3) -> list[dict]:
        """The ``n`` best first-vertical-bending candidates, ranked by score."""
        order = np.argsort(-self.score_vert1)[:n]
        return [
            {
                "mode": int(k),
                "f_hz": float(self.f_hz[k]),
                "score": float(self.score_vert1[k]),
                "beam_fraction": float(self.beam_fraction[k]),
                "ke_z": float(self.ke[k, 2]),
                "mac_vert1": float(self.mac_vertical[k, 0]),
                "label": self.labels[k],
            }
            for k in order
        ]

    @property
    def vert_bend_1(self) -> int | None:
        """Index of the first vertical bending mode, or None where identification refuses."""
        hits = self.find("VERT-BEND-1")
        return hits[0] if hits else None

    def verdict(self) -> str:
        """A one-line account of the first vertical bending identification."""
        k = self.vert_bend_1
        if k is not None:
            return f"VERT-BEND-1 at {self.f_hz[k]:.4f} Hz (score {self.score_vert1[k]:.3f})"
        c = self.candidates(2)
        split = len(c) > 1 and c[0]["mac_vert1"] > MAC_MIN and c[1]["mac_vert1"] > MAC_MIN
        head = "vertical bending split between modes" if split else "no mode passes as VERT-BEND-1"
        return (
            head
            + ": "
            + "; ".join(f"{x['f_hz']:.3f} Hz score {x['score']:.2f} beam {x['beam_fraction']:.2f}" for x in c)
        )


def identify_modes(
    nodes, mass_diag, vectors, f_hz, length, *, n_shapes=6, station_tol=1e-6
) -> ModeIdentification:
    """Identify the modes of a 3-D model with 6 DOFs per node (node-major).

    Parameters
    ----------
    nodes : ndarray, shape (n_nodes, 3)
        x along the carbody [m] (stations are the distinct x), y, z.
    mass_diag : ndarray, shape (n_dofs,)
        Diagonal of the mass matrix (its translational entries weight the fit).
    vectors : ndarray, shape (n_dofs, n_modes)
    f_hz : ndarray, shape (n_modes,)
    length : float
        Carbody length [m].
    n_shapes : int
        Beam bending (and torsion, bar) shapes used for the MAC: the labels go up to
        ``VERT-BEND-6``; with 3, a fourth bending mode (within the 30 lowest elastic modes of a
        carbody shell, 33 Hz on a 26.5 m box) was left ``LOCAL``.
    station_tol : float
        Nodes whose x agree to ``station_tol``·L form one station.
    """
    nodes = np.asarray(nodes, dtype=float)
    V = np.asarray(vectors)
    nm = V.shape[1]
    U = V.reshape(nodes.shape[0], 6, nm)[:, :3, :]  # translations (n_nodes, 3, n_modes)
    m = np.asarray(mass_diag).reshape(nodes.shape[0], 6)[:, :3].mean(axis=1)
    ke_dir = np.einsum("n,ncm->mc", m, U**2)
    ke_tot = ke_dir.sum(axis=1)
    ke = ke_dir / ke_tot[:, None]
    key = np.round(nodes[:, 0] / (station_tol * length)).astype(np.int64)
    st_keys, st_index = np.unique(key, return_inverse=True)
    stations = np.array([nodes[st_index == i, 0].mean() for i in range(st_keys.size)])
    fit_ke = np.zeros(nm)
    rot_ke = np.zeros(nm)
    w_st = np.zeros((stations.size, nm))
    v_st = np.zeros((stations.size, nm))
    t_st = np.zeros((stations.size, nm))
    u_st = np.zeros((stations.size, nm))
    for i in range(stations.size):
        sel = np.flatnonzero(st_index == i)
        mi = m[sel]
        if mi.sum() <= 0:
            continue
        # one or two nodes (a beam's line, a sparse sensor set) fix the translations; the
        # rotations they cannot fix come out as zero (least squares of minimum norm)
        c = (mi[:, None] * nodes[sel]).sum(axis=0) / mi.sum()
        r = nodes[sel] - c
        # u = U0 + θ × r: rows per node and component
        A = np.zeros((sel.size, 3, 6))
        A[:, :, :3] = np.eye(3)
        A[:, 0, 4], A[:, 0, 5] = r[:, 2], -r[:, 1]
        A[:, 1, 3], A[:, 1, 5] = -r[:, 2], r[:, 0]
        A[:, 2, 3], A[:, 2, 4] = r[:, 1], -r[:, 0]
        sw = np.sqrt(np.repeat(mi, 3))
        Aw = A.reshape(-1, 6) * sw[:, None]
        b = U[sel].reshape(-1, nm) * sw[:, None]
        coef, *_ = np.linalg.lstsq(Aw, b, rcond=None)
        fit = Aw @ coef
        fit_ke += np.sum(fit**2, axis=0)
        # rotation about the carbody axis (θ_x) alone
        Ax = Aw[:, 3:4] @ coef[3:4]
        rot_ke += np.sum(Ax**2, axis=0)
        u_st[i], w_st[i], v_st[i], t_st[i] = coef[0], coef[2], coef[1], coef[3]
    beam = fit_ke / ke_tot
    torsion = rot_ke / np.where(fit_ke > 0, fit_ke, 1.0)
    twist = rot_ke / ke_tot
    Y = beam_bending_shapes(stations, length, n_shapes)
    mac_w, mac_v = mac(w_st, Y), mac(v_st, Y)
    mac_t = mac(t_st, torsion_shapes(stations, length, n_shapes))
    mac_u = mac(u_st, torsion_shapes(stations, length, n_shapes))
    score = ke[:, 2] * beam * mac_w[:, 0]
    labels = []
    for k in range(nm):
        if beam[k] > BEAM_MIN and ke[k, 2] > KE_MIN and mac_w[k].max() > MAC_MIN:
            labels.append(f"VERT-BEND-{int(np.argmax(mac_w[k])) + 1}")
        elif beam[k] > BEAM_MIN and ke[k, 1] > KE_MIN and mac_v[k].max() > MAC_MIN:
            labels.append(f"LAT-BEND-{int(np.argmax(mac_v[k])) + 1}")
        elif twist[k] > TORSION_MIN and mac_t[k].max() > MAC_MIN:
            labels.append(f"TORSION-{int(np.argmax(mac_t[k])) + 1}")
        elif beam[k] > BEAM_MIN and ke[k, 0] > KE_MIN and mac_u[k].max() > MAC_MIN:
            labels.append(f"AXIAL-{int(np.argmax(mac_u[k])) + 1}")
        else:
            labels.append("LOCAL")
    # the lowest of several modes matching one bending shape keeps the label; others are LOCAL
    seen = set()
    for k in np.argsort(f_hz):
        lab = labels[k]
        if lab.startswith(("VERT-BEND", "LAT-BEND", "TORSION", "AXIAL")):
            if lab in seen:
                labels[k] = "LOCAL"
            seen.add(lab)
    return ModeIdentification(
        np.asarray(f_hz, float),
        tuple(labels),
        ke,
        beam,
        torsion,
        mac_w,
        mac_v,
        score,
        stations,
        w_st,
        twist,
        mac_t,
        mac_u,
    )
