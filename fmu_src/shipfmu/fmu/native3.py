"""Build the FMI 3.0 FMU (dist/ship-fmi3.fmu): the C core and the instance layer of the native FMU (fmi2/, compiled
with FMI2_FUNCTION_PREFIX so that none of its fmi2* functions is exported) under the FMI 3.0 layer fmi3/fmi3.c,
Co-Simulation and Model Exchange, with a modelDescription.xml (fmiVersion 3.0) generated from the same variable
table (shipfmu.fmu.variables) as the FMI 2 ones. docs/FMI3.md says what it does and where it rests."""
from __future__ import annotations

import html
import json
import re
import shutil
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .. import __version__
from . import native
from .native import (C_HEADERS, DERIVATIVE_CONSTANT, DERIVATIVE_DEPENDENCIES, GENERATED, MODEL_IDENTIFIER,
                     OUTPUT_DEPENDENCIES, STATES, NativeBuildError)
from .modeldescription import _num  # the number format of both modelDescriptions
from .variables import ENUMERATIONS, UNITS, VARIABLES

C_FMI3 = ("fmi3/fmi3.c",)
#: what the FMI 2 FMU compiles (the core, the instance layer and whatever native.py adds to it: FMU_SOURCES where it
#: has C++ files besides the C), then the FMI 3 layer
C_SOURCES3 = tuple(getattr(native, "FMU_SOURCES", native.C_SOURCES)) + C_FMI3
#: the official FMI 3.0 headers (v3.0.2, BSD-2-Clause), in the tree beside fmi3.c
FMI3_HEADERS = ("fmi3/fmi3Functions.h", "fmi3/fmi3FunctionTypes.h", "fmi3/fmi3PlatformTypes.h")
#: the official FMI 2.0.5 headers (BSD-2-Clause; fmpy's copy ignores FMI2_FUNCTION_PREFIX), in the tree in
#: fmi3/fmi2headers/, copied into sources/fmi2/ (the instance layer includes fmi2Functions.h; an FMI 3 importer
#: provides only the FMI 3 headers)
FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: the instance layer's fmi2* names, hidden (fmi2Functions.h exports nothing when a prefix is defined)
DEFINES = {"FMI2_FUNCTION_PREFIX": "ship2_"}
#: FMI 3.0 platform tuples (FMI 3.0 2.5.1.4) -> (zig target, file suffix)
PLATFORMS3 = {
    "x86_64-linux": ("x86_64-linux-gnu.2.17", ".so"),
    "aarch64-linux": ("aarch64-linux-gnu.2.17", ".so"),
    "x86_64-windows": ("x86_64-windows-gnu", ".dll"),
    "x86_64-darwin": ("x86_64-macos.11.0", ".dylib"),
    "aarch64-darwin": ("aarch64-macos.11.0", ".dylib"),
}
N = len(VARIABLES)
VR_DER0 = N
VR_TIME = N + len(STATES)  # fmi3.c VR_TIME


def host_platform3():
    """The FMI 3 platform tuple of this machine's binaries, None when there is none."""
    return {"linux64": "x86_64-linux", "win64": "x86_64-windows"}.get(native.host_platform() or "")


def token() -> str:
    """instantiationToken: UUID-5 of the FMI 3 interface (changes with any variable, the version or the XML)."""
    payload = json.dumps([MODEL_IDENTIFIER, __version__, _render(None)], sort_keys=True)
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "urn:shipfmu-fmi3:" + payload)) + "}"


FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "Enumeration": "Enumeration"}


def _variable(v, vr: int) -> str:
    attrs = [("name", v.name), ("valueReference", str(vr)), ("description", v.description),
             ("causality", v.causality), ("variability", v.fmi_variability)]
    if v.declared_type:
        attrs.append(("declaredType", v.declared_type))
    for k, val in (("unit", v.unit), ("displayUnit", v.display_unit)):
        if val and v.type == "Real":
            attrs.append((k, val))
    for k, val in (("min", v.min), ("max", v.max)):
        if val is not None:
            attrs.append((k, _num(int(val) if v.type == "Integer" else float(val))))
    if v.causality != "output":
        attrs.append(("start", _num(v.start)))
    return f"    <{FMI3_TYPE[v.type]} " + " ".join(f"{k}={quoteattr(val)}" for k, val in attrs) + "/>"


