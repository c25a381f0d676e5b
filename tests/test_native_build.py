"""Building the native FMU: from its own sources/ with fmpy, cross-compiled binaries, the CLI, and the
message when no compiler is there."""
from __future__ import annotations

import shutil
import struct
import subprocess
import sys
import time
import zipfile

import pytest

from native_helpers import Host, build_once, needs_compiler
from shipfmu.fmu import native


@needs_compiler
@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy's build_platform_binary needs cmake")
def test_fmpy_builds_a_working_binary_from_sources(tmp_path_factory, fmu):
    """SourceFiles + sources/ are enough: fmpy compiles them (cmake) into binaries/linux64, and that binary
    gives the pythonfmu FMU's results."""
    from fmpy import extract
    from fmpy.build import build_platform_binary
    built = build_once(tmp_path_factory)
    d = extract(str(built))
    shutil.rmtree(f"{d}/binaries")
    build_platform_binary(d)
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(d)
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="ShipNative", instanceName="from_sources")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    p = Host(fmu)
    try:
        s.setReal([0], [0.5])
        p.set("rudder", 0.5)
        for k in range(300):
            s.doStep(k * 1.0, 1.0)
            p.step(1.0)
        assert s.getReal(list(range(7, 19))) == p.s.getReal(list(range(7, 19)))
    finally:
        s.terminate()
        s.freeInstance()
        p.close()


@pytest.mark.skipif(native.zig_cc() is None, reason="cross-compiling needs the ziglang wheel (pip install ziglang)")
def test_cross_compiled_binaries_for_win64_and_darwin64(tmp_path_factory):
    fmu = build_once(tmp_path_factory, ["win64", "darwin64"])  # the cross-compiled FMU of the session
    with zipfile.ZipFile(fmu) as z:
        dll = z.read("binaries/win64/ShipNative.dll")
        dylib = z.read("binaries/darwin64/ShipNative.dylib")
        doc = z.read("documentation/index.html").decode()
    assert dll[:2] == b"MZ" and b"PE\0\0" in dll[:1024]
    for name in (b"fmi2Instantiate", b"fmi2DoStep", b"fmi2GetDerivatives", b"fmi2DeSerializeFMUstate"):
        assert name in dll and name in dylib
    assert b"python" not in dll.lower() and b"python" not in dylib.lower()
    magic, n = struct.unpack(">II", dylib[:8])
    assert magic == 0xCAFEBABE and n == 2
    cpus = {struct.unpack(">i", dylib[8 + 20 * i:12 + 20 * i])[0] for i in range(n)}
    assert cpus == {0x01000007, 0x0100000C}  # x86_64, arm64
    assert "Windows 10" in doc and "macOS 11" in doc


@pytest.mark.skipif(native.zig_cc() is None, reason="cross-compiling needs the ziglang wheel (pip install ziglang)")
def test_the_quick_tier_refuses_a_cross_build(request, tmp_path_factory, tmp_path):
    """In the quick tier zig cross-compiles nothing (tests/conftest.py, tests/zig_guard.py): the first win64 build on
    a machine compiles the mingw C runtime, ~20 min. It is refused in a line, before any long build starts."""
    if request.config.getoption("--full"):
        pytest.skip("the full tier cross-compiles")
    t0 = time.monotonic()
    with pytest.raises(native.NativeBuildError, match=r"the quick tier does not cross-compile \(zig cc -target "
                                                      r"x86_64-windows-gnu\)"):
        native.build_native(tmp_path / "x.fmu", platforms=["win64"], log=lambda *a: None)
    with pytest.raises(pytest.fail.Exception, match="the quick tier does not cross-compile .win64, darwin64."):
        build_once(tmp_path_factory, ["win64", "darwin64"])
    assert time.monotonic() - t0 < 30


def test_a_zig_build_says_so_before_it_starts(tmp_path, monkeypatch):
    """`shipfmu build --native` with the ziglang wheel (installed by the test extra) cross-compiles win64 and
    darwin64; the first such build compiles zig's C runtime for the target (mingw-w64: ~20 min on a slow machine),
    so a line says it before the compiler starts, not only after."""
    said, calls = [], []

    def fake_compile(cc, src, files, out, target=None, fmi=True):
        calls.append((target, len(said)))
        out.write_bytes(bytes(16))
        return out
    monkeypatch.setattr(native, "zig_cc", lambda: ["zig", "cc"])
    monkeypatch.setattr(native, "compile_shared", fake_compile)
    native.build_binaries(tmp_path / "src", tmp_path / "out", ["win64", "darwin64"], said.append)
    assert said[0] == ("  binaries/win64/ShipNative.dll: compiling with zig cc (the first build for win64 with this zig "
                       "also compiles its C runtime, mingw-w64: up to ~20 min; --platform linux64 builds only this "
                       "machine's) ...")
    assert said[2].startswith("  binaries/darwin64/ShipNative.dylib: compiling with zig cc (the first build for darwin64")
    assert [c for c in calls] == [("x86_64-windows-gnu", 1), ("x86_64-macos.11.0", 3), ("aarch64-macos.11.0", 3)]


@needs_compiler
def test_cli_builds_the_native_fmu(tmp_path):
    out = tmp_path / "n.fmu"
    r = subprocess.run([sys.executable, "-m", "shipfmu.cli", "build", "--native", "--platform", "linux64", "-o",
                        str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert out.is_file() and str(out) in r.stdout


def test_missing_compiler_is_named(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(native, "system_cc", lambda: None)
    monkeypatch.setattr(native, "zig_cc", lambda: None)
    with pytest.raises(native.NativeBuildError, match=r"no system C compiler \(cc\) and the ziglang wheel is not "
                                                      r"installed \(pip install ziglang"):
        native.build_native(tmp_path / "x.fmu", log=lambda *a: None)
    from shipfmu.cli import main
    assert main(["build", "--native", "-o", str(tmp_path / "y.fmu")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("shipfmu build --native: cannot build binaries for linux64")
    assert native.have_compiler() is not None
