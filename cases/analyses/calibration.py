"""Model updating: chosen parameters of a vehicle file fitted to target frequencies or a
measured FRF (``carbody calibrate``).

A calibration file names the starting vehicle, the free parameters (TOML paths of the vehicle
file, with bounds) and the targets: FRF peaks of a configuration (no equipment, rigid or on its
mounts; in-phase input unless a speed is given), carbody modes of the model in use, or a
measured FRF (CSV: ``f_hz`` and ``abs`` or ``re``/``im``; or UFF dataset 58). The parameters are
searched in log scale within their bounds: bounded least squares from the file's values; while
the targets are not met, a global stage (a seeded Latin hypercube over the bounds) and further
local fits from its best samples, up to ``starts`` local fits in all. The cost reuses the vehicle
model and the reports' peak finder (grid, then a zoom around the peak and the parabola through
it, :func:`carbody.coupling.model.frf.parabola_vertex`).

The result says whether the targets are met (every frequency target within ``tolerance``,
relative; an FRF target within its own ``tolerance`` where it gives one): a fit that does not meet
them is a failure, said first and with a non-zero exit by the command. It also says which
parameters end at a bound and, from the Jacobian's singular values and the parameter
correlations, which the targets cannot pin (any number of targets, fewer than the parameters
included).
"""

from __future__ import annotations

import copy
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from carbody.build.carbody_models import ModesRequest, compute_modes
from carbody.build.vehicle_file import (
    build_vehicle,
    read_toml,
    read_vehicle_file,
    resolve_input,
    station_points,
)
from carbody.conventions import FORMAT_VERSION
from carbody.coupling import Rigid, assemble, frequency_response
from carbody.coupling.model.frf import local_extrema, parabola_vertex
from carbody.coupling.model.vehicle import RIDE_POINTS, kmh_to_m_s
from carbody.inputs.errors import InputError, Problem
from carbody.inputs.schema import CalibrationFile, VehicleFile, calibration_rules, validate, vehicle_rules
from carbody.reduction.cache import MemoryCache

GRID_STEP_HZ = 0.01
ZOOM_POINTS = 41
#: A parameter direction is not pinned when its singular value is below ``UNPINNED`` times the
#: largest, or below ``UNPINNED_ABS`` (a 1 % change of the parameters moves the weighted
#: relative residuals by less than 1e-5: no target can be met to better than that by them).
UNPINNED = 1e-6
UNPINNED_ABS = 1e-3
#: The Ritz search (modal-test targets): trust region [log parameter], the step that ends
#: it [log parameter] and the most shell solves per local fit.
RITZ_TRUST = 0.2
RITZ_XTOL = 1e-7
RITZ_OUTER = 12
#: Costs (½ Σ r²) closer than this count as equal: the targets are met (residuals ~1e-8).
EQUAL_COST = 1e-14


def split_path(path: str) -> list:
    """'equipment[0].mount.k_total_n_per_m' → ['equipment', 0, 'mount', 'k_total_n_per_m']."""
    out = []
    for part in path.split("."):
        m = re.fullmatch(r"(\w+)((?:\[\d+\])*)", part)
        if not m:
            raise ValueError(f"{path!r} is not a TOML path")
        out.append(m.group(1))
        out += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return out


def _get(data, parts):
    for p in parts:
        data = data[p]
    return data


def _set(data, parts, value):
    for p in parts[:-1]:
        data = data[p]
    data[parts[-1]] = value


