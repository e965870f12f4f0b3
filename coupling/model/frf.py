"""Frequency response of the vehicle model to vertical track irregularity.

Acceleration FRFs are per metre of track input, (m/s²)/m: all four wheelsets see the same
profile, either in phase (``speed_m_s=None``) or time-lagged at speed V, wheelset k delayed by
τ_k = (ξ_w1 − ξ_wk)/V, i.e. the input vector E(ω) = [e^{−iωτ_k}].

Two methods, equal to round-off:

* ``"modal"`` (default): the state matrix is eigen-decomposed once
  (:class:`~carbody.coupling.model.statespace.StateSpace`) and every frequency is a broadcast over the poles;
* ``"direct"``: a batched solve of the dynamic stiffness D(ω) = K − ω²M + iωC for all
  frequencies at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import positive
from ..threads import single_threaded
from .assembly import VehicleModel


@dataclass(frozen=True)
class Extremum:
    """A local maximum or minimum of |H|: frequency [Hz] and magnitude [(m/s²)/m]."""

    f_hz: float
    value: float


#: The band [Hz] of the FRF peaks the reports compare: above the body modes' hump at 1–2 Hz,
#: below the wheelset-filtered region, around the 8–12 Hz carbody bending (the paper's band).
PEAK_BAND_HZ = (4.0, 20.0)


def parabola_vertex(x, y, k):
    """Vertex (x, y) of the parabola through samples k−1, k, k+1 of a locally uniform grid.

    Parameters
    ----------
    x, y : ndarray
        Grid and values (``y[k]`` a discrete extremum, so the vertex lies within half a step);
        2-D for one grid per row.
    k : int or ndarray of int
        Index of the middle sample (2-D ``x, y``: one index per row).

    Returns
    -------
    (float, float) or (ndarray, ndarray)
        The vertex; one per row for 2-D ``x, y``.

    Examples
    --------
    >>> x = np.array([0.0, 1.0, 2.0])
    >>> parabola_vertex(x, 1.0 - (x - 1.2) ** 2, 1)
    (1.2, 1.0)
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if y.ndim == 1:
        vx, vy = parabola_vertex(x[None], y[None], np.array([k]))
        return float(vx[0]), float(vy[0])
    r, k = np.arange(y.shape[0]), np.asarray(k)
    y0, y1, y2 = y[r, k - 1], y[r, k], y[r, k + 1]
    den = y0 - 2 * y1 + y2
    with np.errstate(invalid="ignore", divide="ignore"):
        shift = np.where(den != 0, np.clip(0.5 * (y0 - y2) / den, -0.5, 0.5), 0.0)
    dx = 0.5 * (x[r, k + 1] - x[r, k - 1])
    return x[r, k] + shift * dx, y1 - 0.25 * (y0 - y2) * shift


def local_extrema(f, y, kind: str) -> list[Extremum]:
    """Interior local maxima (``kind='max'``) or minima of y(f), refined by a parabola.

    Parameters
    ----------
    f : ndarray
        Strictly increasing frequencies [Hz].
    y : ndarray
        Values at ``f`` (same length, finite).
    kind : {'max', 'min'}
    """
    f, y = np.asarray(f, dtype=float), np.asarray(y, dtype=float)
    if f.ndim != 1 or f.shape != y.shape:
        raise ValueError(f"f and y must be 1-D arrays of one length, got shapes {f.shape} and {y.shape}")
    if np.any(np.diff(f) <= 0) or not np.all(np.isfinite(y)):
        raise ValueError("local extrema need strictly increasing frequencies and finite values")
    if kind not in ("max", "min"):
        raise ValueError(f"kind must be 'max' or 'min', got {kind!r}")
    s = y if kind == "max" else -y
    i = np.flatnonzero((s[1:-1] > s[:-2]) & (s[1:-1] >= s[2:])) + 1
    out = []
    for k in i:
        fk, val = parabola_vertex(f, s, k)
        out.append(Extremum(fk, val if kind == "max" else -val))
    return out


