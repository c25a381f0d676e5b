"""What both FMU builders share, so that neither imports the other: which of this project's FMUs
a file is (our_fmu, fmu_kind, is_native, model_identifier, FMUPathError) and the documentation of
the pythonfmu FMU, which the native FMU's documentation starts from (documentation_html).

build.py (pythonfmu) and native.py (native C) both import this module; ensure.py, above both,
picks the builder for a path.
"""
from __future__ import annotations

import html
import re
import sys
import zipfile
from pathlib import Path
from typing import Optional

from .. import MODEL_IDENTIFIER, __version__
from .modeldescription import DEFAULT_EXPERIMENT, DESCRIPTION, MODEL_NAME
from .variables import ENUMERATIONS, VARIABLES

#: the modelIdentifier of the native FMU (shipfmu.fmu.native.MODEL_IDENTIFIER)
NATIVE_IDENTIFIER = "ShipNative"


#: what was measured about the host's CPython (docs/HOSTS.md): one sentence, in the FMU's documentation
MEASURED_HOSTS = ("measured on Linux x86_64, FMUs built under CPython 3.9 and 3.11 run by a C host with libpython "
                  "3.8.18, 3.9.18, 3.10.13, 3.11.7, 3.12.1 and 3.13.0 gave the same results to the bit (a 600 s "
                  "turn); not measured on Windows")


def _builder() -> str:
    return ".".join(map(str, sys.version_info[:3]))


