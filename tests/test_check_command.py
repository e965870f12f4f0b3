"""`carbody check` refuses what the commands refuse without solving, and names what it cannot check."""

import re

import pytest

from carbody.build.vehicle_file import resolve
from carbody.cli import main


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_check_refuses_a_shell_mesh_the_commands_refuse(tmp_path, capsys):
    text = re.sub(
        r"^mesh_size_m = [\d.]+ ",
        "mesh_size_m = 0.01 ",
        resolve("shell_with_openings").read_text(),
        flags=re.M,
    )
    (tmp_path / "v.toml").write_text(text)
    code, _, err = _run(capsys, "check", str(tmp_path / "v.toml"))
    assert code == 2 and "the finest mesh that fits" in err
    code, _, err2 = _run(capsys, "modes", str(tmp_path / "v.toml"), "--out", str(tmp_path / "m"))
    assert code == 2 and "the finest mesh that fits" in err2


def test_check_reads_the_modal_file_a_vehicle_names(tmp_path, capsys):
    text = resolve("paper_set_a").read_text().replace('source = "eb"', 'source = "file"')
    text = text.replace("n_elements = 32", 'path = "modes.npz"')
    (tmp_path / "v.toml").write_text(text)
    (tmp_path / "modes.npz").write_bytes(b"PK\x03\x04 damaged")
    code, _, err = _run(capsys, "check", str(tmp_path / "v.toml"))
    assert code == 2 and "modes.npz" in err and "damaged" in err
    assert _run(capsys, "ride", str(tmp_path / "v.toml"), "--out", str(tmp_path / "r"))[0] == 2


def test_check_names_what_it_cannot_check(capsys):
    code, out, _ = _run(capsys, "check", "shell_with_openings")
    assert code == 0 and "shell mesh: about" in out
    not_checked = [line for line in out.splitlines() if "not checked here:" in line]
    assert len(not_checked) >= 4 and any("VERT-BEND-1" in line for line in not_checked)


def test_check_lists_the_environment_as_the_commands_read_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("CARBODY_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("CARBODY_MEMORY_GB", "3.5")
    monkeypatch.setenv("CARBODY_PARALLEL", "0")
    monkeypatch.delenv("CARBODY_REPRODUCIBLE", raising=False)
    code, out, _ = _run(capsys, "check", "paper_set_a")
    assert code == 0
    assert f"environment: CARBODY_CACHE_DIR = {tmp_path / 'cache'}\n" in out
    assert "environment: CARBODY_MEMORY_GB = 3.5 GiB\n" in out
    assert "environment: CARBODY_PARALLEL = one process\n" in out
    assert "environment: CARBODY_REPRODUCIBLE = off (default)" in out


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("CARBODY_PARALLEL", "yes", "CARBODY_PARALLEL = 'yes': give 1"),
        ("CARBODY_MEMORY_GB", "-2", "CARBODY_MEMORY_GB = '-2': give a positive number of GiB"),
        ("CARBODY_REPRODUCIBLE", "true", "CARBODY_REPRODUCIBLE = 'true': give 1"),
    ],
)
def test_check_refuses_a_setting_the_commands_refuse(monkeypatch, capsys, name, value, message):
    monkeypatch.setenv(name, value)
    code, _, err = _run(capsys, "check", "paper_set_a")
    assert code == 2 and message in err


def test_a_misspelt_variable_is_named_with_the_nearest_setting(monkeypatch, capsys):
    monkeypatch.setenv("CARBODY_MEMORY", "4")
    monkeypatch.setenv("CARBODY_XYZ", "1")
    code, _, err = _run(capsys, "check", "paper_set_a")
    assert code == 0
    assert "warning: CARBODY_MEMORY is not a carbody setting (did you mean CARBODY_MEMORY_GB?)" in err
    assert "warning: CARBODY_XYZ is not a carbody setting (carbody reads CARBODY_CACHE_DIR," in err
