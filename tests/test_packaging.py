"""`pip install .` (not editable): the installed package builds both FMUs, the native one from the C sources
it carries as package data (shipfmu/_csrc), and installs and builds the pythonfmu FMU without a C compiler."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from native_helpers import Host, needs_compiler

ROOT = Path(__file__).resolve().parent.parent
try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib


def test_the_package_list_is_the_tree():
    """pyproject lists its packages (shipfmu._csrc maps to fmu_src/native): a new sub-package must be added."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    tree = sorted(".".join(p.parent.relative_to(ROOT / "fmu_src").parts)
                  for p in (ROOT / "fmu_src" / "shipfmu").rglob("__init__.py"))
    assert sorted(cfg["packages"]) == sorted(tree + ["shipfmu._csrc"])
    assert cfg["package-dir"]["shipfmu._csrc"] == "fmu_src/native"
    from shipfmu.fmu import native
    globs = cfg["package-data"]["shipfmu._csrc"]
    from shipfmu.fmu import native3
    fmi3 = native3.C_FMI3 + native3.FMI3_HEADERS + tuple("fmi3/fmi2headers/" + h for h in native3.FMI2_HEADERS)
    for f in native.FMU_SOURCES + native.C_HEADERS + native.CORE_SOURCES + fmi3:
        assert (ROOT / "fmu_src" / "native" / f).is_file() and f.endswith((".c", ".h", ".cpp")), f
        assert any(Path(f).match(g) and Path(f).parent == Path(g).parent for g in globs), (f, globs)
    # every C file of the tree is one of those (none left out of the package data)
    tree_c = {p.relative_to(ROOT / "fmu_src" / "native").as_posix() for p in (ROOT / "fmu_src" / "native").rglob("*")
              if p.suffix in (".c", ".h", ".cpp")}
    assert tree_c == set(native.FMU_SOURCES + native.C_HEADERS + native.CORE_SOURCES + fmi3)


def test_every_data_file_of_the_package_is_package_data():
    """A file of fmu_src/shipfmu/ that is not Python (a table, offsets) is installed: a non-editable install
    left s175_kn.json and tools/data/ out once, and the tool that reads them failed there."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    data = cfg["package-data"]
    pkg_root = ROOT / "fmu_src" / "shipfmu"
    for f in pkg_root.rglob("*"):
        if f.is_dir() or f.suffix in (".py", ".pyc") or "__pycache__" in f.parts or ".egg-info" in str(f):
            continue
        rel = f.relative_to(pkg_root)
        # the deepest package holding the file, and the file's path relative to it
        parts = rel.parts[:-1]
        while parts and not (pkg_root.joinpath(*parts) / "__init__.py").is_file():
            parts = parts[:-1]
        pkg = ".".join(("shipfmu",) + parts)
        inner = Path(*rel.parts[len(parts):])
        assert any(inner.match(g) and len(inner.parts) == len(Path(g).parts) for g in data.get(pkg, [])), (
            f"{rel} is not package data of {pkg} in pyproject.toml")


def pip(*args, env=None, timeout=600):
    r = subprocess.run([sys.executable, "-m", "pip", "--disable-pip-version-check", *map(str, args)],
                       capture_output=True, text=True, timeout=timeout, env=env)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return r


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> Path:
    """What `pip install .` reads, copied out of the checkout (setuptools writes build/ into it)."""
    d = tmp_path_factory.mktemp("src") / "shipfmu"
    d.mkdir()
    for f in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / f, d / f)
    shutil.copytree(ROOT / "fmu_src", d / "fmu_src", ignore=shutil.ignore_patterns("*.egg-info", "__pycache__"))
    return d


def fresh_venv(where: Path, without=()) -> Path:
    """A venv that sees this test environment's dependencies (a .pth line: their directory, or a copy of it
    as symlinks without the packages named in `without`) but not its editable shipfmu; returns its python."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(where)], check=True, timeout=120)
    py = where / "bin" / "python"
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    deps = Path(sysconfig.get_paths()["purelib"])
    if without:
        view = where / "deps"
        view.mkdir()
        for p in deps.iterdir():
            if not p.name.lower().startswith(tuple(without)):
                (view / p.name).symlink_to(p)
        deps = view
    # appended to sys.path after the venv's own site-packages; .pth files there (the editable install's) are not run
    (site / "zz_test_deps.pth").write_text(f"{deps}\n")
    return py


def run(py: Path, *args, env=None, cwd=None):
    return subprocess.run([str(py), *map(str, args)], capture_output=True, text=True, timeout=600, env=env, cwd=cwd)


