"""Absorber theory: fixed points, closed forms, numerical H∞, limits, vehicle-level tuning."""

from dataclasses import replace

import numpy as np
import pytest

from carbody.coupling import KelvinVoigt, Suspension, ThreeElement, assemble, frequency_response
from carbody.coupling.absorber import theory as dva
from carbody.coupling.absorber import tuning as D

MUS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3)


def test_single_mode_response_matches_the_closed_form_modulus():
    """model.md §5: |H|² = (A² + 4ζ²λ²B²)/(C² + 4ζ²λ²E²) for the three-element absorber."""
    lam = np.linspace(0.3, 2.0, 57)
    mu, g, a, z = 0.12, 0.8, 1.1, 0.27
    A = a * g * (g**2 - lam**2)
    B = (1 + a) * g**2 - lam**2
    C = a * g * ((1 - lam**2) * (g**2 - lam**2) - mu * g**2 * lam**2)
    E = (1 - lam**2) * ((1 + a) * g**2 - lam**2) - mu * (1 + a) * g**2 * lam**2
    ref = np.sqrt((A**2 + 4 * z**2 * lam**2 * B**2) / (C**2 + 4 * z**2 * lam**2 * E**2))
    assert np.allclose(np.abs(dva.amplification(lam, mu, g, z, a)), ref, rtol=1e-12)
    assert np.allclose(dva.magnitude(lam, mu, g, z, a), ref, rtol=1e-12)


def test_magnitude_is_the_modulus_of_the_complex_response_for_every_absorber():
    """|X/X_st| in real arithmetic against the module docstring's complex form, Kelvin–Voigt
    (α = ∞) and three-element side by side in one array, at every damping from none to locked."""
    lam = np.linspace(0.05, 3.0, 301)[:, None]
    mu, g = 0.08, 0.9
    alpha = np.array([0.3, 1.0, 4.0, np.inf])
    for z in (0.0, 0.02, 0.2, 3.0):
        s = 2j * z * lam / g
        with np.errstate(invalid="ignore"):  # α = ∞ takes the first branch
            kappa = np.where(np.isinf(alpha), 1 + s, 1 + alpha * s / (alpha + s))
        ref = (g**2 * kappa - lam**2) / ((1 - lam**2) * (g**2 * kappa - lam**2) - mu * g**2 * kappa * lam**2)
        assert np.allclose(dva.magnitude(lam, mu, g, z, alpha), np.abs(ref), rtol=1e-12, atol=0)
        assert np.allclose(dva.amplification(lam, mu, g, z, alpha), ref, rtol=1e-12, atol=0)


def test_a_parabola_per_row_is_the_parabola_of_each_row():
    """Each row's vertex is exact for a parabola on a uniform grid, and the one the 1-D call gives."""
    from carbody.coupling.model.frf import parabola_vertex

    rng = np.random.default_rng(3)
    k = np.array([1, 4, 7, 2, 5])
    x = rng.uniform(-1, 1, (5, 1)) + 0.1 * np.arange(9)
    v = x[np.arange(5), k] + rng.uniform(-0.04, 0.04, 5)  # each vertex within half a step of x[k]
    h, a = rng.uniform(1, 2, 5), rng.uniform(0.5, 3, 5)
    y = h[:, None] - a[:, None] * (x - v[:, None]) ** 2
    vx, vy = parabola_vertex(x, y, k)
    np.testing.assert_allclose(vx, v, rtol=0, atol=1e-12)
    np.testing.assert_allclose(vy, h, rtol=1e-12)
    for r in range(5):
        assert (vx[r], vy[r]) == parabola_vertex(x[r], y[r], int(k[r]))


@pytest.mark.parametrize("mu", [0.02, 0.1, 0.25])
@pytest.mark.parametrize(("gamma", "alpha"), [(0.8, 1.2), (0.9, 0.5), (0.7, 2.5), (0.85, np.inf)])
def test_curves_for_all_dampings_cross_at_the_fixed_points(mu, gamma, alpha):
    lam, h = dva.fixed_points(mu, gamma, alpha)
    assert lam.size == (2 if np.isinf(alpha) else 3)
    for z in (0.05, 0.1, 0.3, 0.4, 1.0, 5.0):
        assert np.allclose(np.abs(dva.amplification(lam, mu, gamma, z, alpha)), h, rtol=1e-9)
    # and they are not damping-invariant elsewhere
    off = lam[0] * 1.05
    vals = [abs(dva.amplification(off, mu, gamma, z, alpha)) for z in (0.1, 0.4)]
    assert abs(vals[0] - vals[1]) > 1e-3 * vals[0]