def _read_measured(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(f [Hz], |H|) of a measured FRF: CSV (columns f_hz and abs, or f_hz, re and im) or UFF
    with one function dataset 58 (abscissa in Hz, ordinate as written)."""
    from carbody.reduction.io import csv_rows

    if path.suffix.lower() in (".uff", ".unv"):
        return _read_uff58(path)
    try:
        table = [r for _, r in csv_rows(path)]
        if not table:
            raise ValueError("the file is empty")
        header, *lines = table
        rows = [dict(zip([h.strip() for h in header], r, strict=False)) for r in lines]
        f = np.array([float(r["f_hz"]) for r in rows])
        mag = (
            np.array([float(r["abs"]) for r in rows])
            if rows and "abs" in rows[0]
            else np.abs(np.array([complex(float(r["re"]), float(r["im"])) for r in rows]))
        )
    except (OSError, KeyError, ValueError, UnicodeDecodeError) as exc:
        raise InputError(
            path,
            [
                Problem(
                    "(file)", f"a measured FRF needs columns f_hz and abs (or re, im): {exc}", has_value=False
                )
            ],
        ) from None
    if f.size < 3 or np.any(np.diff(f) <= 0) or not np.all(np.isfinite(mag)) or np.any(mag <= 0):
        raise InputError(
            path,
            [Problem("(file)", "frequencies must increase and |H| be positive and finite", has_value=False)],
        )
    return f, mag


def _read_uff58(path: Path) -> tuple[np.ndarray, np.ndarray]:
    import pyuff

    def refuse(what):
        return InputError(path, [Problem("(file)", what, has_value=False)])

    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises bare Exceptions on malformed files
        raise refuse(f"not a readable UFF file ({exc})") from None
    sets = [s for s in (sets if isinstance(sets, list) else [sets]) if s.get("type") == 58]
    if len(sets) != 1:
        raise refuse(f"holds {len(sets)} function datasets (58); a measured FRF is one")
    f = np.asarray(sets[0]["x"], dtype=float)
    mag = np.abs(np.asarray(sets[0]["data"]))
    if f.size < 3 or np.any(np.diff(f) <= 0) or not np.all(np.isfinite(mag)) or np.any(mag <= 0):
        raise refuse("frequencies must increase and |H| be positive and finite")
    return f, mag


@dataclass(frozen=True)
class CalibrationResult:
    """A finished calibration.

    Attributes
    ----------
    parameters : dict
        ``{path: {"start", "fitted", "min", "max", "at_bound"}}``; ``start`` is the file's value.
    targets : list of dict
        ``{"kind", "what", "target", "start", "achieved", "residual_rel", "tolerance", "met"}``
        per target (the FRF kind reports the RMS of its log-magnitude residual; ``met`` is None
        for an FRF target without a tolerance).
    singular_values : list of float
        Of the Jacobian of the weighted residuals in log parameters, at the fit.
    correlation : list of list
        Parameter correlation matrix from (JᵀJ)⁺.
    unpinned : list of str
        Parameters the targets cannot pin (in a direction of a vanishing singular value).
    evaluations : int
    seconds : float
    data : dict
        The calibrated vehicle file's resolved data.
    met : bool
        Whether every judged target is met.
    at_bound : list of str
        Parameters that end at one of their bounds.
    local_fits : int
        Local least-squares fits run.
    global_stage : dict or None
        ``samples`` and ``best_cost`` of the global stage, None where it did not run.
    ritz : list of dict or None
        A fit on Ritz models of the shell (modal-test targets): per shell solve, the step it
        led to [log parameter] and the Ritz model's cost there; None where every evaluation
        was exact.
    """

    parameters: dict
    targets: list
    singular_values: list
    correlation: list
    unpinned: list
    evaluations: int
    seconds: float
    data: dict
    met: bool = True
    at_bound: list = field(default_factory=list)
    local_fits: int = 1
    global_stage: dict | None = None
    ritz: list | None = None

    def to_json(self) -> dict:
        """The fit's part of ``calibration.json`` (everything but the vehicle's data)."""
        return {"format_version": FORMAT_VERSION, **{k: v for k, v in self.__dict__.items() if k != "data"}}


class Calibration:
    """A calibration problem built once from its file, evaluated many times.

    Parameters
    ----------
    path : path
        The calibration file (TOML).
    """

    def __init__(self, path):
        self.path = resolve_input(path, "calibrations", "calibration file")
        self.spec = validate(CalibrationFile, read_toml(self.path), self.path, calibration_rules)
        v = self.spec.calibration.vehicle
        candidate = (self.path.parent / v).resolve()
        self.vehicle_path, vspec = read_vehicle_file(candidate if candidate.is_file() else resolve_input(v))
        self.data = vspec.model_dump(exclude_none=True)
        self.name = vspec.case.name or self.vehicle_path.stem
        problems, start = [], []
        self.parts = []
        for i, p in enumerate(self.spec.parameter):
            where = f"parameter[{i}].path"
            try:
                parts = split_path(p.path)
                value = _get(self.data, parts)
            except (ValueError, KeyError, IndexError, TypeError):
                problems.append(Problem(where, f"no such value in {self.vehicle_path.name}", p.path))
                continue
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                problems.append(
                    Problem(
                        where, f"must name a positive number of the vehicle file, it holds {value!r}", p.path
                    )
                )
                continue
            if not p.min <= value <= p.max:
                problems.append(
                    Problem(
                        where,
                        f"its value {value:g} in the vehicle file lies outside [{p.min:g}, {p.max:g}]",
                        p.path,
                    )
                )
            self.parts.append(parts)
            start.append(float(value))
        self.measured, self.mode_targets = {}, {}
        for i, t in enumerate(self.spec.target):
            if t.kind == "frf":
                self.measured[i] = _read_measured((self.path.parent / t.path).resolve())
            if t.kind == "modes":
                from carbody.analyses.modal_test import ModesTarget

                try:
                    self.mode_targets[i] = ModesTarget(t, i, self.path.parent, vspec, self.vehicle_path)
                except (ValueError, FileNotFoundError) as exc:
                    problems.append(Problem(f"target[{i}].path", str(exc), t.path))
            out = t.output or "carbody_centre"
            names = [*RIDE_POINTS, *(e["name"] for e in self.data.get("equipment", []))]
            if out not in names:
                problems.append(Problem(f"target[{i}].output", f"unknown output; choose from {names}", out))
        if problems:
            raise InputError(self.path, problems)
        self.start = np.array(start)
        self.lo = np.log([p.min for p in self.spec.parameter])
        self.hi = np.log([p.max for p in self.spec.parameter])
        self.evaluations = 0
        self.ritz_log = None
        # FE modes of this calibration, in memory: a change of EI alone rescales a kept solution
        self.modes_cache = MemoryCache()

    # --- one evaluation -----------------------------------------------------------------------

    def data_at(self, values) -> dict:
        """The vehicle file's data with the parameters set to ``values``."""
        d = copy.deepcopy(self.data)
        for parts, v in zip(self.parts, values, strict=True):
            _set(d, parts, float(v))
        return d

    def vehicle_at(self, values):
        """(VehicleFile, Vehicle) with the parameters at ``values`` (FE modes through the
        calibration's memory cache, not the cache folder)."""
        spec = validate(VehicleFile, self.data_at(values), self.vehicle_path, vehicle_rules)
        req = ModesRequest.from_file(spec, self.vehicle_path)
        basis, _ = compute_modes(spec, self.vehicle_path, req, station_points(spec), cache=self.modes_cache)
        return spec, build_vehicle(spec, basis, self.name)

    def achieved(self, values) -> list:
        """What each target measures on the vehicle at ``values``: a frequency [Hz], or for a
        measured FRF the model's |H| at the file's frequencies in the band."""
        self.evaluations += 1
        v = None
        if len(self.mode_targets) < len(self.spec.target):  # a target that needs the vehicle
            _, v = self.vehicle_at(values)
        out = []
        for i, t in enumerate(self.spec.target):
            if t.kind == "modes":
                out.append(self.mode_targets[i].compare(self.data_at(values)))
                continue
            if t.kind == "mode":
                labels = v.carbody.modes.labels
                if t.label not in labels:
                    raise ValueError(
                        f"{self.path}: target[{i}].label = {t.label!r}: the carbody has {list(labels)}"
                    )
                out.append(float(v.carbody.modes.f_hz[labels.index(t.label)]))
                continue
            cfg = {"none": v.with_equipment(), "rigid": v.with_mount(Rigid())}.get(
                t.equipment or "mounted", v
            )
            model = assemble(cfg)
            speed = None if t.speed_kmh is None else kmh_to_m_s(t.speed_kmh)
            output = t.output or "carbody_centre"
            if t.kind == "frf":
                f, _ = self.measured[i]
                sel = (f >= t.band_hz[0]) & (f <= t.band_hz[1])
                out.append(frequency_response(model, f[sel], speed_m_s=speed).magnitude(output))
            else:
                out.append(_peak_hz(model, output, t.band_hz, speed))
        return out

    def residuals(self, x) -> np.ndarray:
        """Weighted relative residuals at log-parameters ``x``."""
        res = []
        for i, (t, a) in enumerate(zip(self.spec.target, self.achieved(np.exp(x)), strict=True)):
            if t.kind == "frf":
                f, mag = self.measured[i]
                sel = (f >= t.band_hz[0]) & (f <= t.band_hz[1])
                res.extend(t.weight * (np.log(a) - np.log(mag[sel])) / np.sqrt(np.count_nonzero(sel)))
            elif t.kind == "modes":
                res.extend(self.mode_targets[i].residuals(a))
            else:
                res.append(t.weight * (a / t.value_hz - 1.0))
        return np.asarray(res)

    # --- the fit ------------------------------------------------------------------------------

    def fit(self, progress: bool = False) -> CalibrationResult:
        """Local least squares from the file's values; while the targets are not met, the global
        stage and local fits from its best samples (``starts`` local fits at most)."""
        t0 = time.perf_counter()
        self.evaluations = 0
        x_file = np.log(self.start)
        ritz = self._ritz_applies()
        if self.mode_targets:  # which measured modes enter the fit: those paired at the start
            for mt in self.mode_targets.values():
                mt.ritz_basis = ritz
            for i, c in enumerate(self.achieved(self.start)):
                if i in self.mode_targets:
                    self.mode_targets[i].start(c)
        local = self._ritz_local if ritz else self._local
        self.ritz_log = [] if ritz else None
        best = local(x_file)
        fits, global_stage = 1, None
        meta = self.spec.calibration
        n_samples = 10 * self.start.size if meta.global_samples is None else meta.global_samples
        if not self._met(best) and meta.starts > 1 and n_samples > 0:
            if ritz:  # the samples ranked on the Ritz model about the file's values
                self._expand_about(x_file)
            samples, costs = self._global(n_samples, meta.seed, progress)
            global_stage = {"samples": int(n_samples), "best_cost": float(np.min(costs))}
            if ritz:
                global_stage["ranked_on"] = "the Ritz model about the file's values"
                self._exact()
            for i in np.argsort(costs, kind="stable")[: meta.starts - 1]:
                r = local(samples[i])
                fits += 1
                # another start replaces the fit only when it is clearly better: where several
                # parameter sets meet the targets, the one reached from the file's values is kept
                if r.cost < best.cost - EQUAL_COST:
                    best = r
                if self._met(best):
                    break
        return self._result(best, time.perf_counter() - t0, fits, global_stage)

    # --- the fit on Ritz models of the shell (modal-test targets) ------------------------------

    def _ritz_applies(self) -> bool:
        """Whether the fit may run on Ritz models of the shell: every target is a modal test's
        and no parameter changes the shell's mesh (only walls, moduli and mass move)."""
        if not self.mode_targets or len(self.mode_targets) < len(self.spec.target):
            return False
        base = self.data_at(self.start)
        for j in range(self.start.size):
            moved = self.start.copy()
            moved[j] *= 1.01
            try:
                if not all(mt.same_mesh(base, self.data_at(moved)) for mt in self.mode_targets.values()):
                    return False
            except (ValueError, InputError):
                return False
        return True

    def _expand_about(self, x) -> None:
        for mt in self.mode_targets.values():
            mt.expand_about(self.data_at(np.exp(x)))

    def _exact(self) -> None:
        for mt in self.mode_targets.values():
            mt.exact()

    def _ritz_local(self, x0):
        """A local fit on Ritz models: solve the shell at x, fit on the Ritz model about it
        within a trust region of ±RITZ_TRUST in log parameters, move there, repeat until the
        step is below RITZ_XTOL (at most RITZ_OUTER solves); the result's residuals are the
        exact ones (a shell solve at the end point)."""
        from scipy.optimize import OptimizeResult, least_squares

        x = np.clip(x0, self.lo, self.hi)
        converged = False
        for k in range(RITZ_OUTER):
            self._expand_about(x)
            lo, hi = np.maximum(self.lo, x - RITZ_TRUST), np.minimum(self.hi, x + RITZ_TRUST)
            r = least_squares(
                self.residuals, x, bounds=(lo, hi), diff_step=1e-7, xtol=1e-12, ftol=1e-12, gtol=1e-12
            )
            step = float(np.max(np.abs(r.x - x)))
            x = r.x
            self.ritz_log.append({"solve": k + 1, "step_log": step, "ritz_cost": float(r.cost)})
            if step <= RITZ_XTOL:
                converged = True
                break
        self._exact()
        fun = self.residuals(x)
        active = np.where(x <= self.lo + 1e-10, -1, np.where(x >= self.hi - 1e-10, 1, 0))
        return OptimizeResult(
            x=x, fun=fun, cost=0.5 * float(fun @ fun), jac=r.jac, active_mask=active, converged=converged
        )

    def _local(self, x0):
        from scipy.optimize import least_squares

        x0 = np.clip(x0, self.lo, self.hi)  # log() of a bound may round just outside it
        return least_squares(
            self.residuals, x0, bounds=(self.lo, self.hi), diff_step=1e-7, xtol=1e-12, ftol=1e-12, gtol=1e-12
        )

    def _global(self, n: int, seed: int, progress: bool):
        """Latin-hypercube samples of the log bounds and their costs (inf where the vehicle
        cannot be built or a target not evaluated there)."""
        from scipy.stats import qmc
        from tqdm import tqdm

        samples = qmc.scale(qmc.LatinHypercube(d=self.start.size, seed=seed).random(n), self.lo, self.hi)
        costs = np.full(n, np.inf)
        for i in tqdm(range(n), desc="global stage", leave=False, disable=not progress):
            try:
                costs[i] = 0.5 * float(np.sum(self.residuals(samples[i]) ** 2))
            except (ValueError, InputError):
                pass  # e.g. a mode that this sample's carbody does not show
        return samples, costs

    def _judged(self, residuals_by_target) -> list:
        """Per target: met (True/False), or None for an FRF target without a tolerance."""
        tol = self.spec.calibration.tolerance
        out = []
        for t, r in zip(self.spec.target, residuals_by_target, strict=True):
            limit = t.tolerance if t.kind == "frf" else tol
            out.append(None if limit is None else bool(abs(r) <= limit))
        return out

    def _per_target(self, x) -> list:
        """Each target's measure at log-parameters ``x``: the relative frequency error, or an FRF
        target's RMS error of ln|H|."""
        out = []
        for i, (t, a) in enumerate(zip(self.spec.target, self.achieved(np.exp(x)), strict=True)):
            if t.kind == "frf":
                mag = self.measured[i][1][self._band(i)]
                out.append(float(np.sqrt(np.mean((np.log(a) - np.log(mag)) ** 2))))
            elif t.kind == "modes":
                out.append(self.mode_targets[i].measure(a))
            else:
                out.append(a / t.value_hz - 1.0)
        return out

    def _band(self, i):
        f = self.measured[i][0]
        lo, hi = self.spec.target[i].band_hz
        return (f >= lo) & (f <= hi)

    def _met(self, r) -> bool:
        """Whether the search may stop at ``r``: every judged target met, and an FRF target
        without a tolerance matched exactly (else a further start may match it better)."""
        judged = self._judged(self._per_target(r.x))
        if any(m is False for m in judged):
            return False
        return all(m is True for m in judged) or r.cost <= EQUAL_COST

    def _pinning(self, r) -> tuple[np.ndarray, list, list]:
        """(singular values, parameters at a bound, parameters the targets cannot pin)."""
        paths = [p.path for p in self.spec.parameter]
        J = r.jac
        at_bound = [paths[j] for j in range(len(paths)) if r.active_mask[j] != 0]
        s = np.linalg.svd(J, compute_uv=False) if J.size else np.zeros(0)
        free = [j for j in range(len(paths)) if r.active_mask[j] == 0]
        unpinned = []
        if free:
            Jf = J[:, free]
            _, sf, vt = np.linalg.svd(Jf)  # vt is (n_free, n_free) for any number of targets
            sf = np.r_[sf, np.zeros(len(free) - sf.size)]  # fewer targets than parameters
            top = sf.max() if sf.size else 0.0
            weak = vt[(sf < UNPINNED * top) | (sf < UNPINNED_ABS)]
            unpinned = [
                paths[free[j]] for j in range(len(free)) if weak.size and np.max(np.abs(weak[:, j])) > 0.1
            ]
        return s, at_bound, unpinned

    def _result(self, r, seconds, fits, global_stage) -> CalibrationResult:
        s, at_bound, unpinned = self._pinning(r)
        J = r.jac
        cov = np.linalg.pinv(J.T @ J)
        d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
        corr = cov / np.outer(d, d)
        fitted = np.exp(r.x)
        self._fitted_x = r.x
        x_file = np.log(self.start)
        before, after = self.achieved(self.start), self.achieved(fitted)
        measure0, measure1 = self._per_target(x_file), self._per_target(r.x)
        judged = self._judged(measure1)
        targets = []
        for i, t in enumerate(self.spec.target):
            measured = t.kind in ("frf", "modes")  # judged by a measure, not one frequency
            row = {
                "kind": t.kind,
                "what": self._what(i),
                "target": None if measured else t.value_hz,
                "start": measure0[i] if measured else before[i],
                "achieved": measure1[i] if measured else after[i],
                "residual_rel": measure1[i],
                "tolerance": t.tolerance if t.kind == "frf" else self.spec.calibration.tolerance,
                "met": judged[i],
            }
            if t.kind == "modes":
                row.update(self._modes_row(i, before[i], after[i]))
            targets.append(row)
        paths = [p.path for p in self.spec.parameter]
        return CalibrationResult(
            parameters={
                p: {
                    "start": float(s0),
                    "fitted": float(v),
                    "min": q.min,
                    "max": q.max,
                    "at_bound": p in at_bound,
                }
                for p, s0, v, q in zip(paths, self.start, fitted, self.spec.parameter, strict=True)
            },
            targets=targets,
            singular_values=s.tolist(),
            correlation=corr.tolist(),
            unpinned=unpinned,
            evaluations=self.evaluations,
            seconds=seconds,
            data=self.data_at(fitted),
            met=all(m is not False for m in judged),
            at_bound=at_bound,
            local_fits=fits,
            global_stage=global_stage,
            ritz=self.ritz_log,
        )

    def _modes_row(self, i: int, before, after) -> dict:
        """A modes target's part of its row: each measured mode before and after, the MAC
        matrices (measured × model), where the pairing changed, the solves it took."""
        mt = self.mode_targets[i]
        return {
            "mac_threshold": mt.threshold,
            "modes": mt.rows(before, after),
            "not_matched": [mt.measured.names[k] for k in range(mt.measured.n_modes) if after.pairs[k] < 0],
            "mac_before": before.mac.tolist(),
            "mac_after": after.mac.tolist(),
            "model_before": {"labels": list(before.labels), "f_hz": before.f_model.tolist()},
            "model_after": {"labels": list(after.labels), "f_hz": after.f_model.tolist()},
            "pair_changes": mt.pair_changes(),
            "sensor_distance_max_m": float(after.sensor_distance_m.max()),
            "shell_solves": mt.solves,
            "shell_solve_seconds": mt.solve_seconds,
            "discretisation": mt.discretisation(self.data_at(np.exp(self._fitted_x)), after),
        }

    def _what(self, i: int) -> str:
        t = self.spec.target[i]
        if t.kind == "modes":
            return self.mode_targets[i].what()
        if t.kind == "frf":
            return f"{t.output or 'carbody_centre'} |H| in {t.band_hz} Hz ({t.path})"
        if t.kind == "mode":
            return t.label
        return f"{t.output or 'carbody_centre'} peak, equipment {t.equipment}, {t.band_hz} Hz" + (
            "" if t.speed_kmh is None else f", {t.speed_kmh:g} km/h"
        )


