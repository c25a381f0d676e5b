"""--fmu FILE: the tools run and rebuild only FMU files this project built; a file that is anything else
(a README, notes, another model's FMU) is a one-line error and stays as it was, whatever its age, and a
mistyped path never makes directories outside the current one."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from shipfmu.fmu.archive import FMUPathError, fmu_kind
from shipfmu.fmu.ensure import ensure_fmu
from shipfmu.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def old_file(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    os.utime(path, (0, 0))  # older than every module: a stale FMU would be rebuilt
    return path


def foreign_fmu(path: Path, name="Other", ident="Other") -> bytes:
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", f'<?xml version="1.0"?>\n<fmiModelDescription fmiVersion="2.0" '
                                           f'modelName="{name}" guid="x">\n  <CoSimulation modelIdentifier='
                                           f'"{ident}"/>\n</fmiModelDescription>\n')
    return path.read_bytes()


def not_ours(tmp_path):
    """(file, the start of what the error says) for files the tools must neither run nor overwrite."""
    zipped = tmp_path / "other.fmu"
    foreign = foreign_fmu(zipped)
    bare = tmp_path / "bare.zip"
    with zipfile.ZipFile(bare, "w") as z:
        z.writestr("readme.txt", "hello")
    return [(old_file(tmp_path / "README.md", b"# a readme\n"), "not an FMU (not a zip file)"),
            (old_file(zipped, foreign), "not an FMU of this project (modelName 'Other'"),
            (old_file(bare, bare.read_bytes()), "not an FMU (a zip file without modelDescription.xml)"),
            (old_file(tmp_path / "ship.fmu", b"not a zip"), "not an FMU (not a zip file)")]


def test_ensure_fmu_never_overwrites_a_file_that_is_not_our_fmu(tmp_path):
    for f, says in not_ours(tmp_path):
        before = f.read_bytes()
        with pytest.raises(FMUPathError) as e:
            ensure_fmu(f)
        assert str(e.value) == f"{f}: {says}" or str(e.value).startswith(f"{f}: {says}")
        assert f.read_bytes() == before and f.stat().st_mtime == 0


def test_only_a_stale_fmu_of_ours_is_rebuilt_and_a_fresh_one_is_left(fmu, tmp_path):
    f = old_file(tmp_path / "mine.fmu", fmu.read_bytes())
    said = []
    assert fmu_kind(f) == "python" and ensure_fmu(f, log=said.append) == f.resolve()
    assert f.stat().st_mtime > 0 and said == [f"built {f.resolve()}"]
    stamp = f.stat().st_mtime_ns
    assert ensure_fmu(f, log=said.append) == f.resolve() and f.stat().st_mtime_ns == stamp
    assert said[-1] == f"{f.resolve()} is up to date"


def test_a_missing_fmu_is_built_only_as_ship_fmu_and_only_under_the_current_directory(tmp_path, monkeypatch):
    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir()
    elsewhere.mkdir()
    monkeypatch.chdir(work)
    with pytest.raises(FMUPathError, match="no such file .only ship.fmu and ship-native.fmu are built"):
        ensure_fmu("dist/shp.fmu")
    far = elsewhere / "new" / "ship.fmu"  # outside the working directory: no directory is made
    with pytest.raises(FMUPathError, match="no directory .* to build it in"):
        ensure_fmu(far)
    assert not far.parent.exists()
    assert fmu_kind(elsewhere / "ship.fmu") == "python"  # an existing directory anywhere is fine
    assert ensure_fmu("dist/ship.fmu") == (work / "dist" / "ship.fmu").resolve()  # dist/ is made here
    assert fmu_kind("dist/ship.fmu") == "python"


@pytest.mark.parametrize("cmd", [["trial", "turning", "--no-progress"], ["report", "--no-progress", "-o", "{tmp}/r.md"],
                                 ["demo", "--plot", "{tmp}/t.png"]], ids=lambda c: c[0])
def test_commands_refuse_a_file_that_is_not_our_fmu_in_one_line(tmp_path, capsys, cmd):
    for f, says in not_ours(tmp_path):
        before = f.read_bytes()
        with pytest.raises(SystemExit) as e:
            main([c.format(tmp=tmp_path) for c in cmd] + ["--fmu", str(f)])
        assert e.value.code == 2
        line, = capsys.readouterr().err.strip().splitlines()
        assert line.startswith(f"shipfmu {cmd[0]}") and f": error: --fmu {f}: {says}" in line, line
        assert f.read_bytes() == before and f.stat().st_mtime == 0


def test_demo_makes_no_directory_outside_the_working_tree(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    far = Path("/nonexistent-shipfmu-test") / "x.fmu"
    for f in (far, far.with_name("ship.fmu")):
        with pytest.raises(SystemExit) as e:
            main(["demo", "--fmu", str(f), "--plot", str(tmp_path / "t.png")])
        assert e.value.code == 2 and not far.parent.exists()
        line, = capsys.readouterr().err.strip().splitlines()
        assert line.startswith(f"shipfmu demo: error: --fmu {f}: no such file"), line


@pytest.mark.parametrize("cmd", [["demo", "--plot", "t.png"], ["trial", "turning", "--no-progress"],
                                 ["report", "--no-progress", "-o", "r.md"], ["bench", "--afap", "--duration", "1"]],
                         ids=lambda c: c[0])
def test_a_missing_fmu_in_a_mistyped_directory_is_one_line_and_makes_nothing(tmp_path, capsys, monkeypatch, cmd):
    """`--fmu nosuch/ship.fmu` (nosuch/ under the current directory) made nosuch/ and built an FMU there; only
    dist/ is made (the default place), any other missing directory is a one-line error, exit 2."""
    monkeypatch.chdir(tmp_path)
    for f in ("nosuch/ship.fmu", "nosuch/deeper/ship-native.fmu"):
        try:
            rc = main(cmd + ["--fmu", f])
        except SystemExit as e:  # argparse's error (bench returns its status)
            rc = e.code
        assert rc == 2
        line, = capsys.readouterr().err.strip().splitlines()
        assert line.startswith(f"shipfmu {cmd[0]}") and f": error: --fmu {f}: no such file" in line, line
        assert list(tmp_path.iterdir()) == []


def test_demo_runs_a_fresh_fmu_as_it_is(fmu, tmp_path, capsys):
    """demo --fmu X follows the rule of the other tools: rebuilt when missing or stale, else used."""
    f = tmp_path / "mine.fmu"
    shutil.copyfile(fmu, f)
    stamp = f.stat().st_mtime_ns
    assert main(["demo", "--fmu", str(f), "--plot", str(tmp_path / "t.png")]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{f.resolve()} is up to date\n") and "tactical_diameter_180_m" in out
    assert f.stat().st_mtime_ns == stamp


def test_an_example_refuses_a_file_that_is_not_our_fmu_in_one_line(tmp_path):
    f = old_file(tmp_path / "old.txt", b"notes\n")
    r = subprocess.run([sys.executable, str(EXAMPLES / "turning_circle.py"), "--fmu", str(f), "--out",
                        str(tmp_path / "t.png")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and r.stderr.strip() == f"turning_circle.py: error: --fmu {f}: not an FMU (not a zip file)"
    assert f.read_bytes() == b"notes\n"
