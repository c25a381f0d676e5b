"""A plain C FMI 2.0 host (examples/c_host/host.c, built with gcc) runs the FMU like fmpy does."""
from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmihost import Host
from shipfmu.fmu.modeldescription import guid
from shipfmu.fmu.variables import value_reference as vr

HOST_C = Path(__file__).resolve().parent.parent / "examples" / "c_host" / "host.c"
OUTS = ("x", "y", "psi", "phi", "u")


def libpython() -> Path:
    """The shared libpython of this interpreter (what a non-Python host must load first)."""
    lib = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
    return lib


@pytest.fixture(scope="module")
def host_exe(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.fail("gcc is needed for the C host test (Debian: apt-get install gcc)")
    exe = tmp_path_factory.mktemp("chost") / "host"
    subprocess.run(["gcc", "-O1", "-Wall", "-Wextra", "-Werror", "-o", str(exe), str(HOST_C), "-ldl"], check=True)
    return exe


def test_c_host_runs_turning_circle_like_fmpy(fmu, host_exe, tmp_path):
    assert sysconfig.get_config_var("Py_ENABLE_SHARED"), "this Python has no shared libpython to preload"
    unz = tmp_path / "ship"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unz)
    rudder = math.radians(35.0)
    env = dict(os.environ, LD_PRELOAD=str(libpython()), PYTHONHOME=sys.base_prefix)
    env.pop("PYTHONPATH", None)  # the FMU needs nothing beyond the standard library
    r = subprocess.run([str(host_exe), str(unz), guid(), "600", "0.1", str(vr("rudder")), repr(rudder),
                        *[str(vr(n)) for n in OUTS]], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    header, *rows = r.stdout.splitlines()  # one run (the host checks that a second instance repeats it bit for bit)
    assert header == ",".join(("time",) + OUTS)
    a = np.loadtxt(rows, delimiter=",")
    assert a.shape == (61, 1 + len(OUTS))
    h = Host(fmu)
    h.set("rudder", rudder)
    rows = []
    for k in range(6001):
        if k % 100 == 0:
            o = h.out()
            rows.append([k * 0.1, *(o[n] for n in OUTS)])
        if k < 6000:
            h.s.doStep(k * 0.1, 0.1)
    h.close()
    np.testing.assert_allclose(a, np.array(rows), rtol=0, atol=1e-9)
    assert a[-1, 3] > 2 * math.pi  # psi: well into the turn


def test_c_host_without_libpython_fails_cleanly(fmu, host_exe, tmp_path):
    """Without libpython in the process the FMU cannot load; the host gets an error, not a crash."""
    unz = tmp_path / "ship"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unz)
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    r = subprocess.run([str(host_exe), str(unz), guid(), "1", "0.1", "0", "0.1", "7"], env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "undefined symbol" in r.stderr


def test_hostile_c_host_survives(fmu, tmp_path):
    """tests/c/hostile_host.c: an unknown value reference, a write to an output, a NaN input, random
    FMU-state bytes, then 60 instantiate/run/free cycles in a process where pythonfmu starts the
    interpreter itself (the loader's over-release of the entry module's dict would free it here)."""
    if shutil.which("gcc") is None:
        pytest.fail("gcc is needed for the C host test (Debian: apt-get install gcc)")
    exe = tmp_path / "hostile_host"
    src = Path(__file__).resolve().parent / "c" / "hostile_host.c"
    subprocess.run(["gcc", "-O1", "-Wall", "-Wextra", "-Werror", "-o", str(exe), str(src), "-ldl", "-lm"], check=True)
    unz = tmp_path / "ship"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unz)
    env = dict(os.environ, LD_PRELOAD=str(libpython()), PYTHONHOME=sys.base_prefix)
    env.pop("PYTHONPATH", None)
    r = subprocess.run([str(exe), str(unz), guid(), str(vr("x"))], env=env, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, (r.returncode, r.stderr[-3000:])
    assert "failures 0" in r.stdout and "errors logged 0" not in r.stdout, r.stdout


def test_c_host_steps_longer_than_20_s_and_refuses_a_bad_step(fmu, host_exe, tmp_path):
    """A row every 10 s rounded to whole steps was 0 steps for STEP > 20 s: k % 0, SIGFPE. Now a row after every
    step; a step or stop that is no number (atof made it 0: a division by zero) is one line, exit 2."""
    unz = tmp_path / "ship"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unz)
    for stop, step, says in (("60", "0", "STEP 0: must be a finite number > 0 [s]"),
                             ("60", "abc", "STEP abc: must be a finite number > 0 [s]"),
                             ("60", "nan", "STEP nan: must be a finite number > 0 [s]"),
                             ("60", "1e-300", "STEP 1e-300: must be at most 1e9 steps in STOP"),
                             ("-1", "0.1", "STOP -1: must be a finite number >= 0 [s]")):
        r = subprocess.run([str(host_exe), str(unz), guid(), stop, step, "0", "0.1", "7"], capture_output=True,
                           text=True, timeout=60)
        assert (r.returncode, r.stderr, r.stdout) == (2, f"host: {says}\n", ""), r
    env = dict(os.environ, LD_PRELOAD=str(libpython()), PYTHONHOME=sys.base_prefix)
    env.pop("PYTHONPATH", None)
    r = subprocess.run([str(host_exe), str(unz), guid(), "90", "30", str(vr("rudder")), "0.1",
                        *[str(vr(n)) for n in OUTS]], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert np.loadtxt(r.stdout.splitlines()[1:], delimiter=",")[:, 0].tolist() == [0.0, 30.0, 60.0, 90.0]
