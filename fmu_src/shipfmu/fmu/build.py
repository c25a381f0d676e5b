"""Build dist/ship.fmu (the pythonfmu FMU): pythonfmu's runtime and the files of our package that run
in it (FMU_MODULES: shipfmu.model and the slave with its variable table and modelDescription), with
the curated modelDescription.xml. Shares archive.py with the native builder; never imports it."""
from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path

from .. import MODEL_IDENTIFIER, __version__
from .archive import MEASURED_HOSTS, _builder, documentation_html
from .modeldescription import render, stamp

#: the package directory (shipfmu/): FMU_MODULES are paths below it
PKG = Path(__file__).resolve().parent.parent
#: files the FMU runs, relative to PKG: the import closure of shipfmu.fmu.slave (tests/test_fmu_layout.py
#: checks it); tooling (the builders, cli, tools, examples' helpers) stays out of it
FMU_MODULES = ("__init__.py", "model/__init__.py", "model/data.py", "model/hull.py", "model/propeller.py",
               "model/rudder.py", "model/actuators.py", "model/dynamics.py", "model/integrator.py",
               "model/simulator.py", "model/free_surface.py", "model/wind.py", "model/nonaka_table.json",
               "model/restoring.py", "model/s175_kn.json",
               "model/propeller_4q.json", "model/waves.py", "model/s175_waves.json", "model/restoring_waves.py",
               "model/s175_gz_waves.json",
               "fmu/__init__.py", "fmu/variables.py", "fmu/modeldescription.py", "fmu/slave.py")


def curated_xml_path() -> Path | None:
    """modeldescription/modelDescription.xml of a source checkout, if there is one."""
    p = PKG.parent.parent / "modeldescription" / "modelDescription.xml"
    return p if p.is_file() else None


def external_dependencies(binaries) -> str:
    """documentation/externalDependencies.txt (FMI 2.0.4, 2.3): what the binaries `binaries` (paths of
    pythonfmu's linux64 and win64 export libraries) need beyond the FMU: the CPython of this build."""
    import re
    import pythonfmu
    py = _builder()

    def floor(data: bytes, tag: bytes) -> str:
        vers = {tuple(int(p) for p in m.group(1).split(b".")) for m in re.finditer(tag + rb"_(\d+(?:\.\d+)+)", data)}
        return ".".join(map(str, max(vers))) if vers else "?"
    import textwrap
    # what the binaries name of Python, read from them (a minor version would bind the host to it)
    named = sorted({m.decode() for b in binaries for m in re.findall(rb"(?i)libpython3[.\d]*\.so[.\d]*|python3\d*\.dll",
                                                                   Path(b).read_bytes())})
    unbound = all(n.lower() == "python3.dll" for n in named)
    about = (f"It need not be the CPython that built the FMU ({py}): the binaries name no minor version of Python "
             f"({', '.join(named) if named else 'no Python library'}); {MEASURED_HOSTS}." if unbound else
             f"The binaries name {', '.join(named)}: the host needs that CPython.")
    lines = [f"External dependencies of this FMU ({MODEL_IDENTIFIER}, shipfmu {__version__}, built with pythonfmu "
             f"{pythonfmu.__version__} under CPython {py})", "",
             *textwrap.wrap("The binaries run the model in the CPython interpreter of the host process (pythonfmu): "
                            "the process must hold a CPython 3 runtime with its standard library. " + about +
                            " No other Python package is needed: the model and pythonfmu's base class are in "
                            "resources/.", 104), ""]
    for b in binaries:
        plat, data = Path(b).parent.name, Path(b).read_bytes()
        if plat == "linux64":
            lines += [f"binaries/linux64/{MODEL_IDENTIFIER}.so: x86_64 Linux, glibc >= {floor(data, b'GLIBC')}, "
                      f"libstdc++ with GLIBCXX_{floor(data, b'GLIBCXX')}, libgcc_s;",
                      "  a CPython 3 libpython (libpython3.X.so.1.0, e.g. that of CPython 3.11) loaded into the process",
                      "  with global symbols before this library: a Python host (fmpy, libcosimpy) has it; a C host must",
                      "  LD_PRELOAD it or dlopen it with RTLD_GLOBAL, and set PYTHONHOME if that Python is not at its",
                      "  built-in prefix."]
        elif plat == "win64":
            lines += [f"binaries/win64/{MODEL_IDENTIFIER}.dll: 64-bit Windows; python3.dll of a CPython 3 installation (it",
                      "  forwards to that installation's python3X.dll) found by the DLL loader (in the process or on",
                      "  the PATH); the Microsoft Visual C++ 2015-2022 runtime (MSVCP140.dll, VCRUNTIME140.dll,",
                      "  VCRUNTIME140_1.dll) and the Universal C Runtime."]
        else:
            lines.append(f"binaries/{plat}/{Path(b).name}: a CPython 3 runtime in the process.")
    plats = {Path(b).parent.name for b in binaries}
    lines += ["", "No binary for " + ", ".join(p for p in ("linux64", "win64", "darwin64") if p not in plats) +
              ". The native build of the same model (shipfmu build --native, modelIdentifier ShipNative)",
              "needs none of the above.", ""]
    return "\n".join(lines)


