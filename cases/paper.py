"""Reproduction of the seed paper: Fig. 2, Table 2, Figs 12–13 (original mounts).

``reproduce(out_dir)`` computes everything first, then writes the figures, ``frf_300kmh.csv``,
``summary.json`` and ``report.md``; each file is written under a temporary name and renamed
into place, so an interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from coupling import (
    FrequencyResponse,
    Rigid,
    assemble,
    damped_modes,
    filter_frequencies,
    frequency_response,
)
from reduction.io import atomic_write

from . import plots, report
from .vehicle_file import VehicleCase, load_vehicle, speed_m_s

DEFAULT_CASE = "paper_set_a"
OTHER_CASES = ("paper_set_b",)
#: Frequency grid of the paper's FRF figures [Hz]: 0.005 Hz steps, peaks refined by a parabola.
F_HZ = np.arange(0.1, 30.0 + 1e-9, 0.005)
#: Band for the 300 km/h FRF peaks [Hz] (carbody bending and equipment resonance region).
PEAK_BAND_HZ = (4.0, 20.0)


@dataclass(frozen=True)
class Fig2:
    """Carbody-centre acceleration FRFs, in-phase input, for the three equipment schemes."""

    bare: FrequencyResponse
    rigid: FrequencyResponse
    elastic: FrequencyResponse

    def peak_frequencies(self) -> dict:
        """The five FRF-peak frequencies the paper quotes for Fig. 2 [Hz]."""
        c = "carbody_centre"
        bare = self.bare.peaks(c)
        elastic = sorted(self.elastic.peaks(c, (4.0, 20.0)), key=lambda e: -e.value)[:2]
        if len(elastic) < 2:
            raise ValueError("the elastic-equipment FRF shows fewer than two peaks in 4–20 Hz")
        lower, upper = sorted(e.f_hz for e in elastic)
        return {
            "bounce_hz": max((e for e in bare if e.f_hz < 3.0), key=lambda e: e.value).f_hz,
            "bending_bare_hz": self.bare.peak(c, (4.0, 20.0)).f_hz,
            "bending_rigid_hz": self.rigid.peak(c, (4.0, 20.0)).f_hz,
            "elastic_lower_hz": lower,
            "elastic_upper_hz": upper,
        }


def fig2(case: VehicleCase, f_hz=F_HZ) -> Fig2:
    """Fig. 2 of the paper for one vehicle case (in-phase input)."""
    v = case.vehicle
    kw = {"points": {"carbody_centre": 0.0}, "equipment": False}
    return Fig2(
        bare=frequency_response(assemble(v.with_equipment()), f_hz, **kw),
        rigid=frequency_response(assemble(v.with_mount(Rigid())), f_hz, **kw),
        elastic=frequency_response(assemble(v), f_hz, **kw),
    )


def frf_at_speed(case: VehicleCase, speed_kmh: float, f_hz=F_HZ) -> FrequencyResponse:
    """Carbody-centre and equipment acceleration FRFs with time-lagged input at speed [km/h]."""
    return frequency_response(assemble(case.vehicle), f_hz, equipment=True, speed_m_s=speed_m_s(speed_kmh))


def _peaks_300(frf: FrequencyResponse, equipment: str) -> dict:
    out = {}
    for key, name in (("carbody_centre", "carbody_centre"), ("equipment", equipment)):
        p = frf.peak(name, PEAK_BAND_HZ)
        out[key] = {"peak_hz": p.f_hz, "peak": p.value}
    return out


def reproduce(out_dir="out/paper", case=DEFAULT_CASE, others=OTHER_CASES, progress=True) -> dict:
    """Run the paper reproduction and write its files to ``out_dir``. Returns the summary."""
    names = [case, *[c for c in others if c != case]]
    steps = tqdm(total=3 * len(names) + 2, desc="carbody paper", disable=not progress)
    cases, figs2, frfs = {}, {}, {}
    for name in names:
        c = load_vehicle(name)
        cases[c.name] = c
        steps.update()
        figs2[c.name] = fig2(c)
        steps.update()
        frfs[c.name] = frf_at_speed(c, c.paper.get("speed_kmh", 300.0))
        steps.update()
    default = cases[next(iter(cases))]
    v = default.vehicle
    speed_kmh = float(default.paper.get("speed_kmh", 300.0))
    filt = filter_frequencies(speed_m_s(speed_kmh), v.bogie_half_distance, v.half_wheelbase)
    modes = damped_modes(assemble(v))
    eq_name = v.equipment[0].name

    summary = {
        "case": default.name,
        "speed_kmh": speed_kmh,
        "fig2": figs2[default.name].peak_frequencies(),
        "fig2_by_case": {n: f.peak_frequencies() for n, f in figs2.items()},
        "filter_300kmh_hz": {k: val.tolist() for k, val in filt.items()},
        "frf_300kmh": {n: _peaks_300(frfs[n], cases[n].vehicle.equipment[0].name) for n in cases},
        "frf_300kmh_minima_hz": [e.f_hz for e in frfs[default.name].minima("carbody_centre", (0.5, 30.0))],
        "modes": modes.to_rows(),
        "paper_stated": {k: val for k, val in default.paper.items()},
        "cases": {n: {"description": c.description, "file": c.path.name} for n, c in cases.items()},
    }
    steps.update()

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures = {
        "fig2.png": lambda p: plots.fig2(figs2[default.name], p, title=default.description),
        "fig12.png": lambda p: plots.frf_at_speed(frfs, "carbody_centre", p, speed_kmh, filt),
        "fig13.png": lambda p: plots.frf_at_speed(
            frfs,
            {n: cases[n].vehicle.equipment[0].name for n in cases},
            p,
            speed_kmh,
            None,
        ),
    }
    for fname, draw in figures.items():
        atomic_write(out / fname, draw)
    frfs[default.name].write_csv(out / "frf_300kmh.csv", ["carbody_centre", eq_name])
    atomic_write(out / "summary.json", lambda p: Path(p).write_text(json.dumps(summary, indent=2) + "\n"))
    text = report.paper_report(summary, cases)
    atomic_write(out / "report.md", lambda p: Path(p).write_text(text))
    steps.update()
    steps.close()
    return summary
