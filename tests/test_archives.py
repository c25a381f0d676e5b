"""FMI 2.0.4 archive hygiene (section 2.3): documentation/index.html in both FMUs; the pythonfmu FMU, which needs
CPython in the host process, says so in documentation/externalDependencies.txt; the native FMU's documentation
says what each of its binaries needs."""
from __future__ import annotations

import sys
import zipfile

import pytest

from native_helpers import needs_compiler
from shipfmu import native


def names(fmu):
    with zipfile.ZipFile(fmu) as z:
        return z.namelist()


def read(fmu, name):
    with zipfile.ZipFile(fmu) as z:
        return z.read(name).decode("utf-8")


def test_pythonfmu_fmu_declares_its_python_dependency(fmu):
    py = f"{sys.version_info.major}.{sys.version_info.minor}"
    binaries = sorted(n for n in names(fmu) if n.startswith("binaries/"))
    assert binaries == ["binaries/linux64/Ship.so", "binaries/win64/Ship.dll"]
    text = read(fmu, "documentation/externalDependencies.txt")
    assert f"Built under CPython {py}" in text and "must hold CPython 3 with its standard library" in text
    assert f"binaries/linux64/Ship.so: x86_64 Linux, glibc >= 2." in text and f"libpython{py}" in text
    assert "LD_PRELOAD" in text
    assert f"binaries/win64/Ship.dll: 64-bit Windows; python3.dll and python{py.replace('.', '')}.dll" in text
    assert "No binary for darwin64." in text
    assert "documentation/externalDependencies.txt" in read(fmu, "documentation/index.html")
    assert all(ord(c) < 128 for c in text)  # plain ASCII text


@needs_compiler
def test_native_fmu_documents_each_binary(tmp_path):
    plats = ["linux64"] + (["win64", "darwin64"] if native.zig_cc() else [])
    f = native.build_native(tmp_path / "n.fmu", platforms=plats, log=lambda *a: None)
    n = names(f)
    assert "documentation/index.html" in n and "documentation/externalDependencies.txt" not in n  # it has none
    doc = read(f, "documentation/index.html")
    for p in plats:
        name = native.PLATFORMS[p][1]
        assert f"binaries/{p}/{name}" in n and f"<code>binaries/{p}/{name}</code>: " in doc
    assert "x86_64 Linux, glibc 2." in doc
    if native.zig_cc():
        assert "64-bit Windows 10 or later" in doc and "macOS 11 or later, x86_64 and arm64" in doc
    assert "No Python" in doc and "fmpy.build.build_platform_binary" in doc


@pytest.mark.parametrize("which", ["pythonfmu", "native"])
def test_fmpy_validate_is_clean(which, fmu, tmp_path):
    from fmpy.validation import validate_fmu
    if which == "native":
        if native.have_compiler():
            pytest.skip(native.have_compiler())
        fmu = native.build_native(tmp_path / "n.fmu", platforms=["linux64"], log=lambda *a: None)
    assert validate_fmu(str(fmu)) == []
