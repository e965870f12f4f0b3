"""The modal basis handed from the carbody model to the vehicle model.

A :class:`ModalBasis` holds carbody modes as plain arrays: natural frequencies, vertical
displacement (and, where known, slope) along the carbody, modal masses, modal damping and
labels. Whatever made it — a finite-element beam, a shell, an analytical formula or a file —
the vehicle model only sees this object.

Conventions
-----------
* ξ [m] is measured from the carbody centre, positive toward the leading end; the carbody spans
  ξ ∈ [−L/2, L/2].
* ``shapes[i, r]`` is the vertical displacement [m] at station i per unit modal coordinate r;
  ``modal_mass[r]`` [kg] is φ_rᵀ M φ_r. Mass-normalised bases have ``modal_mass == 1``
  (shapes in 1/√kg); :meth:`ModalBasis.scaled_to_modal_mass` rescales to any modal mass, e.g.
  the carbody mass for the absorber definitions (uniform beam: φ(0)² = 1.4778).
* Sign rule: symmetric modes are positive at the carbody centre, antisymmetric ones at the
  leading end (ξ = +L/2).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

_MATCH_TOL = 1e-9  # relative to L: a query this close to a station uses the station's value
_STATIONS_KEPT = 256  # station values a basis keeps (a vehicle has a handful of stations)


def merge_stations(positions, points: dict, length: float) -> np.ndarray:
    """Sorted station positions ξ [m]: ``positions`` and the named ``points``, with positions
    closer than 1e-9 L merged (so that every named point is a station).

    Parameters
    ----------
    positions : array_like
        Positions ξ [m] where a model knows its shapes (nodes, probes).
    points : dict of str to float
        Named positions ξ [m].
    length : float
        Carbody length L [m].
    """
    xi = np.union1d(
        np.asarray(positions, dtype=float), np.fromiter(points.values(), dtype=float, count=len(points))
    )
    return xi[np.concatenate([[True], np.diff(xi) > _MATCH_TOL * length])]


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only copy of ``a``."""
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class ModalBasis:
    """Carbody modes sampled along the carbody. Its arrays are its own read-only copies.

    Parameters
    ----------
    f_hz : ndarray, shape (n_modes,)
        Undamped natural frequencies [Hz].
    xi : ndarray, shape (n_stations,)
        Sorted station positions ξ [m] where shapes are known.
    shapes : ndarray, shape (n_stations, n_modes)
        Vertical displacement per unit modal coordinate [m per unit].
    modal_mass : ndarray, shape (n_modes,)
        φᵀMφ of each mode [kg per unit²].
    damping_ratio : ndarray, shape (n_modes,)
        Modal (structural) damping ratio ζ [-].
    labels : tuple of str
        One label per mode, e.g. ``"VERT-BEND-1"``.
    length : float
        Carbody length L [m].
    slopes : ndarray, shape (n_stations, n_modes), optional
        dφ/dξ [1/m per unit]; with slopes, :meth:`at` interpolates exactly for cubic
        (Hermite-element) shapes between stations.
    points : dict of str to float
        Named positions ξ [m] (suspension seats, mounts, outputs); each is a station.
    source : dict
        JSON-serialisable description of where the modes come from (model, mesh size, ...).
    point_values : dict of str to ndarray, optional
        Mode-shape values (n_modes,) at named points that are not on the centre line, e.g. the
        mean of a left/right pair of secondary springs on a shell's floor. A named point with
        such values answers :meth:`point` and :meth:`station` with them instead of the
        centre-line shape.
    """

    f_hz: np.ndarray
    xi: np.ndarray
    shapes: np.ndarray
    modal_mass: np.ndarray
    damping_ratio: np.ndarray
    labels: tuple[str, ...]
    length: float
    slopes: np.ndarray | None = None
    points: dict = field(default_factory=dict)
    source: dict = field(default_factory=dict)
    point_values: dict = field(default_factory=dict)
    # station values already asked for, (name, ξ) → read-only values: a vehicle model is
    # assembled again for every mount a tuning tries, on the same carbody stations
    _stations: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        f = np.atleast_1d(np.asarray(self.f_hz, dtype=float))
        xi = np.atleast_1d(np.asarray(self.xi, dtype=float))
        shapes = np.asarray(self.shapes, dtype=float).reshape(len(xi), -1)
        n = f.size
        mm = np.broadcast_to(np.asarray(self.modal_mass, dtype=float), (n,)).copy()
        zeta = np.broadcast_to(np.asarray(self.damping_ratio, dtype=float), (n,)).copy()
        if shapes.shape[1] != n:
            raise ValueError(f"shapes has {shapes.shape[1]} columns for {n} modes")
        if len(self.labels) != n:
            raise ValueError(f"{len(self.labels)} labels for {n} modes")
        if not np.isfinite(self.length) or self.length <= 0:
            raise ValueError(f"length must be a positive number of m, got {self.length!r}")
        if np.any(~np.isfinite(f)) or np.any(f < 0):
            raise ValueError(f"f_hz must be finite and non-negative (Hz), got {f.tolist()}")
        if np.any(~(mm > 0)):
            raise ValueError(f"modal_mass must be positive (kg), got {mm.tolist()}")
        if np.any(~np.isfinite(zeta)) or np.any(zeta < 0) or np.any(zeta >= 1):
            raise ValueError(f"damping_ratio must lie in [0, 1), got {zeta.tolist()}")
        if np.any(np.diff(xi) <= 0):
            raise ValueError("station positions xi must be strictly increasing (m)")
        half = 0.5 * self.length * (1 + _MATCH_TOL)
        if xi[0] < -half or xi[-1] > half:
            raise ValueError(
                f"stations span ξ = [{xi[0]}, {xi[-1]}] m, outside the carbody ±{self.length / 2} m"
            )
        slopes = None
        if self.slopes is not None:
            slopes = np.asarray(self.slopes, dtype=float).reshape(shapes.shape)
        for name, p in self.points.items():
            if np.min(np.abs(xi - p)) > _MATCH_TOL * self.length:
                raise ValueError(f"named point {name!r} at ξ = {p} m is not a station")
        # the basis owns read-only copies: its station values are kept, and a change in place
        # (here or in the caller's arrays) would leave them stale
        object.__setattr__(self, "f_hz", _frozen(f))
        object.__setattr__(self, "xi", _frozen(xi))
        object.__setattr__(self, "shapes", _frozen(shapes))
        object.__setattr__(self, "slopes", None if slopes is None else _frozen(slopes))
        object.__setattr__(self, "modal_mass", _frozen(mm))
        object.__setattr__(self, "damping_ratio", _frozen(zeta))
        object.__setattr__(self, "labels", tuple(str(s) for s in self.labels))
        object.__setattr__(self, "points", {str(k): float(v) for k, v in self.points.items()})
        values = {}
        for name, v in self.point_values.items():
            if name not in self.points:
                raise ValueError(f"point_values names {name!r}, which is not a named point")
            v = np.asarray(v, dtype=float).reshape(-1)
            if v.size != n or not np.all(np.isfinite(v)):
                raise ValueError(f"point_values[{name!r}] must hold {n} finite values")
            values[str(name)] = _frozen(v)
        object.__setattr__(self, "point_values", values)

    @property
    def n_modes(self) -> int:
        return self.f_hz.size

    @property
    def omega(self) -> np.ndarray:
        """Natural circular frequencies [rad/s]."""
        return 2.0 * np.pi * self.f_hz

    def at(self, xi) -> np.ndarray:
        """Vertical mode-shape values at positions ``xi`` [m], shape (len(xi), n_modes).

        Exact at stations; between stations a cubic Hermite interpolation from values and
        slopes (exact for Hermite beam elements whose nodes are stations). A basis without
        slopes is only known at its stations, and asking elsewhere is an error.
        """
        q = np.atleast_1d(np.asarray(xi, dtype=float))
        half = 0.5 * self.length
        outside = ~np.isfinite(q) | (np.abs(q) > half * (1 + _MATCH_TOL))
        if np.any(outside):
            raise ValueError(
                f"positions ξ = {q[outside].tolist()} m lie outside the carbody [−{half}, {half}] m"
            )
        i = np.clip(np.searchsorted(self.xi, q) - 1, 0, len(self.xi) - 2)
        tol = _MATCH_TOL * self.length
        out = np.empty((q.size, self.n_modes))
        exact_lo = np.abs(q - self.xi[i]) <= tol
        exact_hi = np.abs(q - self.xi[i + 1]) <= tol
        out[exact_lo] = self.shapes[i[exact_lo]]
        out[exact_hi & ~exact_lo] = self.shapes[i[exact_hi & ~exact_lo] + 1]
        between = ~(exact_lo | exact_hi)
        if np.any(between):
            if self.slopes is None:
                raise ValueError(
                    f"this basis has no slopes, so it is known only at its stations; "
                    f"ξ = {q[between].tolist()} m is not one (named points: {self.points})"
                )
            j = i[between]
            h = (self.xi[j + 1] - self.xi[j])[:, None]
            s = ((q[between] - self.xi[j])[:, None]) / h
            out[between] = (
                (1 - 3 * s**2 + 2 * s**3) * self.shapes[j]
                + h * (s - 2 * s**2 + s**3) * self.slopes[j]
                + (3 * s**2 - 2 * s**3) * self.shapes[j + 1]
                + h * (s**3 - s**2) * self.slopes[j + 1]
            )
        return out

    def point(self, name: str) -> np.ndarray:
        """Mode-shape values at the named point, shape (n_modes,)."""
        if name not in self.points:
            raise KeyError(f"no named point {name!r}; the basis has {sorted(self.points)}")
        if name in self.point_values:
            return self.point_values[name]
        return self.at(self.points[name])[0]

    def station(self, name: str, xi: float) -> np.ndarray:
        """Mode-shape values (n_modes,) where the station ``name`` sits at ``xi`` [m].

        The named point's values (e.g. a left/right mean) when the basis has a point of that
        name at that ξ; otherwise the centre-line shape at ``xi`` (a moved station is never
        given the values of its old place).
        """
        key = (name, float(xi))
        known = self._stations.get(key)
        if known is not None:
            return known
        p = self.points.get(name)
        if p is not None and abs(p - float(xi)) <= _MATCH_TOL * self.length:
            values = np.array(self.point(name))
        else:
            values = self.at([xi])[0]
        values.setflags(write=False)
        if len(self._stations) < _STATIONS_KEPT:
            self._stations[key] = values
        return values

    def select(self, modes) -> ModalBasis:
        """A basis with only the given modes (indices or labels), in the given order."""
        idx = []
        for m in np.atleast_1d(modes):
            if isinstance(m, str | np.str_):
                if m not in self.labels:
                    raise KeyError(f"no mode labelled {m!r}; labels are {self.labels}")
                idx.append(self.labels.index(m))
            else:
                idx.append(int(m))
        idx = np.array(idx, dtype=int)
        return replace(
            self,
            f_hz=self.f_hz[idx],
            shapes=self.shapes[:, idx],
            slopes=None if self.slopes is None else self.slopes[:, idx],
            modal_mass=self.modal_mass[idx],
            damping_ratio=self.damping_ratio[idx],
            labels=tuple(self.labels[k] for k in idx),
            point_values={k: v[idx] for k, v in self.point_values.items()},
        )

    def elastic(self) -> ModalBasis:
        """The modes not labelled rigid."""
        return self.select([k for k, lab in enumerate(self.labels) if not lab.startswith("RIGID")])

    def scaled_to_modal_mass(self, mass) -> ModalBasis:
        """Rescale each shape so that its modal mass equals ``mass`` [kg] (scalar or per mode).

        The physics is unchanged: φ²/m_modal is invariant.
        """
        target = np.broadcast_to(np.asarray(mass, dtype=float), (self.n_modes,))
        if np.any(~(target > 0)):
            raise ValueError(f"modal mass must be positive (kg), got {mass!r}")
        scale = np.sqrt(target / self.modal_mass)
        return replace(
            self,
            shapes=self.shapes * scale,
            slopes=None if self.slopes is None else self.slopes * scale,
            modal_mass=target.copy(),
            point_values={k: v * scale for k, v in self.point_values.items()},
        )

    def mass_normalised(self) -> ModalBasis:
        """Rescale to unit modal mass (shapes in 1/√kg)."""
        return self.scaled_to_modal_mass(1.0)

    def with_damping(self, damping_ratio) -> ModalBasis:
        """The same modes with modal damping ratio ζ (scalar or per mode)."""
        return replace(self, damping_ratio=damping_ratio)

    def describe(self) -> str:
        """A short multi-line table of the modes."""
        rows = [f"{'mode':>4}  {'label':<14} {'f [Hz]':>10} {'zeta':>6}"]
        for k in range(self.n_modes):
            rows.append(
                f"{k + 1:>4}  {self.labels[k]:<14} {self.f_hz[k]:>10.4f} {self.damping_ratio[k]:>6.3f}"
            )
        return "\n".join(rows)
