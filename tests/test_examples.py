"""The examples are tests: each is imported, run and its numbers checked."""

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_modal_data_pipeline(tmp_path):
    r = _load("modal_data_pipeline").main(tmp_path)
    assert r["kept"][0] == pytest.approx(10.2917, rel=1e-5)
    # UFF keeps 6 significant digits: the file's vehicle is the beam's to about 1e-5
    assert r["file"]["equipment_peak"] == pytest.approx(r["beam"]["equipment_peak"], rel=1e-4)
    assert r["file"]["rms_carbody_centre"] == pytest.approx(r["beam"]["rms_carbody_centre"], rel=1e-4)


def test_mesh_refinement_converges_at_rate_four():
    r = _load("mesh_refinement").main()
    assert all(3.8 < rate < 4.2 for rate in r["rates"])


def test_eb_vs_fe_modes():
    r = _load("eb_vs_fe_modes").main()
    assert r["eb"]["f1_hz"] == pytest.approx(r["analytical"]["f1_hz"], rel=1e-6)
    assert r["eb"]["carbody_peak"] == pytest.approx(r["analytical"]["carbody_peak"], rel=1e-5)
    # shear (Timoshenko) and section distortion (shell) lower the bending frequency alike here
    assert r["shell"]["f1_hz"] == pytest.approx(r["timoshenko"]["f1_hz"], rel=0.01)
    assert r["timoshenko"]["f1_hz"] < 0.9 * r["eb"]["f1_hz"]