def _render(tok) -> str:
    from .modeldescription import DEFAULT_EXPERIMENT, DESCRIPTION, LOG_CATEGORIES, MODEL_NAME, unit_definitions
    L = ['<?xml version="1.0" encoding="UTF-8"?>']
    root = {"fmiVersion": "3.0", "modelName": MODEL_NAME, "instantiationToken": tok or "",
            "description": DESCRIPTION, "author": "shipfmu developers", "version": __version__, "license": "MIT",
            "generationTool": f"shipfmu {__version__} (native C, FMI 3.0)", "variableNamingConvention": "flat"}
    L.append("<fmiModelDescription " + " ".join(f"{k}={quoteattr(v)}" for k, v in root.items()) + ">")
    common = {"modelIdentifier": MODEL_IDENTIFIER, "canBeInstantiatedOnlyOncePerProcess": "false",
              "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
              # issue 25 part 2 wires these (fmi3.c: THE PLACE TO WIRE)
              "providesDirectionalDerivatives": "true", "providesAdjointDerivatives": "true"}
    me = dict(common, needsCompletedIntegratorStep="true")
    cs = dict(common, canHandleVariableCommunicationStepSize="true", maxOutputDerivativeOrder="0",
              mightReturnEarlyFromDoStep="true", canReturnEarlyAfterIntermediateUpdate="false",
              hasEventMode="false", providesIntermediateUpdate="false")
    L.append("  <ModelExchange " + " ".join(f"{k}={quoteattr(v)}" for k, v in me.items()) + "/>")
    L.append("  <CoSimulation " + " ".join(f"{k}={quoteattr(v)}" for k, v in cs.items()) + "/>")
    L += unit_definitions()
    # the enumerations' items, for a reader (roll_model and restoring are Int32 variables: libcosim and the FMI 2
    # FMUs set them as integers, so they keep that type here)
    L.append("  <TypeDefinitions>")
    for tname, items in ENUMERATIONS.items():
        L.append(f"    <EnumerationType name={quoteattr(tname)}>")
        L += [f'      <Item name={quoteattr(n)} value="{k}" description={quoteattr(d)}/>' for k, (n, d) in items.items()]
        L.append("    </EnumerationType>")
    L.append("  </TypeDefinitions>")
    L.append("  <LogCategories>")
    for cname, cdesc in LOG_CATEGORIES.items():
        cdesc = cdesc.replace("fmi2Warning", "fmi3Warning").replace("fmi2Error", "fmi3Error")
        L.append(f"    <Category name={quoteattr(cname)} description={quoteattr(cdesc)}/>")
    L.append("  </LogCategories>")
    L.append("  <DefaultExperiment " + " ".join(f'{k}="{_num(v)}"' for k, v in DEFAULT_EXPERIMENT.items()) + "/>")
    L.append("  <ModelVariables>")
    L.append(f'    <Float64 name="time" valueReference="{VR_TIME}" causality="independent" variability="continuous" '
             'description="Simulation time" unit="s"/>')
    L += [_variable(v, i) for i, v in enumerate(VARIABLES)]
    vr = {v.name: i for i, v in enumerate(VARIABLES)}
    units = dict(zip(STATES, native.STATE_UNITS))
    for i, s in enumerate(STATES):
        unit = f' unit="{units[s]}"' if units[s] in UNITS else ""
        L.append(f'    <Float64 name="der({s})" valueReference="{VR_DER0 + i}" causality="local" '
                 f'variability="continuous" description="Time derivative of {s}" derivative="{vr[s]}"{unit}/>')
    L.append("  </ModelVariables>")
    L.append("  <ModelStructure>")
    # Outputs: their dependencies among the states and inputs as the FMI 2 FMU declares them (native.py
    # OUTPUT_DEPENDENCIES: ME computes outputs of the current states and inputs; over-declared for CS)
    for i, v in enumerate(VARIABLES):
        if v.causality == "output":
            deps = sorted(vr[d] for d in OUTPUT_DEPENDENCIES[v.name])
            kinds = " ".join("constant" if v.name in STATES else "dependent" for _ in deps)
            L.append(f'    <Output valueReference="{i}" dependencies="{" ".join(map(str, deps))}" '
                     f'dependenciesKind="{kinds}"/>')
    # the state derivatives: the exact Jacobian's pattern (native.py DERIVATIVE_DEPENDENCIES, tested against it)
    for i, s in enumerate(STATES):
        deps = sorted(DERIVATIVE_DEPENDENCIES[s], key=vr.__getitem__)
        kinds = " ".join("constant" if (s, d) in DERIVATIVE_CONSTANT else "dependent" for d in deps)
        L.append(f'    <ContinuousStateDerivative valueReference="{VR_DER0 + i}" '
                 f'dependencies="{" ".join(str(vr[d]) for d in deps)}" dependenciesKind="{kinds}"/>')
    L += [f'    <InitialUnknown valueReference="{i}"/>' for i, v in enumerate(VARIABLES) if v.causality == "output"]
    L += [f'    <InitialUnknown valueReference="{VR_DER0 + i}"/>' for i in range(len(STATES))]
    L.append("  </ModelStructure>")
    L.append("</fmiModelDescription>")
    return "\n".join(L) + "\n"


