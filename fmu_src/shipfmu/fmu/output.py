"""Where a builder may write its FMU, and how: the tools' output rule (shipfmu.outputs.check_output) for the
three FMUs. `shipfmu build -o PATH` replaces only a new path or an earlier FMU of its own kind, told by its
modelDescription.xml (fmiVersion, modelIdentifier, generationTool "shipfmu ..."), never by the file's name; the path
must end in .fmu; a directory, a symbolic link, a CSV or the other kind of FMU is refused before anything compiles.
The builders themselves (called by the examples and ensure_native too) refuse all but the kind rule: an example's
Ship.fmu may be rebuilt as the other kind of ours, never over a file that is not one of our FMUs.
The archive is written to a temporary file beside it and renamed over it at the end: a failed build leaves the
old file as it was and no temporary file behind.

Imported by build.py, native.py and native3.py (it imports none of them)."""
from __future__ import annotations

import contextlib
import os
import re
import tempfile
import zipfile
from pathlib import Path
from typing import Iterator, Optional

from .. import MODEL_IDENTIFIER
from .archive import NATIVE_IDENTIFIER
from ..outputs import Kind, OutputRefused, check_output

#: (fmiVersion, modelIdentifier, what the generationTool says after "shipfmu VERSION") of each build
KINDS = {"python": ("2.0", MODEL_IDENTIFIER, "(pythonfmu runtime)", "the pythonfmu FMI 2.0 FMU (shipfmu build)"),
         "native": ("2.0", NATIVE_IDENTIFIER, "(native C)", "the native FMI 2.0 FMU (shipfmu build --native)"),
         "fmi3": ("3.0", NATIVE_IDENTIFIER, "(native C, FMI 3.0)", "the native FMI 3.0 FMU (shipfmu build --fmi3)")}

#: the most of modelDescription.xml read to tell the kind (ours are about 100 kB)
XML_LIMIT = 4_000_000


def fmu_kind_of(path) -> Optional[str]:
    """'python', 'native' or 'fmi3': which of our FMUs the file at `path` is; None for anything else (not a zip,
    no modelDescription.xml, another tool's or another model's FMU)."""
    try:
        with zipfile.ZipFile(path) as z:
            if z.getinfo("modelDescription.xml").file_size > XML_LIMIT:
                return None
            xml = z.read("modelDescription.xml").decode("utf-8", "replace")
    except (OSError, KeyError, zipfile.BadZipFile, ValueError):
        return None
    root = re.search(r"<fmiModelDescription\b[^>]*>", xml)
    if root is None:
        return None

    def attr(text, name):
        m = re.search(rf'\b{name}="([^"]*)"', text)
        return m.group(1) if m else None
    version, tool = attr(root.group(0), "fmiVersion"), attr(root.group(0), "generationTool") or ""
    idents = set(re.findall(r'<(?:CoSimulation|ModelExchange)\b[^>]*\bmodelIdentifier="([^"]*)"', xml))
    for kind, (v, ident, suffix, _) in KINDS.items():
        if version == v and idents == {ident} and tool.startswith("shipfmu ") and tool.endswith(" " + suffix):
            return kind
    return None


def describe(path) -> str:
    """What the existing file at `path` is, in a few words (for a refusal)."""
    kind = fmu_kind_of(path)
    if kind is not None:
        return KINDS[kind][3]
    try:
        with zipfile.ZipFile(path) as z:
            return "an FMU of another kind" if "modelDescription.xml" in z.namelist() \
                else "a zip file without modelDescription.xml, no FMU"
    except (OSError, zipfile.BadZipFile):
        return "not an FMU (not a zip file)"


def check_fmu_output(dest, kind: Optional[str], option: str = "-o") -> Path:
    """`dest` as a Path when the builder may write there, else OutputRefused, one line: "OPTION DEST: why".

    A new path ending in .fmu in a directory that is (or can be made) a directory passes, and an existing file
    that is an earlier FMU of `kind` ('python', 'native', 'fmi3': `shipfmu build` asks this), or with `kind` None
    of any of the three (what the builders themselves ask: an example's Ship.fmu may be either); everything else
    is refused, before anything is built."""
    dest = Path(dest)
    if dest.is_dir() and not dest.is_symlink():
        raise OutputRefused(f"{option} {dest}: is a directory; give the FMU's file name (ending in .fmu)")
    if dest.suffix.lower() != ".fmu":
        there = f" (it exists: {describe(dest)})" if dest.is_file() else ""
        raise OutputRefused(f"{option} {dest}: not an FMU's name (it must end in .fmu){there}; refusing to write "
                            "an FMU there")
    for d in (dest.parent, *dest.parent.parents):
        if d.exists() or d.is_symlink():
            if not d.is_dir():
                raise OutputRefused(f"{option} {dest}: {d} is not a directory")
            break
    ours = Kind(KINDS[kind][3], lambda p: fmu_kind_of(p) == kind) if kind is not None else \
        Kind("an FMU built by shipfmu (shipfmu build [--native | --fmi3])", lambda p: fmu_kind_of(p) is not None)
    try:
        check_output(dest, option, ours)
    except OutputRefused as e:  # say what the file is, not only what it is not
        raise OutputRefused(str(e).replace(" exists and is not ", f" exists and is {describe(dest)}, not ", 1)) \
            from None
    return dest


@contextlib.contextmanager
def replacing(dest: Path) -> Iterator[Path]:
    """A temporary path beside `dest` to write the archive to; renamed over `dest` when the block ends, removed
    when it raises (also on Ctrl-C): no half-written FMU at `dest`, no temporary file left."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".part")
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.chmod(tmp, 0o644 & ~_umask())
        tmp.replace(dest)
    finally:
        tmp.unlink(missing_ok=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
