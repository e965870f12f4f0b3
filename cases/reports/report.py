"""Markdown reports beside the stated numbers of the paper."""

from __future__ import annotations

from carbody.reports.text import number

FIG2_ROWS = (
    ("bounce_hz", "bounce peak, no equipment"),
    ("bending_bare_hz", "first bending, no equipment"),
    ("bending_rigid_hz", "first bending, rigid equipment at the centre"),
    ("elastic_lower_hz", "elastic equipment, lower (in-phase) peak"),
    ("elastic_upper_hz", "elastic equipment, upper (anti-phase) peak"),
)


def worse_note(outputs) -> str:
    """' (WORSE than the original: ...)' for a design that raises those peaks, else ''."""
    return (
        f" (**worse** than the original: {', '.join(o.replace('_', ' ') for o in outputs)})"
        if outputs
        else ""
    )


def _rel(a, b):
    return f"{100 * (a - b) / b:+.3f} %"


def fig2_table(by_case: dict, stated: dict, notes: dict) -> list[str]:
    """The lines of the Fig. 2 table: each case's peak frequencies beside the paper's, "not
    shown" where a case's FRFs have no such peak, and then the notes that say why.

    Parameters
    ----------
    by_case : dict
        ``{case: {key of FIG2_ROWS: frequency [Hz] or None}}``.
    stated : dict
        The paper's stated frequencies [Hz] by key (missing keys: not stated).
    notes : dict
        ``{case: [sentence, ...]}`` for the cases with a peak not shown.

    Examples
    --------
    >>> lines = fig2_table({"a": dict.fromkeys(("bounce_hz", "bending_bare_hz", "bending_rigid_hz",
    ...     "elastic_lower_hz", "elastic_upper_hz"), 1.0)}, {"bounce_hz": 1.3}, {})
    >>> lines[2]
    '| bounce peak, no equipment | 1.3 | 1.000 (-23.077 %) |'
    """
    names = list(by_case)
    lines = [
        "| quantity | paper [Hz] | " + " | ".join(f"{n} [Hz] (diff.)" for n in names) + " |",
        "|---|---|" + "---|" * len(names),
    ]
    for key, text in FIG2_ROWS:
        ref = stated.get(key)
        cells = []
        for n in names:
            val = by_case[n][key]
            if val is None:
                cells.append("not shown")
            else:
                cells.append(f"{val:.3f} ({_rel(val, ref)})" if ref else f"{val:.3f}")
        lines.append(f"| {text} | {ref if ref is not None else '–'} | " + " | ".join(cells) + " |")
    for n, why in notes.items():
        lines += ["", f"Not shown by `{n}`: " + "; ".join(why) + "."]
    return lines


