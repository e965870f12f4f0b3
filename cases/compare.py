"""``carbody compare``: Euler–Bernoulli vs Timoshenko vs shell carbody in one report."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from coupling import assemble, frequency_response
from reduction.identify import mac
from reduction.io import atomic_write

from . import plots
from .carbody_models import carbody_modes, with_modes
from .output import write_json, write_text
from .vehicle_file import load_vehicle

NAMES = {"eb": "euler_bernoulli", "timoshenko": "timoshenko", "shell": "shell"}
F_HZ = np.arange(0.2, 30.0, 0.01)


def compare(vehicle, out: Path, *, mesh_size=0.625, n_elements=32, n_modes=3, speed_kmh=300.0) -> dict:
    """Modal frequencies, MAC and vehicle FRFs with each carbody model; writes the report files."""
    case = load_vehicle(vehicle)
    models, bases, frfs = {}, {}, {}
    for key, name in NAMES.items():
        entry = {"model": key}
        try:
            basis, info = carbody_modes(
                case, key, n_modes=n_modes, n_elements=n_elements, mesh_size=mesh_size
            )
        except ValueError as exc:  # identification refused: report it, do not stop
            entry.update(vert_bend_1_hz=None, dofs=None, seconds=None, refused=str(exc))
            models[name] = entry
            continue
        entry["dofs"] = int(info["dofs"])
        entry["seconds"] = float(info["seconds"])
        entry["modes"] = [
            {"label": lab, "f_hz": float(f)} for lab, f in zip(basis.labels, basis.f_hz, strict=True)
        ]
        entry["vert_bend_1_hz"] = (
            float(basis.f_hz[basis.labels.index("VERT-BEND-1")]) if "VERT-BEND-1" in basis.labels else None
        )
        if "identification" in info:
            entry["identification"] = info["identification"].verdict()
            entry["vert_bend_1_candidates"] = info["identification"].candidates(3)
        bases[name] = basis
        v = with_modes(case, basis)
        m = assemble(v)
        inphase = frequency_response(m, F_HZ, equipment=False)
        lagged = frequency_response(m, F_HZ, equipment=False, speed_m_s=speed_kmh / 3.6)
        frfs[name] = (inphase, lagged)
        entry["frf_inphase_peak"] = {
            "peak_hz": inphase.peak("carbody_centre").f_hz,
            "peak": inphase.peak("carbody_centre").value,
        }
        entry["frf_300kmh_peak"] = {
            "peak_hz": lagged.peak("carbody_centre").f_hz,
            "peak": lagged.peak("carbody_centre").value,
        }
        models[name] = entry
    # MAC between the models' vertical modes on the shell's stations (or the beams' if no shell)
    mac_tables = {}
    names = list(bases)
    ref = bases.get("shell", bases[names[0]]) if names else None
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            xi = ref.xi
            A, B = (
                bases[a].at(xi) if bases[a].slopes is not None else bases[a].shapes,
                bases[b].at(xi) if bases[b].slopes is not None else bases[b].shapes,
            )
            mac_tables[f"{a}__{b}"] = mac(A, B).tolist()
    result = {
        "case": case.name,
        "settings": {
            "mesh_size_m": mesh_size,
            "n_elements": n_elements,
            "n_modes": n_modes,
            "speed_kmh": speed_kmh,
        },
        "models": models,
        "mac": mac_tables,
    }
    out = Path(out)
    write_json(out / "compare.json", result)
    atomic_write(out / "compare_frf.png", lambda p: plots.compare_frf(frfs, p, speed_kmh))
    atomic_write(out / "compare_mac.png", lambda p: plots.compare_mac(mac_tables, bases, p))
    write_text(out / "compare.md", _report(result))
    return result


def _report(r: dict) -> str:
    lines = [
        f"# Carbody models compared — `{r['case']}`",
        "",
        "All models share the vehicle file's EI and mass; the section's equivalent wall gives the",
        "Timoshenko shear stiffness and the shell walls (see `[carbody.section]`).",
        "",
        "| model | VERT-BEND-1 [Hz] | modes [Hz] | DOFs | modal solution [s] | carbody-centre peak, in phase [Hz] | at 300 km/h [Hz] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, m in r["models"].items():
        if m.get("vert_bend_1_hz") is None and "refused" in m:
            lines.append(f"| {name} | refused | – | – | – | – | – |")
            continue
        f1 = m["vert_bend_1_hz"]
        modes = ", ".join(f"{x['label']} {x['f_hz']:.3f}" for x in m["modes"])
        lines.append(
            f"| {name} | {'refused' if f1 is None else f'{f1:.4f}'} | {modes} | {m['dofs']} | {m['seconds']:.2f} | "
            f"{m['frf_inphase_peak']['peak_hz']:.3f} | {m['frf_300kmh_peak']['peak_hz']:.3f} |"
        )
    for name, m in r["models"].items():
        if "identification" in m:
            lines += ["", f"Shell identification: {m['identification']}."]
        if "refused" in m:
            lines += ["", f"{name}: {m['refused']}"]
    lines += ["", "## MAC between the models' vertical modes", ""]
    for pair, table in r["mac"].items():
        a, b = pair.split("__")
        lines.append(
            f"{a} (rows) vs {b} (columns): "
            + "; ".join("[" + ", ".join(f"{x:.3f}" for x in row) + "]" for row in table)
        )
    lines += ["", "![FRF](compare_frf.png)", "", "![MAC](compare_mac.png)", ""]
    return "\n".join(lines)
