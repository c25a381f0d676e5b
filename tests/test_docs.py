"""The README and the manual (docs/*.md) hold together: the README stays a front page (at most 150 lines),
every relative link and #anchor resolves, the interface tables say what the variable table
(fmu_src/shipfmu/fmu/variables.py) says, and the demo prints what the README shows. The commands of every
page run in tests/test_readme_commands.py."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from shipfmu.fmu.variables import BY_NAME, INPUTS, OUTPUTS, VARIABLES

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

FENCED = re.compile(r"^[ \t]*```.*?^[ \t]*```[ \t]*$", flags=re.M | re.S)
INLINE_CODE = re.compile(r"`[^`\n]*`")
LINK = re.compile(r"!?\[[^\]\n]*\]\(([^)\s]+)\)")


def prose(path: Path) -> str:
    """A page without its fenced blocks and inline code (a `[x](y)` in code is not a link)."""
    return INLINE_CODE.sub("", FENCED.sub("", path.read_text(encoding="utf-8")))


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped (letters, digits, _ and - kept), spaces
    to hyphens."""
    text = re.sub(r"[*`]|\[([^\]]*)\]\([^)]*\)", r"\1", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path: Path) -> set:
    text = FENCED.sub("", path.read_text(encoding="utf-8"))
    found, seen = set(), {}
    for h in re.findall(r"^#{1,6}[ \t]+(.+?)[ \t]*#*[ \t]*$", text, flags=re.M):
        s = slug(h)
        n = seen.get(s, 0)
        seen[s] = n + 1
        found.add(s if n == 0 else f"{s}-{n}")
    return found


def links(path: Path) -> list:
    return [t for t in LINK.findall(prose(path)) if not re.match(r"[a-z][a-z0-9+.-]*:", t)]


def test_the_readme_is_a_front_page():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 150, f"README.md has {len(lines)} lines: the manual belongs in docs/"


def test_the_manual_has_a_contents_page_that_links_every_page():
    contents = {t.split("#")[0] for t in links(ROOT / "docs" / "README.md")}
    assert {p.name for p in (ROOT / "docs").glob("*.md")} - {"README.md"} <= contents


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(page):
    """Every relative link (images too) names an existing file; an #anchor names a heading of its page."""
    assert page.read_text(encoding="utf-8").strip(), page
    bad = []
    for target in links(page):
        file, _, anchor = target.partition("#")
        dest = (page.parent / file).resolve() if file else page
        if not dest.exists():
            bad.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            bad.append(f"{target}: no heading #{anchor} in {dest.relative_to(ROOT)}")
    assert not bad, "\n".join(bad)


def test_links_are_found():
    """The link pattern sees links, anchors and images (so that the tests above test something)."""
    readme = links(ROOT / "README.md")
    assert "docs/img/turning_circle.png" in readme and "docs/INTERFACE.md" in readme
    assert any("#" in t for p in PAGES for t in links(p))
    assert slug("FMU speed: `bash tools/run bench`") == "fmu-speed-bash-toolsrun-bench"
    assert slug("The pythonfmu FMU's own code") == "the-pythonfmu-fmus-own-code"


def table_rows(text: str, header: str) -> list:
    """The body rows of the Markdown table whose header line starts with `header`, as lists of cells."""
    lines = text.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith(header))
    rows = []
    for ln in lines[start + 2:]:
        if not ln.startswith("|"):
            break
        rows.append([c.strip() for c in ln.strip().strip("|").split("|")])
    return rows


def unit_of(cell: str) -> str | None:
    """A unit as the variable table spells it (N.m, m2; None for a variable without one)."""
    cell = cell.replace("·", ".").replace("²", "2")
    return None if cell in ("–", "-", "Integer", "Boolean", "") else cell


def check_rows(rows, name_col, causality_col, unit_col) -> tuple:
    """(the names the rows list, what they say that the variable table does not)."""
    names, wrong = [], []
    for row in rows:
        listed = re.findall(r"`([^`]+)`", row[name_col])
        units = [unit_of(u.strip()) for u in row[unit_col].split(",")]
        for i, n in enumerate(listed):
            v = BY_NAME.get(n)
            if v is None:
                wrong.append(f"{n}: not a variable")
                continue
            if v.causality != row[causality_col]:
                wrong.append(f"{n}: causality {row[causality_col]}, the table says {v.causality}")
            unit = units[0] if len(units) == 1 else units[i] if len(units) == len(listed) else None
            if len(units) == 1 or len(units) == len(listed):
                if unit != v.unit:
                    wrong.append(f"{n}: unit {unit}, the table says {v.unit}")
            elif v.unit not in units:
                wrong.append(f"{n}: unit {v.unit} is not among {units}")
        names += listed
    return names, wrong


def test_the_interface_page_lists_every_variable_as_the_variable_table_does():
    rows = table_rows((ROOT / "docs" / "INTERFACE.md").read_text(encoding="utf-8"), "| name | causality | unit |")
    names, wrong = check_rows(rows, 0, 1, 2)
    assert not wrong, wrong
    assert sorted(names) == sorted(v.name for v in VARIABLES), "each variable once"


def test_the_readme_lists_every_input_and_output_as_the_variable_table_does():
    rows = table_rows((ROOT / "README.md").read_text(encoding="utf-8"), "| name | unit | causality |")
    names, wrong = check_rows(rows, 0, 2, 1)
    assert not wrong, wrong
    assert sorted(names) == sorted(INPUTS + OUTPUTS), "each input and output once"


def test_the_demo_prints_what_the_readme_shows(tmp_path):
    """`bash tools/run demo` execs `.venv/bin/shipfmu demo`: its metrics are the README's, to the digit."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    shown = re.search(r"The demo prints[^\n]*\n\n```\n(.*?)```", readme, flags=re.S).group(1).splitlines()
    assert len(shown) == 11
    r = subprocess.run([sys.executable, "-m", "shipfmu.cli", "demo"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=600, env={**__import__("os").environ, "MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr
    printed = [ln for ln in r.stdout.splitlines() if ln.startswith("  ")]
    assert printed == shown
