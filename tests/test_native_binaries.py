"""What the native FMU's binaries export, its dylib's install name, sources/buildDescription.xml (rebuilt from
exactly the files it lists, to the shipped binary's results) and documentation/index.html's links.

The symbol tables are read in Python (tests/binsyms.py: ELF .dynsym, the PE export table, the Mach-O symbol
table and export trie), not with nm, which a CI machine may lack for PE and Mach-O."""
from __future__ import annotations

import shutil
import struct
import subprocess
import zipfile
from html.parser import HTMLParser
from pathlib import Path, PurePosixPath

import pytest

import binsyms
from fmihost import Host
from native_helpers import needs_compiler
from shipfmu.fmu import native
from shipfmu.fmu.variables import OUTPUTS

PLATS = ["linux64"] + (["win64", "darwin64"] if native.zig_cc() else [])
#: what zig's Mach-O linker defines and exports in every dylib (the image header, the DSO handle): no code of
#: ours, and no flag of zig's linker unexports them (-exported_symbols_list is ignored, -unexported_symbol refused)
MACHO_LINKER = {"_mh_dylib_header", "__dso_handle"}


@pytest.fixture(scope="module")
def nfmu(request, tmp_path_factory):
    """The native FMU: every platform this machine cross-compiles in the full tier, linux64 in the quick one
    (the cross-compiled binaries take minutes; a test that needs them says so and skips in the quick tier)."""
    if native.have_compiler():
        pytest.skip(native.have_compiler())
    from native_helpers import build_once
    if not request.config.getoption("--full"):
        return build_once(tmp_path_factory)
    return build_once(tmp_path_factory, PLATS)


def built_platforms(fmu) -> list:
    with zipfile.ZipFile(fmu) as z:
        return [p for p in native.PLATFORMS if f"binaries/{p}/{native.PLATFORMS[p][1]}" in z.namelist()]


@needs_compiler
def test_every_binary_exports_exactly_the_fmi2_api(nfmu):
    plats = built_platforms(nfmu)
    if plats != PLATS:
        pytest.skip(f"the FMU holds {plats}, not {PLATS}: the cross-compiled binaries are built in the full tier")
    with zipfile.ZipFile(nfmu) as z:
        seen = []
        for plat in plats:
            data = z.read(f"binaries/{plat}/{native.PLATFORMS[plat][1]}")
            for part, names in binsyms.exported(data).items():
                extra = MACHO_LINKER if plat == "darwin64" else set()
                assert names == binsyms.FMI2_API | extra, (plat, part, sorted(names ^ binsyms.FMI2_API))
                seen.append((plat, part))
            if plat == "darwin64":
                for part, names in binsyms.macho_export_trie(data).items():
                    assert names == binsyms.FMI2_API | MACHO_LINKER, (part, sorted(names ^ binsyms.FMI2_API))
    assert len(binsyms.FMI2_API) == 44
    assert ("linux64", "elf") in seen and (len(PLATS) == 1 or {("win64", "pe"), ("darwin64", "arm64")} <= set(seen))


@pytest.mark.skipif("darwin64" not in PLATS, reason="darwin64 needs the ziglang wheel")
def test_darwin_install_name_is_rpath_relative(nfmu):
    if "darwin64" not in built_platforms(nfmu):
        pytest.skip("the darwin64 binary is cross-compiled in the full tier")
    with zipfile.ZipFile(nfmu) as z:
        names = binsyms.macho_install_names(z.read("binaries/darwin64/ShipNative.dylib"))
    assert names == {"x86_64": "@rpath/ShipNative.dylib", "arm64": "@rpath/ShipNative.dylib"}


@pytest.mark.skipif("darwin64" not in PLATS, reason="darwin64 needs the ziglang wheel")
def test_darwin_signature_identifier_is_the_model_identifier(nfmu):
    """zig's linker signs each slice ad hoc (arm64 macOS runs nothing unsigned), the CodeDirectory's identifier
    from the output file's name: the dylib's name, not a temporary build file's (it was "1.dylib")."""
    if "darwin64" not in built_platforms(nfmu):
        pytest.skip("the darwin64 binary is cross-compiled in the full tier")
    with zipfile.ZipFile(nfmu) as z:
        ids = binsyms.macho_signature_identifiers(z.read("binaries/darwin64/ShipNative.dylib"))
    assert ids.get("arm64") == "ShipNative.dylib", ids
    assert ids.get("x86_64") in (None, "ShipNative.dylib"), ids


def _build_description(z):
    import xml.etree.ElementTree as ET
    root = ET.fromstring(z.read("sources/buildDescription.xml"))
    (bc,) = root.findall("BuildConfiguration")
    fs, cxx = bc.findall("SourceFileSet")  # the C99 files, and the C++ one of the directional derivatives
    return root, bc, fs, [f.get("name") for f in fs.findall("SourceFile")]


