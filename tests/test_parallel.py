"""Work a command splits over two processes gives what one process gives; CARBODY_PARALLEL=0
keeps it in one."""

import os
import sys

import numpy as np
import pytest

from carbody.reports.output import write_figures


def _draws(pids):
    def draw(k):
        def write(path):
            pids.append(os.getpid())
            with open(path, "w") as fh:
                fh.write(f"figure {k} drawn by {os.getpid()}\n" if k < 0 else f"figure {k}\n")

        return write

    return {f"f{k}.txt": draw(k) for k in range(6)}


@pytest.mark.skipif(
    sys.platform != "linux" or (os.cpu_count() or 1) < 2, reason="forked workers: Linux, 2 cores"
)
def test_figures_drawn_on_two_processes_are_the_figures_drawn_here(tmp_path, monkeypatch):
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir(), there.mkdir()
    monkeypatch.setenv("CARBODY_PARALLEL", "0")
    pids = []
    assert write_figures(here, _draws(pids)) == [f"f{k}.txt" for k in range(6)]
    assert set(pids) == {os.getpid()}  # drawn in this process
    monkeypatch.setenv("CARBODY_PARALLEL", "1")
    assert write_figures(there, _draws([])) == [f"f{k}.txt" for k in range(6)]
    for k in range(6):
        assert (here / f"f{k}.txt").read_text() == (there / f"f{k}.txt").read_text()
    assert not [p for p in there.iterdir() if p.name.startswith(".")]  # no temporary file left


def test_a_figure_that_fails_in_a_worker_fails_the_write(tmp_path):
    def broken(path):
        raise RuntimeError("cannot draw")

    draws = {**_draws([]), "bad.png": broken}
    with pytest.raises(RuntimeError, match="cannot draw"):
        write_figures(tmp_path, draws)
    assert not (tmp_path / "bad.png").exists()


@pytest.mark.skipif(
    sys.platform != "linux" or (os.cpu_count() or 1) < 2, reason="forked workers: Linux, 2 cores"
)
def test_the_error_estimate_computed_beside_the_solve_is_the_one_computed_after_it(monkeypatch):
    from importlib import resources

    from carbody.build.carbody_models import carbody_modes
    from carbody.build.vehicle_file import read_vehicle_file

    path, spec = read_vehicle_file(resources.files("carbody") / "vehicles" / "shell_with_openings.toml")
    out = {}
    for parallel in ("0", "1"):
        monkeypatch.setenv("CARBODY_PARALLEL", parallel)
        basis, info = carbody_modes(spec, path, mesh_size=0.625)
        assert info["estimate_beside_solve"] is (parallel == "1")
        out[parallel] = basis.source["discretisation"]["modes"]
    for label, serial in out["0"].items():
        beside = out["1"][label]
        assert beside["rel_error"] == pytest.approx(serial["rel_error"], rel=1e-8, abs=1e-12)
        assert beside["f_hz"] == pytest.approx(serial["f_hz"], rel=1e-10)


@pytest.mark.skipif(
    sys.platform != "linux" or (os.cpu_count() or 1) < 2, reason="forked workers: Linux, 2 cores"
)
def test_coarser_levels_that_fail_beside_the_solve_are_computed_after_it(monkeypatch):
    from carbody.build import discretisation as d
    from carbody.build.carbody_models import shell_carbody
    from carbody.build.description import CarbodyDescription, SectionDescription

    parent, real = os.getpid(), d.coarse_levels

    def flaky(*args, **kwargs):
        if os.getpid() != parent:
            raise MemoryError("no memory left in the forked process")
        return real(*args, **kwargs)

    monkeypatch.setattr(d, "coarse_levels", flaky)
    body = CarbodyDescription(
        length_m=24.5,
        mass_kg=32000.0,
        bending_stiffness_n_m2=2.2e9,
        section=SectionDescription(shape="box", width_m=3.0, height_m=3.5, wall_thickness_m=0.1),
    )
    levels = d.CoarseLevels(shell_carbody(body), 0.625, True, 6)
    assert levels.parallel
    got = levels.result()
    expected = real(shell_carbody(body), 0.625, True, 6)
    assert [n for n, _ in got] == [n for n, _ in expected]
    for (_, a), (_, b) in zip(got, expected, strict=True):
        np.testing.assert_allclose(a.f_hz, b.f_hz, rtol=1e-10)