def _peak_hz(model, output: str, band, speed) -> float:
    """Frequency [Hz] of the largest FRF peak in ``band``: a grid, then a zoom and a parabola."""
    lo, hi = band
    f = np.arange(lo, hi + GRID_STEP_HZ / 2, GRID_STEP_HZ)
    frf = frequency_response(model, f, speed_m_s=speed)
    mag = frf.magnitude(output)
    peaks = local_extrema(f, mag, "max")
    if not peaks:
        # no peak in the band (a mode damped out of sight): the |H|⁴-weighted mean frequency of
        # the band, which moves smoothly with the parameters (the band's largest |H| sits at an
        # edge whatever they do, a plateau on which a local fit stops)
        w = mag**4
        return float(np.sum(f * w) / np.sum(w))
    centre = max(peaks, key=lambda e: e.value).f_hz
    fz = centre + GRID_STEP_HZ * np.linspace(-1.0, 1.0, ZOOM_POINTS)
    zoom = frequency_response(model, fz, speed_m_s=speed).magnitude(output)
    k = int(np.clip(np.argmax(zoom), 1, ZOOM_POINTS - 2))
    return parabola_vertex(fz, zoom, k)[0]


def write_outputs(cal: Calibration, result: CalibrationResult, out: Path) -> list[Path]:
    """calibration.json, calibration.md, calibration.png and the fitted vehicle.toml: the
    original vehicle file with its comments, the fitted values replaced and tagged [F] where the
    targets are met, [X] (a best fit, not a calibration) where they are not."""
    from carbody.inputs.toml_edit import edited_text
    from carbody.reports import plots
    from carbody.reports.output import atomic_write, write_json, write_text

    out = Path(out)
    if result.met:
        tag = f"[F] fitted by carbody calibrate ({cal.path.name})"
        header = [f"{cal.name} calibrated by carbody from {cal.path.name}: the values marked [F] are fitted."]
    else:
        tag = f"[X] best fit of carbody calibrate ({cal.path.name}), targets NOT met: not a calibration"
        header = [
            f"{cal.name}: the best fit carbody calibrate found for {cal.path.name} does NOT meet its targets;",
            "the values marked [X] are that fit, not a calibration.",
        ]
    header.append(f"Every other value as in {cal.vehicle_path}, with its provenance.")
    from carbody.build.vehicle_file import moved_paths

    changes = {
        tuple(parts): (float(result.parameters[p]["fitted"]), tag)
        for parts, p in zip(cal.parts, result.parameters, strict=True)
    }
    changes.update(
        moved_paths(
            validate(VehicleFile, cal.data, cal.vehicle_path, vehicle_rules),
            cal.vehicle_path,
            out / "vehicle.toml",
        )
    )
    files = [
        write_json(
            out / "calibration.json",
            {"calibration": str(cal.path), "vehicle": str(cal.vehicle_path), **result.to_json()},
        ),
        write_text(out / "vehicle.toml", edited_text(cal.vehicle_path, changes, header)),
    ]
    updated = None
    if cal.mode_targets:  # a model updated from a modal test: what it changes downstream
        from carbody.analyses import updated_model

        updated = updated_model.compare(cal.vehicle_path, out / "vehicle.toml")
        files.append(write_json(out / "updated_model.json", updated))
    files.append(write_text(out / "calibration.md", report(cal, result, updated)))
    files.append(atomic_write(out / "calibration.png", lambda p: plots.calibration(result, p, cal.name)))
    for t in result.targets:
        if t["kind"] == "modes":
            for when in ("before", "after"):
                files.append(
                    atomic_write(
                        out / f"mac_{when}.png",
                        lambda p, w=when: plots.mac_matrix(t, w, p, cal.name),  # noqa: B023
                    )
                )
    return files