def render_xml3() -> str:
    """modelDescription.xml (fmiVersion 3.0) of dist/ship-fmi3.fmu, without generationDateAndTime."""
    return _render(token())


def build_description_xml3() -> str:
    """sources/buildDescription.xml (FMI 3.0 2.5.1.5): the C files in link order, relative to sources/; the FMI 2
    headers the instance layer includes are in sources/fmi2/, the FMI 3 ones the importer provides (also in
    sources/fmi3/)."""
    files = "".join(f'      <SourceFile name="{f}"/>\n' for f in C_SOURCES3 if not f.endswith(".cpp"))
    defs = "".join(f'      <PreprocessorDefinition name="{k}" value="{v}"/>\n' for k, v in DEFINES.items())
    cxx = [f for f in C_SOURCES3 if f.endswith(".cpp")]  # native.py's C++ set, as its buildDescription has it
    cxx_set = ("" if not cxx else
               f'    <SourceFileSet language="C++20" compilerOptions="{getattr(native, "CXX_OPTIONS", "")}">\n' +
               "".join(f'      <SourceFile name="{f}"/>\n' for f in cxx) + "    </SourceFileSet>\n")
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier="{MODEL_IDENTIFIER}" description="the FMI 3.0 layer (fmi3/) over '
            'the instance layer (fmi2/, its fmi2* functions prefixed and not exported) and the C core (model/); '
            'Co-Simulation and Model Exchange in one binary">\n'
            '    <SourceFileSet language="C99" compilerOptions="-ffp-contract=off">\n'
            f"{files}{defs}"
            '    </SourceFileSet>\n'
            f"{cxx_set}"
            '    <Library name="m" external="true" description="the C math library (libm; part of the C runtime on '
            'Windows and macOS)"/>\n'
            '  </BuildConfiguration>\n</fmiBuildDescription>\n')


def _sources_dir3(gen: Path) -> Path:
    """native._sources_dir with the FMI 3 layer, its headers, fmpy's FMI 2 headers in fmi2/, and variables.h of
    the FMI 3 instantiationToken."""
    native._sources_dir(gen)
    src = native.csources()
    for f in C_FMI3 + FMI3_HEADERS:
        if src is None or not (src / f).is_file():
            raise NativeBuildError(f"the C source {f} is missing from {src}: reinstall shipfmu")
        (gen / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src / f, gen / f)
    for h in FMI2_HEADERS:
        shutil.copy2(src / "fmi3" / "fmi2headers" / h, gen / "fmi2" / h)
    (gen / "fmi2" / "variables.h").write_text(native.variables_header(token()), encoding="utf-8")
    return gen


def _compile(src: Path, out: Path, target=None, cc=None) -> Path:
    return native.compile_shared(list(cc) + [f"-D{k}={v}" for k, v in DEFINES.items()], src, C_SOURCES3, out,
                                 target, fmi=False)