@needs_compiler
def test_an_installed_wheel_builds_the_native_fmu(source, tmp_path, fmu):
    """A wheel (not editable), installed in a fresh venv and run outside the checkout: `shipfmu build --native`
    finds the C sources in the installed package, and its FMU gives the pythonfmu FMU's doubles."""
    pip("wheel", "--no-deps", "-w", tmp_path / "wheel", source)
    wheel = next((tmp_path / "wheel").glob("shipfmu-*.whl"))
    import zipfile
    with zipfile.ZipFile(wheel) as z:  # license = "MIT": setuptools finds LICENSE by its name
        assert any(n.endswith(".dist-info/licenses/LICENSE") for n in z.namelist())
        assert "License-Expression: MIT" in z.read(next(n for n in z.namelist() if n.endswith("METADATA"))).decode()
    py = fresh_venv(tmp_path / "venv")
    pip("--python", py, "install", "--no-deps", wheel)
    r = run(py, "-c", "import shipfmu.fmu.native as n; print(n.csources())", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert Path(r.stdout.strip()) == Path(run(py, "-c", "import shipfmu; print(shipfmu.__file__)").stdout.strip()
                                          ).parent / "_csrc"
    out = tmp_path / "dist" / "ship-native.fmu"
    r = run(tmp_path / "venv" / "bin" / "shipfmu", "build", "--native", "--platform", "linux64", "-o", out,
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert out.is_file() and str(out) in r.stdout
    a, b = Host(out, name="installed"), Host(fmu, name="python")
    try:
        for h in (a, b):
            h.set("rudder", 0.6)
            for _ in range(50):
                h.step(1.0)
        assert a.out() == b.out() and a.out()["psi"] > 0.3
    finally:
        a.close()
        b.close()


def test_pip_install_without_a_c_compiler(source, tmp_path):
    """`pip install .` with no cc, gcc or clang on the PATH and no ziglang: the pythonfmu FMU builds, and
    `shipfmu build --native` says in one line which compilers are missing."""
    py = fresh_venv(tmp_path / "venv", without=("ziglang",))
    bare = {k: v for k, v in os.environ.items() if k not in ("CC", "PYTHONPATH")}
    bare["PATH"] = str(tmp_path / "venv" / "bin")  # no compiler (nor anything else) on it
    for c in ("cc", "gcc", "clang"):
        assert shutil.which(c, path=bare["PATH"]) is None
    pip("--python", py, "install", "--no-deps", source, env=bare)
    assert run(py, "-c", "import ziglang", env=bare).returncode != 0
    shipfmu = tmp_path / "venv" / "bin" / "shipfmu"
    r = run(shipfmu, "build", "-o", tmp_path / "ship.fmu", env=bare, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "ship.fmu").stat().st_size > 100_000
    r = run(shipfmu, "build", "--native", "-o", tmp_path / "n.fmu", env=bare, cwd=tmp_path)
    assert r.returncode == 1 and r.stdout == ""
    assert r.stderr.splitlines() == [
        "shipfmu build --native: cannot build binaries for linux64, win64, darwin64: no system C compiler (cc) and "
        "the ziglang wheel is not installed (pip install ziglang, or pip install '.[native]')"]
    assert not (tmp_path / "n.fmu").exists()


def test_every_model_citation_resolves_to_a_section_of_docs_model_md():
    """Code and docs cite the model specification as docs/MODEL.md §N: the file is in the repository and
    has every section cited (a user's clone has no ../shared)."""
    import re
    root = Path(__file__).resolve().parent.parent
    spec = (root / "docs" / "MODEL.md").read_text(encoding="utf-8")
    sections = set(re.findall(r"^## (\d+)\.", spec, flags=re.M))
    cited = {}
    for f in [root / "README.md", *root.glob("docs/*.md"), *root.glob("fmu_src/**/*.py"),
              *root.glob("fmu_src/native/**/*.[ch]"), *root.glob("examples/**/*.py"), *root.glob("tests/*.py")]:
        for m in re.finditer(r"(\S*)MODEL\.md §(\d+)", f.read_text(encoding="utf-8")):
            cited.setdefault(m.group(2), []).append(f.name)
            assert m.group(1).endswith("docs/") or f.parent.name == "docs", (f, m.group(0))
    assert cited and set(cited) <= sections, {k: v for k, v in cited.items() if k not in sections}



def test_readme_states_the_value_references_of_the_state_derivatives():
    """The value references of der(u) ... der(shaft_rpm) that docs/NATIVE.md states: after the table's variables."""
    from shipfmu.fmu.native import STATES
    from shipfmu.fmu.variables import VARIABLES
    first = len(VARIABLES)
    text = (Path(__file__).resolve().parents[1] / "docs" / "NATIVE.md").read_text(encoding="utf-8")
    assert f"value references {first}–{first + len(STATES) - 1}, for ME" in text


def test_license_and_citation_agree_with_pyproject():
    """LICENSE is the MIT licence pyproject.toml names; CITATION.cff (CFF 1.2.0) parses, has the keys the format
    requires, and its version and licence are pyproject's; every reference has a type, a title and authors (the
    model's papers, MSS, Capytaine and Nonaka: docs/MODEL.md's references)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License\n\nCopyright (c) 2026 the shipfmu authors\n") and "WITHOUT WARRANTY" in text
    raw = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    try:
        import yaml
    except ImportError:  # PyYAML is not a dependency: the top-level keys by their lines
        import re
        cff = {m.group(1): m.group(2).strip().strip('"') for m in re.finditer(r"^([a-z-]+):(.*)$", raw, re.M)}
        assert {"cff-version", "message", "title", "authors", "license", "version", "references"} <= set(cff)
    else:
        cff = yaml.safe_load(raw)
        assert cff["authors"] == [{"name": "the shipfmu authors"}]
        for ref in cff["references"]:
            assert ref["type"] and ref["title"] and ref["authors"], ref
        assert [(r["authors"][0]["family-names"], r.get("year")) for r in cff["references"]] == [
            ("Son", 1981), ("Son", 1982), ("Sohn", None), ("Fossen", None), ("Ancellin", 2019), ("Nonaka", None)]
    assert cff["cff-version"] == "1.2.0" and cff["message"] and cff["title"]
    assert str(cff["version"]) == project["version"] and cff["license"] == project["license"]
