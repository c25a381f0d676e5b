"""tests/c/hostile_host_fmi3.c, a hostile plain-C FMI 3.0 host, against the FMI 3 FMU as built and rebuilt from its
sources/ under AddressSanitizer and UndefinedBehaviorSanitizer (leaks too): every check's status and log line as
docs/FMI3.md says, no crash, no bad memory access."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from fmi3_helpers import build_from_sources
from native_helpers import needs_compiler
from shipfmu.fmu import native3

pytestmark = needs_compiler
HOST = Path(__file__).parent / "c" / "hostile_host_fmi3.c"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """(unzipped FMU, instantiationToken, host executable)"""
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        pytest.skip("no C compiler for the host")
    d = tmp_path_factory.mktemp("fmi3-hostile")
    fmu = native3.build_fmi3(d / "ship-fmi3.fmu", platforms=["x86_64-linux"], log=lambda *a: None)
    from fmpy import extract
    root = Path(extract(str(fmu), str(d / "x")))
    tok = re.search(r'instantiationToken="([^"]+)"', (root / "modelDescription.xml").read_text()).group(1)
    host = d / "hostile_host_fmi3"
    subprocess.run([gcc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-I", str(root / "sources" / "fmi3"),
                    str(HOST), "-o", str(host), "-ldl", "-lm"], check=True, timeout=120)
    return root, tok, host


def _check(r):
    lines = r.stdout.splitlines()
    assert r.returncode == 0 and lines[-1:] == ["end 0"], (r.returncode, [x for x in lines if not x.startswith("ok")],
                                                           r.stderr[-3000:])
    assert len([x for x in lines if x.startswith("ok ")]) >= 70  # the checks ran (74 of them)
    assert not [x for x in lines if x.startswith("FAIL")]


def test_hostile_host_on_the_built_binary(built):
    root, tok, host = built
    r = subprocess.run([str(host), str(root / "binaries" / "x86_64-linux" / "ShipNative.so"), tok],
                       capture_output=True, text=True, timeout=300)
    _check(r)


def test_hostile_host_under_address_and_undefined_behaviour_sanitizers(built, tmp_path):
    root, tok, host = built
    cc = shutil.which("gcc")
    if cc is None:
        pytest.skip("no gcc (AddressSanitizer's runtime is gcc's libasan here)")
    libs = [subprocess.run([cc, f"-print-file-name={n}"], capture_output=True, text=True).stdout.strip()
            for n in ("libasan.so", "libubsan.so")]
    if not all(os.path.isabs(p) and os.path.exists(p) for p in libs):
        pytest.skip("gcc has no libasan/libubsan here")
    lib = build_from_sources(cc, root / "sources", tmp_path / "ShipNative.so",
                             flags=("-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover=undefined"))
    env = {"LD_PRELOAD": " ".join(libs), "ASAN_OPTIONS": "detect_leaks=1", "PATH": os.defpath}
    r = subprocess.run([str(host), str(lib), tok], env=env, capture_output=True, text=True, timeout=600)
    assert "AddressSanitizer" not in r.stderr and "runtime error" not in r.stderr, r.stderr[-3000:]
    _check(r)
