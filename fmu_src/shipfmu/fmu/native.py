"""Build the native FMU (dist/ship-native.fmu): the C twin of the Python core behind an FMI 2.0
layer in C, Co-Simulation and Model Exchange in one FMU, no Python at run time.

The C sources are fmu_src/native/ of a source checkout (model/: the core; fmi2/: the FMI 2.0 layer;
test/: the ctypes hook of the agreement tests), installed as the package data shipfmu/_csrc/
(pip install . maps that directory there; `csources` finds either). Two headers are generated here at
build time, never committed, so that the C code and the modelDescription come from the same
tables as the pythonfmu FMU: `variables.h` (value references, types, causalities, starts, the
range rules of the hardening design) from shipfmu.fmu.variables, `nonaka_table.h` (the
free-surface table) from nonaka_table.json, `s175_kn.h` (the cross-curve interpolant of restoring 3:
shipfmu.model.restoring's coefficients of s175_kn.json) and `propeller_4q.h` (the four-quadrant series
and the astern estimates) from propeller_4q.json.

Compilers: the system `cc` for linux64; the `ziglang` wheel (`pip install ziglang`, the extra
`native`) cross-compiles win64 and darwin64 (x86_64 + arm64 in one universal dylib) and, when
there is no system cc, linux64 too. FMI headers come from fmpy's package (fmpy/c-code).
"""
from __future__ import annotations

import html
import json
import math
import os
import platform
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path
from typing import Optional

from .. import __version__
from .archive import NATIVE_IDENTIFIER as MODEL_IDENTIFIER, is_native, model_identifier  # noqa: F401
from .variables import ENUMERATIONS, GM_MAX, TIME_MAX, VARIABLES

#: the package directory (shipfmu/), where an installed package keeps the C sources (_csrc)
PKG = Path(__file__).resolve().parent.parent
#: compiled into the FMU, in link order (generated headers aside)
#: model/ is the C core (the twin of the Python core, no FMI), fmi2/ the FMI 2.0 layer over it (the split of
#: the Modelica Reference-FMUs: an FMI 3 layer can sit beside fmi2/ without touching model/); paths are
#: relative to fmu_src/native (and to the FMU's sources/)
C_CORE = ("model/pycompat.c", "model/hull.c", "model/propeller.c", "model/rudder.c", "model/actuators.c",
          "model/free_surface.c", "model/wind.c", "model/restoring.c", "model/waves.c", "model/dynamics.c", "model/integrator.c", "model/simulator.c",
          "model/outputs.c")
#: the directional derivatives: jacobian.c (C) over dual.cpp, the physics files compiled again as C++ dual numbers
#: (the one C++ file: CXX_SOURCES, compiled with CXXFLAGS, linked with the C)
C_AD = ("model/jacobian.c",)
CXX_SOURCES = ("model/dual.cpp",)
C_FMI2 = ("fmi2/instance.c", "fmi2/variables.c", "fmi2/states.c", "fmi2/cs.c", "fmi2/me.c", "fmi2/derivatives.c")
C_SOURCES = C_CORE + C_AD + C_FMI2  # the C files; the FMU is C_SOURCES + CXX_SOURCES
FMU_SOURCES = C_SOURCES + CXX_SOURCES
C_HEADERS = ("model/data.h", "model/ship.h", "model/real.h", "model/dual.h", "fmi2/fmi2.h")
#: generated at build time, each beside the files that include it
GENERATED = ("fmi2/variables.h", "model/nonaka_table.h", "model/s175_kn.h", "model/propeller_4q.h", "model/s175_waves.h",
             "model/s175_gz_waves.h")
#: the test library (ctypes): the core without FMI and test/testhook.c, its flat interface (not in the FMU)
CORE_SOURCES = C_CORE + C_AD + ("test/testhook.c",) + CXX_SOURCES


def csources() -> Optional[Path]:
    """The directory of the C sources: an installed package's shipfmu/_csrc, else the checkout's
    fmu_src/native; None when neither holds them all."""
    for d in (PKG / "_csrc", PKG.parent / "native"):
        if all((d / f).is_file() for f in FMU_SOURCES + C_HEADERS):
            return d
    return None


NATIVE_SRC = csources() or PKG.parent / "native"
#: no fused multiply-add (it would change the last bits against CPython) and no fast-math
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-ffp-contract=off", "-fno-fast-math", "-fvisibility=hidden",
          "-Wall", "-Wextra")
#: dual.cpp (the directional derivatives): C++ with nothing of its runtime or library, so that the C driver links
#: it and the binary needs no libc++ / libstdc++; the same floating-point flags as the C
CXXFLAGS = ("-x", "c++", "-std=c++20", "-O2", "-fPIC", "-ffp-contract=off", "-fno-fast-math", "-fvisibility=hidden",
            "-fno-exceptions", "-fno-rtti", "-fno-threadsafe-statics", "-nostdinc++", "-Wall", "-Wextra")
#: what a host building sources/ must pass for dual.cpp (buildDescription.xml)
CXX_OPTIONS = "-ffp-contract=off -fno-exceptions -fno-rtti -fno-threadsafe-statics -nostdinc++"
#: state order of the C core (and of dynamics.STATE_NAMES) and the output each state is
STATES = ("u", "v", "r", "x", "y", "psi", "p", "phi", "rudder_angle", "shaft_rpm")
STATE_UNITS = ("m/s2", "rad/s2", "rad/s2", "m/s", "m/s", "rad/s", "rad/s2", "rad/s", "rad/s", "rpm/s")
OUTPUT_ENUM = {"x": "OUT_x", "y": "OUT_y", "psi": "OUT_psi", "phi": "OUT_phi", "u": "OUT_u", "v": "OUT_v",
               "r": "OUT_r", "p": "OUT_p", "rudder_angle": "OUT_rudder_angle", "shaft_rpm": "OUT_shaft_rpm",
               "U": "OUT_U", "beta": "OUT_beta", "Fn": "OUT_Fn", "sog": "OUT_sog", "cog": "OUT_cog",
               "X_wind": "OUT_X_wind", "Y_wind": "OUT_Y_wind", "K_wind": "OUT_K_wind", "N_wind": "OUT_N_wind",
               "wind_speed_rel": "OUT_wind_speed_rel", "wind_angle_rel": "OUT_wind_angle_rel",
               **{k: "OUT_" + k for k in ("wave_elevation", "X_wave", "Y_wave", "K_wave", "N_wave", "X_drift", "Y_drift",
                                          "N_drift", "heave", "pitch", "GZ_wave")}}

