"""Carbody modes made elsewhere: the project's own NPZ + JSON files and UFF files (pyuff).

A UFF file holds nodes (dataset 15 or 2411), optionally units (164) and one real normal mode
per dataset 55 (frequency, modal mass, modal damping, nodal translations): what ANSYS,
Nastran, Abaqus or modal-test software export. Reading one:

* lengths and modal masses are converted to SI with the file's unit factors (dataset 164:
  SI = file value / factor; the mass unit is force·s²/length), or with ``length_unit`` for a
  file without units (force in N then);
* shapes need not be mass-normalised: the file's modal masses are used, scaled with the shapes
  so that φ²/m — all the vehicle model sees — is the file's;
* a mode is kept when its vertical translations carry at least half of its translational
  amplitude² over the nodes and it is not a rigid-body mode (f > 0.5 Hz); the others are
  dropped and listed;
* along the carbody the vertical displacement of a mode is the mean over the nodes of each
  cross-section (one node per section for a beam model), interpolated to the stations by a
  cubic spline whose slopes go with the basis.

Every error names the file and what is wrong.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from reduction import ModalBasis
from reduction.basis import merge_stations

AXES = {"x": 0, "y": 1, "z": 2}
#: SI = file value / factor, as in UFF dataset 164
LENGTH_FACTORS = {"m": 1.0, "cm": 100.0, "mm": 1000.0, "in": 1 / 0.0254, "ft": 1 / 0.3048}
RIGID_HZ = 0.5
MIN_VERTICAL_SHARE = 0.5
EXTENT_TOL = 0.02  # relative mismatch allowed between the nodes' extent and the carbody length


def _fail(path, what):
    return ValueError(f"{path}: {what}")


def _uff_sets(path: Path) -> list[dict]:
    import pyuff

    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises bare Exceptions on malformed files
        raise _fail(path, f"not a readable UFF file ({exc})") from None
    return sets if isinstance(sets, list) else [sets]


def _units(path, sets, length_unit):
    units = [s for s in sets if s.get("type") == 164]
    if units:
        if length_unit is not None:
            raise _fail(path, "the file has a units dataset (164); remove length_unit from the vehicle file")
        u = units[0]
        return float(u["length"]), float(u["force"]), f"dataset 164 (code {u.get('units_code')})"
    if length_unit is None:
        raise _fail(path, "the file has no units dataset (164): give carbody.modes.length_unit")
    return LENGTH_FACTORS[length_unit], 1.0, f"length_unit = {length_unit!r}, force in N"


def read_uff(path, length_unit=None) -> dict:
    """Nodes [m] (n, 3), and per mode f [Hz], modal mass [kg, SI-consistent], damping ratio and
    translations [m] (n, 3) of a UFF file."""
    path = Path(path)
    sets = _uff_sets(path)
    lf, ff, units = _units(path, sets, length_unit)
    node_sets = [s for s in sets if s.get("type") in (15, 2411)]
    if not node_sets:
        raise _fail(path, "no node dataset (15 or 2411)")
    nums = np.concatenate([np.asarray(s["node_nums"], dtype=int) for s in node_sets])
    xyz = np.concatenate([np.column_stack([s["x"], s["y"], s["z"]]) for s in node_sets]) / lf
    index = {int(n): i for i, n in enumerate(nums)}
    modes = [s for s in sets if s.get("type") == 55]
    if not modes:
        raise _fail(path, "no mode dataset (55)")
    f, mm, zeta, shapes = [], [], [], []
    for k, s in enumerate(modes):
        m = float(s.get("modal_m", 0.0) or 0.0)
        if not m > 0:
            raise _fail(
                path,
                f"mode {k + 1} ({float(s.get('freq', 0)):.3f} Hz) has no modal mass (dataset 55 modal_m)",
            )
        r = np.zeros((len(nums), 3))
        rows = [index.get(int(n)) for n in s["node_nums"]]
        if any(i is None for i in rows):
            raise _fail(path, f"mode {k + 1} names nodes that no node dataset defines")
        for c, key in enumerate(("r1", "r2", "r3")):
            r[rows, c] = np.real(np.asarray(s[key], dtype=complex))
        # φ in m and m in kg·m² per unit² keep φ²/m, the file's physics (module docstring)
        shapes.append(r / lf)
        mm.append(m / (lf * ff))
        f.append(float(s["freq"]))
        zeta.append(float(s.get("modal_damp_vis", 0.0) or 0.0))
    return {
        "nodes": xyz,
        "f_hz": np.array(f),
        "modal_mass": np.array(mm),
        "damping_ratio": np.array(zeta),
        "shapes": np.array(shapes),  # (n_modes, n_nodes, 3)
        "units": units,
    }


def _section_means(s, w, length, path):
    """Unique axial positions and the mean vertical value over each cross-section's nodes."""
    key = np.round(s / (1e-6 * length)).astype(np.int64)
    _, inverse = np.unique(key, return_inverse=True)
    counts = np.bincount(inverse)
    pos = np.bincount(inverse, weights=s) / counts
    means = np.stack([np.bincount(inverse, weights=w[:, r]) / counts for r in range(w.shape[1])], axis=1)
    if pos.size < 4:
        raise _fail(path, f"the nodes lie at only {pos.size} positions along the axis; at least 4 are needed")
    return pos, means


