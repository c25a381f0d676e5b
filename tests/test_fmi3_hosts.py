"""Other hosts run the FMI 3 FMU: the Reference-FMUs' fmusim, fmi4c (built from its stored copy, cached), a plain C
FMI 3 host (tests/c/host_fmi3.c) with no Python anywhere, and the same host built for Windows running the
x86_64-windows binary under wine; the cross-built binaries are what their platform tuples say (docs/FMI3.md)."""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from native_helpers import build_once, needs_compiler
from shipfmu.fmu import native, native3
from shipfmu.fmu.variables import value_reference as vr

pytestmark = needs_compiler
C = Path(__file__).parent / "c"
FMUSIM = shutil.which("fmusim") or next((p for p in ("/work/fmusim/fmusim",) if os.access(p, os.X_OK)), None)
#: fmi4c's sources: a git directory (the stored copy of github:robbr48/fmi4c) or a checkout
FMI4C_SRC = Path(os.environ.get("SHIPFMU_FMI4C_SRC", "/work/.mirror/robbr48+fmi4c/repo"))
CACHE = Path(os.environ.get("SHIPFMU_HOSTS_CACHE", Path.home() / ".cache" / "shipfmu-ci"))
RUDDER = math.radians(35.0)
_BUILT: dict = {}


@pytest.fixture(scope="module")
def fmi3_fmu(tmp_path_factory):
    return native3.build_fmi3(tmp_path_factory.mktemp("fmi3h") / "ship-fmi3.fmu", platforms=["x86_64-linux"],
                              log=lambda *a: None)


@pytest.fixture(scope="module")
def fmi2_fmu(tmp_path_factory):
    return build_once(tmp_path_factory)


def all_platforms(tmp_path_factory):
    """The FMI 3 FMU with every platform (zig cross-compiles), once per session."""
    if native.zig_cc() is None:
        pytest.skip("the cross-built binaries need the ziglang wheel (pip install ziglang)")
    if "all" not in _BUILT:
        _BUILT["all"] = native3.build_fmi3(tmp_path_factory.mktemp("fmi3-all") / "ship-fmi3.fmu", log=lambda *a: None)
    return _BUILT["all"]


def token(fmu) -> str:
    with zipfile.ZipFile(fmu) as z:
        return re.search(r'instantiationToken="([^"]+)"', z.read("modelDescription.xml").decode()).group(1)


# ------------------------------------------------------------------------------------------ fmusim