def _cxx_set(z):
    """(the C++ files of buildDescription.xml, their compilerOptions)"""
    fs = _build_description(z)[1].findall("SourceFileSet")[1]
    return [f.get("name") for f in fs.findall("SourceFile")], fs.get("compilerOptions").split()


@needs_compiler
def test_build_description_lists_every_c_file_of_sources_and_validates(nfmu):
    from fmpy.model_description import read_build_description
    (bc,) = read_build_description(str(nfmu))  # fmpy validates it against fmi3BuildDescription.xsd
    with zipfile.ZipFile(nfmu) as z:
        root, b, fs, files = _build_description(z)
        c_files = [n[len("sources/"):] for n in z.namelist() if n.startswith("sources/") and n.endswith(".c")]
        md = z.read("modelDescription.xml").decode()
    assert bc.modelIdentifier == b.get("modelIdentifier") == "ShipNative"
    assert files == bc.sourceFileSets[0].sourceFiles == list(native.C_SOURCES)
    assert sorted(files) == sorted(c_files)  # no C file left out, none listed that is not there
    assert fs.get("language") == "C99" and "-ffp-contract=off" in fs.get("compilerOptions")
    with zipfile.ZipFile(nfmu) as z:
        cxx, opts = _cxx_set(z)
        assert cxx == list(native.CXX_SOURCES) == [n[len("sources/"):] for n in z.namelist() if n.endswith(".cpp")]
    assert {"-ffp-contract=off", "-fno-exceptions", "-fno-rtti", "-nostdinc++"} <= set(opts)
    for f in files:  # SourceFiles of both interfaces say the same
        assert md.count(f'<File name="{f}"/>') == 2, f


def _plain_build(cc, src, files, out, target=None, flags=(), cxx=((), ())):
    """cc on the C files `files` (and the C++ files cxx[0] with their options cxx[1], compiled to objects first)"""
    from shipfmu.fmu.native import fmi_headers
    pic = [] if target and "windows" in target else ["-fPIC"]
    objs = []
    for f in cxx[0]:
        o = out.parent / (Path(f).stem + ".o")
        subprocess.run([*cc, *(["-target", target] if target else []), "-x", "c++", "-std=c++20", "-O2", *cxx[1],
                        *pic, "-c", str(src / f), "-o", str(o)], check=True, capture_output=True, text=True)
        objs.append(str(o))
    cmd = [*cc, *(["-target", target] if target else []), "-std=c99", "-O2", *flags, "-shared",
           *pic, "-I", str(fmi_headers()),
           *[str(src / f) for f in files], *objs, "-o", str(out)]
    if not target:
        cmd.append("-lm")
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return out


