"""Every command the README and the manual (docs/*.md) show in their ```sh blocks, run as a newcomer would:
the README's first, then each page of PAGES in turn, in a fresh directory holding only the examples, with the
installed `shipfmu`, `fmpy` and `python` first on PATH (as `source .venv/bin/activate` puts them). Long
commands run in a quick form (named below, with the reason); commands that need a cluster or a second program
are skipped, saying why; a line shown on two pages runs once. A command a page gains must be added to
COMMANDS, and a page added to docs/ to PAGES, so this test cannot go stale silently."""
from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NATIVE = "--fmu dist/ship-native.fmu"

#: a line the shell must run (pipes, redirections, $(...), &&), and a line that only sets a shell variable
SHELL = re.compile(r"[|&;<>$`]")
ASSIGNMENT = re.compile(r"^[A-Za-z_]\w*=(\$\(.*\)|\S*)$")

#: the pages whose commands run, in the order they run: the README first (it builds dist/), then the manual
PAGES = ("README.md", "docs/README.md", "docs/INTERFACE.md", "docs/FMI-BEHAVIOUR.md", "docs/HOSTS.md",
         "docs/NATIVE.md", "docs/FMI3.md", "docs/MODEL.md", "docs/NONAKA.md", "docs/VALIDATION.md", "docs/TRIALS.md",
         "docs/BENCH.md", "docs/SWEEPS.md", "docs/PERFORMANCE.md", "docs/DEVELOPING.md")
PAGES += ("docs/LINEARIZE.md",)  # after the trials' pages: `shipfmu linearize` builds the native FMU when missing

