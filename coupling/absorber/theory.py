"""Dynamic vibration absorber (DVA) theory on one carbody mode: Kelvin–Voigt and three-element.

Definitions used everywhere in this module
------------------------------------------
* Target mode r of the carbody, shape φ_r normalised so that its modal mass M equals the carbody
  mass (uniform free–free beam: φ(centre)² = 1.4778).
* Absorber mass m_a at x_a; effective mass ratio μ_e = (m_a/M)·φ_r(x_a)².
* Tuning γ = ω_a/ω_r with ω_a² = k/m_a (k: the parallel, "main" spring).
* Three-element stiffness ratio α = k_b/k (k_b: series stiffness of the damper).
* Damping ratio ζ = c/(2 m_a ω_a) — relative to the absorber frequency, not ω_r.
* λ = ω/ω_r. "Peak" = max over λ of the primary's amplification |X/X_st| under a harmonic
  force on the undamped primary (single-mode equivalent system), X_st = F/(M ω_r²).

With κ(λ) = k*(ω)/k = 1 + α s/(α + s), s = 2iζλ/γ (Kelvin–Voigt: κ = 1 + s)::

    X/X_st = (γ²κ − λ²) / [(1 − λ²)(γ²κ − λ²) − μ_e γ²κ λ²]

Results
-------
* Den Hartog (KV fixed points): γ = 1/(1+μ), ζ = √(3μ/(8(1+μ))).
* Exact KV H∞ optimum: Nishihara & Asami, J. Vib. Acoust. 124 (2002) 576–582
  (:func:`kelvin_voigt_hinf_exact`).
* Three-element fixed points P, Q, R: roots x = λ² of
  2(1−x)(s₀−x)(s∞−x) − μ x [2 s₀ s∞ − (s₀+s∞) x] = 0, s₀ = γ², s∞ = (1+α)γ² (damper free /
  locked); their equal heights give γ² = (1−r)/(1+μ), α = 2r/(1−r), height 1/r,
  r = √(μ/(1+μ)) (after Asami & Nishihara, J. Vib. Acoust. 124 (2002) 583–592; re-derived in
  the project's model notes). ζ then makes the two resonance peaks equal, solved here by root
  finding (no curve fit).
* Free–free carbody refinement: keeping the carbody's rigid bounce, the absorber acts through the
  reduced mass m_a M/(m_a + M), so μ' = μφ²/(1+μ) and ω_a = √(k/m_red).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize

from ..checks import positive
from ..model.frf import parabola_vertex


def _mu(mu):
    mu = positive("mass ratio mu_e", mu, "-")
    if mu >= 1:
        raise ValueError(f"mass ratio mu_e = {mu} is outside the absorber range (0, 1)")
    return mu


# --- the single-mode response -----------------------------------------------------------------


def _parts(lam, mu, gamma, zeta, alpha):
    """Real and imaginary parts of the numerator and the denominator of X/X_st, in real
    arithmetic (a third of the complex form's time on the 1401-point grid of the peaks).

    With s = i w, w = 2ζλ/γ: κ = 1 + α s/(α + s) = 1 + w²/(α + w²/α) + i w/(1 + (w/α)²),
    written so that α = ∞ gives the Kelvin–Voigt κ = 1 + i w without a special case.
    """
    lam = np.asarray(lam, dtype=float)
    gamma, alpha = np.asarray(gamma, dtype=float), np.asarray(alpha, dtype=float)
    w = 2.0 * np.asarray(zeta, dtype=float) * lam / gamma
    with np.errstate(invalid="ignore", divide="ignore"):
        kr = 1.0 + w * w / (alpha + w * w / alpha)
        ki = w / (1.0 + (w / alpha) ** 2)
    g2, l2 = gamma * gamma, lam * lam
    nr, ni = g2 * kr - l2, g2 * ki
    one, mul2 = 1.0 - l2, np.asarray(mu, dtype=float) * l2 * g2
    return nr, ni, one * nr - mul2 * kr, one * ni - mul2 * ki


def amplification(lam, mu, gamma, zeta, alpha=np.inf):
    """Complex X/X_st of the primary at frequency ratios ``lam`` (any broadcastable shapes).

    Parameters
    ----------
    lam : array_like
        λ = ω/ω_r.
    mu, gamma, zeta : float or array_like
        μ_e, γ, ζ (see the module docstring).
    alpha : float or array_like
        α = k_b/k; ``np.inf`` for the Kelvin–Voigt absorber.
    """
    nr, ni, dr, di = _parts(lam, mu, gamma, zeta, alpha)
    return (nr + 1j * ni) / (dr + 1j * di)


def magnitude(lam, mu, gamma, zeta, alpha=np.inf):
    """|X/X_st| of the primary at frequency ratios ``lam``: ``abs(amplification(...))`` without
    complex numbers.

    Parameters
    ----------
    lam : array_like
        λ = ω/ω_r.
    mu, gamma, zeta : float or array_like
        μ_e, γ, ζ (see the module docstring).
    alpha : float or array_like
        α = k_b/k; ``np.inf`` for the Kelvin–Voigt absorber.

    Examples
    --------
    >>> lam = np.array([0.8, 1.0, 1.2])
    >>> bool(np.allclose(magnitude(lam, 0.1, 0.9, 0.15, 2.0), abs(amplification(lam, 0.1, 0.9, 0.15, 2.0))))
    True
    """
    nr, ni, dr, di = _parts(lam, mu, gamma, zeta, alpha)
    return np.sqrt((nr * nr + ni * ni) / (dr * dr + di * di))


def fixed_points(mu, gamma, alpha=np.inf):
    """Damping-invariant frequency ratios and heights.

    Parameters
    ----------
    mu : float
        Effective mass ratio μ_e.
    gamma : float
        Tuning γ = ω_a/ω_r.
    alpha : float
        k_b/k of a three-element absorber; ``np.inf`` for Kelvin–Voigt.

    Returns
    -------
    lam : ndarray
        λ of P, Q (and R for a three-element absorber), ascending.
    height : ndarray
        |X/X_st| there (independent of ζ).
    """
    mu = _mu(mu)
    s0 = gamma**2
    if np.isinf(alpha):
        # Kelvin–Voigt: H(ζ=0) = −H(ζ=∞) with H(∞) = 1/(1 − λ²(1+μ))
        # (2+μ) x² − 2(1 + γ²(1+μ)) x + 2γ² = 0
        x = np.sort(np.roots([2 + mu, -2 * (1 + s0 * (1 + mu)), 2 * s0]).real)
    else:
        si = (1 + alpha) * s0
        p, q = s0 + si, s0 * si
        # 2(1−x)(s0−x)(si−x) − μx(2q − p x), expanded in powers of x
        coeffs = [-2.0, 2 * (1 + p) + mu * p, -2 * (p + q) - 2 * mu * q, 2 * q]
        x = np.sort(np.roots(coeffs).real)
    lam = np.sqrt(x)
    h = magnitude(lam, mu, gamma, 0.0, alpha)
    return lam, h


# --- peaks ------------------------------------------------------------------------------------


_LAM = np.linspace(0.2, 3.0, 1401)  # resonances of a 2-DOF absorber system for μ_e <= 1
_ZOOM = (_LAM[1] - _LAM[0]) * np.linspace(-1.0, 1.0, 41)  # a grid step either side of a grid maximum


def resonance_peaks(mu, gamma, zeta, alpha=np.inf):
    """The local maxima of |X/X_st| over λ, ascending in λ (one or two (λ, height) pairs).

    ``mu``, ``gamma``, ``zeta`` and ``alpha`` are μ_e, γ, ζ and k_b/k as in :func:`amplification`.

    A grid of 1401 points over λ ∈ [0.2, 3], then a 41-point zoom around each grid maximum
    and a parabola through the zoomed maximum: heights to about 1e-10 relative.
    """
    h = magnitude(_LAM, mu, gamma, zeta, alpha)
    i = np.flatnonzero((h[1:-1] > h[:-2]) & (h[1:-1] >= h[2:])) + 1
    if i.size == 0:
        k = int(np.argmax(h))
        return [(float(_LAM[k]), float(h[k]))]
    lam = _LAM[i][:, None] + _ZOOM  # (n_peaks, 41)
    hz = magnitude(lam, mu, gamma, zeta, alpha)
    x, y = parabola_vertex(lam, hz, np.clip(hz.argmax(axis=1), 1, _ZOOM.size - 2))
    return list(zip(x.tolist(), y.tolist(), strict=True))


def peak(mu, gamma, zeta, alpha=np.inf) -> float:
    """max over λ of |X/X_st| (the H∞ measure) for μ_e ``mu``, γ ``gamma``, ζ ``zeta``, k_b/k ``alpha``."""
    return max(h for _, h in resonance_peaks(mu, gamma, zeta, alpha))


# --- designs ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Design:
    """An absorber design in dimensionless form.

    Attributes
    ----------
    method : str
        How it was obtained.
    mu : float
        μ_e it was designed for.
    gamma, zeta : float
        Tuning γ and damping ratio ζ = c/(2 m_a ω_a).
    alpha : float
        k_b/k (``inf`` for Kelvin–Voigt).
    peak : float
        max |X/X_st| of the single-mode system with this design.
    """

    method: str
    mu: float
    gamma: float
    zeta: float
    alpha: float
    peak: float

    @property
    def kind(self) -> str:
        return "kelvin_voigt" if np.isinf(self.alpha) else "three_element"

    def to_dict(self) -> dict:
        d = {"gamma": self.gamma, "zeta": self.zeta, "peak": self.peak}
        if not np.isinf(self.alpha):
            d["alpha"] = self.alpha
        return d

    @classmethod
    def from_dict(cls, method: str, mu: float, values: dict) -> Design:
        """The design whose :meth:`to_dict` gave ``values``, found by ``method`` for ``mu``.

        Parameters
        ----------
        method : str
            How it was obtained (:attr:`method`).
        mu : float
            μ_e it was designed for.
        values : dict
            ``gamma``, ``zeta``, ``peak`` and, for a three-element design, ``alpha``.
        """
        return cls(
            method,
            float(mu),
            float(values["gamma"]),
            float(values["zeta"]),
            float(values.get("alpha", np.inf)),
            float(values["peak"]),
        )

    def mount_values(self, absorber_mass, omega_r, n_mounts=1) -> dict:
        """Physical values (eq. 64): k = m γ² ω_r², k_b = α k, c = 2 ζ m γ ω_r, per mount.

        Parameters
        ----------
        absorber_mass : float
            m_a [kg] (the reduced mass for a free–free-refined design).
        omega_r : float
            Target-mode circular frequency [rad/s].
        n_mounts : int
            Mounts sharing the totals.
        """
        m = positive("absorber_mass", absorber_mass, "kg")
        w = positive("omega_r", omega_r, "rad/s")
        k = m * self.gamma**2 * w**2
        totals = {"k": k, "c": 2 * self.zeta * m * self.gamma * w}
        if not np.isinf(self.alpha):
            totals["kb"] = self.alpha * k
        out = {}
        for part, total in totals.items():
            unit = "ns_per_m" if part == "c" else "n_per_m"
            out[f"{part}_total_{unit}"] = total
            out[f"{part}_per_mount_{unit}"] = total / n_mounts
        return out


def den_hartog(mu) -> Design:
    """Kelvin–Voigt fixed-point design for mass ratio ``mu``: γ = 1/(1+μ), ζ = √(3μ/(8(1+μ)))."""
    mu = _mu(mu)
    g, z = 1 / (1 + mu), np.sqrt(3 * mu / (8 * (1 + mu)))
    return Design("den_hartog", mu, g, z, np.inf, peak(mu, g, z))


def kelvin_voigt_hinf_exact(mu) -> Design:
    """Exact H∞ optimum for mass ratio ``mu`` of the Kelvin–Voigt absorber (Nishihara & Asami 2002, closed form)."""
    mu = _mu(mu)
    g = (2 / (1 + mu)) * np.sqrt(
        2
        * (16 + 23 * mu + 9 * mu**2 + 2 * (2 + mu) * np.sqrt(4 + 3 * mu))
        / (3 * (64 + 80 * mu + 27 * mu**2))
    )
    z = 0.25 * np.sqrt((8 + 9 * mu - 4 * np.sqrt(4 + 3 * mu)) / (1 + mu))
    return Design("nishihara_asami_exact", mu, g, z, np.inf, peak(mu, g, z))


def three_element_tuning(mu):
    """(γ_opt, α_opt, common invariant height 1/r) of the three-element fixed-point design for mass ratio ``mu``."""
    mu = _mu(mu)
    r = np.sqrt(mu / (1 + mu))
    return np.sqrt((1 - r) / (1 + mu)), 2 * r / (1 - r), 1 / r


def equal_peak_damping(mu, gamma, alpha=np.inf, bracket=(1e-3, 2.0)) -> float:
    """ζ at which the two resonance peaks of |X/X_st| are equal (root finding, no fit).

    Parameters
    ----------
    mu, gamma, alpha : float
        μ_e, γ and k_b/k (``np.inf``: Kelvin–Voigt).
    bracket : (float, float)
        Range of ζ searched (on a log grid, then Brent's method).
    """

    lam_fixed = fixed_points(mu, gamma, alpha)[0]
    lam_q = lam_fixed[len(lam_fixed) // 2]  # the middle invariant point separates the two peaks

    def diff(z):
        pk = resonance_peaks(mu, gamma, z, alpha)
        if len(pk) < 2:  # one merged peak: its side of Q tells which peak has won
            return 1.0 if pk[0][0] < lam_q else -1.0
        return pk[0][1] - pk[-1][1]

    lo, hi = bracket
    zs = np.geomspace(lo, hi, 40)
    d = np.array([diff(z) for z in zs])
    change = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
    if change.size == 0:
        raise ValueError(f"no damping in {bracket} equalises the two peaks (mu_e={mu}, gamma={gamma})")
    j = change[0]
    return float(brentq(diff, zs[j], zs[j + 1], xtol=1e-13, rtol=1e-12))


def three_element_fixed_point(mu) -> Design:
    """Closed-form three-element design for mass ratio ``mu``: equal P, Q, R heights, then equal resonance peaks."""
    g, a, _ = three_element_tuning(mu)
    z = equal_peak_damping(mu, g, a)
    return Design("fixed_point", float(mu), float(g), z, float(a), peak(mu, g, z, a))


#: The method of the numerical H∞ designs (:func:`kelvin_voigt_hinf`, :func:`three_element_hinf`).
HINF_METHOD = "hinf_numerical"


def _hinf(mu, start: Design, kelvin_voigt: bool, starts=3) -> Design:
    """Numerical minimax of the peak from several starts (epigraph form, then a simplex polish)."""

    def unpack(x):
        x = np.clip(x, lo, hi)  # stay within a factor e³ of the start in every parameter
        g, z = np.exp(x[0]), np.exp(x[1])
        a = np.inf if kelvin_voigt else np.exp(x[2])
        return g, z, a

    known = {}  # SLSQP asks both constraints, and their finite differences, at the same points

    def peaks_of(x):
        key = np.asarray(x, dtype=float).tobytes()
        if key not in known:
            if len(known) >= 4096:
                known.clear()
            g, z, a = unpack(x)
            pk = resonance_peaks(mu, g, z, a)
            known[key] = pk[0][1], pk[-1][1]
        return known[key]

    x0 = [np.log(start.gamma), np.log(start.zeta)] + ([] if kelvin_voigt else [np.log(start.alpha)])
    lo, hi = np.array(x0) - 3.0, np.array(x0) + 3.0
    best = None
    rng = np.random.default_rng(0)
    for k in range(starts):
        xs = np.array(x0) + (0 if k == 0 else rng.normal(scale=0.05, size=len(x0)))
        t0 = max(peaks_of(xs))
        # minimise t subject to both resonance peaks <= t
        res = minimize(
            lambda y: y[-1],
            np.append(xs, t0),
            method="SLSQP",
            constraints=[
                {"type": "ineq", "fun": lambda y: y[-1] - peaks_of(y[:-1])[0]},
                {"type": "ineq", "fun": lambda y: y[-1] - peaks_of(y[:-1])[1]},
            ],
            options={"ftol": 1e-12, "maxiter": 200},
        )
        x = res.x[:-1]
        res2 = minimize(
            lambda y: max(peaks_of(y)), x, method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-12}
        )
        val = float(res2.fun)
        if best is None or val < best[0]:
            best = (val, res2.x)
    g, z, a = unpack(best[1])
    design = Design(HINF_METHOD, float(mu), float(g), float(z), float(a), peak(mu, g, z, a))
    if design.peak > start.peak * (1 + 1e-9):  # never worse than the design it started from
        return Design(HINF_METHOD, start.mu, start.gamma, start.zeta, start.alpha, start.peak)
    return design


def kelvin_voigt_hinf(mu, starts=3) -> Design:
    """Numerical H∞ optimum of the Kelvin–Voigt absorber for ``mu``, from Den Hartog and ``starts`` − 1 perturbed starts."""
    return _hinf(_mu(mu), den_hartog(mu), True, starts)


def three_element_hinf(mu, starts=3) -> Design:
    """Numerical H∞ optimum of the three-element absorber for ``mu``, from the fixed-point design and ``starts`` − 1 perturbed starts."""
    return _hinf(_mu(mu), three_element_fixed_point(mu), False, starts)


# --- mass ratios --------------------------------------------------------------------------------


def effective_mass_ratio(absorber_mass, modal_mass, phi) -> float:
    """μ_e = (m_a/M) φ² for ``absorber_mass`` m_a [kg], ``modal_mass`` M [kg] and ``phi``, the mode value at the mount for that modal mass."""
    m = positive("absorber_mass", absorber_mass, "kg")
    M = positive("modal_mass", modal_mass, "kg")
    return m / M * float(phi) ** 2


def free_free_mass_ratio(absorber_mass, carbody_mass, phi):
    """Refined ratio for a free–free carbody: μ' = μφ²/(1+μ) and the reduced mass [kg].

    μ = m_a/M with ``absorber_mass`` m_a [kg] and ``carbody_mass`` M [kg] (= the modal mass of
    the normalisation of ``phi``, the mode value at the mount).
    """
    m = positive("absorber_mass", absorber_mass, "kg")
    M = positive("carbody_mass", carbody_mass, "kg")
    mu = m / M
    return mu * float(phi) ** 2 / (1 + mu), m * M / (m + M)