@pytest.mark.parametrize("opt", ["-O0", "-O2", "-Os"])
def test_sources_compile_pedantic_c99_without_a_warning(opt, tmp_path):
    """sources/ (as any build writes it: the same bytes) under cc -std=c99 -pedantic -Wall -Wextra -Werror:
    no warning at any usual optimisation level (-Wformat-truncation, for one, depends on it)."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no system C compiler (gcc or cc) to compile sources/ with")
    src = native._sources_dir(tmp_path / "sources")
    for f in native.C_SOURCES:
        r = subprocess.run([cc, "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", opt, "-c", "-I",
                            str(native.fmi_headers()), "-I", str(src), str(src / f), "-o", str(tmp_path / "x.o")],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, f"{f} {opt}:\n{r.stderr}"


@needs_compiler
def test_a_plain_build_of_sources_exports_only_fmi2(nfmu, tmp_path, request):
    """cc -shared -fPIC on the files buildDescription.xml lists, no visibility flag: only the fmi2* API is exported
    (the internal functions are ship_* and hidden in the internal headers); in the full tier a win64 and an arm64
    macOS build with zig likewise (the quick tier does not cross-compile: the first win64 build on a machine
    compiles the mingw C runtime, ~20 min)."""
    with zipfile.ZipFile(nfmu) as z:
        z.extractall(tmp_path / "fmu")
        files = _build_description(z)[3]
        cxx = _cxx_set(z)
    src = tmp_path / "fmu" / "sources"
    cc = native.system_cc()
    builds = []
    if cc:
        builds.append(("elf", _plain_build([cc], src, files, tmp_path / "plain.so", cxx=cxx)))
    zig = native.zig_cc()
    if zig and not cc:
        builds.append(("elf", _plain_build(zig, src, files, tmp_path / "plain.so", cxx=cxx)))
    if zig and request.config.getoption("--full"):
        builds.append(("pe", _plain_build(zig, src, files, tmp_path / "plain.dll", "x86_64-windows-gnu", cxx=cxx)))
        builds.append(("arm64", _plain_build(zig, src, files, tmp_path / "plain.dylib", "aarch64-macos.11.0", cxx=cxx)))
    for part, lib in builds:
        names = binsyms.exported(lib.read_bytes())[part]
        extra = MACHO_LINKER if part == "arm64" else set()
        assert names == binsyms.FMI2_API | extra, (lib.name, sorted(names ^ binsyms.FMI2_API))


@needs_compiler
@pytest.mark.skipif(native.system_cc() is None, reason="needs a system C compiler")
def test_rebuilt_from_the_build_description_runs_as_the_shipped_binary(nfmu, tmp_path):
    """Compile exactly the listed files with the listed options (and the FMI headers): the binary gives the
    shipped binary's outputs, the same doubles, over a manoeuvre."""
    with zipfile.ZipFile(nfmu) as z:
        _, _, fs, files = _build_description(z)
        cxx = _cxx_set(z)
    rebuilt = tmp_path / "rebuilt.fmu"
    d = tmp_path / "x"
    with zipfile.ZipFile(nfmu) as z:
        z.extractall(d)
    lib = d / "binaries" / "linux64" / "ShipNative.so"
    lib.unlink()
    _plain_build([native.system_cc()], d / "sources", files, lib, flags=fs.get("compilerOptions").split(), cxx=cxx)
    with zipfile.ZipFile(rebuilt, "w") as z:
        for p in sorted(d.rglob("*")):
            if p.is_file() and not (p.parts[-3:-1] == ("binaries", "win64") or p.parts[-3:-1] == ("binaries", "darwin64")):
                z.write(p, p.relative_to(d).as_posix())
    a, b = Host(nfmu, name="shipped"), Host(rebuilt, name="rebuilt")
    try:
        for k in range(200):
            rudder = 0.6 if k < 120 else -0.3
            oa, ob = a.run(1.0, 0.5, rudder=rudder, wind_speed=10.0), b.run(1.0, 0.5, rudder=rudder, wind_speed=10.0)
            assert [struct.pack("<d", oa[n]) for n in OUTPUTS] == [struct.pack("<d", ob[n]) for n in OUTPUTS], k
    finally:
        a.close()
        b.close()


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links = []

    def handle_starttag(self, tag, attrs):
        self.links += [v for k, v in attrs if k in ("href", "src") and v]


def _links(z):
    p = _Links()
    p.feed(z.read("documentation/index.html").decode("utf-8"))
    return p.links


def _resolve(link):
    parts = []
    for part in PurePosixPath("documentation", link).parts:
        if part == "..":
            parts.pop()
        elif part != ".":
            parts.append(part)
    return "/".join(parts)


@pytest.mark.parametrize("which", ["pythonfmu", "native"])
def test_every_documentation_link_is_in_the_archive(which, fmu, request):
    f = fmu if which == "pythonfmu" else request.getfixturevalue("nfmu")
    with zipfile.ZipFile(f) as z:
        names = set(z.namelist())
        links = _links(z)
        doc = z.read("documentation/index.html").decode("utf-8")
    local = [u for u in links if "://" not in u and not u.startswith(("#", "mailto:"))]
    for u in local:
        assert _resolve(u.split("#")[0]) in names, u
    if which == "native":
        assert len(local) >= 4  # binaries, sources, buildDescription, terminals, modelDescription
        h1 = doc.split("<h1>", 1)[1].split("</h1>", 1)[0]
        assert "Co-Simulation and Model Exchange" in h1
        assert "resources/" not in doc  # nothing of the pythonfmu FMU's resources: the table is compiled in
        for code in __import__("re").findall(r"<code>((?:binaries|sources|documentation|terminalsAndIcons)/[^<]+)</code>", doc):
            assert code in names, code


@pytest.mark.skipif(shutil.which("cc") is None and native.zig_cc() is None, reason="needs a C compiler")
def test_the_sources_are_the_same_bytes_in_two_builds(tmp_path):
    """Two builds write the same sources/, buildDescription and terminals (nothing of the build's time or path)."""
    a = native.build_native(tmp_path / "a.fmu", platforms=["linux64"], log=lambda *a: None)
    b = native.build_native(tmp_path / "b.fmu", platforms=["linux64"], log=lambda *a: None)
    with zipfile.ZipFile(a) as za, zipfile.ZipFile(b) as zb:
        keep = [n for n in za.namelist() if n.startswith(("sources/", "terminalsAndIcons/", "modelDescription"))]
        assert keep == [n for n in zb.namelist() if n.startswith(("sources/", "terminalsAndIcons/", "modelDescription"))]
        for n in keep:
            if n != "modelDescription.xml":
                assert za.read(n) == zb.read(n), n
