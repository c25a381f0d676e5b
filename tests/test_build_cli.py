"""`shipfmu build` as a newcomer met it: a directory or a result file given as -o, the other kind of FMU at the path,
options that contradict each other, platforms skipped without a reason, a tool silent while it rebuilds the native
FMU. Each refusal is one line on stderr before anything compiles (the compilers are replaced by a failure here, so a
refusal that came too late fails the test), writes nothing and leaves no temporary file; each kind of FMU replaces
only an earlier FMU of its own kind (shipfmu.fmu.output, the rule of shipfmu.tools.files.check_output)."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from shipfmu.cli import main
from shipfmu.fmu import build as pybuild, native, native3, output
from shipfmu.fmu.modeldescription import render, stamp
from shipfmu.tools.files import OutputRefused

ROOT = Path(__file__).resolve().parent.parent
FLAGS = {"python": [], "native": ["--native", "--platform", "linux64"], "fmi3": ["--fmi3", "--platform", "linux64"]}


def fake_fmu(path: Path, kind: str) -> Path:
    """A zip holding only the modelDescription.xml the builder of `kind` writes (what the kind is told by)."""
    xml = {"python": render, "native": native.render_xml, "fmi3": native3.render_xml3}[kind]()
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", stamp(xml))
    return path


@pytest.fixture
def no_build(monkeypatch, tmp_path):
    """Every builder's first step fails the test: a refusal must come before it. Runs in tmp_path."""
    def boom(*a, **kw):
        raise AssertionError("the build started before the refusal")
    monkeypatch.setattr(native, "build_binaries", boom)
    monkeypatch.setattr(native3, "build_binaries3", boom)
    monkeypatch.setattr(pybuild, "render", boom)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def refused(capsys, argv, status=2) -> str:
    assert main(["build", *argv]) == status
    cap = capsys.readouterr()
    lines = cap.err.splitlines()
    assert cap.out == "" and len(lines) == 1 and "Traceback" not in cap.err, cap.err
    return lines[0]


def no_part_files(d: Path) -> None:
    assert not [p.name for p in d.rglob("*.part")], list(d.rglob("*"))


@pytest.mark.parametrize("kind", list(FLAGS))
def test_a_directory_as_output_is_refused_before_the_build(no_build, capsys, kind):
    (no_build / "out").mkdir()
    line = refused(capsys, [*FLAGS[kind], "-o", "out"])
    assert line.startswith("shipfmu build") and "-o out: is a directory" in line and ".fmu" in line
    assert list((no_build / "out").iterdir()) == []
    no_part_files(no_build)


@pytest.mark.parametrize("kind", list(FLAGS))
def test_a_result_file_is_never_replaced_by_an_fmu(no_build, capsys, kind):
    csv = no_build / "turn_fmi3.csv"
    csv.write_text("time,x\n0,0\n")
    line = refused(capsys, [*FLAGS[kind], "-o", str(csv)])
    assert f"-o {csv}: not an FMU's name (it must end in .fmu)" in line and "not a zip file" in line
    assert csv.read_text() == "time,x\n0,0\n"
    assert "must end in .fmu" in refused(capsys, [*FLAGS[kind], "-o", "new.csv"])  # a new one neither
    assert not (no_build / "new.csv").exists()


@pytest.mark.parametrize("what, content, says", [
    ("notes.fmu", b"my notes\n", "not an FMU (not a zip file)"),
    ("other.fmu", None, "an FMU of another kind"),
    ("empty.fmu", b"", "exists and is empty"),
])
def test_a_file_named_fmu_that_is_not_ours_is_refused(no_build, capsys, what, content, says):
    p = no_build / what
    if content is None:  # another model's FMU
        with zipfile.ZipFile(p, "w") as z:
            z.writestr("modelDescription.xml", '<fmiModelDescription fmiVersion="2.0" modelName="Other" '
                                               'generationTool="other"><CoSimulation modelIdentifier="Other"/>'
                                               '</fmiModelDescription>')
    else:
        p.write_bytes(content)
    before = p.read_bytes()
    for kind in FLAGS:
        assert says in refused(capsys, [*FLAGS[kind], "-o", what])
    assert p.read_bytes() == before


KIND_NAME = {"python": "the pythonfmu FMI 2.0 FMU", "native": "the native FMI 2.0 FMU",
             "fmi3": "the native FMI 3.0 FMU"}