@dataclass(frozen=True)
class FrequencyResponse:
    """Acceleration FRFs at named outputs.

    Attributes
    ----------
    f_hz : ndarray, shape (n_f,)
        Frequencies [Hz].
    names : tuple of str
        Output names (carbody points and equipment units).
    values : ndarray, complex, shape (n_outputs, n_f)
        Acceleration per metre of track input [(m/s²)/m].
    speed_m_s : float or None
        Vehicle speed of the time-lagged input [m/s]; None for the in-phase input.
    """

    f_hz: np.ndarray
    names: tuple[str, ...]
    values: np.ndarray
    speed_m_s: float | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.names:
            raise KeyError(f"no output {name!r}; outputs are {self.names}")
        return self.values[self.names.index(name)]

    def magnitude(self, name: str) -> np.ndarray:
        """|H| [(m/s²)/m] of output ``name``."""
        return np.abs(self[name])

    def _band(self, band):
        lo, hi = band
        sel = (self.f_hz >= lo) & (self.f_hz <= hi)
        if np.count_nonzero(sel) < 3:
            raise ValueError(f"band {band} Hz holds fewer than 3 of the computed frequencies")
        return self.f_hz[sel], sel

    def peaks(self, name: str, band=(0.0, np.inf)) -> list[Extremum]:
        """Local maxima of |H| inside ``band`` [Hz], ascending in frequency."""
        f, sel = self._band(band)
        return local_extrema(f, self.magnitude(name)[sel], "max")

    def minima(self, name: str, band=(0.0, np.inf)) -> list[Extremum]:
        """Local minima of |H| inside ``band`` [Hz], ascending in frequency."""
        f, sel = self._band(band)
        return local_extrema(f, self.magnitude(name)[sel], "min")

    def peak(self, name: str, band=PEAK_BAND_HZ) -> Extremum:
        """The largest value of |H| in ``band`` [Hz] (a band edge if |H| is monotonic there)."""
        f, sel = self._band(band)
        mag = self.magnitude(name)[sel]
        inner = self.peaks(name, band)
        best = max(inner, key=lambda e: e.value) if inner else None
        k = int(np.argmax(mag))
        if best is None or mag[k] > best.value:
            return Extremum(float(f[k]), float(mag[k]))
        return best


def output_rows(model: VehicleModel, points, equipment) -> tuple[tuple[str, ...], np.ndarray]:
    """Names and DOF rows (n_outputs, n_dofs) of ``model``'s carbody ``points`` {name: ξ [m]}
    (default the centre) and ``equipment`` units (True: all; or a sequence of names)."""
    points = {"carbody_centre": 0.0} if points is None else dict(points)
    names = list(points)
    rows = [model.carbody_row(list(points.values()))] if points else []
    eq = [e.name for e in model.vehicle.equipment] if equipment is True else list(equipment or [])
    for name in eq:
        if name in names:
            raise ValueError(f"output name {name!r} is both a carbody point and an equipment unit")
        names.append(name)
        rows.append(model.equipment_row(name)[None, :])
    if not names:
        raise ValueError("no outputs asked for: give carbody points or equipment names")
    return tuple(names), np.vstack(rows)


def input_vector(model: VehicleModel, omega: np.ndarray, speed_m_s: float | None) -> np.ndarray:
    """E(ω) of shape (n_f, 4) for the ``model``'s wheelsets at ``omega`` [rad/s]: ones (in phase,
    ``speed_m_s`` None) or e^{−iωτ_k} at ``speed_m_s`` [m/s]."""
    if speed_m_s is None:
        return np.ones((omega.size, 4), dtype=complex)
    phase = np.outer(omega, model.vehicle.wheelset_delays(speed_m_s))
    E = np.empty(phase.shape, dtype=complex)
    E.real, E.imag = np.cos(phase), -np.sin(phase)
    return E


def _check_f(f_hz) -> np.ndarray:
    # f = 0 is the static limit (every pole is off the origin), so it is allowed
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    if f.ndim != 1 or f.size == 0 or np.any(~np.isfinite(f)) or np.any(f < 0):
        raise ValueError("f_hz must be a 1-D array of non-negative finite frequencies (Hz)")
    return f


_BLOCK = 1024  # frequencies per block in the modal FRF


@single_threaded
def wheelset_response(model: VehicleModel, f_hz, rows, method="modal") -> np.ndarray:
    """Displacement FRFs of output ``rows`` (n_out, n_dofs) of ``model`` to each wheelset input
    separately, at frequencies ``f_hz`` [Hz].

    Returns a complex array (n_out, n_f, 4) [m/m]: column k is the response to a unit
    displacement of wheelset k alone. See the module docstring for ``method``.
    """
    f = _check_f(f_hz)
    w = 2 * np.pi * f
    rows = np.atleast_2d(rows)
    n_out = rows.shape[0]
    if method == "modal":
        ss = model.state_space
        lam, V, Vinv = ss.eigen
        RPV = rows @ ss.position @ V  # (n_out, ns)
        # residues of every pole for each (output, wheelset), displacement and velocity input
        R = np.concatenate(
            [RPV[:, :, None] * (Vinv @ ss.B0)[None], RPV[:, :, None] * (Vinv @ ss.B1)[None]], axis=2
        )  # (n_out, ns, 8)
        R = R.transpose(1, 0, 2).reshape(lam.size, n_out * 8)
        # A is real, so poles and residues come in conjugate pairs: summing each pair,
        # R/(iω−λ) + R̄/(iω−λ̄) = (2iω Re R − 2 Re(R λ̄)) / (|λ|² − ω² − 2iω Re λ),
        # halves the complex divisions and leaves real residue matrices.
        tol = 1e-9 * np.abs(lam)
        up, real = lam.imag > tol, np.abs(lam.imag) <= tol
        lu, Ru = lam[up], R[up]
        P, Q = 2 * Ru.real, 2 * (Ru * np.conj(lu)[:, None]).real
        lr, Rr = lam[real].real, R[real].real
        out = np.empty((n_out, f.size, 4), dtype=complex)
        # blocks of frequencies keep the temporaries in cache; each block is vectorised
        for lo in range(0, f.size, _BLOCK):
            wb = w[lo : lo + _BLOCK]
            g = 1.0 / ((np.abs(lu) ** 2)[None, :] - (wb**2)[:, None] - 2j * np.outer(wb, lu.real))
            H = (1j * wb)[:, None] * (g @ P) - g @ Q
            if lr.size:
                H += (1.0 / (1j * wb[:, None] - lr[None, :])) @ Rr
            H = H.reshape(wb.size, n_out, 8)
            out[:, lo : lo + _BLOCK] = (H[..., :4] + (1j * wb)[:, None, None] * H[..., 4:]).transpose(1, 0, 2)
        return out
    if method == "direct":
        w3 = w[:, None, None]
        D = model.K[None] - w3**2 * model.M[None] + 1j * w3 * model.C[None]
        rhs = model.Kw[None] + 1j * w3 * model.Cw[None]  # (n_f, n, 4)
        q = np.linalg.solve(D, rhs)  # (n_f, n, 4)
        return np.einsum("od,fdk->ofk", rows, q)
    if method == "complex-stiffness":
        return _complex_stiffness_response(model, w, rows)
    if method == "loop":
        out = np.empty((n_out, f.size, 4), dtype=complex)
        for i, wi in enumerate(w):
            D = model.K - wi**2 * model.M + 1j * wi * model.C
            out[:, i, :] = rows @ np.linalg.solve(D, model.Kw + 1j * wi * model.Cw)
        return out
    raise ValueError(f"method must be 'modal', 'direct', 'complex-stiffness' or 'loop', got {method!r}")