def paper_report(summary, cases: dict) -> str:
    """The reproduction report (figures are referenced by file name)."""
    default = summary.case
    names = list(summary.fig2_by_case)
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
        *fig2_table(summary.fig2_by_case, summary.paper_stated, summary.fig2_notes),
    ]
    filt = summary.filter_at_speed_hz
    v = summary.speed_kmh
    lines += [
        "",
        "**Agreement by construction.** These five frequencies are the fitting targets of the shipped",
        "parameter sets, not a check of the model: `carbody calibrate paper_set_a` (and `_b`) fits the",
        "parameters tagged [F] in the vehicle files (set A: carbody mass, bending stiffness EI,",
        "secondary stiffness, mount k and c; set B: equipment mass in place of the carbody mass) to",
        "them, from `cases/calibrations/`. What is not a fit: the 300 km/h minima at the geometric",
        "filter frequencies (Table 2 below), the absorber tables against the closed forms, the damped",
        "modes, the time domain against the PSD method, and the comparisons with independent",
        "implementations in the test suite.",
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
    minima = ", ".join(f"{f:.2f}" for f in summary.frf_at_speed_minima_hz)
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
    for n, p in summary.frf_at_speed.items():
        c, e = p["carbody_centre"], p["equipment"]
        lines.append(f"| {n} | {c['peak_hz']:.3f} | {c['peak']:.1f} | {e['peak_hz']:.3f} | {e['peak']:.1f} |")
    lines += [
        "",
        "Peaks are the maxima of |H| in 4–20 Hz with the original mounts; the figures add the",
        "closed-form optimal mounts of Table 3 for the default case.",
        "",
    ]
    lines += dva_section(summary)
    lines += rubber_section(summary)
    lines += ride_section(summary)
    lines += carbody_model_section(summary)
    lines += [
        f"## Damped modes of `{default}` (original mounts)",
        "",
        "| f [Hz] | damped f [Hz] | ζ | dominant DOF |",
        "|---|---|---|---|",
    ]
    for m in summary.modes:
        lines.append(f"| {m['f_hz']:.3f} | {m['f_damped_hz']:.3f} | {m['zeta']:.3f} | {m['label']} |")
    lines.append("")
    return "\n".join(lines)


SCHEME_TEXT = {
    "original": "original (vehicle file)",
    "kelvin_voigt": "Kelvin–Voigt, Den Hartog with μ_e (paper's method)",
    "three_element": "three-element, fixed points with μ_e (paper's method)",
    "kelvin_voigt_refined": "Kelvin–Voigt, Den Hartog with free–free μ'",
    "three_element_refined": "three-element, fixed points with free–free μ'",
    "kelvin_voigt_vehicle": "Kelvin–Voigt, tuned on the vehicle",
    "three_element_vehicle": "three-element, tuned on the vehicle",
}
PAPER_REDUCTION = {"kelvin_voigt": 60.5, "three_element": 59.3}  # [S] equipment FRF max at 300 km/h


def dva_section(summary) -> list[str]:
    """Absorber design: H∞ table, Table 3, Figs 4, 5, 7–11, 14."""
    d = summary.dva
    mr, t3 = d["mass_ratio"], d["table3"]
    lines = [
        "## Absorber design (Figs 4, 5, 7–11, 14; Table 3)",
        "",
        f"Definitions: {d['definitions']}.",
        "",
        f"Default case: φ at the mount = {mr['phi_at_mount']:.4f} (modal mass = carbody mass), "
        f"μ = {mr['mu']:.4f}, μ_e = {mr['mu_e']:.4f}, free–free μ' = {mr['mu_refined']:.4f}, "
        f"target mode {mr['target_mode_hz']:.3f} Hz.",
        "",
        "Mount position: the effective mass ratio falls with φ² off-centre:",
        "",
        "| ξ_e [m] | " + " | ".join(f"{r['xi_m']:g}" for r in d["position"]) + " |",
        "|---|" + "---|" * len(d["position"]),
        "| μ_e | " + " | ".join(f"{r['mu_e']:.4f}" for r in d["position"]) + " |",
        "",
        "### Single-mode optima (peak = max |X/X_st|, force on the undamped primary)",
        "",
        "| μ_e | KV Den Hartog γ / ζ / peak | KV H∞ γ / ζ / peak | 3E fixed point γ / α / ζ / peak | 3E H∞ γ / α / ζ / peak |",
        "|---|---|---|---|---|",
    ]
    for r in d["hinf_table"]:
        a, b = r["kelvin_voigt_den_hartog"], r["kelvin_voigt_hinf"]
        c, e = r["three_element_fixed_point"], r["three_element_hinf"]
        lines.append(
            f"| {r['mu_e']:g} | {a['gamma']:.4f} / {a['zeta']:.4f} / {a['peak']:.3f} "
            f"| {b['gamma']:.4f} / {b['zeta']:.4f} / {b['peak']:.3f} "
            f"| {c['gamma']:.4f} / {c['alpha']:.4f} / {c['zeta']:.4f} / {c['peak']:.3f} "
            f"| {e['gamma']:.4f} / {e['alpha']:.4f} / {e['zeta']:.4f} / {e['peak']:.3f} |"
        )
    lines += [
        "",
        "The numerical Kelvin–Voigt optimum is checked against the exact closed form of Nishihara &",
        "Asami (J. Vib. Acoust. 124, 2002, 576–582); the three-element fixed-point design follows",
        "Asami & Nishihara (J. Vib. Acoust. 124, 2002, 583–592) with ζ from equal resonance peaks",
        "(solved by root finding). The paper's own closed forms were lost with its equations.",
        "",
        f"### Table 3 — mounts for {t3['n_mounts']} mounts (per mount) and the {summary.speed_kmh:g} km/h FRF peaks",
        "",
        "The paper's Table 3 values were lost; these follow from eq. (64) with this case's data.",
        "",
        "| scheme | k [kN/m] | k_b [kN/m] | c [kN s/m] | carbody 4–20 Hz | carbody, bending band | equipment | equipment reduction | paper's reduction |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for key, text in SCHEME_TEXT.items():
        if key not in t3:
            continue
        s = t3[key]
        pk = s["peaks_at_speed"]
        red = s["reduction_pct"]["equipment"]
        paper = PAPER_REDUCTION.get(key)
        lines.append(
            f"| {text} | {number(s.get('k_per_mount_n_per_m'), '.1f', 1e3)} | {number(s.get('kb_per_mount_n_per_m'), '.1f', 1e3)} | {number(s.get('c_per_mount_ns_per_m'), '.2f', 1e3)} "
            f"| {pk['carbody_centre']['peak']:.1f} | {pk['carbody_centre_bending_band']['peak']:.1f} "
            f"| {pk['equipment']['peak']:.1f} | {red:.1f} % | {'–' if paper is None else f'{paper} %'} |"
        )
    lines += [
        "",
        "FRF peaks in (m/s²)/m. The bending band is 0.7–1.6 × the target-mode frequency; below it the",
        f"carbody peak at {summary.speed_kmh:g} km/h is the rigid-body/bogie hump near 5 Hz, which no absorber moves.",
        "The vehicle-tuned designs minimise the carbody-centre peak in that band only; they leave the",
        "equipment freer (see its column). The paper's reductions come from its SIMPACK model, not",
        "from this planar model.",
        "",
        "![Fig. 4](fig4.png)",
        "",
        "![Fig. 5](fig5.png)",
        "",
        "![Fig. 7](fig7.png)",
        "",
        "![Fig. 8](fig8.png)",
        "",
        "![Fig. 9](fig9.png)",
        "",
        "![Fig. 10](fig10.png)",
        "",
        "![Fig. 11](fig11.png)",
        "",
        "![Fig. 14](fig14.png)",
        "",
    ]
    return lines


def rubber_section(summary) -> list[str]:
    """The designs of Table 3 built in real rubber, beside a rubber-aware design."""
    r = summary.rubber
    if not r:
        return []
    c = r["compound"]
    lines = [
        "",
        "## The designs in real rubber",
        "",
        f"The shipped rubber compound (`{c['case']}`: fractional Zener, α = {c['alpha']:.3f}, τ = {1e3 * c['tau_s']:.3g} ms, "
        f"k∞/k0 = {c['kinf_total_n_per_m'] / c['k0_total_n_per_m']:.2f}; fitted to assumed data [A]). A mount is chosen by "
        "its static stiffness; at the absorber frequency the rubber is stiffer, so a design built that way is "
        "mistuned, and its damping is the compound's, not the design's ζ. The rubber-aware design sizes the same "
        f"compound for the least carbody-centre peak in the bending band ({summary.speed_kmh:g} km/h).",
        "",
        "| design | built as | γ | ζ (η/2 of the rubber) | FRF peak: carbody centre [(m/s²)/m] | bending band | equipment | "
        "ride RMS (FRA 5, 60 s): carbody centre [m/s²] | equipment [m/s²] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in r["rows"]:
        p = row["peaks"]
        zeta = f"{row['zeta']:.4f}" if "zeta" in row else "as designed"
        lines.append(
            f"| {row['scheme']} | {row['how']} | {row['gamma']:.4f} | {zeta} | {p['carbody_centre']['peak']:.1f} | "
            f"{p['carbody_centre_bending_band']['peak']:.1f} | {p['equipment']['peak']:.1f} | "
            f"{row['ride_rms_carbody_centre_m_s2']:.4f} | {row['ride_rms_equipment_m_s2']:.4f} |"
        )
    return [*lines, ""]


def ride_section(summary) -> list[str]:
    """Figs 16–17: RMS and Sperling over speed for the three mount schemes."""
    r = summary.ride
    st = r["settings"]
    lines = [
        "## Ride over speed (Figs 16–17)",
        "",
        f"Track: {r['track']} ({st['wavelength_band_m'][0]}–{st['wavelength_band_m'][1]} m), {st['duration_s']:g} s "
        f"records at 1/dt = {1 / st['dt_s']:.0f} Hz, seed {st['seed']}; {st['synthesis']}. Sperling: {st['sperling']}.",
        f"Time domain (exact first-order-hold discretisation) and PSD method agree to "
        f"{100 * r['method_agreement']:.2f} % in RMS. The class-5 spectrum is used far above the speeds",
        "that class allows, as in the paper, so the indices are pessimistic.",
        "",
        "![Fig. 16](fig16.png)",
        "",
        "![Fig. 17](fig17.png)",
        "",
        "| speed [km/h] | "
        + " | ".join(
            f"{s}: RMS carbody / equipment [m/s²], Wz carbody"
            for s in ("original", "kelvin_voigt", "three_element")
        )
        + " |",
        "|---|---|---|---|",
    ]
    for i, v in enumerate(r["speeds_kmh"]):
        cells = [
            f"{r[s]['rms_carbody_centre'][i]:.3f} / {r[s]['rms_equipment'][i]:.3f}, {r[s]['sperling_carbody_centre'][i]:.3f}"
            for s in ("original", "kelvin_voigt", "three_element")
        ]
        lines.append(f"| {v:.0f} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "The unweighted carbody RMS is dominated by the 1.2 Hz bounce, which no equipment absorber",
        "touches, so the schemes differ little there; their difference is in the 8–12 Hz band",
        "(Figs 12–13) and in the equipment's own motion.",
        "",
    ]
    return lines


MODEL_TEXT = {"euler_bernoulli": "Euler–Bernoulli beam", "timoshenko": "Timoshenko beam", "shell": "shell"}


def carbody_model_section(summary) -> list[str]:
    """The three carbody models side by side with their designed mounts, and the mode count."""
    cm, models = summary.carbody_model, summary.carbody_models
    speed = summary.speed_kmh
    lines = [
        "## Carbody model",
        "",
        f"The vehicle above ran on the `{cm['source']}` carbody ({cm['dofs']} DOFs, kept modes "
        + ", ".join(f"{lab} {f:.3f} Hz" for lab, f in zip(cm["labels"], cm["f_hz"], strict=True))
        + "). Below, the same vehicle on each FE model: φ at the mounts and μ_e come from the model in use",
        "(on the shell, the mean of the left and right mount points on the floor), and the closed-form",
        f"mounts (per mount) are designed on that model's own VERT-BEND-1. FRF peaks in 4–20 Hz at {speed:g} km/h,",
        "ride at the same speed on FRA class 5 (60 s).",
        *(f"The carbody in use: {note}" for note in cm.get("discretisation_notes") or []),
        "",
        "| model | VERT-BEND-1 [Hz] | φ at mounts | μ_e | scheme | k / k_b [kN/m] | c [kN s/m] | carbody peak [(m/s²)/m] at [Hz] | equipment peak at [Hz] | RMS carbody [m/s²] | Wz carbody | RMS equipment [m/s²] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, m in models.items():
        if m.get("refused"):
            lines.append(f"| {MODEL_TEXT.get(name, name)} | refused: {m['refused']} |" + " |" * 10)
            continue
        for scheme, p in m["frf_at_speed"].items():
            d = m["design"].get(scheme, {})
            k, kb, c = (
                d.get(f"{x}_per_mount_{u}")
                for x, u in (("k", "n_per_m"), ("kb", "n_per_m"), ("c", "ns_per_m"))
            )
            kk = "–" if k is None else f"{k / 1e3:.1f}" + ("" if kb is None else f" / {kb / 1e3:.1f}")
            q = m["ride_at_speed"][scheme]
            head = (
                f"| {MODEL_TEXT.get(name, name)} | {m['vert_bend_1_hz']:.4f} | {m['phi_mounts']:.4f} | {m['mu_e']:.4f}"
                if scheme == "original"
                else "| | | |"
            )
            worse = worse_note(m.get("worse_than_original", {}).get(scheme))
            lines.append(
                f"{head} | {scheme}{worse} | {kk} | {'–' if c is None else f'{c / 1e3:.2f}'} | "
                f"{p['carbody_centre']['peak']:.1f} at {p['carbody_centre']['peak_hz']:.2f} | "
                f"{p['equipment']['peak']:.1f} at {p['equipment']['peak_hz']:.2f} | "
                f"{q['rms_carbody_centre']:.4f} | {q['sperling_carbody_centre']:.3f} | {q['rms_equipment']:.4f} |"
            )
    for name, m in models.items():
        for note in m.get("discretisation_notes", []):
            lines += ["", f"{MODEL_TEXT.get(name, name)}: {note}"]
    lines += [
        "",
        "![Carbody models](carbody_models.png)",
        "",
        "### How many carbody modes does the ride need?",
        "",
        "The paper keeps the first vertical bending mode only. The same vehicle (original mounts) with",
        f"1, 2, … vertical modes kept, FRF peaks and ride at {speed:g} km/h:",
        "",
        "| model | modes kept | highest kept [Hz] | carbody peak [(m/s²)/m] at [Hz] | equipment peak at [Hz] | RMS carbody [m/s²] | Wz carbody | RMS equipment [m/s²] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for source, rows in summary.mode_count.items():
        for r in rows:
            if r.get("refused"):
                lines.append(f"| {source} | refused: {r['refused']} |" + " |" * 6)
                continue
            lines.append(
                f"| {source} | {r['n_modes']} | {r['highest_mode_hz']:.2f} | {r['carbody_centre_peak']:.1f} at {r['carbody_centre_peak_hz']:.2f} | "
                f"{r['equipment_peak']:.1f} at {r['equipment_peak_hz']:.2f} | {r['rms_carbody_centre']:.4f} | "
                f"{r['sperling_carbody_centre']:.3f} | {r['rms_equipment']:.4f} |"
            )
    for source, rows in summary.mode_count.items():
        if len(rows) > 1:
            first, last = rows[0], rows[-1]
            d = 100 * (first["rms_carbody_centre"] / last["rms_carbody_centre"] - 1)
            lines.append("")
            lines.append(
                f"{source}: one mode against {last['n_modes']} changes the carbody-centre RMS by {d:+.2f} % "
                f"and the equipment peak by {100 * (first['equipment_peak'] / last['equipment_peak'] - 1):+.2f} %; "
                "antisymmetric modes leave the centre and a centred unit untouched."
            )
    lines.append("")
    return lines