def verdict(cal: Calibration, result: CalibrationResult) -> str:
    """One line: whether the targets are met, and which are not."""
    if result.met:
        return f"targets met (frequency targets within {cal.spec.calibration.tolerance:g} relative)"
    missed = [t["what"] for t in result.targets if t["met"] is False]
    return (
        f"targets not met: {len(missed)} of {len(result.targets)} outside their tolerance ("
        + "; ".join(missed)
        + "); the best fit is written, tagged [X], not as a calibration"
    )


def report(cal: Calibration, result: CalibrationResult, updated: dict | None = None) -> str:
    """The calibration in Markdown: parameters, targets before and after, what is not pinned;
    with ``updated`` (:func:`carbody.analyses.updated_model.compare`) the updated model's
    modes, mount design and ride against the start."""
    g = result.global_stage
    search = f"{result.local_fits} local fit(s)" + (
        "" if g is None else f" after a global stage of {g['samples']} Latin-hypercube samples"
    )
    lines = [
        f"# Calibration of `{cal.name}` — `{cal.path.name}`",
        "",
        f"**{verdict(cal, result)}.**",
        "",
        f"{len(result.parameters)} parameters, {len(result.targets)} targets; {result.evaluations} model evaluations "
        f"in {result.seconds:.2f} s (bounded least squares in log parameters: {search}).",
        "",
        "| parameter | start (file) | fitted | min | max | |",
        "|---|---|---|---|---|---|",
    ]
    for p, v in result.parameters.items():
        note = "at its bound" if v.get("at_bound") else ""
        lines.append(
            f"| `{p}` | {v['start']:.6g} | {v['fitted']:.6g} | {v['min']:.4g} | {v['max']:.4g} | {note} |"
        )
    lines += ["", "| target | value | at the start | fitted | residual | met |", "|---|---|---|---|---|---|"]
    mark = {True: "yes", False: "**no**", None: "not judged (no tolerance)"}
    for t in result.targets:
        if t["kind"] == "frf":
            lines.append(
                f"| {t['what']} | measured | RMS log error {t['start']:.4f} | {t['achieved']:.4f} | – | {mark[t['met']]} |"
            )
        elif t["kind"] == "modes":
            lines.append(
                f"| {t['what']} | measured | largest frequency error {_pct(t['start'])} | {_pct(t['achieved'])} | – | "
                f"{mark[t['met']]} |"
            )
        else:
            lines.append(
                f"| {t['what']} | {t['target']:g} Hz | {t['start']:.4f} Hz | {t['achieved']:.6f} Hz | "
                f"{100 * t['residual_rel']:+.2e} % | {mark[t['met']]} |"
            )
    if result.ritz and result.ritz[-1]["step_log"] > RITZ_XTOL:
        lines += [
            "",
            f"The Ritz search stopped after {len(result.ritz)} shell solves with its last step "
            f"{result.ritz[-1]['step_log']:.1e} (log parameter) above {RITZ_XTOL:g}: not converged; "
            "the values above are evaluated exactly at where it stopped.",
        ]
    sv = result.singular_values
    lines += [
        "",
        "![targets before and after](calibration.png)",
        "",
        "Singular values of the Jacobian (weighted residuals per unit log parameter): "
        + ", ".join(f"{x:.3g}" for x in sv)
        + (f" (condition {sv[0] / sv[-1]:.3g})." if sv and sv[-1] > 0 else "."),
    ]
    if result.at_bound:
        lines.append(
            "At a bound: "
            + ", ".join(f"`{p}`" for p in result.at_bound)
            + " (the fit would go beyond it; widen the bounds or check the targets)."
        )
    if result.unpinned:
        lines.append(
            "The targets cannot pin: "
            + ", ".join(f"`{p}`" for p in result.unpinned)
            + " (a vanishing singular value); add a target that depends on them or fix them."
        )
    elif not result.at_bound:
        lines.append("Every parameter is pinned by the targets (no vanishing singular value).")
    paths = list(result.parameters)
    strong = [
        f"`{paths[i]}`–`{paths[j]}` {result.correlation[i][j]:+.3f}"
        for i in range(len(paths))
        for j in range(i + 1, len(paths))
        if abs(result.correlation[i][j]) > 0.95
    ]
    lines.append("Strongly correlated pairs (|r| > 0.95): " + (", ".join(strong) if strong else "none") + ".")
    for t in result.targets:
        if t["kind"] == "modes":
            lines += modes_report(t)
    if updated is not None:
        from carbody.analyses import updated_model

        lines += updated_model.report(updated)
    lines.append("")
    return "\n".join(lines)


