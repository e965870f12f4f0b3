"""Parameter studies: a study file names a vehicle, the axes to vary and the outputs to collect.

Every combination of the axis values is one case with a stable id (a hash of its parameters).
Cases run through a ``concurrent.futures.Executor`` (in-process, local processes, or a Dask
cluster: see :mod:`cases.executors`); every finished case is appended at once to
``cases.jsonl`` in the output folder, so an interrupted study resumes where it stopped: no case
runs twice and none is lost. A failing case is recorded with its error and the others go on.
FE modal solutions are cached on disk (``modal_cache/``) under a hash of the carbody model and
mesh settings.

Study file (TOML)::

    [study]
    name = "ride"
    vehicle = "paper_set_a"            # shipped case name or a path relative to this file

    [axes]                             # every combination is a case
    speed_kmh = [200, 250, 300]        # or {start = 160, stop = 360, step = 20}
    seed = [1, 2, 3]
    mount = ["kelvin_voigt", "three_element"]

    [settings]
    duration_s = 60.0
    track = "fra5"

    [outputs]
    collect = ["rms", "sperling", "frf_peak", "modal_frequencies"]
    points = ["carbody_centre", "equipment"]
    plot = ["rms_carbody_centre", "sperling_carbody_centre"]
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import os
import time
import tomllib
import traceback
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

AXES = {
    "speed_kmh": "vehicle speed [km/h]",
    "seed": "random seed of the track profile",
    "mount": "mount scheme: original, kelvin_voigt, three_element, *_refined, or a file alternative",
    "track": "track spectrum name",
    "equipment_xi_m": "position of the first equipment unit [m]",
    "equipment_mass_kg": "mass of the first equipment unit [kg]",
    "n_elements": "FE elements of the carbody beam (uses FE modes, cached)",
    "duration_s": "record length [s]",
}
OUTPUTS = ("rms", "rms_psd", "sperling", "sperling_line_sum", "frf_peak", "modal_frequencies")
DEFAULTS = {
    "speed_kmh": 300.0,
    "seed": 1,
    "mount": "original",
    "track": "fra5",
    "duration_s": 60.0,
    "dt_s": 1e-3,
    "modes": "file",  # "file" (as the vehicle file says) or "fem"
    "n_elements": 32,
    "n_modes": None,
}


@dataclass(frozen=True)
class Study:
    """A parsed study file (plain data, picklable)."""

    name: str
    vehicle: str
    axes: dict
    settings: dict
    collect: tuple
    points: tuple
    plots: tuple = ()
    path: str = ""

    def cases(self) -> list[dict]:
        """Every combination of the axis values, in axis order, each with its ``case_id``."""
        names = list(self.axes)
        out = []
        for values in itertools.product(*(self.axes[n] for n in names)):
            params = dict(zip(names, values, strict=True))
            out.append({"case_id": case_id(params), **params})
        return out


def case_id(params: dict) -> str:
    """Stable 12-hex-digit id of a case's parameters (independent of axis order)."""
    text = json.dumps(params, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _axis_values(name, spec, path):
    if isinstance(spec, dict):
        try:
            start, stop, step = float(spec["start"]), float(spec["stop"]), float(spec["step"])
        except (KeyError, TypeError, ValueError):
            raise ValueError(f"{path}: axes.{name} must be a list or {{start, stop, step}}") from None
        if step <= 0 or stop < start:
            raise ValueError(f"{path}: axes.{name} needs step > 0 and stop >= start, got {spec}")
        return [round(float(v), 9) for v in np.arange(start, stop + 1e-9 * max(1.0, abs(stop)), step)]
    if not isinstance(spec, list) or not spec:
        raise ValueError(f"{path}: axes.{name} must be a non-empty list or {{start, stop, step}}")
    return list(spec)


def load_study(path) -> Study:
    """Read and check a study file."""
    path = Path(path)
    if not path.is_file():
        from importlib import resources

        shipped = resources.files("cases") / "studies" / f"{path.stem}.toml"
        if not shipped.is_file():
            names = sorted(
                p.name.removesuffix(".toml") for p in (resources.files("cases") / "studies").iterdir()
            )
            raise FileNotFoundError(f"no study file {str(path)!r}; give a path or a shipped study {names}")
        path = Path(str(shipped))
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    st = raw.get("study", {})
    if "vehicle" not in st:
        raise ValueError(f"{path}: missing field study.vehicle (a case name or a vehicle file)")
    vehicle = str(st["vehicle"])
    candidate = (path.parent / vehicle).resolve()
    if candidate.is_file():
        vehicle = str(candidate)
    axes_raw = raw.get("axes", {})
    if not axes_raw:
        raise ValueError(f"{path}: [axes] is empty: name at least one axis of {sorted(AXES)}")
    axes = {}
    for name, spec in axes_raw.items():
        if name not in AXES:
            raise ValueError(f"{path}: unknown axis {name!r}; axes are {sorted(AXES)}")
        axes[name] = _axis_values(name, spec, path)
    for name in ("speed_kmh", "duration_s", "equipment_mass_kg"):
        for v in axes.get(name, []):
            if not isinstance(v, int | float) or isinstance(v, bool) or v <= 0:
                unit = {"speed_kmh": "km/h", "duration_s": "s", "equipment_mass_kg": "kg"}[name]
                raise ValueError(f"{path}: axes.{name} must hold positive numbers of {unit}, got {v!r}")
    settings = {**DEFAULTS, **raw.get("settings", {})}
    unknown = set(raw.get("settings", {})) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"{path}: unknown settings {sorted(unknown)}; known are {sorted(DEFAULTS)}")
    out = raw.get("outputs", {})
    collect = tuple(out.get("collect", ["rms", "sperling"]))
    bad = [c for c in collect if c not in OUTPUTS]
    if bad:
        raise ValueError(f"{path}: unknown outputs {bad}; choose from {list(OUTPUTS)}")
    return Study(
        name=str(st.get("name", path.stem)),
        vehicle=vehicle,
        axes=axes,
        settings=settings,
        collect=collect,
        points=tuple(out.get("points", ["carbody_centre"])),
        plots=tuple(out.get("plot", [])),
        path=str(path),
    )