def build_binaries3(src: Path, stage: Path, platforms=None, log=print) -> dict:
    """binaries/<tuple>/ShipNative.<ext> for each FMI 3 platform asked (default: all a compiler is there for)."""
    cc, zig = native.system_cc(), native.zig_cc()
    wanted = list(platforms) if platforms else list(PLATFORMS3)
    done, missing = {}, []
    for plat in wanted:
        target, ext = PLATFORMS3[plat]
        d = stage / "binaries" / plat
        d.mkdir(parents=True, exist_ok=True)
        lib = d / (MODEL_IDENTIFIER + ext)
        if plat == "x86_64-linux" and cc:
            _compile(src, lib, cc=[cc])
            done[plat] = f"x86_64 Linux, {native.glibc_floor(lib)} (libc, libm), built with {Path(cc).name}"
        elif zig is None:
            missing.append(plat)
            shutil.rmtree(d)
            continue
        else:
            log(f"  binaries/{plat}/{lib.name}: compiling with zig cc (its first build for a target also compiles that "
                "target's C runtime: minutes) ...")
            _compile(src, lib, target, cc=zig)
            done[plat] = {"x86_64-linux": f"x86_64 Linux, {native.glibc_floor(lib)}",
                          "aarch64-linux": f"aarch64 Linux, {native.glibc_floor(lib)}",
                          "x86_64-windows": "64-bit Windows 10 or later (the Universal C Runtime), kernel32 only besides",
                          "x86_64-darwin": "macOS 11 or later, x86_64, libSystem only",
                          "aarch64-darwin": "macOS 11 or later, arm64, libSystem only"}[plat] + \
                ("" if plat == "x86_64-linux" else "; built with zig cc")
        log(f"  binaries/{plat}/{lib.name}: {done[plat]}")
    native.refuse_or_skip(missing, "x86_64-linux" in missing, bool(platforms) or not done, log)
    return done


def documentation_html3(binaries: dict) -> str:
    """documentation/index.html: the model's page (archive.documentation_html) with this FMU's runtime section."""
    from .archive import documentation_html as python_doc
    rows = "".join(f'<li><a href="../binaries/{p}/{MODEL_IDENTIFIER}{PLATFORMS3[p][1]}"><code>binaries/{p}/'
                   f'{MODEL_IDENTIFIER}{PLATFORMS3[p][1]}</code></a>: {html.escape(need)}</li>'
                   for p, need in binaries.items())
    runtime = f"""<h2>Runtime</h2>
<p>This is the FMI 3.0 build (modelIdentifier <code>{MODEL_IDENTIFIER}</code>): the C core and the instance layer of
the native FMI 2.0 FMU under an FMI 3.0 layer (<code>sources/fmi3/fmi3.c</code>), Co-Simulation and Model Exchange,
no Python at run time. Co-Simulation may return early from <code>fmi3DoStep</code> (mightReturnEarlyFromDoStep):
at the last good internal step when the ship capsizes or exceeds the Froude-number limit (terminateSimulation),
or after the internal-step cap. Binaries:</p>
<ul>{rows}</ul>
<p>Any other platform: compile <code>sources/</code> as <a href="../sources/buildDescription.xml">
<code>sources/buildDescription.xml</code></a> says (define FMI2_FUNCTION_PREFIX=ship2_; -ffp-contract=off for results
identical to the Python core). Terminals: <a href="../terminalsAndIcons/terminalsAndIcons.xml">
<code>terminalsAndIcons/terminalsAndIcons.xml</code></a>.</p>
"""
    doc = python_doc().replace("(FMI 2.0 co-simulation, ", "(FMI 3.0 Co-Simulation and Model Exchange, ", 1)
    out, n = re.subn(r"<h2>Runtime</h2>.*?(?=<h2>References</h2>)", lambda _: runtime, doc, count=1, flags=re.S)
    if n != 1:
        raise NativeBuildError("shipfmu.fmu.archive.documentation_html() changed shape: no Runtime section")
    return out


#: FMI-LS-REF (org.fmi-standard.fmi-ls-ref 1.0.0-alpha.1, as the Reference-FMUs ship theirs): the directory in
#: extra/, the outputs recorded, and the runs: (file stem, description, stop time [s], rudder input [rad] or None)
LS_REF = "extra/org.fmi-standard.fmi-ls-ref"
REF_OUTPUTS = ("x", "y", "psi", "phi", "u", "v", "r", "p", "rudder_angle", "shaft_rpm", "U", "Fn")
REF_RUNS = (("Ship", "Output of the default experiment (Co-Simulation, stepSize 0.1 s, the start values)", None, None),
            ("Ship_turn35", "Output of a 35 deg starboard turning circle (Co-Simulation, 0.1 s steps, 600 s; the "
                            "input: Ship_turn35_in.csv)", 600.0, 0.6108652381980153))