def _complex_stiffness_response(model: VehicleModel, w, rows) -> np.ndarray:
    """The wheelset FRFs with every elastic mount as its dynamic stiffness k*(ω) (a fractional
    Zener mount exactly, not its series), solved frequency by frequency without damper nodes."""
    from .assembly import assemble, carbody_rows

    v = model.vehicle
    bare = assemble(v, mounts=False)
    n0 = bare.n_dofs  # the damper nodes come last: the first n0 DOFs are the bare model's
    w3 = w[:, None, None]
    D = bare.K[None] - w3**2 * bare.M[None] + 1j * w3 * bare.C[None]
    for e in v.equipment:
        if e.is_rigid:
            continue
        d = carbody_rows(v.carbody.modes, n0, [e.xi], [e.station])[0]
        d[bare.dof_index(f"{e.name} bounce")] -= 1.0
        D += e.mount.dynamic_stiffness(w)[:, None, None] * np.outer(d, d)[None]
    q = np.linalg.solve(D, bare.Kw[None] + 1j * w3 * bare.Cw[None])
    return np.einsum("od,fdk->ofk", rows[:, :n0], q)


@single_threaded
def displacement_response(model: VehicleModel, f_hz, rows, speed_m_s=None, method="modal"):
    """Displacement FRF of output ``rows`` (n_out, n_dofs) of ``model`` per metre of track input,
    at frequencies ``f_hz`` [Hz].

    In phase (``speed_m_s=None``) or time-lagged at speed [m/s]. Returns a complex array
    (n_out, n_f) [m/m]. See the module docstring for ``method``.
    """
    f = _check_f(f_hz)
    if speed_m_s is not None:
        speed_m_s = positive("speed", speed_m_s, "m/s")
    E = input_vector(model, 2 * np.pi * f, speed_m_s)
    H = wheelset_response(model, f, rows, method)
    return np.einsum("ofk,fk->of", H, E)


@single_threaded
def frequency_response(
    model: VehicleModel,
    f_hz,
    *,
    points: dict | None = None,
    equipment=True,
    speed_m_s: float | None = None,
    method: str = "modal",
) -> FrequencyResponse:
    """Acceleration FRFs per metre of track input at carbody points and equipment units.

    Parameters
    ----------
    model : VehicleModel
        From :func:`~carbody.coupling.model.assembly.assemble`.
    f_hz : array_like
        Frequencies [Hz], positive.
    points : dict of str to float, optional
        Carbody output points, name → ξ [m]; default ``{"carbody_centre": 0.0}``.
    equipment : True, or sequence of str
        Equipment units to output (True: all). A rigidly mounted unit moves with its carbody point.
    speed_m_s : float, optional
        Speed [m/s] for the time-lagged input; None for the in-phase input.
    method : {"modal", "direct", "complex-stiffness", "loop"}
        Modal broadcast (fast), batched direct solve, a solve with every mount as its dynamic
        stiffness k*(ω) (a fractional Zener mount exactly), or a Python loop (reference only).

    Returns
    -------
    FrequencyResponse
    """
    names, rows = output_rows(model, points, equipment)
    f = _check_f(f_hz)
    x = displacement_response(model, f, rows, speed_m_s, method)
    acc = -((2 * np.pi * f) ** 2) * x
    return FrequencyResponse(f, names, acc, speed_m_s)