# --- one case ------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=8)
def _vehicle_case(vehicle: str):
    from .vehicle_file import load_vehicle

    return load_vehicle(vehicle)


def _fe_modes(case, n_elements: int, n_modes: int, cache_dir):
    """Hermite FE modes of the case's uniform carbody beam, through the modal cache."""
    from fem import Beam, assemble_beam
    from reduction import beam_modal_basis
    from reduction.cache import ModalCache

    cb = case.raw["carbody"]
    L, m, EI = float(cb["length_m"]), float(cb["mass_kg"]), float(cb["bending_stiffness_n_m2"])
    zeta = float(cb.get("structural_damping_ratio", 0.02))
    lb = float(case.raw["bogie"]["half_distance_m"])
    params = {
        "model": "euler-bernoulli-fe",
        "length_m": L,
        "mass_per_length_kg_m": m / L,
        "bending_stiffness_n_m2": EI,
        "damping_ratio": zeta,
        "n_elements": int(n_elements),
        "n_modes": int(n_modes),
        "points": {"carbody_centre": 0.0, "secondary_1": lb, "secondary_2": -lb},
    }
    cache = ModalCache(cache_dir)

    def compute():
        model = assemble_beam(Beam.uniform(L, EI, m / L), int(n_elements))
        return beam_modal_basis(model, int(n_modes), points=params["points"], damping_ratio=zeta)

    return cache.get(params, compute)


def _vehicle_for(study: Study, params: dict, cache_dir):
    from coupling import design as D

    case = _vehicle_case(study.vehicle)
    s = {**study.settings, **params}
    v = case.vehicle
    if s["modes"] == "fem" or "n_elements" in params:
        n_modes = s["n_modes"] or v.carbody.modes.n_modes
        basis = _fe_modes(case, s["n_elements"], n_modes, cache_dir)
        v = replace(v, carbody=replace(v.carbody, modes=basis))
    if not v.equipment:
        raise ValueError("the study's vehicle has no equipment")
    unit = v.equipment[0]
    if "equipment_xi_m" in params or "equipment_mass_kg" in params:
        unit = replace(
            unit,
            xi=float(s.get("equipment_xi_m", unit.xi)),
            mass=float(s.get("equipment_mass_kg", unit.mass)),
        )
        v = v.with_equipment(unit, *v.equipment[1:])
    scheme = str(s["mount"])
    if scheme == "original":
        return v
    if scheme in case.alternatives:
        for name, mount in case.alternatives[scheme].items():
            v = v.with_mount(mount, name)
        return v
    refined = scheme.endswith("_refined")
    kind = scheme.removesuffix("_refined")
    if kind not in D.KINDS:
        raise ValueError(
            f"unknown mount scheme {scheme!r}: original, {', '.join(D.KINDS)}, *_refined or {sorted(case.alternatives)}"
        )
    return v.with_mount(D.design_mount(v, unit.name, kind, refined=refined)[0], unit.name)