#: command -> ("run", the command as run (None: as written), why a quick form) or ("skip", why)
COMMANDS = {
    "bash tools/run demo": ("skip", "creates its own .venv: CI runs it on Python 3.9 (.ci/run); "
                                    "tests/test_docs.py runs `shipfmu demo`, which it execs"),
    "bash tools/run test": ("skip", "this suite"),
    "bash tools/run test --full": ("skip", "this suite"),
    "source .venv/bin/activate": ("skip", "this test puts this interpreter's bin (.venv/bin) first on PATH"),
    "shipfmu build --native --platform linux64": ("run", None, ""),
    "shipfmu build --fmi3 --platform x86_64-linux": ("run", None, ""),
    "fmpy validate dist/ship-fmi3.fmu": ("run", None, ""),
    "fmpy simulate dist/ship-fmi3.fmu --start-values rudder 0.6109 --output-file out/turn_fmi3.csv": ("run", None, ""),
    "shipfmu demo --rudder 20 --gm 0.5 --roll-model son_nomoto": ("run", None, ""),
    "shipfmu report -o out/report.html": ("run", f"shipfmu report -o out/report.html {NATIVE}", "eleven trials"),
    "fmpy validate dist/ship.fmu": ("run", None, ""),
    "fmpy simulate dist/ship.fmu --start-values rudder 0.6109 --output-file out/turn.csv": ("run", None, ""),
    "fmpy simulate dist/ship.fmu --start-values wave_Hs 4 wave_Tp 10 wave_direction 1.5708 --stop-time 300 "
    "--output-file out/waves.csv": ("run", None, ""),
    "python examples/turning_circle.py": ("run", None, ""),
    "python examples/zigzag.py": ("run", f"python examples/zigzag.py {NATIVE}", "the native FMU: 60 000 doSteps"),
    "cc -O2 -o out/host examples/c_host/host.c -ldl": ("run", None, ""),
    "mkdir -p out/native && unzip -oq dist/ship-native.fmu -d out/native": ("run", None, ""),
    """guid=$(sed -n 's/.*guid="\\([^"]*\\)".*/\\1/p' out/native/modelDescription.xml | head -n 1)""": ("run", None, ""),
    'out/host out/native "$guid" 600 0.1 0 0.6109 7 8 9 10 > out/c_host_turn.csv': ("run", None, ""),
    "shipfmu trial turning --rudder 35 --gm 0.3 --roll-model son_nomoto --json": ("run", None, ""),
    "shipfmu trial zigzag --rudder 20 --switch 10 --first port": ("run", None, ""),
    "shipfmu trial spiral --gm 0.3": ("run", f"shipfmu trial spiral --gm 0.3 {NATIVE}", "19 000 s simulated"),
    "shipfmu trial pullout": ("run", None, ""),
    "shipfmu trial initial-turning": ("run", None, ""),
    "shipfmu trial stopping --stop-rpm 0": ("run", None, ""),
    "shipfmu report --gm 0.3 --roll-model sohn_kim -o out/report.html":
        ("run", f"shipfmu report --gm 0.3 --roll-model sohn_kim -o out/report.html {NATIVE}", "eleven trials"),
    "shipfmu report -o out/report.pdf": ("run", f"shipfmu report -o out/report.pdf {NATIVE}", "eleven trials"),
    "shipfmu trial turning --current 2,90 --wind 25,0": ("run", None, ""),
    "shipfmu linearize --rudder 10 --json out/lin.json": ("run", None, ""),
    "shipfmu linearize": ("run", None, ""),
    "shipfmu linearize --rudder 10 --gm 1 --roll-model son_nomoto --json out/lin/turn10.json --csv-dir out/lin/turn10":
        ("run", None, ""),
    "shipfmu linearize --inputs rudder,rpm,N_ext --outputs r,psi,U,beta --method central --richardson":
        ("run", None, ""),
    "shipfmu linearize --method python --roll-model frozen_roll": ("run", None, ""),
    "python examples/autopilot_lqr.py --out out/examples/autopilot_lqr.png": ("run", None, ""),
    "python examples/gm_study.py": ("run", f"python examples/gm_study.py --quick --no-progress {NATIVE}",
                                    "about 7 min in full"),
    "shipfmu bench": ("run", "shipfmu bench --afap --duration 5", "real time without end"),
    "shipfmu bench --rtf 20 --duration 600 --autopilot --course-step 30:45 --record out/bench.csv":
        ("run", "shipfmu bench --afap --duration 60 --autopilot --course-step 30:45 --record out/bench.csv",
         "30 s of wall time at --rtf 20"),
    'echo "rudder=10 rpm=80" > /dev/udp/127.0.0.1/10111': ("skip", "needs a bench listening: tests/test_bench_run.py"),
    'while :; do echo "rudder=10 rpm=80" > /dev/udp/127.0.0.1/10111; sleep 1; done':
        ("skip", "an order loop for a running bench: tests/test_bench_run.py"),
    "shipfmu bench --cmd-timeout 0": ("run", "shipfmu bench --cmd-timeout 0 --afap --duration 5", "real time without end"),
    'echo "course=90" > /dev/udp/127.0.0.1/10111': ("skip", "needs a bench listening with --autopilot"),
    "shipfmu bench --scenario examples/bench/crossing.toml --rtf 10 --record-dir out/crossing":
        ("run", "shipfmu bench --scenario examples/bench/crossing.toml --afap --record-dir out/crossing",
         "60 s of wall time at --rtf 10"),
    'echo "course=135" > /dev/udp/127.0.0.1/10111': ("skip", "an order to a running fleet: tests/test_bench_fleet.py"),
    "python examples/bench/plot_tracks.py out/crossing -o out/crossing.png": ("run", None, ""),
    "shipfmu sweep examples/sweeps/gm_roll_models.toml":
        ("run", "shipfmu sweep examples/sweeps/gm_roll_models.toml --dry-run", "20 runs on a LocalCluster"),
    "shipfmu sweep SPEC.toml --serial":
        ("run", "shipfmu sweep examples/sweeps/zigzag_rudder.toml --serial --dry-run", "SPEC: a spec of the examples"),
    "shipfmu sweep SPEC.toml --scheduler tcp://head-node:8786": ("skip", "needs a dask cluster"),
    "shipfmu sweep SPEC.toml --dry-run": ("run", "shipfmu sweep examples/sweeps/zigzag_rudder.toml --dry-run", "SPEC"),
    "shipfmu sweep SPEC.toml --trials-from my_trials.py":
        ("run", "shipfmu sweep examples/sweeps/turning_in_ship_lengths.toml --trials-from "
                "examples/sweeps/my_trials.py --dry-run", "SPEC and the example's trials file"),
    "shipfmu sweep examples/sweeps/waves.toml --fmu dist/ship-native.fmu --serial -o out/sweeps/waves_native.csv":
        ("run", None, ""),
    "python examples/osp/sea_state.py --check": ("run", None, ""),
    "python examples/osp/run_osp.py --native --waves --stop 100": ("run", None, ""),
    "python examples/gm_sweep.py": ("run", f"python examples/gm_sweep.py --serial {NATIVE}", "the native FMU"),
    "dask scheduler": ("skip", "a cluster's head node"),
    "dask worker tcp://head-node:8786 --nworkers auto --nthreads 1": ("skip", "a cluster's compute node"),
    "shipfmu sweep spec.toml --scheduler tcp://head-node:8786": ("skip", "needs a dask cluster"),
    "DASK_SCHEDULER_ADDRESS=tcp://head-node:8786 shipfmu sweep spec.toml": ("skip", "needs a dask cluster"),
    "shipfmu sweep spec.toml --scheduler-file ~/scheduler.json": ("skip", "needs a dask cluster"),
    "python benchmarks/bench_sweep.py --scheduler tcp://head-node:8786 --scaling-runs 2000":
        ("skip", "needs a dask cluster"),
    "shipfmu sweep examples/sweeps/gm_roll_models.toml --fmu dist/ship-native.fmu --serial": ("run", None, ""),
}


