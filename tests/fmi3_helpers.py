"""Shared by the tests of the FMI 3 FMU (tests/test_fmi3*.py): building its sources/ as an importer would, and
loading the result."""
from __future__ import annotations

import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

#: loads a library with RTLD_NOW (every symbol resolved) and prints its fmi3GetVersion()
LOAD_C = """#include <dlfcn.h>
#include <stdio.h>
int main(int argc, char **argv) {
    void *h = argc > 1 ? dlopen(argv[1], RTLD_NOW | RTLD_LOCAL) : NULL;
    if (!h) { fprintf(stderr, "%s\\n", dlerror()); return 1; }
    const char *(*v)(void) = (const char *(*)(void))dlsym(h, "fmi3GetVersion");
    if (!v) return 2;
    printf("%s\\n", v());
    return 0;
}
"""


def build_from_sources(cc, src, out, flags=()):
    """sources/ compiled as its buildDescription.xml says, as an importer would: each SourceFileSet with its
    language and options, the preprocessor definitions, then linked (libm) into the shared library `out`."""
    desc = ET.parse(Path(src) / "buildDescription.xml")
    objs = []
    for k, fs in enumerate(desc.iter("SourceFileSet")):
        lang = fs.get("language", "C99")
        std = ["-x", "c++", "-std=c++20"] if lang.startswith("C++") else ["-std=c99"]
        defs = [f"-D{d.get('name')}={d.get('value')}" for d in fs.iter("PreprocessorDefinition")]
        for i, f in enumerate(fs.iter("SourceFile")):
            o = Path(out).parent / f"obj{k}_{i}.o"
            subprocess.run([cc, *std, *fs.get("compilerOptions", "").split(), *defs, *flags, "-fPIC", "-c",
                            str(Path(src) / f.get("name")), "-o", str(o)], check=True, capture_output=True)
            objs.append(str(o))
    subprocess.run([cc, "-shared", *flags, *objs, "-o", str(out), "-lm"], check=True, capture_output=True)
    return Path(out)