#: the states and inputs each output is a function of (simulator.c ship_simulator_outputs, wind.c): a state output
#: is the state itself; U, beta, Fn of the speed; sog, cog over the ground (the current); the wind outputs of the
#: relative wind (current and wind) and K_wind of the heeling arm (GM) too
_KIN = ("u", "v", "psi", "phi", "current_speed", "current_direction")
_WIND = _KIN + ("wind_speed", "wind_direction")
OUTPUT_DEPENDENCIES = dict({s: (s,) for s in STATES}, U=("u", "v"), beta=("u", "v"), Fn=("u", "v"), sog=_KIN, cog=_KIN,
                           wind_speed_rel=_WIND, wind_angle_rel=_WIND,
                           X_wind=_WIND, Y_wind=_WIND, K_wind=_WIND + ("GM",), N_wind=_WIND,
                           # the waves (and time): the phase at the ship's place, the relative heading, the sea's
                           # height now; the roll moment's lever to G; the mean drift of the heading alone; the
                           # righting-lever change of the heel too
                           **{k: d + ("wave_height_factor",) for k, d in dict(
                               wave_elevation=("x", "y"), heave=("x", "y", "psi"), pitch=("x", "y", "psi"),
                               X_wave=("x", "y", "psi"), Y_wave=("x", "y", "psi"), N_wave=("x", "y", "psi"),
                               K_wave=("x", "y", "psi", "GM"), X_drift=("psi",), Y_drift=("psi",), N_drift=("psi",),
                               GZ_wave=("x", "y", "psi", "phi")).items()})

#: the states and inputs each state derivative is a function of (dynamics.c ship_derivatives, and the seaway's loads
#: through loads_now: the place, heading, heel, GM's lever arm and the height factor), over every roll model,
#: restoring, wind and sea (one ModelStructure serves them all); tests/test_directional_derivatives.py checks it
#: against the exact Jacobian both ways. der(phi) = p is the one "constant" dependency (FMI 2.0.4 §2.2.8).
_SEA = ("x", "y", "psi", "wave_height_factor")
_AIR = ("current_speed", "current_direction", "wind_speed", "wind_direction")
_FORCES = ("u", "v", "r", "phi", "rudder_angle", "shaft_rpm") + _SEA + _AIR
DERIVATIVE_DEPENDENCIES = dict(
    u=_FORCES + ("X_ext",),
    **{s: _FORCES + ("p", "GM", "Y_ext", "K_ext", "N_ext") for s in ("v", "r", "p")},
    x=("u", "v", "psi", "phi", "current_speed", "current_direction"),
    y=("u", "v", "psi", "phi", "current_speed", "current_direction"),
    psi=("r", "phi"), phi=("p",), rudder_angle=("rudder_angle", "rudder"), shaft_rpm=("shaft_rpm", "rpm"))
DERIVATIVE_CONSTANT = {("phi", "p")}


def _range_text(v) -> str:
    """The tail of variables.range_error's message for v: ' must be in [lo, hi] unit (why)'."""
    from .variables import _fmt
    unit = f" {v.unit}" if v.unit else ""
    lo = _fmt(v.min) if v.min is not None else "-inf"
    hi = _fmt(v.max) if v.max is not None else "inf"
    return f" must be in {'(' if v.min_open else '['}{lo}, {hi}]{unit}" + (f" ({v.why})" if v.why else "")


#: (platform directory, zig target(s), file name); darwin64 is a universal x86_64 + arm64 dylib
PLATFORMS = {
    "linux64": (("x86_64-linux-gnu.2.17",), f"{MODEL_IDENTIFIER}.so"),
    "win64": (("x86_64-windows-gnu",), f"{MODEL_IDENTIFIER}.dll"),
    "darwin64": (("x86_64-macos.11.0", "aarch64-macos.11.0"), f"{MODEL_IDENTIFIER}.dylib"),
}


class NativeBuildError(RuntimeError):
    """The native FMU cannot be built here (a missing compiler, header or source)."""


# --------------------------------------------------------------------------- generated headers

def _c(x) -> str:
    """A C literal of a Python number that reads back to the same double (repr is round-trip)."""
    if isinstance(x, bool):
        return "1.0" if x else "0.0"
    x = float(x)
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "-HUGE_VAL"
    r = repr(x)
    return r if ("." in r or "e" in r) else r + ".0"


