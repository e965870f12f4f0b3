"""Markdown reports beside the stated numbers of the paper."""

from __future__ import annotations

FIG2_ROWS = (
    ("bounce_hz", "bounce peak, no equipment"),
    ("bending_bare_hz", "first bending, no equipment"),
    ("bending_rigid_hz", "first bending, rigid equipment at the centre"),
    ("elastic_lower_hz", "elastic equipment, lower (in-phase) peak"),
    ("elastic_upper_hz", "elastic equipment, upper (anti-phase) peak"),
)


def _rel(a, b):
    return f"{100 * (a - b) / b:+.3f} %"


def paper_report(summary: dict, cases: dict) -> str:
    """The reproduction report (figures are referenced by file name)."""
    default = summary["case"]
    stated = summary["paper_stated"]
    names = list(summary["fig2_by_case"])
    lines = [
        "# carbody — reproduction of the seed paper",
        "",
        "Paper: Adv. Mech. Eng. 2020, DOI 10.1177/1687814020922647 (its tables were lost; the",
        "parameter sets are reconstructions whose provenance is tagged in the vehicle files).",
        "",
        "Cases: " + "; ".join(f"`{n}` — {cases[n].description}" for n in names) + ".",
        "",
        "## Fig. 2 — carbody-centre acceleration FRF, in-phase input",
        "",
        "![Fig. 2](fig2.png)",
        "",
        "| quantity | paper [Hz] | " + " | ".join(f"{n} [Hz] (diff.)" for n in names) + " |",
        "|---|---|" + "---|" * len(names),
    ]
    for key, text in FIG2_ROWS:
        ref = stated.get(key)
        cells = []
        for n in names:
            val = summary["fig2_by_case"][n][key]
            cells.append(f"{val:.3f} ({_rel(val, ref)})" if ref else f"{val:.3f}")
        lines.append(f"| {text} | {ref if ref is not None else '–'} | " + " | ".join(cells) + " |")
    filt = summary["filter_300kmh_hz"]
    v = summary["speed_kmh"]
    lines += [
        "",
        f"## Table 2 — geometric filtering frequencies at {v:g} km/h",
        "",
        "The paper's Table 2 values were lost; these follow from its formulas with the case's",
        "bogie spacing and wheelbase. The paper states that the extreme points of the 300 km/h",
        "carbody FRF coincide with them and remarks on the pitch filter frequency (9.5 Hz).",
        "",
        "| n | carbody bounce [Hz] | carbody pitch [Hz] | bogie bounce [Hz] | bogie pitch [Hz] |",
        "|---|---|---|---|---|",
    ]
    for n in range(len(filt["carbody_bounce"])):
        bb = filt["bogie_bounce"][n] if n < len(filt["bogie_bounce"]) else None
        bp = filt["bogie_pitch"][n] if n < len(filt["bogie_pitch"]) else None
        lines.append(
            f"| {n + 1} | {filt['carbody_bounce'][n]:.2f} | {filt['carbody_pitch'][n]:.2f} | "
            f"{'–' if bb is None else f'{bb:.2f}'} | {'–' if bp is None else f'{bp:.2f}'} |"
        )
    minima = ", ".join(f"{f:.2f}" for f in summary["frf_300kmh_minima_hz"])
    lines += [
        "",
        f"Minima of the computed {v:g} km/h carbody-centre FRF (`{default}`): {minima} Hz.",
        "",
        f"## Figs 12–13 — FRFs at {v:g} km/h (time-lagged input), original mounts",
        "",
        "![Fig. 12](fig12.png)",
        "",
        "![Fig. 13](fig13.png)",
        "",
        "| case | carbody centre peak [Hz] | peak [(m/s²)/m] | equipment peak [Hz] | peak [(m/s²)/m] |",
        "|---|---|---|---|---|",
    ]
    for n, p in summary["frf_300kmh"].items():
        c, e = p["carbody_centre"], p["equipment"]
        lines.append(f"| {n} | {c['peak_hz']:.3f} | {c['peak']:.1f} | {e['peak_hz']:.3f} | {e['peak']:.1f} |")
    lines += [
        "",
        "Peaks are the maxima of |H| in 4–20 Hz. The paper's curves for the optimal",
        "Kelvin–Voigt and three-element mounts and its 60.5 % / 59.3 % reductions belong to the",
        "absorber design and are not part of this report.",
        "",
        f"## Damped modes of `{default}` (original mounts)",
        "",
        "| f [Hz] | damped f [Hz] | ζ | dominant DOF |",
        "|---|---|---|---|",
    ]
    for m in summary["modes"]:
        lines.append(f"| {m['f_hz']:.3f} | {m['f_damped_hz']:.3f} | {m['zeta']:.3f} | {m['label']} |")
    lines.append("")
    return "\n".join(lines)
