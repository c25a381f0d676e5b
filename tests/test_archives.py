"""FMI 2.0.4 archive hygiene (section 2.3): documentation/index.html in both FMUs; the pythonfmu FMU, which needs
CPython in the host process, says so in documentation/externalDependencies.txt; the native FMU's documentation
says what each of its binaries needs."""
from __future__ import annotations

import sys
import zipfile

import pytest

from native_helpers import needs_compiler
from shipfmu.fmu import native


def names(fmu):
    with zipfile.ZipFile(fmu) as z:
        return z.namelist()


def read(fmu, name):
    with zipfile.ZipFile(fmu) as z:
        return z.read(name).decode("utf-8")


def test_pythonfmu_fmu_declares_its_python_dependency(fmu):
    py = ".".join(map(str, sys.version_info[:3]))
    binaries = sorted(n for n in names(fmu) if n.startswith("binaries/"))
    assert binaries == ["binaries/linux64/Ship.so", "binaries/win64/Ship.dll"]
    text = read(fmu, "documentation/externalDependencies.txt")
    flat = " ".join(text.split())
    # which CPython built it, that the host's need not be that one, and which hosts were measured: once each
    assert f"under CPython {py})" in text and "must hold a CPython 3 runtime with its standard library" in flat
    assert f"It need not be the CPython that built the FMU ({py}): the binaries name no minor version" in flat
    assert "libpython 3.8.18, 3.9.18, 3.10.13, 3.11.7, 3.12.1 and 3.13.0 gave the same results to the bit" in flat
    minor = f"{sys.version_info.major}.{sys.version_info.minor}"
    assert f"libpython{minor}" not in text and f"python{minor.replace('.', '')}.dll" not in text
    assert f"binaries/linux64/Ship.so: x86_64 Linux, glibc >= 2." in text and "a CPython 3 libpython" in flat
    assert "LD_PRELOAD" in text
    assert "binaries/win64/Ship.dll: 64-bit Windows; python3.dll of a CPython 3 installation" in flat
    doc = " ".join(read(fmu, "documentation/index.html").split())
    assert f"It was built under CPython {py}; the host's CPython need not be that one: measured on Linux" in doc
    assert "No binary for darwin64." in text
    assert "documentation/externalDependencies.txt" in read(fmu, "documentation/index.html")
    assert all(ord(c) < 128 for c in text)  # plain ASCII text


@needs_compiler
def test_native_fmu_documents_each_binary(tmp_path_factory):
    from native_helpers import ALL_PLATFORMS, build_once
    plats = list(ALL_PLATFORMS)
    f = build_once(tmp_path_factory, plats)  # the cross-compiled FMU of the session
    n = names(f)
    assert "documentation/index.html" in n and "documentation/externalDependencies.txt" not in n  # it has none
    doc = read(f, "documentation/index.html")
    for p in plats:
        name = native.PLATFORMS[p][1]
        assert f"binaries/{p}/{name}" in n and f'<a href="../binaries/{p}/{name}"><code>binaries/{p}/{name}</code></a>: ' in doc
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