def documentation_html() -> str:
    """documentation/index.html of the FMU: model summary, variables table, references."""
    rows = []
    for i, v in enumerate(VARIABLES):
        start = "" if v.causality == "output" else html.escape(str(v.start))
        rows.append(f"<tr><td><code>{v.name}</code></td><td>{i}</td><td>{v.causality}</td><td>{v.type}</td>"
                    f"<td>{v.unit or ''}</td><td>{start}</td><td>{html.escape(v.description)}</td></tr>")
    enum = "".join(f"<li>{k}: <code>{n}</code>: {html.escape(d)}</li>"
                   for k, (n, d) in ENUMERATIONS["RollModel"].items())
    gz = "".join(f"<li>{k}: <code>{n}</code>: {html.escape(d)}</li>"
                 for k, (n, d) in ENUMERATIONS["Restoring"].items())
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{MODEL_IDENTIFIER} — SR-108 4-DOF manoeuvring FMU</title></head>
<body>
<h1>SR-108 4-DOF manoeuvring model (FMI 2.0 co-simulation, shipfmu {__version__})</h1>
<p>{html.escape(DESCRIPTION)}.</p>
<h2>Model</h2>
<ul>
<li>Surge, sway, roll and yaw of the SR-108 high-speed container ship (L = 175 m) in Son &amp; Nomoto's
non-dimensional system; rigid-body and added masses as Son &amp; Nomoto; positions from the kinematics
x&#775; = u cos&psi; &minus; v cos&phi; sin&psi;, y&#775; = u sin&psi; + v cos&phi; cos&psi;, &psi;&#775; = r cos&phi;.</li>
<li>Propeller thrust T = &rho;D&#8308;K<sub>T</sub>n|n| (no division by n: rpm 0 coasts), rudder normal force
with Son &amp; Nomoto's inflow, rate-limited steering gear (unit time constant) and first-order shaft dynamics.</li>
<li>Roll coupling (<code>roll_model</code>): {enum}</li>
<li>Hydrostatic restoring &minus;&rho;g&nabla;&middot;GZ(&phi;) (<code>restoring</code>): {gz}</li>
<li>Optional free-surface (Froude-number) correction after Nonaka (<code>free_surface</code>): Y_v, N_v, Y_r,
N_r scaled by the ratios R(Fn)/R(Fn_ref) of Nonaka's slender-body wave-making theory, interpolated from a table
shipped in <code>resources/shipfmu_&lt;hash&gt;/model/nonaka_table.json</code>.</li>
<li>Environment: a uniform current (<code>current_speed</code>, <code>current_direction</code>, the direction it
flows towards): the hull, propeller and rudder see the velocity through the water (<code>u</code>, <code>v</code>,
<code>U</code>), the track adds the current (<code>sog</code>, <code>cog</code>); a current that changes carries the ship
with the water (the velocity through the water stays continuous: a uniform current's pressure gradient and
the added-mass reaction cancel the rigid body's inertia). Wind (<code>wind_speed</code> at 10 m, <code>wind_direction</code> it comes from):
Blendermann's (1994) container-ship loads on the windage (<code>A_F_wind</code>, <code>A_L_wind</code>,
<code>s_L_wind</code>, <code>s_H_wind</code>, <code>L_oa</code>) from the relative wind, in excess of those of still air.</li>
<li>Fixed-step classical RK4, steps of at most <code>h_max</code>, landing exactly on every communication point;
inputs are held over a communication step.</li>
<li>Validity: forward-speed manoeuvring model; below <code>U_min</code>, with |&phi;| &gt; 30&deg; or with reverse rpm
the FMU warns once and goes on; a non-finite input or state refuses the step (fmi2Discard) and keeps the state.</li>
</ul>
<h2>Conventions</h2>
<p>Earth axes x North, y East, z down; body axes x forward, y starboard, z down, origin at G.
&psi; clockwise from North; &phi; positive starboard side down. Positive rudder turns to starboard (r &gt; 0);
in a steady starboard turn v &lt; 0 and the ship heels outward (&phi; &lt; 0).</p>
<p>Default experiment: {DEFAULT_EXPERIMENT['stopTime']} s, output step {DEFAULT_EXPERIMENT['stepSize']} s.
Set the input <code>rudder</code> (e.g. start value 0.6109 rad = 35&deg;) for a turning circle.</p>
<h2>Variables</h2>
<table border="1" cellpadding="3"><tr><th>name</th><th>vr</th><th>causality</th><th>type</th><th>unit</th>
<th>start</th><th>description</th></tr>
{chr(10).join(rows)}
</table>
<h2>Runtime</h2>
<p>The FMU is built with pythonfmu: the host process needs a CPython 3 runtime (libpython) in the process.
It was built under CPython {_builder()}; the host's CPython need not be that one: {html.escape(MEASURED_HOSTS)}.
fmpy and other Python hosts provide the runtime; a C host must load libpython (e.g. LD_PRELOAD) before the FMU.
<code>documentation/externalDependencies.txt</code> lists what each binary needs.</p>
<h2>References</h2>
<ol>
<li>Sohn, K.-H. &amp; Kim, Y.-M. — A study on new mathematical model of ship manoeuvring motion taking
coupling effect of roll into consideration (Korean).</li>
<li>Son, K.-H. &amp; Nomoto, K. (1981) — On the coupled motion of steering and rolling of a high speed container
ship, J. Soc. Naval Architects of Japan 150; in English: Naval Architecture and Ocean Engineering 20:73–83 (1982).</li>
<li>Fossen, T. I. — Marine Systems Simulator, <code>container.m</code> (carrier of the SR-108 data).</li>
<li>Nonaka, K. — Free surface effect on the force and moment acting on a ship in manoeuvring motion (Japanese).</li>
</ol>
</body></html>
"""


def model_identifier(path: str | Path) -> Optional[str]:
    """The Co-Simulation modelIdentifier of the FMU file at `path`; None when it is no readable FMU."""
    try:
        with zipfile.ZipFile(path) as z:
            xml = z.read("modelDescription.xml").decode("utf-8", "replace")
    except (OSError, KeyError, zipfile.BadZipFile):
        return None
    m = re.search(r'<CoSimulation\b[^>]*\bmodelIdentifier="([^"]*)"', xml)
    return m.group(1) if m else None


def is_native(path: str | Path) -> bool:
    """Whether `path` is (or, when there is no file yet, is named as) the native FMU: a file whose
    modelIdentifier is ShipNative, or a missing one whose name ends in -native.fmu / _native.fmu."""
    path = Path(path)
    if path.is_file():
        return model_identifier(path) == NATIVE_IDENTIFIER
    return not path.exists() and path.name.lower().endswith(("-native.fmu", "_native.fmu"))


#: the FMU files the tools build when they are missing (dist/ship.fmu, dist/ship-native.fmu)
DEFAULT_NAMES = ("ship.fmu", "ship-native.fmu")


class FMUPathError(ValueError):
    """An --fmu path the tools may neither run nor (re)build: a file that is not an FMU this project
    built, a directory, or a missing file that is not one of the default builds. Its text starts
    with the path."""


def our_fmu(path: str | Path) -> str:
    """'python' or 'native': which of this project's FMUs the file at `path` is (modelName Ship,
    modelIdentifier Ship or ShipNative). FMUPathError saying what it is otherwise."""
    try:
        with zipfile.ZipFile(path) as z:
            xml = z.read("modelDescription.xml").decode("utf-8", "replace")
    except IsADirectoryError:
        raise FMUPathError(f"{path}: not a file") from None
    except zipfile.BadZipFile:
        raise FMUPathError(f"{path}: not an FMU (not a zip file)") from None
    except KeyError:
        raise FMUPathError(f"{path}: not an FMU (a zip file without modelDescription.xml)") from None
    name = re.search(r'<fmiModelDescription\b[^>]*\bmodelName="([^"]*)"', xml)
    ident = re.search(r'<CoSimulation\b[^>]*\bmodelIdentifier="([^"]*)"', xml)
    name, ident = (name.group(1) if name else None), (ident.group(1) if ident else None)
    if name == MODEL_NAME and ident in (MODEL_IDENTIFIER, NATIVE_IDENTIFIER):
        return "native" if ident == NATIVE_IDENTIFIER else "python"
    raise FMUPathError(f"{path}: not an FMU of this project (modelName {name!r}, modelIdentifier {ident!r}; "
                       f"shipfmu builds {MODEL_NAME!r} with {MODEL_IDENTIFIER!r} or {NATIVE_IDENTIFIER!r}); "
                       "it is neither run nor overwritten")


def fmu_kind(path: str | Path) -> str:
    """'python' or 'native': what ensure_fmu would run (and, missing or stale, build) at `path`.

    Checked before anything is built or run: an existing file must be one of our FMUs (a README or an
    FMU of another model is never overwritten); a missing one must be named ship.fmu or ship-native.fmu
    (a mistyped --fmu is an error, not a fresh FMU there) in a directory that exists, or in dist/ of the
    current directory (the default place, made when missing; a mistyped directory is never made).
    FMUPathError otherwise."""
    p = Path(path)
    if p.exists():
        if not p.is_file():
            raise FMUPathError(f"{path}: not a file")
        return our_fmu(p)
    if p.name not in DEFAULT_NAMES:
        raise FMUPathError(f"{path}: no such file (only ship.fmu and ship-native.fmu are built when missing; "
                           f"`shipfmu build -o {path}` [--native] builds one there)")
    parent = p.resolve().parent
    if parent.exists() and not parent.is_dir():
        raise FMUPathError(f"{path}: {p.parent} is not a directory")
    if not parent.exists() and parent != Path.cwd().resolve() / "dist":
        first = next(d for d in parent.parents if d.exists())
        if not first.is_dir():
            raise FMUPathError(f"{path}: {first} is not a directory")
        raise FMUPathError(f"{path}: no such file, and no directory {p.parent} to build it in (only dist/ is made; "
                           f"mkdir {p.parent} first to build it there)")
    return "native" if is_native(p) else "python"