def _cstr(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def variables_header(guid: str) -> str:
    """variables.h: the variable table of shipfmu.fmu.variables and the range rules, as C data."""
    names = [v.name for v in VARIABLES]
    for n in STATES + tuple(OUTPUT_ENUM):
        if n not in names:
            raise NativeBuildError(f"variable {n} of the native FMU is not in shipfmu.fmu.variables")
    L = ["/* Generated by shipfmu.fmu.native from shipfmu/fmu/variables.py; do not edit. */",
         "#ifndef SHIP_VARIABLES_H", "#define SHIP_VARIABLES_H", "#include <math.h>", "",
         f"#define SHIP_MODEL_IDENTIFIER {_cstr(MODEL_IDENTIFIER)}",
         f"#define SHIP_GUID {_cstr(guid)}",
         f"#define SHIP_VERSION {_cstr(__version__)}",
         f"#define N_VARIABLES {len(VARIABLES)}",
         f"#define GM_MAX {_c(GM_MAX)}",
         f"#define TIME_MAX {_c(TIME_MAX)}",
         f"#define VR_DER0 {len(VARIABLES)} /* der(state i) has value reference VR_DER0 + i */", "",
         "enum {"]
    L += [f"    VR_{v.name} = {i}," for i, v in enumerate(VARIABLES)]
    L += ["};", "", "enum { VT_REAL, VT_INTEGER, VT_BOOLEAN, VT_ENUMERATION };",
          "enum { VC_INPUT, VC_OUTPUT, VC_PARAMETER };",
          "typedef struct { const char *name; int type; int causality; double start; const char *unit; "
          "int output; int has_range; double lo, hi; int lo_open, hi_open; const char *interval; } VarInfo;",
          "/* output: 1 + OUT_* index for outputs, 0 otherwise */",
          "static const VarInfo VARIABLES[N_VARIABLES] = {"]
    types = {"Real": "VT_REAL", "Integer": "VT_INTEGER", "Boolean": "VT_BOOLEAN", "Enumeration": "VT_ENUMERATION"}
    caus = {"input": "VC_INPUT", "output": "VC_OUTPUT", "parameter": "VC_PARAMETER"}
    for v in VARIABLES:
        start = "0.0" if v.start is None else _c(v.start)
        out = f"1 + {OUTPUT_ENUM[v.name]}" if v.causality == "output" else "0"
        ranged = v.type in ("Real", "Integer") and (v.min is not None or v.max is not None)
        lo = -math.inf if v.min is None else v.min
        hi = math.inf if v.max is None else v.max
        L.append(f"    {{{_cstr(v.name)}, {types[v.type]}, {caus[v.causality]}, {start}, {_cstr(v.unit or '')}, "
                 f"{out}, {int(ranged)}, {_c(lo)}, {_c(hi)}, {int(v.min_open)}, 0, "
                 f"{_cstr(_range_text(v) if ranged else '')}}},")
    L += ["};", "", "/* roll_model items */", "static const char *const ROLL_MODEL_NAMES[] = {\"\", " +
          ", ".join(_cstr(n) for n, _ in ENUMERATIONS["RollModel"].values()) + "};", "", "#endif", ""]
    return "\n".join(L)


def nonaka_header(path: Path = PKG / "model" / "nonaka_table.json") -> str:
    """nonaka_table.h: the free-surface table of nonaka_table.json as C arrays (the same doubles)."""
    d = json.loads(Path(path).read_text(encoding="utf-8"))
    n = len(d["SL"])
    L = ["/* Generated by shipfmu.fmu.native from shipfmu/model/nonaka_table.json; do not edit. */",
         "#ifndef NONAKA_TABLE_H", "#define NONAKA_TABLE_H",
         f"#define NONAKA_N {n}L", f"#define NONAKA_KAPPA0 {_c(d['kappa0'])}",
         f"#define NONAKA_DKAPPA {_c(d['dkappa'])}", f"#define NONAKA_FN_MIN {_c(d['fn_min'])}",
         f"#define NONAKA_FN_MAX {_c(d['fn_max'])}"]
    for k in ("SL", "SM", "TL", "TM"):
        if len(d[k]) != n:
            raise NativeBuildError(f"{path}: column {k} has {len(d[k])} entries, SL has {n}")
        L.append(f"static const double NONAKA_{k}[{n}] = {{")
        vals = [_c(x) for x in d[k]]
        L += ["    " + ", ".join(vals[i:i + 6]) + "," for i in range(0, n, 6)]
        L.append("};")
    L += ["#endif", ""]
    return "\n".join(L)


def s175_kn_header(path: Path = PKG / "model" / "s175_kn.json") -> str:
    """s175_kn.h: the cross-curve interpolant of restoring.py (its coefficients of s175_kn.json, the same doubles:
    the C evaluates the polynomial, never recomputes it)."""
    from ..model.restoring import load_cross_curves
    cc = load_cross_curves(Path(path))
    n = len(cc.C)
    L = ["/* Generated by shipfmu.fmu.native from shipfmu/model/s175_kn.json (shipfmu.model.restoring's "
         "interpolant); do not edit. */", "#ifndef S175_KN_H", "#define S175_KN_H",
         f"#define S175_N {n}L /* intervals */", f"#define S175_DPHI {_c(cc.dphi)} /* [rad] */",
         f"#define S175_KM_HULL {_c(cc.KM_hull)} /* [m] */",
         f"#define S175_PHI_DECK_EDGE {_c(cc.phi_deck_edge)} /* [rad] */",
         f"static const double S175_C[{n}][5] = {{ /* R = c0 + t (c1 + t (c2 + t (c3 + t c4))) [m] */"]
    L += ["    {" + ", ".join(_c(x) for x in row) + "}," for row in cc.C]
    L += ["};", "#endif", ""]
    return "\n".join(L)


def s175_waves_header(path: Path = PKG / "model" / "s175_waves.json") -> str:
    """s175_waves.h: the wave database as waves.table_of reads it from s175_waves.json (the ω = 0 and cut-off
    columns added in Python: the C core gets the same doubles)."""
    import json
    from ..model.waves import NQ, table_of
    tab = table_of(json.loads(Path(path).read_text(encoding="utf-8")))
    nb, nw = len(tab.rows), len(tab.omega)
    L = ["/* Generated by shipfmu.fmu.native from shipfmu/model/s175_waves.json (waves.table_of); do not edit. */",
         "#ifndef S175_WAVES_H", "#define S175_WAVES_H",
         f"#define SHIP_WAVE_NB {nb}", f"#define SHIP_WAVE_NW {nw}", f"#define SHIP_WAVE_DBETA {_c(tab.dbeta)} /* [rad] */",
         f"static const double SHIP_WAVE_OMEGA[{nw}] = {{" + ", ".join(_c(w) for w in tab.omega) + "};",
         f"#define SHIP_WAVE_VOLUME {_c(tab.volume)} /* the mesh's [m^3] */",
         f"static const double SHIP_WAVE_A[4][{nw}] = {{ /* A11, A22, A42, A62 [kg, kg m] */"]
    L += ["    {" + ", ".join(_c(x) for x in a) + "}," for a in tab.added_mass]
    L += ["};",
         f"static const double SHIP_WAVE_ROWS[{nb}][{nw}][{NQ}] = {{"]
    for row in tab.rows:
        L.append("    {")
        L += ["        {" + ", ".join(_c(x) for x in col) + "}," for col in row]
        L.append("    },")
    L += ["};", "#endif", ""]
    return "\n".join(L)


def s175_gz_waves_header(path: Path = PKG / "model" / "s175_gz_waves.json") -> str:
    """s175_gz_waves.h: the righting-lever change in waves as restoring_waves.table_of reads it (the same doubles)."""
    import json
    from ..model.restoring_waves import table_of
    t = table_of(json.loads(Path(path).read_text(encoding="utf-8")))
    n = len(t.data)
    L = ["/* Generated by shipfmu.fmu.native from shipfmu/model/s175_gz_waves.json (restoring_waves.table_of); do not "
         "edit. */", "#ifndef S175_GZ_WAVES_H", "#define S175_GZ_WAVES_H",
         f"#define GZW_NPHI {t.nphi}", f"#define GZW_DPHI {_c(t.dphi)} /* [rad] */", f"#define GZW_NLAM {len(t.lam)}",
         f"#define GZW_DH {_c(t.dH)} /* [m] */", f"#define GZW_NH {t.nH}", f"#define GZW_NXI {t.nxi}",
         f"static const double GZW_LAM[{len(t.lam)}] = {{" + ", ".join(_c(v) for v in t.lam) + "};",
         f"static const double GZW_DATA[{n}] = {{ /* dKN [m], [phi][lambda][H][xi] */"]
    vals = [_c(v) for v in t.data]
    L += ["    " + ", ".join(vals[i:i + 8]) + "," for i in range(0, n, 8)]
    L += ["};", "#endif", ""]
    return "\n".join(L)


def propeller_4q_header(path: Path = PKG / "model" / "propeller_4q.json") -> str:
    """propeller_4q.h: the SR-108's four-quadrant series and astern estimates as data.four_quadrant reads them
    from propeller_4q.json (the P/D interpolation done once, in Python: the C core gets the same doubles)."""
    from ..model.data import four_quadrant
    q = four_quadrant(Path(path))
    if len(q.A_T) != len(q.B_T):
        raise NativeBuildError(f"{path}: A_T has {len(q.A_T)} terms, B_T {len(q.B_T)}")
    n = len(q.A_T)
    L = ["/* Generated by shipfmu.fmu.native from shipfmu/model/propeller_4q.json (data.four_quadrant); do not edit. */",
         "#ifndef PROPELLER_4Q_H", "#define PROPELLER_4Q_H",
         f"#define FOURQ_N {n}", f"#define FOURQ_S {_c(q.s)}", f"#define FOURQ_J0 {_c(q.J0)}",
         f"#define ASTERN_T_A {_c(q.t_A)}", f"#define ASTERN_J_A {_c(q.J_A)}", f"#define ASTERN_K_H {_c(q.k_H)}",
         f"#define ASTERN_KAPPA_R {_c(q.kappa_R)}", f"#define ASTERN_C_REV {_c(q.c_rev)}",
         "#ifdef PROPELLER_4Q_TABLE /* the arrays only where they are used (propeller.c) */"]
    for k, vals in (("A_T", q.A_T), ("B_T", q.B_T)):
        L.append(f"static const double FOURQ_{k}[{n}] = {{")
        v = [_c(x) for x in vals]
        L += ["    " + ", ".join(v[i:i + 4]) + "," for i in range(0, n, 4)]
        L.append("};")
    L += ["#endif", "#endif", ""]
    return "\n".join(L)


# --------------------------------------------------------------------------- modelDescription

def guid() -> str:
    """UUID-5 of the native interface (changes with any variable, the version or the C layer's XML)."""
    from .modeldescription import render
    payload = json.dumps([MODEL_IDENTIFIER, __version__, render()], sort_keys=True)
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "urn:shipfmu-native:" + payload)) + "}"


