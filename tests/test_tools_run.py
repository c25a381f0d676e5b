"""tools/run's one-line answers about the interpreter, before any pip install: the tests' floor
(Python >= 3.11) and a PYTHON= that an existing .venv does not use."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def fake_python(path: Path, version: str) -> Path:
    """A stand-in interpreter answering only tools/run's two questions (its version, and whether it is >= 3.11)."""
    major, minor = map(int, version.split(".")[:2])
    path.write_text("#!/bin/sh\n"
                    f'case "$2" in *"(3, 11)"*) exit {0 if (major, minor) >= (3, 11) else 1};; '
                    f'*version_info*) echo {version};; venv) echo "The virtual environment was not created '
                    'successfully because ensurepip is not available. On Debian/Ubuntu systems, you need to install '
                    'the python3-venv package"; exit 1;; *) exit 99;; esac\n')
    path.chmod(0o755)
    return path


def tools_run(tmp_path: Path, job: str, python_env=None, venv=True):
    (tmp_path / "tools").mkdir()
    shutil.copy(ROOT / "tools" / "run", tmp_path / "tools" / "run")
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    if venv:
        (tmp_path / ".venv" / "bin").mkdir(parents=True)
        fake_python(tmp_path / ".venv" / "bin" / "python", "3.9.18")
    env = {k: v for k, v in os.environ.items() if k != "PYTHON"}
    if python_env:
        env["PYTHON"] = str(python_env)
    return subprocess.run(["bash", str(tmp_path / "tools" / "run"), job], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=60)


def test_the_tests_on_a_python_39_venv_say_the_floor_in_one_line(tmp_path):
    r = tools_run(tmp_path, "test")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip() == ("tools/run: the tests need Python >= 3.11 (libcosimpy has no wheels before), .venv "
                                "has Python 3.9.18; recreate it: rm -rf .venv && PYTHON=python3.11 bash tools/run test")
    assert not (tmp_path / ".venv" / "pip.log").exists()  # pip never ran


def test_a_python_the_existing_venv_does_not_use_is_said(tmp_path):
    py313 = fake_python(tmp_path / "python3.13", "3.13.0")
    r = tools_run(tmp_path, "test", python_env=py313)
    first, second = r.stderr.strip().splitlines()
    assert first == (f"tools/run: using the existing .venv (Python 3.9.18), not PYTHON={py313} (3.13.0); "
                     "rm -rf .venv to make it with PYTHON")
    assert second.startswith("tools/run: the tests need Python >= 3.11") and r.returncode == 2
    other = tmp_path / "other"
    other.mkdir()
    r = tools_run(other, "demo", python_env=tmp_path / "no-such-python")
    assert r.returncode == 2 and r.stderr.strip() == f"tools/run: PYTHON={tmp_path / 'no-such-python'}: no such Python"


def test_a_python_that_is_not_there_is_one_line_for_a_new_venv_too(tmp_path):
    """PYTHON=python3.99 with no .venv printed two bash errors ("python3.99: command not found") and went on."""
    for job in ("demo", "test"):
        d = tmp_path / job
        d.mkdir()
        r = tools_run(d, job, python_env="python3.99-no-such", venv=False)
        assert (r.returncode, r.stdout, r.stderr) == (2, "", "tools/run: PYTHON=python3.99-no-such: no such Python\n")
        assert not (d / ".venv").exists()


def test_a_venv_that_cannot_be_made_leaves_nothing_behind(tmp_path):
    """Debian's python3 without python3-venv: `-m venv` fails after making .venv/bin/python (no pip in it);
    tools/run says why in one line and removes the half-made .venv (the next run would take it for a venv)."""
    py = fake_python(tmp_path / "python3.11", "3.11.2")
    d = tmp_path / "w"
    d.mkdir()
    r = tools_run(d, "demo", python_env=py, venv=False)
    assert r.returncode == 1 and r.stdout == "tools/run: creating .venv with Python 3.11.2\n"
    assert r.stderr == (f"tools/run: {py} -m venv .venv failed: The virtual environment was not created successfully "
                        "because ensurepip is not available. On Debian/Ubuntu systems, you need to install the "
                        "python3-venv package\n")
    assert not (d / ".venv").exists() and not (d / ".venv.log").exists()