@pytest.mark.parametrize("mu", MUS)
def test_three_element_tuning_makes_the_three_heights_equal(mu):
    g, a, height = dva.three_element_tuning(mu)
    lam, h = dva.fixed_points(mu, g, a)
    assert np.allclose(h, height, rtol=1e-9)
    r = np.sqrt(mu / (1 + mu))
    assert np.allclose(
        lam**2, [1 - np.sqrt(mu * (2 + mu)) / (1 + mu), 1 / (1 + mu), 1 + np.sqrt(mu * (2 + mu)) / (1 + mu)]
    )
    assert height == pytest.approx(1 / r)


def test_reference_values_of_the_three_element_fixed_point_design():
    """model.md §5 table (two independent scripts): γ, α, ζ (equal peaks), peak."""
    table = {
        0.02: (0.91821, 0.32566, 0.13559, 10.001),
        0.05: (0.86288, 0.55826, 0.20761, 6.249),
        0.10: (0.79686, 0.86332, 0.28164, 4.394),
        0.20: (0.70223, 1.37980, 0.37276, 3.126),
        0.30: (0.63222, 1.84900, 0.43221, 2.589),
    }
    for mu, (g, a, z, p) in table.items():
        d = dva.three_element_fixed_point(mu)
        assert (d.gamma, d.alpha, d.zeta) == pytest.approx((g, a, z), abs=6e-6)
        assert d.peak == pytest.approx(p, abs=6e-4)


@pytest.mark.parametrize("mu", MUS)
def test_equal_peaks_at_the_optimal_damping(mu):
    d = dva.three_element_fixed_point(mu)
    pk = dva.resonance_peaks(mu, d.gamma, d.zeta, d.alpha)
    assert len(pk) == 2
    assert pk[0][1] == pytest.approx(pk[1][1], rel=1e-9)
    # the resonant peaks sit above the invariant height (the fixed-point design is a quasi-optimum)
    assert d.peak > dva.three_element_tuning(mu)[2]


@pytest.mark.parametrize("mu", MUS)
def test_den_hartog_and_the_exact_kelvin_voigt_optimum(mu):
    dh = dva.den_hartog(mu)
    assert dh.gamma == pytest.approx(1 / (1 + mu))
    assert dh.zeta == pytest.approx(np.sqrt(3 * mu / (8 * (1 + mu))))
    _lam, h = dva.fixed_points(mu, dh.gamma)
    assert h[0] == pytest.approx(h[1], rel=1e-9)
    assert h[0] == pytest.approx(np.sqrt(1 + 2 / mu), rel=1e-9)  # Den Hartog's fixed-point height
    num = dva.kelvin_voigt_hinf(mu)
    exact = dva.kelvin_voigt_hinf_exact(mu)  # Nishihara & Asami, J. Vib. Acoust. 124 (2002) 576
    assert num.gamma == pytest.approx(exact.gamma, rel=1e-5)
    assert num.zeta == pytest.approx(exact.zeta, rel=1e-4)
    assert num.peak == pytest.approx(exact.peak, rel=1e-8)
    assert num.peak < dh.peak
    pk = dva.resonance_peaks(mu, num.gamma, num.zeta)
    assert pk[0][1] == pytest.approx(pk[1][1], rel=1e-6)


@pytest.fixture(scope="module")
def hinf_three_element():
    return {mu: dva.three_element_hinf(mu) for mu in MUS}


@pytest.mark.parametrize("mu", MUS)
def test_numerical_three_element_optimum_beats_closed_form_and_kelvin_voigt(mu, hinf_three_element):
    num = hinf_three_element[mu]
    fp = dva.three_element_fixed_point(mu)
    kv = dva.kelvin_voigt_hinf_exact(mu)
    assert num.peak < fp.peak
    assert num.peak < kv.peak
    pk = dva.resonance_peaks(mu, num.gamma, num.zeta, num.alpha)
    assert pk[0][1] == pytest.approx(pk[1][1], rel=1e-5)  # a minimax optimum has equal peaks
    assert abs(dva.peak(mu, num.gamma * 1.01, num.zeta, num.alpha)) > num.peak


