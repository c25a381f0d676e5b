"""A third-party FMI 3 host from PyPI, so that one runs on CI: Ecos (ecospy, the Python face of Ecos's C++
engine; it loads FMUs with fmi4c; FMI 3 co-simulation only, no Model Exchange). The FMI 3 FMU's CS run under Ecos
must be the FMI 2 FMU's run under fmpy to the bit (the same C core, the same step); and where the FMU refuses a
step, Ecos (which does not look at doStep's status) must find the state kept and every later step refused.

Why not OMSimulator: every release of `omsimulator` on PyPI is a source package whose build downloads its binaries
from the OpenModelica build server, which is no package registry (CI reaches PyPI, Debian and npm only); docs/HOSTS.md.
ecospy's wheel ships its binaries but declares no dependency on the TBB runtime they link (libtbb.so.12): the test
extras add PyPI's `tbb`, whose library lies in the venv's lib/, and it is loaded here before ecospy."""
from __future__ import annotations

import ctypes
import ctypes.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from native_helpers import build_once, needs_compiler
from shipfmu.fmu import native3
from test_fmi3 import _cs_run  # the fmpy run (FMU2Slave, one doStep of dt at a time)

pytestmark = needs_compiler


def _import_ecospy():
    """ecospy, with the TBB runtime its libecosc.so needs loaded first (PyPI's tbb wheel, else the system's)."""
    for lib in (Path(sys.prefix) / "lib" / "libtbb.so.12", ctypes.util.find_library("tbb")):
        if lib and (not isinstance(lib, Path) or lib.exists()):
            try:
                ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
                break
            except OSError:
                pass
    import ecospy
    return ecospy


try:
    ecospy = _import_ecospy()
    WHY_NOT = None
except (ImportError, OSError) as e:  # not installed, or its binaries do not load here (they are linux/win x86_64)
    ecospy, WHY_NOT = None, f"needs ecospy (pip install -e '.[test]'): {type(e).__name__}: {e}"

needs_ecos = pytest.mark.skipif(ecospy is None, reason=WHY_NOT or "")
RUDDER = math.radians(35.0)
DT = 0.5  # s, the communication step of both runs


@pytest.fixture(scope="module")
def fmi3_fmu(tmp_path_factory):
    return native3.build_fmi3(tmp_path_factory.mktemp("fmi3e") / "ship-fmi3.fmu", platforms=["x86_64-linux"],
                              log=lambda *a: None)


@pytest.fixture(scope="module")
def fmi2_fmu(tmp_path_factory):
    return build_once(tmp_path_factory)


def ecos_run(fmu, stop=300.0, params=None, before_step=None):
    """A fixed-step Ecos run of `fmu` as instance "ship", the rudder set through its API after init; the track
    [t, x, y, psi, phi] after each step (Ecos's own clock)."""
    with ecospy.EcosSimulationStructure() as ss:
        ss.add_model("ship", Path(fmu))
        if params:
            ss.add_parameter_set("p", {f"ship::{k}": v for k, v in params.items()})
        with ecospy.EcosSimulation(structure=ss, step_size=DT) as sim:
            sim.init(parameter_set="p" if params else None)
            sim.set_real("ship::rudder", RUDDER)
            track = []
            for i in range(int(round(stop / DT))):
                if before_step:
                    before_step(sim, i)
                sim.step()
                track.append([sim.get_time()] + [sim.get_real(f"ship::{v}") for v in ("x", "y", "psi", "phi")])
            sim.terminate()
    return np.array(track)


@needs_ecos
def test_ecos_runs_the_fmi3_fmu_as_fmpy_runs_the_fmi2_fmu(fmi3_fmu, fmi2_fmu, capfd):
    a = ecos_run(fmi3_fmu)
    assert "Loading FMI version 3" in capfd.readouterr().out  # fmi4c's line: it took the FMI 3 API
    ref = _cs_run(fmi2_fmu, 2, stop=300.0, dt=DT)  # [x, y, psi], fmpy, FMI 2 CS
    assert a.shape == (600, 5) and np.allclose(a[:, 0], DT * np.arange(1, 601), rtol=0, atol=1e-9)
    assert np.max(np.abs(a[:, 1:3] - ref[:, :2])) <= 1e-9  # m (measured 2026-12-24: 0, to the bit)
    assert np.max(np.abs(a[:, 3] - ref[:, 2])) <= 1e-12  # rad (0)
    # it turns to starboard: past 180 deg of heading in 300 s, a tactical diameter of a few ship lengths (175 m)
    assert a[-1, 3] > math.pi and 300.0 < np.max(a[:, 2]) < 1500.0
    b = ecos_run(fmi2_fmu)  # and Ecos as an FMI 2 host: the same track
    assert np.array_equal(a, b)


@needs_ecos
def test_a_refused_step_under_ecos_keeps_the_state_and_refuses_the_rest(fmi3_fmu, capfd):
    """Ecos goes on calling doStep after fmi3Error (its clock runs on, its log has the FMU's message only at debug
    level): the FMU keeps the last good state, finite, and refuses each later step, naming the time mismatch."""
    ecospy.EcosLib.set_log_level("debug")
    try:
        capsize = ecos_run(fmi3_fmu, stop=10.0, params={"K_ext": 2e9, "GM": 0.05})  # a heel past 90 deg at 2 s
        log = capfd.readouterr().out
        nan_at = 4  # the 5th step: the rudder set to NaN
        bad = ecos_run(fmi3_fmu, stop=5.0,
                       before_step=lambda sim, i: sim.set_real("ship::rudder", math.nan) if i == nan_at else None)
        log_nan = capfd.readouterr().out
    finally:
        ecospy.EcosLib.set_log_level("info")
    assert capsize[-1, 0] == pytest.approx(10.0)  # Ecos's clock ran on to the end
    stuck = np.flatnonzero(np.all(capsize[:, 1:] == capsize[-1, 1:], axis=1))[0]  # the first step of the kept state
    assert 1 <= stuck < 10 and np.all(np.isfinite(capsize[:, 1:])) and abs(capsize[-1, 4]) < math.radians(90.0)
    # one refusal names the capsize; each step after it, the FMU time it still stands at
    assert "the ship capsizes" in log and log.count("does not match the FMU time") == len(capsize) - stuck - 2
    # NaN rudder: refused at the next doStep, named; the pose is the one before it, finite
    assert "input rudder = nan is not finite" in log_nan and np.all(np.isfinite(bad[:, 1:]))
    assert np.array_equal(bad[nan_at:, 1:], np.repeat(bad[nan_at - 1:nan_at, 1:], len(bad) - nan_at, axis=0))