def render_xml() -> str:
    """modelDescription.xml of the native FMU: shipfmu.fmu.modeldescription.render() (the same variables,
    value references, units, starts and structure as dist/ship.fmu) turned into CS + ME: a distinct
    modelIdentifier, no execution tool, the state derivatives appended, SourceFiles."""
    from .modeldescription import render
    xml = render()
    g = guid()
    xml, n = re.subn(r'guid="\{[^"]*\}"', f'guid="{g}"', xml, count=1)
    xml = re.sub(r'generationTool="[^"]*"', f'generationTool="shipfmu {__version__} (native C)"', xml, count=1)
    m = re.search(r"  <CoSimulation ([^>]*)/>\n", xml)
    if n != 1 or m is None:
        raise NativeBuildError("shipfmu.fmu.modeldescription.render() changed shape: no guid or CoSimulation element")
    attrs = dict(re.findall(r'(\w+)="([^"]*)"', m.group(1)))
    attrs.update(modelIdentifier=MODEL_IDENTIFIER, needsExecutionTool="false",
                 canNotUseMemoryManagementFunctions="false", providesDirectionalDerivative="true",
                 canBeInstantiatedOnlyOncePerProcess="false", canGetAndSetFMUstate="true",
                 canSerializeFMUstate="true")
    files = "".join(f'      <File name="{f}"/>\n' for f in FMU_SOURCES)
    src = f"    <SourceFiles>\n{files}    </SourceFiles>\n"
    cs = " ".join(f'{k}="{v}"' for k, v in attrs.items())
    me_keys = ("modelIdentifier", "needsExecutionTool", "completedIntegratorStepNotNeeded",
               "canBeInstantiatedOnlyOncePerProcess", "canNotUseMemoryManagementFunctions",
               "canGetAndSetFMUstate", "canSerializeFMUstate", "providesDirectionalDerivative")
    me_attrs = dict(attrs, completedIntegratorStepNotNeeded="false")
    me = " ".join(f'{k}="{me_attrs[k]}"' for k in me_keys)
    xml = xml.replace(m.group(0), f"  <ModelExchange {me}>\n{src}  </ModelExchange>\n"
                                  f"  <CoSimulation {cs}>\n{src}  </CoSimulation>\n")
    # the state derivatives: der(<state>) after the table's variables (value references from N)
    index = {v.name: i + 1 for i, v in enumerate(VARIABLES)}
    N = len(VARIABLES)
    der = []
    for i, s in enumerate(STATES):
        der.append(f"    <!-- index {N + i + 1} -->\n"
                   f'    <ScalarVariable name="der({s})" valueReference="{N + i}" '
                   f'description="Time derivative of {s}" causality="local" variability="continuous">\n'
                   f'      <Real derivative="{index[s]}"/>\n    </ScalarVariable>')
    xml = xml.replace("  </ModelVariables>", "\n".join(der) + "\n  </ModelVariables>", 1)
    # Outputs: what each depends on among the knowns of Model Exchange (the states and the inputs; ME outputs are
    # computed from the current ones at fmi2GetReal). One ModelStructure serves both interfaces: in Co-Simulation
    # the outputs change only at a step (no direct feedthrough), so the inputs listed are over-declared there,
    # which is conservative. Derivatives: DERIVATIVE_DEPENDENCIES; InitialUnknowns keep no dependencies attribute (all knowns).
    outs = re.search(r"    <Outputs>\n(.*?)    </Outputs>\n", xml, flags=re.S)
    rows = []
    for line in outs.group(1).splitlines():
        i = int(re.search(r'index="(\d+)"', line).group(1))
        name = VARIABLES[i - 1].name
        deps = sorted(index[d] for d in OUTPUT_DEPENDENCIES[name])
        kinds = " ".join("constant" if name in STATES else "dependent" for _ in deps)
        rows.append(f'      <Unknown index="{i}" dependencies="{" ".join(map(str, deps))}" dependenciesKind="{kinds}"/>\n')
    xml = xml.replace(outs.group(0), "    <Outputs>\n" + "".join(rows) + "    </Outputs>\n", 1)
    drows = []
    for i, s in enumerate(STATES):
        deps = sorted(DERIVATIVE_DEPENDENCIES[s], key=index.__getitem__)
        kinds = " ".join("constant" if (s, d) in DERIVATIVE_CONSTANT else "dependent" for d in deps)
        drows.append(f'      <Unknown index="{N + i + 1}" dependencies="{" ".join(str(index[d]) for d in deps)}" '
                     f'dependenciesKind="{kinds}"/>\n')
    ders = "".join(f'      <Unknown index="{N + i + 1}"/>\n' for i in range(len(STATES)))
    xml = xml.replace("    <InitialUnknowns>\n", f"    <Derivatives>\n{''.join(drows)}    </Derivatives>\n"
                                                   "    <InitialUnknowns>\n", 1)
    xml = xml.replace("    </InitialUnknowns>", ders + "    </InitialUnknowns>", 1)
    return xml