def test_series_stiffness_to_infinity_recovers_kelvin_voigt():
    mu, g, z = 0.1, 0.9, 0.18
    lam = np.linspace(0.5, 1.6, 301)
    kv = dva.amplification(lam, mu, g, z)
    te = dva.amplification(lam, mu, g, z, 1e9)
    assert np.allclose(te, kv, rtol=1e-7)
    assert dva.peak(mu, g, z, 1e9) == pytest.approx(dva.peak(mu, g, z), rel=1e-7)
    lam_kv, _h_kv = dva.fixed_points(mu, g)
    lam_te, _h_te = dva.fixed_points(mu, g, 1e9)
    assert np.allclose(lam_te[[0, 1]], lam_kv, rtol=1e-6)  # R runs off to infinity


def test_design_formula_reproduces_the_reference_table3():
    """model.md §8 (eq. 64, ω_b = 2π·10.3 rad/s, 3000 kg on 4 mounts, μ_e = 0.2029)."""
    w = 2 * np.pi * 10.3
    kv = dva.den_hartog(0.2029).mount_values(3000, w, 4)
    assert kv["k_per_mount_n_per_m"] == pytest.approx(2.171e6, rel=1e-3)
    assert kv["c_per_mount_ns_per_m"] == pytest.approx(20.30e3, rel=1e-3)
    te = dva.three_element_fixed_point(0.2029).mount_values(3000, w, 4)
    assert te["k_per_mount_n_per_m"] == pytest.approx(1.539e6, rel=1e-3)
    assert te["kb_per_mount_n_per_m"] == pytest.approx(2.145e6, rel=1e-3)
    assert te["c_per_mount_ns_per_m"] == pytest.approx(25.47e3, rel=1e-3)


def test_mass_ratio_of_the_paper_vehicle_and_off_centre_mounts(set_a):
    v = set_a.vehicle
    mr = D.mass_ratio(v, "equipment")
    assert mr.phi**2 == pytest.approx(1.4778, rel=1e-4)
    assert mr.mu_e == pytest.approx(0.2029, rel=1e-3)
    assert mr.mu_refined == pytest.approx(0.1784, rel=1e-3)
    unit = v.equipment[0]
    off = v.with_equipment(replace(unit, xi=6.0))
    assert D.mass_ratio(off, "equipment").mu_e < 0.5 * mr.mu_e


def test_vehicle_designs_lower_the_300kmh_equipment_peak(set_a):
    v = set_a.vehicle
    obj = D.PeakObjective(v, "equipment", speeds_m_s=(300 / 3.6,))
    original = obj(v.equipment[0].mount)
    for kind in D.KINDS:
        mount, _design, _ = D.design_mount(v, "equipment", kind, refined=True)
        assert obj(mount) < 0.8 * original
        tuned = D.tune_vehicle(obj, kind)
        # the reported optimum is the objective's value at the returned mount, and lower than
        # every closed-form design of either kind
        assert obj(tuned.mount) == pytest.approx(tuned.peak, rel=1e-9)
        for k in D.KINDS:
            for refined in (False, True):
                assert tuned.peak < obj(D.design_mount(v, "equipment", k, refined=refined)[0])
        assert tuned.n_evaluations > 10


def test_vehicle_tuning_in_the_single_mode_limit_recovers_the_single_mode_optimum(set_a):
    """Carbody rigid motion frozen, a vanishing undamped secondary, a rigid undamped primary
    and no structural damping: the equipment acts on one undamped bending mode under a
    frequency-independent modal force, which is the single-mode problem; the vehicle-level
    displacement optimum must then be the single-mode H∞ optimum."""
    v = set_a.vehicle
    body = replace(v.carbody, mass=1e12, pitch_inertia=1e14, modes=v.carbody.modes.with_damping(0.0))
    v = replace(
        v, carbody=body, secondary=Suspension(1e3, 0.0, "secondary"), primary=Suspension(1e10, 0.0, "primary")
    )
    mr = D.mass_ratio(v, "equipment")
    m = v.equipment[0].mass
    obj = D.PeakObjective(v, "equipment", quantity="displacement", df_hz=0.005)
    for kind, ref in (
        ("kelvin_voigt", dva.kelvin_voigt_hinf_exact(mr.mu_e)),
        ("three_element", dva.three_element_hinf(mr.mu_e)),
    ):
        t = D.tune_vehicle(obj, kind)
        wa = np.sqrt(t.mount.k / m)
        assert wa / mr.omega_r == pytest.approx(ref.gamma, rel=3e-3)
        assert t.mount.c / (2 * m * wa) == pytest.approx(ref.zeta, rel=1e-2)
        if kind == "three_element":
            assert t.mount.kb / t.mount.k == pytest.approx(ref.alpha, rel=1e-2)