@pytest.mark.parametrize("old", list(FLAGS))
@pytest.mark.parametrize("new", list(FLAGS))
def test_an_fmu_of_another_kind_is_never_replaced(no_build, capsys, old, new):
    """`shipfmu build --fmi3 -o dist/ship.fmu` replaced the FMI 2 FMU: each kind replaces only its own."""
    p = fake_fmu(no_build / f"{old}.fmu", old)
    before = p.read_bytes()
    if old == new:  # allowed: the check passes, and the (failing) build is what stops it here
        with pytest.raises(AssertionError, match="the build started"):
            main(["build", *FLAGS[new], "-o", p.name])
        output.check_fmu_output(p, new)
    else:
        line = refused(capsys, [*FLAGS[new], "-o", p.name])
        assert f"-o {p.name}: exists and is {KIND_NAME[old]}" in line and f"not {KIND_NAME[new]}" in line, line
    assert p.read_bytes() == before
    no_part_files(no_build)


BUILDERS = {"python": pybuild.build, "native": native.build_native, "fmi3": native3.build_fmi3}


@pytest.mark.parametrize("kind", list(BUILDERS))
def test_the_builders_refuse_what_is_no_fmu_of_ours_before_compiling(no_build, kind):
    """The builders (examples/osp/run_osp.py, ensure_native call them) refuse a directory, a CSV, another model's
    FMU by themselves; an example's Ship.fmu may be rebuilt as the other kind of ours (run_osp.py, then --native)."""
    (no_build / "d").mkdir()
    (no_build / "r.csv").write_text("t\n")
    (no_build / "notes.fmu").write_text("notes\n")
    for bad, says in (("d", "is a directory"), ("r.csv", "must end in .fmu"), ("notes.fmu", "not a zip file")):
        with pytest.raises(OutputRefused, match=re.escape(says)):
            BUILDERS[kind](no_build / bad)
    other = "fmi3" if kind == "python" else "python"
    p = fake_fmu(no_build / "Ship.fmu", other)
    with pytest.raises(AssertionError, match="the build started"):  # allowed: the build itself starts
        BUILDERS[kind](p)
    assert (no_build / "notes.fmu").read_text() == "notes\n" and (no_build / "r.csv").read_text() == "t\n"


def test_the_kind_is_told_by_the_content_not_the_name(tmp_path):
    assert output.fmu_kind_of(fake_fmu(tmp_path / "ship-native.fmu", "python")) == "python"
    assert output.fmu_kind_of(fake_fmu(tmp_path / "ship.fmu", "fmi3")) == "fmi3"
    assert output.fmu_kind_of(fake_fmu(tmp_path / "x.fmu", "native")) == "native"
    (tmp_path / "t.fmu").write_text("x")
    assert output.fmu_kind_of(tmp_path / "t.fmu") is None


def test_a_symbolic_link_and_a_file_as_directory_are_refused(no_build, capsys):
    fake_fmu(no_build / "real.fmu", "python")
    (no_build / "link.fmu").symlink_to("real.fmu")
    assert "is a symbolic link" in refused(capsys, ["-o", "link.fmu"])
    (no_build / "afile").write_text("x")
    assert "afile is not a directory" in refused(capsys, ["-o", "afile/ship.fmu"])


@pytest.mark.parametrize("argv, says, status", [
    (["--fmi3", "--native"], "--native and --fmi3 build different FMUs", 2),
    (["--native", "--fmi3", "-o", "x.fmu"], "pick one", 2),
    (["--platform", "linux64"], "--platform is for --native or --fmi3", 2),
    (["--native", "--platform", "x86_64-linux"], "the FMI 3 tuples are for --fmi3", 1),
    (["--fmi3", "--platform", "darwin64"], "not darwin64", 1),
])
def test_contradicting_options_are_refused(no_build, capsys, argv, says, status):
    assert says in refused(capsys, argv, status)
    assert list(no_build.iterdir()) == []


def test_a_failed_build_leaves_the_old_fmu_and_no_part_file(tmp_path, monkeypatch):
    """The archive is written beside the output and renamed at the end: a build failing while it writes (here the
    documentation, after the binaries) leaves the earlier FMU byte for byte and no temporary file."""
    def fail(*a, **kw):
        raise RuntimeError("disk full")
    monkeypatch.setattr(native, "build_binaries", lambda *a, **kw: {})
    monkeypatch.setattr(native3, "build_binaries3", lambda *a, **kw: {})
    monkeypatch.setattr(native, "documentation_html", fail)
    monkeypatch.setattr(native3, "documentation_html3", fail)
    monkeypatch.setattr(pybuild, "documentation_html", fail)
    for kind, builder in (("python", pybuild.build), ("native", native.build_native), ("fmi3", native3.build_fmi3)):
        p = fake_fmu(tmp_path / f"{kind}.fmu", kind)
        before = p.read_bytes()
        with pytest.raises(RuntimeError, match="disk full"):
            builder(p)
        assert p.read_bytes() == before, kind
        with pytest.raises(RuntimeError):
            builder(tmp_path / f"new-{kind}.fmu")
        assert not (tmp_path / f"new-{kind}.fmu").exists()
    assert sorted(q.name for q in tmp_path.iterdir()) == ["fmi3.fmu", "native.fmu", "python.fmu"]


