"""Absorber design: the full H∞ table and a full-vehicle tuning.

Targets: H∞ table (6 mass ratios × 2 mount types) under 10 s; vehicle tuning under 30 s.
Alternatives measured in the same run: a peak by a dense λ grid of equal accuracy instead of
grid + zoom, and by the same grid on the complex response's modulus instead of the real form; the vehicle objective through batched direct solves instead of the modal form.
"""

from __future__ import annotations

import time

import numpy as np

from carbody import load_vehicle
from carbody.analyses.absorber_tables import HINF_MUS, TUNING_BAND
from carbody.coupling.absorber import theory as dva
from carbody.coupling.absorber import tuning as D
from carbody.coupling.model.frf import input_vector, output_rows, wheelset_response

from ._timing import best_time


def _dense_peak(mu, g, z, a, n=200_001):
    lam = np.linspace(0.2, 3.0, n)
    return float(np.abs(dva.amplification(lam, mu, g, z, a)).max())


def run() -> dict:
    t0 = time.perf_counter()
    for mu in HINF_MUS:
        dva.kelvin_voigt_hinf(mu)
        dva.three_element_hinf(mu)
    t_table = time.perf_counter() - t0

    d = dva.three_element_fixed_point(0.2)
    t_zoom = best_time(lambda: dva.peak(0.2, d.gamma, d.zeta, d.alpha), repeat=20)
    t_dense = best_time(lambda: _dense_peak(0.2, d.gamma, d.zeta, d.alpha), repeat=5)
    err = abs(_dense_peak(0.2, d.gamma, d.zeta, d.alpha) - dva.peak(0.2, d.gamma, d.zeta, d.alpha))
    # the same grid and zoom on the modulus of the complex response (the obvious way)
    real_form = dva.magnitude
    dva.magnitude = lambda *args: np.abs(dva.amplification(*args))
    try:
        t_complex = best_time(lambda: dva.peak(0.2, d.gamma, d.zeta, d.alpha), repeat=20)
    finally:
        dva.magnitude = real_form

    v = load_vehicle("paper_set_a").vehicle
    f_r = D.mass_ratio(v, "equipment").omega_r / (2 * np.pi)
    obj = D.PeakObjective(v, "equipment", speeds_m_s=(300 / 3.6,), band_hz=tuple(TUNING_BAND * f_r))
    tunings = {}
    for kind in D.KINDS:
        t0 = time.perf_counter()
        t = D.tune_vehicle(obj, kind)
        tunings[kind] = {
            "seconds": time.perf_counter() - t0,
            "evaluations": t.n_evaluations,
            "start_peak": t.start_peak,
            "peak": t.peak,
        }
    mount = v.equipment[0].mount
    t_eval = best_time(lambda: obj(mount), repeat=10)

    def direct_eval():
        from carbody.coupling import assemble

        m = assemble(v)
        _, rows = output_rows(m, obj.points, False)
        H = wheelset_response(m, obj.f_hz, rows, method="direct")
        return np.abs(np.einsum("ofk,fk->of", H, input_vector(m, 2 * np.pi * obj.f_hz, 300 / 3.6))).max()

    t_direct = best_time(direct_eval, repeat=5)
    return {
        "hinf_table": {
            "seconds": t_table,
            "designs": 2 * len(HINF_MUS),
            "target": "< 10 s",
            "met": bool(t_table < 10),
        },
        "peak_evaluation": {
            "zoom_s": t_zoom,
            "dense_grid_s": t_dense,
            "ratio_dense_over_zoom": t_dense / t_zoom,
            "abs_diff": err,
            "complex_modulus_s": t_complex,
            "ratio_complex_over_real": t_complex / t_zoom,
        },
        "vehicle_tuning": {
            **tunings,
            "objective_modal_s": t_eval,
            "objective_direct_s": t_direct,
            "ratio_direct_over_modal": t_direct / t_eval,
            "target": "< 30 s each",
            "met": bool(all(t["seconds"] < 30 for t in tunings.values())),
        },
    }


def report(r: dict) -> str:
    h, p, t = r["hinf_table"], r["peak_evaluation"], r["vehicle_tuning"]
    lines = [
        f"H∞ table ({h['designs']} designs): {h['seconds']:.2f} s (target < 10 s, met: {h['met']})",
        f"single-mode peak: grid+zoom {1e6 * p['zoom_s']:.0f} µs vs dense 200k grid {1e3 * p['dense_grid_s']:.1f} ms "
        f"({p['ratio_dense_over_zoom']:.0f}x), |difference| {p['abs_diff']:.1e}; with the complex "
        f"modulus {1e6 * p['complex_modulus_s']:.0f} µs ({p['ratio_complex_over_real']:.2f}x)",
    ]
    for kind in D.KINDS:
        k = t[kind]
        lines.append(
            f"vehicle tuning {kind}: {k['seconds']:.2f} s, {k['evaluations']} evaluations, "
            f"peak {k['start_peak']:.1f} -> {k['peak']:.1f} (m/s²)/m (target < 30 s, met: {t['met']})"
        )
    lines.append(
        f"vehicle objective: modal {1e3 * t['objective_modal_s']:.2f} ms vs batched direct solve "
        f"{1e3 * t['objective_direct_s']:.2f} ms ({t['ratio_direct_over_modal']:.1f}x)"
    )
    return "\n".join(lines)