def run_case(study: Study, params: dict, cache_dir) -> dict:
    """Compute one case; never raises: a failure is returned as ``status = "error"``."""
    t0 = time.perf_counter()
    row = dict(params)
    try:
        row.update(_compute(study, {k: v for k, v in params.items() if k != "case_id"}, cache_dir))
        row["status"], row["error"] = "ok", ""
    except Exception as exc:  # a case's failure must not stop the study
        row["status"] = "error"
        row["error"] = f"{type(exc).__name__}: {exc}"
        row["traceback"] = traceback.format_exc(limit=4)
    row["seconds"] = time.perf_counter() - t0
    row["pid"] = os.getpid()
    return row


def _compute(study: Study, params: dict, cache_dir) -> dict:
    from coupling import assemble, damped_modes, frequency_response
    from coupling.ride import psd_response, rms, sperling_filter, sperling_line_sum
    from coupling.timedomain import TimeSolver
    from coupling.track import synthesize_ifft, track_spectrum, wheelset_inputs

    s = {**study.settings, **params}
    v = _vehicle_for(study, params, cache_dir)
    model = assemble(v)
    speed = float(s["speed_kmh"]) / 3.6
    eq_names = [e.name for e in v.equipment]
    lb = v.bogie_half_distance
    known = {"carbody_centre": 0.0, "over_bogie_1": lb, "over_bogie_2": -lb}
    points = {p: known[p] for p in study.points if p in known}
    equipment = [p for p in study.points if p in eq_names]
    unknown = [p for p in study.points if p not in known and p not in eq_names]
    if unknown:
        raise ValueError(f"unknown output points {unknown}; use {sorted(known)} or equipment {eq_names}")
    out = {}
    if {"rms", "sperling", "sperling_line_sum"} & set(study.collect):
        spectrum = track_spectrum(s["track"])
        dt, T = float(s["dt_s"]), float(s["duration_s"])
        lo, hi = spectrum.band()
        if T < hi / speed:
            raise ValueError(
                f"duration_s = {T} s is too short for the lowest input frequency {speed / hi:.3f} Hz"
            )
        profile = synthesize_ifft(spectrum, speed * T, dx=min(0.25, lo / 4), seed=int(s["seed"]))
        lam = model.state_space.eigen[0]
        n_settle = int(np.ceil(5.0 / float(np.min(-lam.real)) / dt))
        t = np.arange(n_settle + int(np.floor(T / dt))) * dt
        res = TimeSolver(model, dt, points=points, equipment=equipment).run(
            wheelset_inputs(profile, v.wheelset_xi, speed, t)
        )
        for j, name in enumerate(res.names):
            a = res.acceleration[j]
            if "rms" in study.collect:
                out[f"rms_{name}"] = rms(a[n_settle:])
            if "sperling" in study.collect:
                out[f"sperling_{name}"] = sperling_filter(a, 1 / dt, skip=n_settle)
            if "sperling_line_sum" in study.collect:
                out[f"sperling_line_sum_{name}"] = sperling_line_sum(a[n_settle:], 1 / dt).value
    if "rms_psd" in study.collect:
        psd = psd_response(model, track_spectrum(s["track"]), speed, points=points, equipment=equipment)
        for name in psd.names:
            out[f"rms_psd_{name}"] = psd.rms(name)
    if "frf_peak" in study.collect:
        frf = frequency_response(
            model, np.arange(4.0, 20.0, 0.01), points=points, equipment=equipment, speed_m_s=speed
        )
        for name in frf.names:
            p = frf.peak(name, (4.0, 20.0))
            out[f"frf_peak_{name}"] = p.value
            out[f"frf_peak_hz_{name}"] = p.f_hz
    if "modal_frequencies" in study.collect:
        basis = v.carbody.modes
        for k in range(basis.n_modes):
            out[f"f_{basis.labels[k].lower().replace('-', '_')}_hz"] = float(basis.f_hz[k])
        dm = damped_modes(model)
        bend = dm.find("VERT-BEND-1")
        out["f_vehicle_bending_hz"] = float(dm.f_hz[bend[0]]) if bend else float("nan")
    return out


