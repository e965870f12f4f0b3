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

from .basis import ModalBasis, merge_stations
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


def shape_and_slope(beta_l: float, s: np.ndarray):
    """Y and dY/d(x/L) at s = x/L for one root, in a form that does not overflow.

    Parameters
    ----------
    beta_l : float
        A free–free root βL.
    s : ndarray
        Positions x/L in [0, 1].
    """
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
    xi = merge_stations(np.linspace(-L / 2, L / 2, int(n_stations)), points, L)
    s = np.clip(xi / L + 0.5, 0.0, 1.0)
    Y = np.empty((xi.size, roots.size))
    dY = np.empty_like(Y)
    centre, lead = np.empty(roots.size), np.empty(roots.size)
    for k, b in enumerate(roots):
        Y[:, k], dY[:, k] = shape_and_slope(b, s)
        centre[k], lead[k] = shape_and_slope(b, np.array([0.5, 1.0]))[0]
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


def _timoshenko_determinants(omega, h, EI, kGA, rhoA, rhoI):
    """Free–free frequency determinants (symmetric, antisymmetric) of a uniform Timoshenko
    beam of half length h, scaled by 1/cosh(αh) so that they cannot overflow."""
    w2 = omega**2
    a, b, c = kGA * EI, w2 * (kGA * rhoI + rhoA * EI), rhoA * w2 * (rhoI * w2 - kGA)
    disc = np.sqrt(b**2 - 4 * a * c)
    s1, s2 = (-b + disc) / (2 * a), (-b - disc) / (2 * a)  # s1 > 0 > s2 below the shear cut-off
    al, be = np.sqrt(s1), np.sqrt(-s2)
    p = (kGA * al**2 + rhoA * w2) / (kGA * al)  # θ/w ratio of the cosh/sinh terms
    q = (rhoA * w2 - kGA * be**2) / (kGA * be)  # θ/w ratio of the cos/sin terms
    t = np.tanh(al * h)
    sym = -p * al * (be + q) * np.sin(be * h) - q * be * (al - p) * t * np.cos(be * h)
    anti = p * al * t * (be + q) * np.cos(be * h) - q * be * (al - p) * np.sin(be * h)
    return sym, anti


def timoshenko_free_free_hz(
    length, bending_stiffness, shear_stiffness, mass_per_length, rotary_inertia, n_modes=3
):
    """Exact elastic frequencies [Hz] of a uniform free–free Timoshenko beam.

    With w = Σ C e^{kx}, the two wavenumbers follow from
    κGA·EI k⁴ + ω²(κGA ρI + ρA EI) k² + ρA ω²(ρI ω² − κGA) = 0 (one real α, one imaginary iβ
    below the shear cut-off √(κGA/ρI)). Splitting into modes symmetric and antisymmetric about
    the centre and imposing M = EI θ' = 0 and V = κGA (w' − θ) = 0 at the free end gives two
    2×2 determinants, written with tanh(αL/2) so that slender beams do not overflow; their roots
    are bracketed on a fine grid and refined with Brent's method. In the slender limit they
    reduce to the Euler–Bernoulli roots βL = 4.7300407, 7.8532046, …

    Parameters
    ----------
    length : float
        L [m].
    bending_stiffness, shear_stiffness : float
        EI [N m²] and κGA [N].
    mass_per_length, rotary_inertia : float
        ρA [kg/m] and ρI [kg m].
    n_modes : int
        Number of elastic modes (the lowest, both symmetries).
    """
    for name, v, unit in (
        ("length", length, "m"),
        ("bending_stiffness", bending_stiffness, "N m²"),
        ("shear_stiffness", shear_stiffness, "N"),
        ("mass_per_length", mass_per_length, "kg/m"),
    ):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be a positive number of {unit}, got {v!r}")
    if not np.isfinite(rotary_inertia) or rotary_inertia <= 0:
        raise ValueError(f"rotary_inertia must be a positive number of kg m, got {rotary_inertia!r}")
    h = length / 2
    args = (h, bending_stiffness, shear_stiffness, mass_per_length, rotary_inertia)
    w_eb = free_free_roots(n_modes + 1)[-1] ** 2 * np.sqrt(bending_stiffness / (mass_per_length * length**4))
    w_cut = np.sqrt(shear_stiffness / rotary_inertia)
    w_max = min(1.05 * w_eb, 0.999 * w_cut)
    grid = np.linspace(1e-6 * w_max, w_max, 20001)
    roots = []
    for k in (0, 1):
        vals = _timoshenko_determinants(grid, *args)[k]
        idx = np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)
        for i in idx:
            roots.append(
                brentq(
                    lambda w, k=k: _timoshenko_determinants(w, *args)[k],
                    grid[i],
                    grid[i + 1],
                    xtol=1e-14,
                    rtol=1e-13,
                )
            )
    roots = np.sort(roots)
    if roots.size < n_modes:
        raise ValueError(f"only {roots.size} modes lie below the shear cut-off {w_cut / (2 * np.pi):.1f} Hz")
    return roots[:n_modes] / (2 * np.pi)