def test_the_pythonfmu_build_replaces_its_own_fmu_and_leaves_nothing_else(tmp_path):
    """End to end through the command (a subprocess, as typed): a build over an earlier one, then a refused
    --fmi3 over it, and the directory holds the one FMU, mode rw-r--r-- under umask 022."""
    cmd = [sys.executable, "-m", "shipfmu.cli", "build", "-o", "d/ship.fmu"]
    env = {**os.environ, "PYTHONPATH": str(ROOT / "fmu_src")}
    for _ in range(2):
        r = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0 and r.stderr == "", r.stderr
        assert Path(r.stdout.strip()) == (tmp_path / "d" / "ship.fmu").resolve()
    fmu = tmp_path / "d" / "ship.fmu"
    assert output.fmu_kind_of(fmu) == "python"
    before = fmu.read_bytes()
    r = subprocess.run([*cmd, "--fmi3"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and r.stdout == "" and len(r.stderr.splitlines()) == 1, r.stderr
    assert "exists and is the pythonfmu FMI 2.0 FMU" in r.stderr and fmu.read_bytes() == before
    assert [p.name for p in tmp_path.rglob("*") if p.is_file()] == ["ship.fmu"]
    if os.name == "posix":
        assert fmu.stat().st_mode & 0o777 == 0o666 & ~_umask() or fmu.stat().st_mode & 0o777 == 0o644


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def test_fmi3_says_why_it_skipped_platforms(monkeypatch, tmp_path):
    """`shipfmu build --fmi3` without the ziglang wheel listed the skipped platforms without the reason that
    --native gives."""
    monkeypatch.setattr(native, "zig_cc", lambda: None)
    monkeypatch.setattr(native, "system_cc", lambda: "cc")
    monkeypatch.setattr(native3, "_compile", lambda src, out, target=None, cc=None: out.write_bytes(b"\0"))
    monkeypatch.setattr(native, "glibc_floor", lambda lib: "glibc 2.17")
    said = []
    done = native3.build_binaries3(tmp_path, tmp_path / "stage", None, said.append)
    assert list(done) == ["x86_64-linux"]
    skipped = [s for s in said if "skipped" in s]
    assert skipped == ["  skipped aarch64-linux, x86_64-windows, x86_64-darwin, aarch64-darwin: the ziglang wheel "
                       "is not installed (pip install ziglang, or pip install '.[native]')"]
    monkeypatch.setattr(native, "system_cc", lambda: None)  # nothing at all: the reason names both
    with pytest.raises(native.NativeBuildError, match=r"no system C compiler \(cc\) and the ziglang wheel"):
        native3.build_binaries3(tmp_path, tmp_path / "stage2", None, said.append)


def test_ensure_native_says_on_stderr_that_it_builds_and_why(monkeypatch, tmp_path, capsys):
    """`shipfmu linearize` paused 6-9 s in silence while it rebuilt the native FMU."""
    built = []

    def fake_build(path, platforms=None, log=None):
        built.append(platforms)
        fake_fmu(Path(path), "native")
    monkeypatch.setattr(native, "build_native", fake_build)
    p = tmp_path / "ship-native.fmu"
    native.ensure_native(p)
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err == f"building {p} (missing)\n"
    os.utime(p, (1e9, 1e9))  # 2001: older than every source
    with zipfile.ZipFile(p, "a") as z:
        z.writestr("binaries/linux64/ShipNative.so", b"")
    os.utime(p, (1e9, 1e9))
    native.ensure_native(p)
    err = capsys.readouterr().err
    assert re.fullmatch(rf"building {re.escape(str(p))} \(stale: older than \S+\)\n", err), err
    assert built[-1] == ["linux64"]
    native.ensure_native(p)  # up to date now: nothing said, nothing built
    assert capsys.readouterr().err == "" and len(built) == 2
    assert native.stale_reason(p) is None and not native.stale(p)
    monkeypatch.setattr(native, "system_cc", lambda: None)  # no compiler: only build_native's own error
    monkeypatch.setattr(native, "zig_cc", lambda: None)
    native.ensure_native(tmp_path / "other-native.fmu")
    assert capsys.readouterr().err == "" and len(built) == 3


def test_the_readme_lists_every_page_of_the_manual_and_the_fmi3_build():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    docs = readme[readme.index("## Documentation"):]
    docs = docs[:docs.index("\n## ")]
    listed = set(re.findall(r"\(docs/([A-Za-z0-9-]+\.md)\)", docs))
    assert {p.name for p in (ROOT / "docs").glob("*.md")} - {"README.md"} <= listed
    commands = readme[readme.index("## Commands"):]
    assert re.search(r"^shipfmu build --fmi3\b", commands, re.M)