def build_description_xml() -> str:
    """sources/buildDescription.xml (FMI 2.0.4 allows it in an FMI 2.0 FMU, in the FMI 3.0 format, whose schema
    asks fmiVersion 3.x): the C files to compile, in link order, relative to sources/; the includes are relative
    (fmi2/*.c include "../model/ship.h", "variables.h"), so the only include directory a host adds is that of
    the FMI 2.0 headers (fmi2Functions.h), which FMI 2.0 has the importer provide. -ffp-contract=off: the
    results of the Python core to the last bit (any C99 compiler builds it without). The directional derivatives'
    dual.cpp is a second set, C++20 with no exceptions, RTTI or C++ library, linked with the C."""
    files = "".join(f'      <SourceFile name="{f}"/>\n' for f in C_SOURCES)
    cxx = "".join(f'      <SourceFile name="{f}"/>\n' for f in CXX_SOURCES)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier="{MODEL_IDENTIFIER}" description="the FMI 2.0 layer (fmi2/) over '
            'the C core (model/); Co-Simulation and Model Exchange in one binary">\n'
            '    <SourceFileSet language="C99" compilerOptions="-ffp-contract=off">\n'
            f"{files}"
            '    </SourceFileSet>\n'
            f'    <SourceFileSet language="C++20" compilerOptions="{CXX_OPTIONS}">\n'
            f"{cxx}"
            '    </SourceFileSet>\n'
            '    <Library name="m" external="true" description="the C math library (libm; part of the C runtime on '
            'Windows and macOS)"/>\n'
            '  </BuildConfiguration>\n</fmiBuildDescription>\n')