#: a ```sh / ```bash fence, also one indented inside a list item (its closing fence at the same indent)
FENCE = re.compile(r"^([ \t]*)```(?:sh|bash)[ \t]*\n(.*?)^\1```[ \t]*$", flags=re.M | re.S)


def page_blocks(page: str) -> list:
    """A page's ```sh blocks (indented ones too), each as its command lines, comments and blank lines dropped."""
    text = (ROOT / page).read_text(encoding="utf-8")
    blocks = []
    for _, body in FENCE.findall(text):
        lines = [re.sub(r"\s+#.*$", "", ln).strip() for ln in body.splitlines()]
        blocks.append([ln for ln in lines if ln and not ln.startswith("#")])
    return blocks


def readme_blocks() -> list:
    """The ```sh blocks of every page, in PAGES order."""
    return [block for page in PAGES for block in page_blocks(page)]


def readme_commands() -> list:
    return [ln for block in readme_blocks() for ln in block]


def test_every_page_of_the_manual_is_in_pages():
    assert sorted(PAGES) == sorted(["README.md", *(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md"))])


@pytest.mark.parametrize("page", PAGES)
def test_every_sh_fence_of_the_readme_is_found(page):
    """An opening ```sh at any indentation is a block this test reads (none is run or flagged by nobody)."""
    text = (ROOT / page).read_text(encoding="utf-8")
    openers = re.findall(r"^[ \t]*```(?:sh|bash)[ \t]*$", text, flags=re.M)
    assert len(openers) == len(FENCE.findall(text)) == len(page_blocks(page))


def test_the_indented_c_host_block_is_read():
    assert any(ln.startswith("cc -O2 -o out/host ") for ln in readme_commands()), "the indented C host block"


def test_every_readme_command_is_known():
    shown = readme_commands()
    assert shown, "no ```sh blocks found"
    assert [c for c in shown if c not in COMMANDS] == [], "a command shown that this test does not run or skip"
    assert [c for c in COMMANDS if c not in shown] == [], "a command no page shows any longer"


def test_the_readme_commands_run_in_order_in_a_fresh_directory(tmp_path):
    """In PAGES order: the README's `shipfmu build --native` and demo first, then everything that reads dist/ and out/."""
    work = tmp_path / "newcomer"
    work.mkdir()
    for d in ("examples", "benchmarks"):
        shutil.copytree(ROOT / d, work / d, ignore=shutil.ignore_patterns("*.fmu", "__pycache__"))
    bindir = Path(sys.executable).parent
    env = dict(os.environ, PATH=f"{bindir}{os.pathsep}{os.environ.get('PATH', '')}", MPLBACKEND="Agg")
    failures = []
    ran = set()  # a line shown on two pages (the README's examples, repeated on their page) runs once
    for block in readme_blocks():
        assigned = []  # a block's shell variables (guid=$(...)) reach its later lines
        for cmd in block:
            what = COMMANDS[cmd]
            if what[0] == "skip":
                continue
            line = what[1] or cmd
            if line in ran and not assigned and not ASSIGNMENT.match(line):
                continue
            ran.add(line)
            if assigned or SHELL.search(line):  # pipes, redirections, $(...): as the README's shell runs it
                argv = ["bash", "-c", "set -eo pipefail; " + "".join(f"{a}; " for a in assigned) + line]
            else:
                argv = shlex.split(line)
                if argv[0] == "python":
                    argv[0] = sys.executable
            r = subprocess.run(argv, cwd=work, env=env, capture_output=True, text=True, timeout=900)
            if r.returncode != 0 or "Traceback" in r.stderr:
                failures.append(f"{line}: exit {r.returncode}\n{r.stderr[-800:]}")
            if ASSIGNMENT.match(line):
                assigned.append(line)
    assert not failures, "\n\n".join(failures)
    last = (work / "out" / "c_host_turn.csv").read_text().split()[-1].split(",")
    assert last[0] == "600" and last[1].startswith("362.55") and last[2].startswith("147.96")  # the README's row
    assert (work / "dist" / "ship.fmu").is_file() and (work / "dist" / "ship-native.fmu").is_file()
    assert len((work / "out" / "turn.csv").read_text().splitlines()) == 752  # the README's 751 rows + header
    html = (work / "out" / "report.html").read_text(encoding="utf-8")
    assert "IMO" in html and "src='data:image/png;base64," in html
    assert (work / "out" / "report.pdf").read_bytes()[:5] == b"%PDF-"
    assert {p.name for p in (work / "out" / "crossing").iterdir()} == {"ALPHA.csv", "BRAVO.csv"}
    assert (work / "out" / "crossing.png").stat().st_size > 20_000