def fmusim(fmu, kind, *args, cwd):
    out = Path(cwd) / f"{Path(fmu).stem}-{kind}.csv"
    r = subprocess.run([FMUSIM, "--interface-type", kind, "--stop-time", "300", "--output-interval", "1",
                        "--start-value", "rudder", repr(RUDDER), "--output-variable", "x", "--output-variable", "y",
                        *args, "--output-file", str(out), str(fmu)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return np.genfromtxt(out, delimiter=",", names=True)


@pytest.mark.skipif(FMUSIM is None, reason="needs the Reference-FMUs' fmusim")
def test_fmusim_runs_cs_as_the_fmi2_fmu_and_me_with_cvode(fmi3_fmu, fmi2_fmu, tmp_path):
    a, b = fmusim(fmi3_fmu, "cs", cwd=tmp_path), fmusim(fmi2_fmu, "cs", cwd=tmp_path)
    assert len(a) == 301 and np.array_equal(a["x"], b["x"]) and np.array_equal(a["y"], b["y"])  # to the bit
    me = fmusim(fmi3_fmu, "me", "--solver", "cvode", cwd=tmp_path)
    assert len(me) == 301 and np.max(np.hypot(me["x"] - a["x"], me["y"] - a["y"])) < 0.05  # m (8.5e-3 measured)


@pytest.mark.skipif(FMUSIM is None, reason="needs the Reference-FMUs' fmusim")
def test_fmusim_early_return_ends_the_run_at_the_capsize(fmi3_fmu, tmp_path):
    out = tmp_path / "er.csv"
    r = subprocess.run([FMUSIM, "--interface-type", "cs", "--early-return-allowed", "--stop-time", "20",
                        "--output-interval", "5", "--start-value", "K_ext", "2e9", "--start-value", "GM", "0.05",
                        "--output-variable", "phi", "--output-file", str(out), str(fmi3_fmu)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "the ship capsizes" in r.stdout + r.stderr, r.stdout + r.stderr
    rows = np.genfromtxt(out, delimiter=",", names=True)
    # the last row at lastSuccessfulTime (1.5 s: 30 internal steps of 0.05 s), heeled, not capsized
    assert rows["time"][-1] == pytest.approx(1.5, abs=1e-9) and 1.0 < rows["phi"][-1] < math.pi / 2


# ------------------------------------------------------------------------------------------ fmi4c

def fmi4c_test_exe() -> Path:
    """fmi4c's fmi4ctest, built with cmake from FMI4C_SRC once per fmi4c commit (CACHE/fmi4c-<commit>)."""
    if shutil.which("cmake") is None:
        pytest.skip("fmi4c needs cmake")
    if not FMI4C_SRC.exists():
        pytest.skip(f"no fmi4c sources at {FMI4C_SRC} (SHIPFMU_FMI4C_SRC: a clone of github:robbr48/fmi4c)")
    rev = subprocess.run(["git", "--git-dir" if (FMI4C_SRC / "HEAD").is_file() else "-C", str(FMI4C_SRC),
                          "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    if rev.returncode != 0:
        pytest.skip(f"{FMI4C_SRC} is no git repository")
    d = CACHE / f"fmi4c-{rev.stdout.strip()}"
    exe = d / "build" / "test" / "fmi4ctest"
    if not exe.is_file():
        shutil.rmtree(d, ignore_errors=True)
        (d / "src").mkdir(parents=True)
        git = ["git", "--git-dir", str(FMI4C_SRC)] if (FMI4C_SRC / "HEAD").is_file() else ["git", "-C", str(FMI4C_SRC)]
        tar = subprocess.run([*git, "archive", "HEAD"], capture_output=True, check=True, timeout=120).stdout
        subprocess.run(["tar", "-x", "-C", str(d / "src")], input=tar, check=True)
        for cmd in (["cmake", "-S", str(d / "src"), "-B", str(d / "build"), "-DFMI4C_BUILD_TEST=ON",
                     "-DCMAKE_BUILD_TYPE=Release"], ["cmake", "--build", str(d / "build"), "-j2"]):
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
            assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return exe


def fmi4c(fmu, mode, stop, tmp_path):
    exe = fmi4c_test_exe()
    inp, out = tmp_path / "in.csv", tmp_path / f"{mode}.csv"
    inp.write_text(f"time,rudder\n0,{RUDDER!r}\n1000,{RUDDER!r}\n")
    r = subprocess.run([str(exe), "-m", mode, "-i", str(inp), "-o", str(out), "-h", "0.5", "-s", str(stop), "-l", "2",
                        str(fmu)], cwd=exe.parent, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "FMU successfully terminated" in r.stdout, r.stdout[-2000:]
    return np.genfromtxt(out, delimiter=",", names=True)


def test_fmi4c_runs_cs_and_me(fmi3_fmu, tmp_path):
    import fmpy
    kw = dict(start_values={"rudder": RUDDER}, output=["x", "y", "psi", "phi"], output_interval=0.5)
    # CS: fmi4ctest enters initialisation with stopTime 10 s whatever -s says (its test loop), so 9.5 s; each row
    # labelled t holds the outputs after the step from t (%f: 6 decimals)
    cs = fmi4c(fmi3_fmu, "cs", 9.5, tmp_path)
    ref = fmpy.simulate_fmu(str(fmi3_fmu), fmi_type="CoSimulation", step_size=0.5, stop_time=10.0, **kw)
    for k in ("x", "y", "psi", "phi"):
        assert np.max(np.abs(cs[k] - ref[k][1:])) <= 5e-7, k
    # ME: its own forward Euler at 0.5 s over 300 s; y, psi, phi are fmpy's Euler's at the row's time to the printed
    # digits (measured: 5.0e-7), x one Euler step ahead (its loop prints after the state update)
    me = fmi4c(fmi3_fmu, "me", 300, tmp_path)
    eu = fmpy.simulate_fmu(str(fmi3_fmu), fmi_type="ModelExchange", solver="Euler", step_size=0.5, stop_time=300.0,
                           **kw)
    assert len(me) == len(eu) == 601
    for k in ("y", "psi", "phi"):
        assert np.max(np.abs(me[k] - eu[k])) <= 1e-6, k
    assert me["psi"][-1] > math.pi  # turned


# ------------------------------------------------------------------------------------------ plain C, wine

def host_args(lib, tok, stop=600):
    return [str(lib), tok, str(stop), "0.1", str(vr("rudder")), repr(RUDDER), *[str(vr(n)) for n in ("x", "y", "psi")]]


def test_plain_c_host_under_env_i_equals_fmpy(fmi3_fmu, tmp_path):
    cc = native.system_cc()
    if cc is None:
        pytest.skip("needs a system C compiler")
    with zipfile.ZipFile(fmi3_fmu) as z:
        z.extractall(tmp_path / "u")
    exe = tmp_path / "host_fmi3"
    subprocess.run([cc, "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", "-I", str(tmp_path / "u" / "sources" / "fmi3"),
                    "-o", str(exe), str(C / "host_fmi3.c"), "-ldl"], check=True)
    lib = tmp_path / "u" / "binaries" / "x86_64-linux" / "ShipNative.so"
    r = subprocess.run(["env", "-i", str(exe), *host_args(lib, token(fmi3_fmu))], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    a = np.loadtxt(r.stdout.splitlines()[1:], delimiter=",")
    import fmpy
    ref = fmpy.simulate_fmu(str(fmi3_fmu), fmi_type="CoSimulation", step_size=0.1, output_interval=1.0, stop_time=600,
                            start_values={"rudder": RUDDER}, output=["x", "y", "psi"])
    assert a.shape == (601, 4)
    for i, k in enumerate(("x", "y", "psi")):
        assert np.max(np.abs(a[:, 1 + i] - ref[k])) <= 1e-9, k  # m, rad
    assert a[-1, 3] > 2 * math.pi


WINE = shutil.which("wine") or shutil.which("wine64")


@pytest.mark.skipif(WINE is None, reason="wine is not installed here: the x86_64-windows binary is not run")
def test_wine_runs_the_windows_binary_as_linux_runs_its_own(tmp_path, tmp_path_factory):
    fmu = all_platforms(tmp_path_factory)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path / "u")
    inc = str(tmp_path / "u" / "sources" / "fmi3")
    exe, win = tmp_path / "host_fmi3", tmp_path / "host_fmi3.exe"
    subprocess.run([native.system_cc() or "cc", "-std=c99", "-O1", "-I", inc, "-o", str(exe), str(C / "host_fmi3.c"),
                    "-ldl"], check=True)
    subprocess.run([*native.zig_cc(), "-target", "x86_64-windows-gnu", "-O2", "-Wall", "-Wextra", "-Werror", "-I", inc,
                    "-o", str(win), str(C / "host_fmi3.c")], check=True, capture_output=True, timeout=600)
    tok = token(fmu)
    lin = subprocess.run(["env", "-i", str(exe), *host_args(tmp_path / "u/binaries/x86_64-linux/ShipNative.so", tok)],
                         capture_output=True, text=True, timeout=120)
    assert lin.returncode == 0, lin.stderr
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "WINEPREFIX": str(tmp_path / "wineprefix"),
           "WINEDEBUG": "-all"}
    w = subprocess.run([WINE, str(win), *host_args(tmp_path / "u/binaries/x86_64-windows/ShipNative.dll", tok)],
                       capture_output=True, text=True, timeout=900, env=env)
    assert w.returncode == 0, w.stderr[-2000:]
    a = np.loadtxt(lin.stdout.splitlines()[1:], delimiter=",")
    b = np.loadtxt(w.stdout.replace("\r\n", "\n").splitlines()[1:], delimiter=",")
    assert a.shape == b.shape == (601, 4) and np.abs(a - b).max() <= 1e-9, np.abs(a - b).max()


def test_every_platform_tuple_has_its_binary(tmp_path_factory):
    """x86_64-linux, aarch64-linux (ELF machine 62, 183), x86_64-windows (PE, machine 0x8664), x86_64-darwin and
    aarch64-darwin (thin Mach-O, CPU types 0x01000007, 0x0100000c)."""
    import struct
    fmu = all_platforms(tmp_path_factory)
    with zipfile.ZipFile(fmu) as z:
        data = {p: z.read(f"binaries/{p}/ShipNative{ext}") for p, (_, ext) in native3.PLATFORMS3.items()}
        doc = z.read("documentation/index.html").decode()
    for p in ("x86_64-linux", "aarch64-linux"):
        assert data[p][:4] == b"\x7fELF" and struct.unpack("<H", data[p][18:20])[0] == {"x86_64-linux": 62,
                                                                                     "aarch64-linux": 183}[p]
    pe = struct.unpack("<I", data["x86_64-windows"][0x3C:0x40])[0]
    assert data["x86_64-windows"][pe:pe + 6] == b"PE\0\0\x64\x86"
    for p, cpu in (("x86_64-darwin", 0x01000007), ("aarch64-darwin", 0x0100000C)):
        assert struct.unpack("<II", data[p][:8]) == (0xFEEDFACF, cpu)
    assert b"fmi3DoStep" in data["x86_64-windows"] and b"ship2_fmi2DoStep" not in data["x86_64-windows"]
    assert all(f"binaries/{p}/" in doc for p in native3.PLATFORMS3)
