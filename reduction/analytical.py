"""Analytical free–free Euler–Bernoulli beam modes (uniform beam).

Y_n(x) = cosh βx + cos βx − σ_n (sinh βx + sin βx),
σ_n = (cosh βL − cos βL)/(sinh βL − sin βL),  cos βL cosh βL = 1,
ω_n = (β_n L)² √(EI / (ρA L⁴)).

With this scaling ∫₀ᴸ Y² dx = L and Y(0) = 2, so the modal mass of Y is ρA L. The shapes are
evaluated in an overflow-free form (the growing exponential is paired with 1 − σ_n, which is
of order e^{−βL}), so high modes stay accurate.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from .basis import ModalBasis
from .modes import sign_rule


def free_free_roots(n: int) -> np.ndarray:
    """First ``n`` roots β_nL of cos(βL) cosh(βL) = 1 (the zero root excluded).

    Solved as cos x − 1/cosh x = 0 (no overflow) with bracketing around (n + ½)π.

    Examples
    --------
    >>> free_free_roots(3).round(7).tolist()
    [4.7300407, 7.8532046, 10.9956078]
    """
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")

    def g(x):
        return np.cos(x) - 1.0 / np.cosh(x)

    roots = []
    for k in range(1, int(n) + 1):
        c = (k + 0.5) * np.pi
        roots.append(brentq(g, c - 0.5, c + 0.5, xtol=1e-15, rtol=4 * np.finfo(float).eps))
    return np.array(roots)


def _shape_and_slope(beta_l: float, s: np.ndarray):
    """Y and dY/d(x/L) at s = x/L for one root, in a form that does not overflow."""
    b = beta_l
    u = b * s
    em = np.exp(-b)
    den = 1.0 - em**2 - 2.0 * np.sin(b) * em  # (sinh b − sin b) · 2e^{−b}
    sigma = (np.cosh(b) - np.cos(b)) / (np.sinh(b) - np.sin(b)) if b < 30 else 1.0
    # (1 − σ)·e^u / 2, written with e^{u−b}
    grow = np.exp(u - b) * (np.cos(b) - np.sin(b) - em) / den
    decay = 0.5 * (1.0 + sigma) * np.exp(-u)
    Y = grow + decay + np.cos(u) - sigma * np.sin(u)
    dY = b * (grow - decay - np.sin(u) - sigma * np.cos(u))
    return Y, dY


def euler_bernoulli_modes(
    length: float,
    bending_stiffness: float,
    mass_per_length: float,
    n_modes: int = 4,
    *,
    points: dict | None = None,
    n_stations: int = 101,
    damping_ratio: float = 0.02,
) -> ModalBasis:
    """Vertical bending modes of a uniform free–free beam as a :class:`ModalBasis`.

    Parameters
    ----------
    length : float
        L [m].
    bending_stiffness : float
        EI [N m²].
    mass_per_length : float
        ρA [kg/m].
    n_modes : int
        Number of elastic modes.
    points : dict of str to float, optional
        Named positions ξ [m] from the centre to include as stations.
    n_stations : int
        Uniform stations along the beam (the named points are added).
    damping_ratio : float
        Modal damping ratio ζ of every mode [-].

    Returns
    -------
    ModalBasis
        Mass-normalised (modal mass 1 kg), with slopes, sign rule applied, labelled
        ``VERT-BEND-n``.
    """
    for name, v, unit in (
        ("length", length, "m"),
        ("bending_stiffness", bending_stiffness, "N m²"),
        ("mass_per_length", mass_per_length, "kg/m"),
    ):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be a positive number of {unit}, got {v!r}")
    L = float(length)
    points = dict(points or {})
    roots = free_free_roots(n_modes)
    omega = roots**2 * np.sqrt(bending_stiffness / (mass_per_length * L**4))
    xi = np.union1d(np.linspace(-L / 2, L / 2, int(n_stations)), list(points.values()))
    xi = xi[np.concatenate([[True], np.diff(xi) > 1e-9 * L])]
    s = np.clip(xi / L + 0.5, 0.0, 1.0)
    Y = np.empty((xi.size, roots.size))
    dY = np.empty_like(Y)
    centre, lead = np.empty(roots.size), np.empty(roots.size)
    for k, b in enumerate(roots):
        Y[:, k], dY[:, k] = _shape_and_slope(b, s)
        centre[k], lead[k] = _shape_and_slope(b, np.array([0.5, 1.0]))[0]
    # odd n (1, 3, ...) symmetric about the centre, even n antisymmetric
    sym = np.where(np.arange(roots.size) % 2 == 0, 1.0, -1.0)
    scale = sign_rule(centre, lead, sym) / np.sqrt(mass_per_length * L)
    return ModalBasis(
        f_hz=omega / (2 * np.pi),
        xi=xi,
        shapes=Y * scale,
        slopes=dY * scale / L,
        modal_mass=np.ones(roots.size),
        damping_ratio=damping_ratio,
        labels=tuple(f"VERT-BEND-{k + 1}" for k in range(roots.size)),
        length=L,
        points={k: float(v) for k, v in points.items()},
        source={
            "model": "euler-bernoulli-analytical",
            "beta_l": roots.tolist(),
            "bending_stiffness_n_m2": float(bending_stiffness),
            "mass_per_length_kg_m": float(mass_per_length),
        },
    )