def test_three_element_vehicle_peak_vs_series_stiffness_falls_then_rises(set_a):
    """Fig. 5: with k and c of the closed-form design, the carbody peak first falls with k_b
    (the damper starts to work), then rises toward the Kelvin–Voigt value."""
    v = set_a.vehicle
    mount, _, _ = D.design_mount(v, "equipment", "three_element")
    obj = D.PeakObjective(v, "equipment", speeds_m_s=(300 / 3.6,))
    kbs = mount.k * np.geomspace(0.05, 100, 25)
    peaks = np.array([obj(ThreeElement(mount.k, mount.c, kb)) for kb in kbs])
    i = int(np.argmin(peaks))
    assert 0 < i < len(kbs) - 1
    assert peaks[0] > 1.2 * peaks[i] and peaks[-1] > 1.02 * peaks[i]
    kv = obj(KelvinVoigt(mount.k, mount.c))
    assert peaks[-1] == pytest.approx(kv, rel=0.02)


def test_bad_design_input():
    with pytest.raises(ValueError, match="mass ratio"):
        dva.den_hartog(-0.1)
    with pytest.raises(ValueError, match="outside the absorber range"):
        dva.three_element_fixed_point(1.5)
    with pytest.raises(ValueError, match="kind"):
        D.single_mode_design(0.1, "hydraulic", "hinf")


def test_design_mounts_change_the_vehicle(set_a):
    v = set_a.vehicle
    mount, design, _mr = D.design_mount(v, "equipment", "three_element", "hinf")
    m = assemble(v.with_mount(mount))
    f = np.linspace(5, 15, 2000)
    frf, original = frequency_response(m, f), frequency_response(assemble(v), f)
    assert "equipment damper node" in m.dofs
    # the designed absorber lowers both in-phase peaks of the fitted original mount by a third or more
    for out in ("carbody_centre", "equipment"):
        assert frf.peak(out).value < 0.75 * original.peak(out).value
    assert isinstance(mount, ThreeElement) and mount.kb / mount.k == pytest.approx(design.alpha)


def test_an_equipment_too_light_to_be_an_absorber_is_refused_plainly(set_a):
    from dataclasses import replace

    from carbody.coupling.absorber.tuning import design_mount

    v = set_a.vehicle
    unit = v.equipment[0]
    light = v.with_equipment(replace(unit, mass=1e-3))
    with pytest.raises(
        ValueError,
        match=r"equipment 'equipment' \(0.001 kg at ξ = 0 m\) is too light .* mass ratio is 6.76e-08",
    ):
        design_mount(light, unit.name, "three_element")
    with pytest.raises(ValueError) as light_at_centre:
        design_mount(light, unit.name, "kelvin_voigt")
    assert "node" not in str(light_at_centre.value)  # the mode moves at the centre: the unit is light
    # the whole unit at a node of the bending mode (ξ = -6.896 m, φ about 2e-5 there): refused,
    # and the message says where the trouble is
    with pytest.raises(ValueError, match=r"3000 kg at ξ = -6.896 m.*φ = 2e-05 .*near one of its nodes"):
        design_mount(v.with_equipment(replace(unit, xi=-6.896)), unit.name, "kelvin_voigt")
    design_mount(
        v.with_equipment(replace(unit, mass=5.0)), unit.name, "three_element"
    )  # 5 kg: a mass ratio of 3e-4, designed


def test_the_hinf_table_is_kept_between_runs_and_a_damaged_entry_is_computed_again(tmp_path, monkeypatch):
    from carbody.analyses import absorber_tables as T

    monkeypatch.setenv("CARBODY_CACHE_DIR", str(tmp_path))
    mus = (0.05, 0.1)
    fresh = T.hinf_table(mus, cache=False)
    first = T.hinf_table(mus)  # computed on two processes, then kept
    assert first == fresh
    (entry,) = (tmp_path / "theory").glob("hinf_table_*.json")
    calls = []
    monkeypatch.setattr(T, "_numerical_optima", lambda *a, **k: calls.append(a) or ([], []))
    assert T.hinf_table(mus) == fresh and not calls  # from the file, nothing computed
    entry.write_text(entry.read_text()[:50])
    monkeypatch.undo()
    monkeypatch.setenv("CARBODY_CACHE_DIR", str(tmp_path))
    with pytest.warns(UserWarning, match="unreadable"):
        assert T.hinf_table(mus) == fresh
    assert T.hinf_table((0.05,)) == fresh[:1]  # other μ values: another entry
    assert len(list((tmp_path / "theory").glob("hinf_table_*.json"))) == 2