#: The slave module pythonfmu loads. Its findClass runs this file again at every fmi2Instantiate
#: and then releases a reference to the module's dict that it never took (Py_DECREF of the
#: borrowed PyModule_GetDict): after enough instantiations the dict is freed while the module is
#: in use, and the heap is corrupted (a crash at the next instantiation or at exit). Each run of
#: this file takes that reference first, so the count never falls.
SLAVE_MODULE = '''"""pythonfmu's entry module of the SR-108 FMU: the slave class lives in {pkg}.fmu.slave."""
from {pkg}.fmu.slave import Ship, pin_module_dict  # noqa: F401
pin_module_dict(globals())
'''


def private_name() -> str:
    """The name the FMU's copy of the package runs under: `shipfmu_` and a hash of the code.

    pythonfmu imports the slave module by name and Python caches modules per process, so under
    the plain name `shipfmu` an FMU would run whichever copy the process imported first (the
    installed package, or another FMU's). A content hash gives each build its own modules, and
    two extractions of one FMU file the same (already loaded) ones.
    """
    h = hashlib.sha256()
    for name in FMU_MODULES:
        h.update(name.encode() + b"\0" + (PKG / name).read_bytes() + b"\0")
    return "shipfmu_" + h.hexdigest()[:16]


def build(dest: str | Path = "dist/ship.fmu") -> Path:
    """Build the FMU at `dest`; return its path.

    The archive is pythonfmu's runtime (its binaries and its Python package) with our package
    under a private name (see private_name) and a one-line slave module that imports it. In a
    source checkout the committed modeldescription/modelDescription.xml must equal the rendering
    of shipfmu.fmu.variables (one source of truth): a stale file stops the build. `dest` must end in
    .fmu and be new or an earlier FMU of ours (output.check_fmu_output: OutputRefused otherwise).
    """
    import pythonfmu  # build-time dependency only
    from .output import check_fmu_output, replacing

    dest = check_fmu_output(dest, None, "dest").resolve()  # before anything is written
    xml = render()
    curated = curated_xml_path()
    if curated is not None and curated.read_text(encoding="utf-8") != xml:
        raise RuntimeError(f"{curated} is out of date with shipfmu.fmu.variables; run `shipfmu modeldescription`")
    pkg = private_name()
    runtime = Path(pythonfmu.__file__).parent
    binaries = sorted(p for p in (runtime / "resources" / "binaries").rglob("*")
                      if p.suffix in (".so", ".dll", ".dylib"))
    if not binaries:
        raise RuntimeError(f"pythonfmu at {runtime} carries no binaries")
    with replacing(dest) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", stamp(xml))
        z.writestr("documentation/index.html", documentation_html())
        z.writestr("documentation/externalDependencies.txt", external_dependencies(binaries))
        from .modeldescription import terminals_xml
        z.writestr("terminalsAndIcons/terminalsAndIcons.xml", terminals_xml())
        for b in binaries:
            z.write(b, f"binaries/{b.parent.name}/{MODEL_IDENTIFIER}{b.suffix}")
        z.writestr("resources/slavemodule.txt", pkg + "_slave")
        # pythonfmu's findClass reads this file and takes the Fmi2Slave class it defines
        z.writestr(f"resources/{pkg}_slave.py", SLAVE_MODULE.format(pkg=pkg))
        for name in FMU_MODULES:
            z.write(PKG / name, f"resources/{pkg}/{name}")
        for f in sorted(runtime.glob("*.py")):  # the base class, for hosts without pythonfmu installed
            z.write(f, f"resources/pythonfmu/{f.name}")
    return dest


def stale(path: str | Path) -> bool:
    """Whether the pythonfmu FMU at `path` is missing or older than the package's FMU modules."""
    path = Path(path)
    newest = max((PKG / n).stat().st_mtime for n in FMU_MODULES)
    return not path.is_file() or path.stat().st_mtime < newest