def reference_results(fmu: Path) -> dict:
    """{file name in LS_REF: bytes}: the manifest and the runs of REF_RUNS through fmpy on `fmu` (Co-Simulation, its
    x86_64-linux binary: the numbers every platform's binary gives to 1e-9, tests/test_fmi3_hosts.py)."""
    import fmpy
    from .modeldescription import DEFAULT_EXPERIMENT
    files, related = {}, []

    def csv(names, cols) -> bytes:
        rows = [",".join(names)] + [",".join(repr(float(c[i])) for c in cols) for i in range(len(cols[0]))]
        return ("\n".join(rows) + "\n").encode()

    for stem, description, stop, rudder in REF_RUNS:
        kw = dict(stop_time=stop or DEFAULT_EXPERIMENT["stopTime"], step_size=DEFAULT_EXPERIMENT["stepSize"],
                  output_interval=1.0, output=list(REF_OUTPUTS), fmi_type="CoSimulation", validate=False)
        if rudder is not None:
            kw["start_values"] = {"rudder": rudder}
            files[f"{stem}_in.csv"] = csv(["time", "rudder"], [[0.0, stop], [rudder, rudder]])
            related.append((f"{stem}_in.csv", "testcase", f"Input of {stem}_out.csv (fmusim --input-file)"))
        r = fmpy.simulate_fmu(str(fmu), **kw)
        files[f"{stem}_out.csv"] = csv(["time", *REF_OUTPUTS], [r["time"], *(r[k] for k in REF_OUTPUTS)])
        related.append((f"{stem}_out.csv", "result", description))
    rel = "".join(f'    <Related type="text/csv" source="{s}" role="{role}" description={quoteattr(d)}/>\n'
                  for s, role, d in related)
    files["fmi-ls-manifest.xml"] = (
        '<?xml version="1.0" encoding="UTF-8"?>\n<fmiReferences\n'
        '    xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"\n'
        '    xmlns:fmi-ls="http://fmi-standard.org/fmi-ls-manifest"\n'
        '    fmi-ls:fmi-ls-name="org.fmi-standard.fmi-ls-ref"\n    fmi-ls:fmi-ls-version="1.0.0-alpha.1"\n'
        '    fmi-ls:fmi-ls-description="Layered Standard providing information on related files included in an '
        f'FMU.">\n{rel}</fmiReferences>\n').encode()
    return files


def build_fmi3(dest: str | Path = "dist/ship-fmi3.fmu", platforms=None, log=print) -> Path:
    """Build the FMI 3.0 FMU at `dest` (platforms: FMI 3 tuples; default every one a compiler is there for).

    `dest` must end in .fmu and be new or an earlier FMU of ours (output.check_fmu_output: OutputRefused, before
    compiling); the archive is written beside it and renamed over it once complete."""
    from .output import check_fmu_output, replacing
    dest = check_fmu_output(dest, None, "dest").resolve()
    with tempfile.TemporaryDirectory(prefix="shipfmu_fmi3_") as tmp:
        tmp = Path(tmp)
        src = _sources_dir3(tmp / "sources")
        stage = tmp / "fmu"
        binaries = build_binaries3(src, stage, platforms, log)
        from .modeldescription import stamp, terminals_xml
        xml = stamp(render_xml3())
        with replacing(dest) as part:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("modelDescription.xml", xml)
                for plat in PLATFORMS3:
                    if plat in binaries:
                        name = MODEL_IDENTIFIER + PLATFORMS3[plat][1]
                        z.write(stage / "binaries" / plat / name, f"binaries/{plat}/{name}")
                for f in C_SOURCES3 + C_HEADERS + FMI3_HEADERS + GENERATED + tuple("fmi2/" + h for h in FMI2_HEADERS):
                    z.write(src / f, f"sources/{f}")
                z.writestr("sources/buildDescription.xml", build_description_xml3())
                z.writestr("terminalsAndIcons/terminalsAndIcons.xml", terminals_xml())
                z.writestr("documentation/index.html", documentation_html3(binaries))
            # the reference results, run on this machine's binary (none when it was not built: said, not faked)
            if "x86_64-linux" in binaries and host_platform3() == "x86_64-linux":
                ref = reference_results(part)
                with zipfile.ZipFile(part, "a", zipfile.ZIP_DEFLATED) as z:
                    for name, data in ref.items():
                        z.writestr(f"{LS_REF}/{name}", data)
            else:
                log(f"  {LS_REF}/: left out (the reference results are run on an x86_64-linux binary built here)")
    return dest