def test_the_hinf_designs_at_one_mass_ratio_are_the_optimisers_and_kept_between_runs(tmp_path, monkeypatch):
    """The two numerical H∞ designs at one μ_e equal the optimisers' own results, field by field
    (method and μ included), and a second run reads them from the cache without optimising."""
    from carbody.analyses import absorber_tables as T
    from carbody.coupling.absorber import theory as dva

    monkeypatch.setenv("CARBODY_CACHE_DIR", str(tmp_path))
    mu = 0.0734
    first = T.hinf_designs(mu)
    assert first == {
        "kelvin_voigt_hinf": dva.kelvin_voigt_hinf(mu),
        "three_element_hinf": dva.three_element_hinf(mu),
    }
    assert np.isinf(first["kelvin_voigt_hinf"].alpha) and first["three_element_hinf"].kind == "three_element"
    monkeypatch.setattr(T, "_numerical_optima", lambda *a, **k: pytest.fail("optimised again"))
    assert T.hinf_designs(mu) == first
    monkeypatch.undo()
    monkeypatch.setenv("CARBODY_CACHE_DIR", str(tmp_path))
    (entry,) = [p for p in (tmp_path / "theory").glob("hinf_table_*.json")]
    entry.write_text(entry.read_text().replace('"three_element_hinf"', '"three_element_other"'))
    with pytest.warns(UserWarning, match="not whole"):  # valid JSON, a design missing: computed again
        assert T.hinf_designs(mu) == first
    assert (
        dva.Design.from_dict("x", 0.1, first["three_element_hinf"].to_dict()).alpha
        == first["three_element_hinf"].alpha
    )


def test_the_position_sweep_moves_a_unit_to_the_stations_of_a_basis_known_only_there(set_a):
    from carbody.analyses.absorber_tables import position_sweep

    v = set_a.vehicle
    eq = v.equipment[0].name
    with_slopes = position_sweep(v, eq)
    assert [r["xi_m"] for r in with_slopes] == [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
    # a shell's or a modal file's basis: values at its stations only (coarse ones here)
    basis = v.carbody.modes
    grid = np.linspace(-basis.length / 2, basis.length / 2, 10)  # 2.78 m apart
    stations = np.unique(np.concatenate([grid, list(basis.points.values())]))
    coarse = replace(basis, xi=stations, shapes=basis.at(stations), slopes=None, point_values={})
    v_coarse = replace(v, carbody=replace(v.carbody, modes=coarse))
    rows = position_sweep(v_coarse, eq)
    used = [r["xi_m"] for r in rows]
    assert len(used) == len(set(used)) and set(used) <= set(stations.tolist())
    assert used[:3] == pytest.approx([0.0, grid[5], grid[6]])  # the stations nearest to 0, 2 and 4 m
    for r in rows:  # each row is the unit at the station it names
        phi = coarse.scaled_to_modal_mass(v.carbody.mass).at([r["xi_m"]])[0, 0]
        assert r["phi"] == pytest.approx(phi, rel=1e-12)


def test_the_hinf_search_evaluates_each_point_once(monkeypatch):
    """SLSQP asks both peak constraints, and their finite differences, at the same points: each
    point's peaks are computed once in the search (and once more for the design found)."""
    start = dva.three_element_fixed_point(0.1)
    asked = []
    real = dva.resonance_peaks

    def spy(mu, gamma, zeta, alpha=np.inf):
        asked.append((gamma, zeta, alpha))
        return real(mu, gamma, zeta, alpha)

    monkeypatch.setattr(dva, "resonance_peaks", spy)
    monkeypatch.setattr(dva, "three_element_fixed_point", lambda mu: start)
    d = dva.three_element_hinf(0.1, starts=1)
    assert len(asked) > 50 and len(set(asked)) == len(asked) - 1
    assert asked[-1] == (d.gamma, d.zeta, d.alpha) and d.peak <= start.peak