def file_modes(
    path,
    *,
    length,
    points,
    damping_ratio,
    axis="x",
    vertical="z",
    centre_m=None,
    length_unit=None,
) -> tuple[ModalBasis, dict]:
    """The vertical carbody modes of a modal-data file as a :class:`ModalBasis`, and a report.

    Parameters
    ----------
    path : path
        ``.npz`` (the project's modal-data file) or ``.uff``/``.unv`` (UFF).
    length : float
        Carbody length [m]; the file's extent along ``axis`` must match it within 2 %.
    points : dict of str to float
        Named stations ξ [m].
    damping_ratio : float
        Modal damping ratio of modes for which the file gives none.
    axis, vertical : {'x', 'y', 'z'}
        The file's axis along the carbody and its vertical axis.
    centre_m : float, optional
        The carbody centre's coordinate along ``axis`` [m] (default: the middle of the nodes).
    length_unit : str, optional
        Unit of a UFF file without a units dataset.

    Returns
    -------
    (ModalBasis, dict)
        The kept modes (labelled VERT-BEND-1, 2, ... in order of frequency) and a report with
        the kept and dropped modes, their vertical share and the units used.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such modal-data file")
    if axis == vertical:
        raise _fail(path, f"axis and vertical are both {axis!r}")
    if path.suffix.lower() == ".npz":
        return _npz_modes(path, length, points)
    data = read_uff(path, length_unit)
    s = data["nodes"][:, AXES[axis]]
    extent = float(np.ptp(s))
    if abs(extent - length) > EXTENT_TOL * length:
        raise _fail(
            path,
            f"the nodes span {extent:.6g} m along {axis!r} but the carbody is {length:g} m long "
            f"(units: {data['units']}; is the axis or the length unit wrong?)",
        )
    centre = 0.5 * (s.min() + s.max()) if centre_m is None else float(centre_m)
    xi = s - centre
    if np.max(np.abs(xi)) > 0.5 * length * (1 + EXTENT_TOL):
        raise _fail(
            path,
            f"with the centre at {centre:.4g} m the nodes reach ξ = {np.max(np.abs(xi)):.4g} m, beyond ±{length / 2:g} m",
        )
    shapes = data["shapes"]
    amp = np.sum(shapes**2, axis=(1, 2))
    share = np.sum(shapes[:, :, AXES[vertical]] ** 2, axis=1) / np.where(amp > 0, amp, 1.0)
    keep = [k for k in range(len(amp)) if data["f_hz"][k] > RIGID_HZ and share[k] >= MIN_VERTICAL_SHARE]
    order = sorted(keep, key=lambda k: data["f_hz"][k])
    report = {
        "path": str(path),
        "units": data["units"],
        "modes": [
            {
                "f_hz": float(data["f_hz"][k]),
                "vertical_share": float(share[k]),
                "kept": k in keep,
                "why": "kept"
                if k in keep
                else ("rigid-body mode" if data["f_hz"][k] <= RIGID_HZ else "vertical share below 0.5"),
            }
            for k in range(len(amp))
        ],
    }
    if not order:
        raise _fail(
            path,
            f"no vertical elastic mode: vertical shares {np.round(share, 3).tolist()} at {np.round(data['f_hz'], 3).tolist()} Hz",
        )
    w = shapes[order][:, :, AXES[vertical]].T  # (n_nodes, n_kept)
    pos, means = _section_means(np.clip(xi, -length / 2, length / 2), w, length, path)
    zeta = np.where(data["damping_ratio"][order] > 0, data["damping_ratio"][order], damping_ratio)
    report["damping"] = (
        "file"
        if np.all(data["damping_ratio"][order] > 0)
        else "file where given, else structural_damping_ratio"
    )
    basis = _resampled(
        pos,
        means,
        points,
        length,
        data["f_hz"][order],
        data["modal_mass"][order],
        zeta,
        {"model": "file", "path": str(path), "format": "uff"},
    )
    return basis, report


def _resampled(pos, values, points, length, f_hz, modal_mass, zeta, source) -> ModalBasis:
    """A basis on the file's positions and the named points: cubic spline values and slopes."""
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(pos, values, axis=0, bc_type="not-a-knot")
    xi = merge_stations(pos, points, length)
    n = len(f_hz)
    return ModalBasis(
        f_hz=f_hz,
        xi=xi,
        shapes=spline(xi),
        slopes=spline(xi, 1),
        modal_mass=modal_mass,
        damping_ratio=zeta,
        labels=tuple(f"VERT-BEND-{k + 1}" for k in range(n)),
        length=length,
        points=points,
        source=source,
    )


def _npz_modes(path, length, points):
    from reduction import load_modal_basis

    b = load_modal_basis(path)
    if abs(b.length - length) > EXTENT_TOL * length:
        raise _fail(path, f"the modes are for a {b.length:g} m carbody, the vehicle's is {length:g} m")
    b = b.elastic()
    if b.n_modes == 0:
        raise _fail(path, "no elastic mode")
    # the same resampling as a UFF file: one path from any file to the stations
    basis = _resampled(
        b.xi,
        b.shapes,
        points,
        length,
        b.f_hz,
        b.modal_mass,
        b.damping_ratio,
        {**b.source, "path": str(path), "format": "npz"},
    )
    report = {
        "path": str(path),
        "units": "SI (carbody modal-data file)",
        "damping": "file",
        "modes": [
            {"f_hz": float(f), "label": lab, "kept": True} for f, lab in zip(b.f_hz, b.labels, strict=True)
        ],
    }
    return replace(basis, labels=b.labels), report