def _pct(x) -> str:
    return "–" if x is None or not np.isfinite(x) else f"{100 * x:.3g} %"


def modes_report(t: dict) -> list[str]:
    """A modes target in Markdown: each measured mode's pair before and after the fit, the
    modes not matched, where the pairing changed, and the MAC matrices."""
    lines = [
        "",
        f"## {t['what']}",
        "",
        f"Pairs by MAC at the sensors (one-to-one, MAC at least {t['mac_threshold']:g}); "
        f"{t['shell_solves']} shell solves took {t['shell_solve_seconds']:.1f} s; "
        f"sensors at most {1000 * t['sensor_distance_max_m']:.0f} mm from their model nodes.",
        "",
        "| measured mode | test [Hz] | in fit | model mode before | error before | MAC before | model mode after | error after | MAC after |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def side(e):
        if not e["paired"]:
            return f"none (best {e['best_label']})", "–", f"{e['mac']:.3f}"
        return (
            f"{e['label']} {e['f_hz']:.4f} Hz",
            f"{100 * e['frequency_error_rel']:+.3g} %",
            f"{e['mac']:.4f}",
        )

    for m in t["modes"]:
        b, a = side(m["before"]), side(m["after"])
        lines.append(
            f"| {m['measured']} | {m['f_hz']:.4f} | {'yes' if m['in_fit'] else '**no**'} | {' | '.join(b)} | {' | '.join(a)} |"
        )
    lines.append("")
    if t["not_matched"]:
        lines.append(
            "Not matched by any model mode (MAC below the threshold), reported and not forced: "
            + ", ".join(t["not_matched"])
            + "."
        )
    d = t.get("discretisation")
    if d:
        from carbody.build.discretisation import SHELL_ERROR_TOL

        parts = [
            f"{lab} unknown ({e['method']})"
            if e["rel_error"] is None
            else f"{lab} {100 * e['rel_error']:+.3g} %"
            + (
                f" (ABOVE the {100 * SHELL_ERROR_TOL:g} % tolerance)"
                if abs(e["rel_error"]) > SHELL_ERROR_TOL
                else ""
            )
            for lab, e in d["modes"].items()
        ]
        lines.append(
            f"Estimated discretisation error of the paired model modes at mesh size {d['mesh_size_m']:g} m "
            f"({d['method']}): " + "; ".join(parts) + "."
        )
    changes = t["pair_changes"]
    if changes:
        lines.append(
            f"The pairing changed {len(changes)} time(s) during the fit: "
            + "; ".join(
                f"evaluation {c['evaluation']}: {c['measured']} {c['from']} → {c['to']}" for c in changes[:10]
            )
            + ("; …" if len(changes) > 10 else "")
            + "."
        )
    else:
        lines.append("The pairing did not change during the fit.")
    lines += ["", "![MAC before the fit](mac_before.png) ![MAC after the fit](mac_after.png)"]
    return lines