# --- the study ------------------------------------------------------------------------------------


@dataclass
class StudyResult:
    """Rows of a finished (or interrupted) study."""

    rows: list
    out_dir: Path
    ran: int = 0
    skipped: int = 0
    failed: int = 0
    seconds: float = 0.0
    files: list = field(default_factory=list)


def read_written(path: Path) -> dict:
    """Rows already in ``cases.jsonl``, by case id (a torn last line is ignored)."""
    done = {}
    if not path.is_file():
        return done
    with open(path) as fh:
        for line in fh:
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue  # an interrupted write
            done[row["case_id"]] = row
    return done


def run_study(study: Study, out_dir, *, executor=None, progress=True, retry_failed=False) -> StudyResult:
    """Run every case not yet in ``out_dir/cases.jsonl`` through ``executor`` (default: in process).

    Parameters
    ----------
    study : Study
    out_dir : path
    executor : concurrent.futures.Executor, optional
        Anything with ``submit``; None runs the cases one by one in this process.
    retry_failed : bool
        Run again the cases recorded with an error.
    """
    from concurrent.futures import as_completed

    from tqdm import tqdm

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    jsonl = out / "cases.jsonl"
    cache_dir = out / "modal_cache"
    cases = study.cases()
    written = read_written(jsonl)
    todo = [
        c
        for c in cases
        if c["case_id"] not in written or (retry_failed and written[c["case_id"]]["status"] != "ok")
    ]
    result = StudyResult(rows=[], out_dir=out, skipped=len(cases) - len(todo))
    t0 = time.perf_counter()
    bar = tqdm(total=len(cases), initial=result.skipped, desc=f"study {study.name}", disable=not progress)

    def record(row, fh):
        fh.write(json.dumps(row, default=float) + "\n")
        fh.flush()  # on disk for the OS at once: a killed study keeps every finished case
        written[row["case_id"]] = row
        result.ran += 1
        result.failed += row["status"] != "ok"
        bar.update()

    if jsonl.is_file() and jsonl.stat().st_size:
        with open(jsonl, "rb") as fh:
            fh.seek(-1, os.SEEK_END)
            torn = fh.read(1) != b"\n"
        if torn:  # end the line an interruption cut, so that the next case starts its own
            with open(jsonl, "a") as fh:
                fh.write("\n")
    with open(jsonl, "a") as fh:
        if executor is None:
            from threadpoolctl import threadpool_limits

            with threadpool_limits(1):  # the same single-threaded BLAS as the workers
                for c in todo:
                    record(run_case(study, c, str(cache_dir)), fh)
        else:
            futures = {executor.submit(run_case, study, c, str(cache_dir)): c for c in todo}
            try:
                for fut in as_completed(futures):
                    c = futures[fut]
                    try:
                        row = fut.result()
                    except Exception as exc:  # the worker itself died
                        row = {
                            **c,
                            "status": "error",
                            "error": f"{type(exc).__name__}: {exc}",
                            "seconds": float("nan"),
                        }
                    record(row, fh)
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
    bar.close()
    result.seconds = time.perf_counter() - t0
    result.rows = [written[c["case_id"]] for c in cases if c["case_id"] in written]
    return result


def write_results(study: Study, result: StudyResult, fmt: str = "csv") -> list[Path]:
    """The tidy table (one row per case) and the plots of the study's chosen outputs."""
    from . import plots
    from .output import write_csv

    out = result.out_dir
    rows = [{k: v for k, v in r.items() if k != "traceback"} for r in result.rows]
    fields = list(dict.fromkeys(k for r in rows for k in r))
    files = []
    if fmt == "csv":
        files.append(write_csv(out / "results.csv", rows, fields))
    elif fmt == "parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ValueError(
                "--format parquet needs pyarrow (pip install pyarrow); use --format csv"
            ) from None
        from reduction.io import atomic_write

        table = pa.Table.from_pylist([{f: r.get(f) for f in fields} for r in rows])
        files.append(atomic_write(out / "results.parquet", lambda p: pq.write_table(table, p)))
    else:
        raise ValueError(f"--format must be csv or parquet, got {fmt!r}")
    x_axis = next(iter(study.axes))
    for col in study.plots:
        if not any(col in r for r in rows):
            continue
        from reduction.io import atomic_write

        files.append(
            atomic_write(out / f"{col}.png", lambda p, c=col: plots.study(rows, x_axis, c, p, study))
        )
    return files