def documentation_html(binaries: dict) -> str:
    """documentation/index.html: the pythonfmu FMU's page with the runtime section of this one."""
    from .archive import documentation_html as python_doc
    doc = python_doc()
    rows = "".join(f'<li><a href="../binaries/{p}/{PLATFORMS[p][1]}"><code>binaries/{p}/{PLATFORMS[p][1]}</code></a>: '
                   f"{html.escape(need)}</li>" for p, need in binaries.items())
    runtime = f"""<h2>Runtime</h2>
<p>This is the native build (modelIdentifier <code>{MODEL_IDENTIFIER}</code>): the same model compiled from C99
(<code>sources/</code>, the twin of the Python core, tested against it to the last bit on the build platform),
Co-Simulation and Model Exchange. No Python and nothing but the C runtime's math library is needed. The
free-surface table is compiled in. Binaries:</p>
<ul>{rows}</ul>
<p>Any other platform: compile <code>sources/</code> (the files listed in SourceFiles and in
<a href="../sources/buildDescription.xml"><code>sources/buildDescription.xml</code></a>: the C core in
<code>model/</code>, the FMI 2.0 layer in <code>fmi2/</code>; FMI 2.0 headers on the include path;
<code>fmpy.build.build_platform_binary</code> does it with cmake). Use <code>-ffp-contract=off</code> for results
identical to the Python core. Only the fmi2* functions are exported, also without visibility flags.</p>
<p>Terminals (groups of the inputs and outputs for connecting): <a href="../terminalsAndIcons/terminalsAndIcons.xml">
<code>terminalsAndIcons/terminalsAndIcons.xml</code></a>. The variables and the model structure:
<a href="../modelDescription.xml"><code>modelDescription.xml</code></a>.</p>
<p>Model Exchange: the rudder and rpm saturations and the rudder rate limit are inside the right-hand side
(continuous, piecewise smooth), so there are no event indicators; validity warnings are checked in
fmi2CompletedIntegratorStep. Directional derivatives are not provided.</p>
"""
    doc = doc.replace("(FMI 2.0 co-simulation, ", "(FMI 2.0 Co-Simulation and Model Exchange, ", 1)
    # the pythonfmu FMU ships the free-surface table as a resource; this one has it compiled in
    table = "shipped in <code>resources/shipfmu_&lt;hash&gt;/model/nonaka_table.json</code>."
    if table not in doc or "Co-Simulation and Model Exchange" not in doc.split("<h2>", 1)[0]:
        raise NativeBuildError("shipfmu.fmu.archive.documentation_html() changed shape: cannot adapt it to the native FMU")
    doc = doc.replace(table, 'compiled into the binary (<a href="../sources/model/nonaka_table.h">'
                             "<code>sources/model/nonaka_table.h</code></a>, generated from nonaka_table.json).", 1)
    doc = doc.replace("inputs are held over a communication step.</li>",
                      "inputs are held over a communication step (Co-Simulation; in Model Exchange the host's "
                      "integrator takes the right-hand side, with the outputs of the current states and inputs).</li>", 1)
    return re.sub(r"<h2>Runtime</h2>.*?(?=<h2>References</h2>)", lambda _: runtime, doc, count=1, flags=re.S)


# --------------------------------------------------------------------------- compilers

def fmi_headers() -> Path:
    """fmpy's copy of the FMI 2.0 headers (fmi2Functions.h ...)."""
    try:
        import fmpy
    except ImportError as e:  # pragma: no cover - fmpy is a dependency
        raise NativeBuildError("the FMI 2.0 headers come from fmpy (pip install fmpy)") from e
    d = Path(fmpy.__file__).parent / "c-code"
    if not (d / "fmi2Functions.h").is_file():
        raise NativeBuildError(f"fmpy's FMI headers are missing: {d / 'fmi2Functions.h'}")
    return d


def system_cc() -> Optional[str]:
    """The system C compiler for linux64 builds on Linux x86_64, if there is one."""
    if not (sys.platform.startswith("linux") and os.uname().machine == "x86_64"):
        return None
    for name in (os.environ.get("CC") or "cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


def zig_cc() -> Optional[list]:
    """`python -m ziglang cc` when the ziglang wheel is installed."""
    try:
        import ziglang  # noqa: F401
    except ImportError:
        return None
    return [sys.executable, "-m", "ziglang", "cc"]


def _run(cmd: list, what: str) -> None:
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise NativeBuildError(f"{what} failed ({' '.join(map(str, cmd[:4]))} ...):\n{r.stderr.strip()}")


def _sources_dir(gen: Path, files=FMU_SOURCES) -> Path:
    """A directory with the C sources, headers and both generated headers (what goes into sources/)."""
    gen.mkdir(parents=True, exist_ok=True)
    src = csources()
    for f in tuple(files) + C_HEADERS:
        if src is None or not (src / f).is_file():
            raise NativeBuildError(f"the C source {f} is in neither {PKG / '_csrc'} (an installed package) nor "
                                   f"{PKG.parent / 'native'} (a source checkout): reinstall shipfmu")
        (gen / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src / f, gen / f)
    (gen / "fmi2").mkdir(exist_ok=True)
    (gen / "model").mkdir(exist_ok=True)
    (gen / "fmi2" / "variables.h").write_text(variables_header(guid()), encoding="utf-8")
    (gen / "model" / "nonaka_table.h").write_text(nonaka_header(), encoding="utf-8")
    (gen / "model" / "s175_kn.h").write_text(s175_kn_header(), encoding="utf-8")
    (gen / "model" / "propeller_4q.h").write_text(propeller_4q_header(), encoding="utf-8")
    (gen / "model" / "s175_waves.h").write_text(s175_waves_header(), encoding="utf-8")
    (gen / "model" / "s175_gz_waves.h").write_text(s175_gz_waves_header(), encoding="utf-8")
    return gen


def compile_shared(cc: list, src: Path, files, out: Path, target: Optional[str] = None, fmi=True) -> Path:
    """Compile `files` of `src` into the shared library `out` (target: a zig target triple)."""
    cmd = list(cc)
    if target:
        cmd += ["-target", target]
    objs = []
    tmp = tempfile.TemporaryDirectory()
    for f in [f for f in files if f.endswith(".cpp")]:  # compiled alone (the C flags' -std=c99 is not C++)
        o = Path(tmp.name) / (Path(f).stem + ".o")
        cxx = cmd + [c for c in CXXFLAGS if not (c == "-fPIC" and target and "windows" in target)]
        _run(cxx + ["-c", "-I", str(src), str(src / f), "-o", str(o)],
             f"compiling {f}" + (f" for {target}" if target else ""))
        objs.append(str(o))
    files = [f for f in files if not f.endswith(".cpp")]
    cmd += list(CFLAGS) + ["-shared", "-I", str(src)]
    if fmi:
        cmd += ["-I", str(fmi_headers())]
    if target and "windows" in target:
        cmd = [c for c in cmd if c != "-fPIC"]
    cmd += [str(src / f) for f in files] + objs + ["-o", str(out)]
    if target and "macos" in target:  # the install name (LC_ID_DYLIB): not the temporary build path
        cmd += [f"-Wl,-install_name,@rpath/{MODEL_IDENTIFIER}.dylib"]
    if not (target and ("windows" in target or "macos" in target)):
        cmd += ["-lm"]
    try:
        _run(cmd, f"compiling {out.name}" + (f" for {target}" if target else ""))
    finally:
        tmp.cleanup()
    return out


def _lipo(slices: list, out: Path) -> None:
    """A universal (fat) Mach-O from thin dylibs: the fat header, then each slice 2^14-aligned."""
    datas = [p.read_bytes() for p in slices]
    align = 14
    header = struct.pack(">II", 0xCAFEBABE, len(datas))
    offset = (len(header) + 20 * len(datas) + (1 << align) - 1) & ~((1 << align) - 1)
    archs, body, pos = b"", b"", offset
    for d in datas:
        cputype, cpusubtype = struct.unpack("<ii", d[4:12])
        archs += struct.pack(">iiIII", cputype, cpusubtype & 0x00FFFFFF, pos, len(d), align)
        pad = ((pos + len(d) + (1 << align) - 1) & ~((1 << align) - 1)) - (pos + len(d))
        body += d + b"\0" * pad
        pos += len(d) + pad
    first = header + archs
    out.write_bytes(first + b"\0" * (offset - len(first)) + body)


def glibc_floor(so: Path) -> str:
    """The newest GLIBC_x.y symbol version a Linux binary needs (from its dynamic symbol table)."""
    data = so.read_bytes()
    vers = {tuple(int(p) for p in m.group(1).split(b".")) for m in re.finditer(rb"GLIBC_(\d+(?:\.\d+)+)", data)}
    return "glibc " + ".".join(map(str, max(vers))) if vers else "no versioned glibc symbols"


def build_binaries(src: Path, out: Path, platforms=None, log=print) -> dict:
    """Compile binaries/<platform>/ for each platform a compiler is there for.

    Returns {platform: what the binary needs}. linux64 uses the system cc (else zig); win64 and
    darwin64 need the ziglang wheel. Asked-for platforms without a compiler raise NativeBuildError.
    """
    cc, zig = system_cc(), zig_cc()
    wanted = list(platforms) if platforms else list(PLATFORMS)
    done, missing = {}, []
    for plat in wanted:
        targets, name = PLATFORMS[plat]
        d = out / "binaries" / plat
        d.mkdir(parents=True, exist_ok=True)
        if plat == "linux64" and cc:
            lib = compile_shared([cc], src, FMU_SOURCES, d / name)
            done[plat] = f"x86_64 Linux, {glibc_floor(lib)} (libc, libm), built with {Path(cc).name}"
        elif zig is None:
            missing.append(plat)
            shutil.rmtree(d)
            continue
        else:
            # said before it starts: zig's first build for a target also compiles that target's C runtime
            log(f"  binaries/{plat}/{name}: compiling with zig cc (the first build for {plat} with this zig also "
                f"compiles its C runtime{', mingw-w64' if plat == 'win64' else ''}: up to ~20 min; "
                "--platform linux64 builds only this machine's) ...")
            if plat == "darwin64":
                with tempfile.TemporaryDirectory() as tmp:
                    # each slice linked to a file named as the dylib (tmp/<i>/ShipNative.dylib): the linker's ad-hoc
                    # code signature takes its identifier from the output file's name
                    thin = []
                    for i, t in enumerate(targets):
                        (Path(tmp) / str(i)).mkdir()
                        thin.append(compile_shared(zig, src, FMU_SOURCES, Path(tmp) / str(i) / name, t))
                    _lipo(thin, d / name)
                done[plat] = "macOS 11 or later, x86_64 and arm64 (universal), libSystem only; built with zig cc"
            else:
                lib = compile_shared(zig, src, FMU_SOURCES, d / name, targets[0])
                done[plat] = ({"win64": "64-bit Windows 10 or later (the Universal C Runtime; Windows 7/8.1 with its "
                                        "update), kernel32 only besides; built with zig cc (mingw-w64)",
                               "linux64": f"x86_64 Linux, {glibc_floor(lib)}, built with zig cc"}[plat])
        log(f"  binaries/{plat}/{name}: {done[plat]}")
    refuse_or_skip(missing, "linux64" in missing, bool(platforms) or not done, log)
    return done


def refuse_or_skip(missing: list, host_missing: bool, refuse: bool, log=print) -> None:
    """The platforms whose binaries could not be built: refused (NativeBuildError) when they were asked for or
    nothing was built, else a line saying which were skipped and why (both FMI 2 and FMI 3 builds)."""
    if not missing:
        return
    which = ("no system C compiler (cc) and " if host_missing else "") + \
            "the ziglang wheel is not installed (pip install ziglang, or pip install '.[native]')"
    if refuse:
        raise NativeBuildError(f"cannot build binaries for {', '.join(missing)}: {which}")
    log(f"  skipped {', '.join(missing)}: {which}")


def build_native(dest: str | Path = "dist/ship-native.fmu", platforms=None, log=print) -> Path:
    """Build the native FMU at `dest` with every platform a compiler is there for; return its path.

    platforms: e.g. ["linux64"]; by default all of linux64, win64, darwin64 that can be built
    (at least one must). Raises NativeBuildError saying what is missing. `dest` must end in .fmu and be
    new or an earlier FMU of ours (output.check_fmu_output: OutputRefused, before compiling).
    """
    from .output import check_fmu_output, replacing
    dest = check_fmu_output(dest, None, "dest").resolve()
    with tempfile.TemporaryDirectory(prefix="shipfmu_native_") as tmp:
        tmp = Path(tmp)
        src = _sources_dir(tmp / "sources")
        stage = tmp / "fmu"
        binaries = build_binaries(src, stage, platforms, log)
        from .modeldescription import stamp
        xml = stamp(render_xml())
        with replacing(dest) as part, zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", xml)
            for plat, (_, name) in PLATFORMS.items():
                if plat in binaries:
                    z.write(stage / "binaries" / plat / name, f"binaries/{plat}/{name}")
            for f in FMU_SOURCES + C_HEADERS + GENERATED:
                z.write(src / f, f"sources/{f}")
            z.writestr("sources/buildDescription.xml", build_description_xml())
            from .modeldescription import terminals_xml
            z.writestr("terminalsAndIcons/terminalsAndIcons.xml", terminals_xml())
            z.writestr("documentation/index.html", documentation_html(binaries))
    return dest


def build_core_library(dest: str | Path) -> Path:
    """The C core without the FMI layer, plus testhook.c, as a shared library for ctypes tests
    (system cc, else zig for this machine)."""
    cc = system_cc()
    cmd = [cc] if cc else zig_cc()
    if cmd is None:
        raise NativeBuildError("no C compiler: neither a system cc nor the ziglang wheel (pip install ziglang)")
    dest = Path(dest)
    with tempfile.TemporaryDirectory(prefix="shipfmu_core_") as tmp:
        src = _sources_dir(Path(tmp) / "sources", CORE_SOURCES)
        return compile_shared(cmd, src, CORE_SOURCES, dest, fmi=False)


#: what a native FMU is built from besides the C sources (the generated headers, the XML, the documentation)
_INPUTS = ("fmu/native.py", "fmu/variables.py", "fmu/modeldescription.py", "fmu/archive.py", "model/nonaka_table.json",
           "model/s175_kn.json", "model/restoring.py", "model/propeller_4q.json", "model/data.py",
           "model/s175_waves.json", "model/waves.py", "model/s175_gz_waves.json", "model/restoring_waves.py",
           "__init__.py")


def stale(path: str | Path) -> bool:
    """Whether the native FMU at `path` is missing or older than what it is built from."""
    return stale_reason(path) is not None


def stale_reason(path: str | Path) -> Optional[str]:
    """Why the native FMU at `path` needs a build ("missing", "stale: older than fmu_src/native/model/hull.c"),
    None when it is up to date."""
    path = Path(path)
    if not path.is_file():
        return "missing"
    src = csources()
    inputs = [PKG / n for n in _INPUTS] + ([src / f for f in FMU_SOURCES + C_HEADERS] if src else [])
    newest = max((p for p in inputs if p.is_file()), key=lambda p: p.stat().st_mtime)
    if path.stat().st_mtime >= newest.stat().st_mtime:
        return None
    try:
        shown = newest.relative_to(PKG.parent.parent)
    except ValueError:
        shown = newest
    return f"stale: older than {shown}"


def host_platform() -> Optional[str]:
    """The platform directory of this machine's binaries (linux64, win64, darwin64), None for any other."""
    machine = platform.machine().lower()
    if sys.platform.startswith("linux") and machine in ("x86_64", "amd64"):
        return "linux64"
    if sys.platform == "win32" and machine in ("x86_64", "amd64"):
        return "win64"
    if sys.platform == "darwin":
        return "darwin64"
    return None


def _model_description_head(path: Path) -> bytes:
    """The first 400 bytes of the modelDescription.xml of the FMU at `path` (b"" when it has none)."""
    try:
        with zipfile.ZipFile(path) as z:
            return z.read("modelDescription.xml")[:400]
    except (OSError, KeyError, zipfile.BadZipFile):
        return b""


def ensure_native(path: str | Path = "dist/ship-native.fmu", log=lambda *a: None) -> Path:
    """`path`, (re)built when missing or stale: a stale one with the platforms the old file had (those a
    compiler is there for), a missing one for this machine (host_platform; the tools that call this run it
    here, and a cross-build's first run compiles zig's C runtime, up to ~20 min: `shipfmu build --native`
    builds every platform), said first on stderr ("building PATH (stale: older than ...)"). A stale file that cannot be rebuilt here (no compiler) is used as it is; a
    missing one raises NativeBuildError saying which compiler is missing."""
    path = Path(path)
    if path.is_file() and b'fmiVersion="3.0"' in _model_description_head(path):
        raise NativeBuildError(f"{path} is the FMI 3.0 FMU (shipfmu build --fmi3, docs/FMI3.md): the tools run the "
                               "FMI 2.0 ones (dist/ship-native.fmu)")
    why = stale_reason(path)
    if why is not None:
        old = []
        if path.is_file():
            with zipfile.ZipFile(path) as z:
                old = [p for p, (_, name) in PLATFORMS.items() if f"binaries/{p}/{name}" in z.namelist()]
            can = [p for p in old if (p == "linux64" and system_cc()) or zig_cc()]
            if not can:
                return path.resolve()
            old = can
        host = host_platform()
        # a build takes seconds (minutes for a first cross-build): said on stderr, stdout stays the tool's;
        # without any compiler build_native's one-line error is all there is to say
        if system_cc() or zig_cc():
            print(f"building {path} ({why})", file=sys.stderr, flush=True)
        build_native(path, platforms=old or ([host] if host else None), log=log)
    return path.resolve()


def have_compiler() -> Optional[str]:
    """None when a linux64 (this machine) build is possible, else the reason."""
    if system_cc() or zig_cc():
        return None
    return "no C compiler: neither a system cc nor the ziglang wheel (pip install ziglang)"
