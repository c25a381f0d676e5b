"""The SSP 1.0 package of the OSP example (examples/ssp): archive layout, and the same tracks as the OSP run
in fmpy's SSP support and in libcosim, for each GM parameter set."""
from __future__ import annotations

import math
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
sys.path.insert(0, str(EXAMPLES / "ssp"))
sys.path.insert(0, str(EXAMPLES / "osp"))
import build_ssp  # noqa: E402
import run_osp  # noqa: E402
import run_ssp  # noqa: E402

STOP = 200.0  # through the course change (60 s), the ramps (120 s) and the wind's veer (120-180 s)
H = 0.01      # the OSP file's BaseStepSize and the SSD's FixedStepAlgorithm baseStepSize
SAMPLE = 1.0
# fmpy's simulate_ssp adds its step up (t += h), so its communication points drift from k h (3.7e-11 s
# at 200 s) and it takes a 20001st step; the FMUs that read the time (load ramp, environment) then give
# inputs different in the 11th digit: positions agree to 1.1e-11 m as measured, asserted to 1e-8 m.
TOL_M, TOL_RAD = 1e-8, 1e-11  # positions; the other outputs (angles, speeds), measured <= 5e-14


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    return build_ssp.build(tmp_path_factory.mktemp("ssp"))


@pytest.fixture(scope="module")
def osp_runs(ssp):
    """The OSP example in libcosim at each GM (OspSystemStructure.xml with GM's initial value changed)."""
    d = ssp.parent / "fmus"  # build_ssp built the FMUs and copied the OSP files here
    text = (d / "OspSystemStructure.xml").read_text()
    gm_line = '<InitialValue variable="GM"><Real value="0.3"/></InitialValue>'
    assert text.count(gm_line) == 1
    runs = {}
    for gm in build_ssp.GM_SETS:
        name = f"OspSystemStructure_gm{gm}.xml"
        (d / name).write_text(text.replace(gm_line, gm_line.replace("0.3", gm)))
        runs[gm] = {k: np.asarray(v) for k, v in run_osp.run(d, STOP, SAMPLE, config=name).items()}
    return runs


def test_archive_holds_the_system_the_fmus_and_the_parameter_sets(ssp):
    from lxml import etree
    from fmpy.ssp.ssd import read_ssv, validate_tree
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
        ssds = {n: z.read(n).decode() for n in names if n.endswith(".ssd")}
    assert {"resources/Ship.fmu", "resources/Autopilot.fmu", "resources/CurrentLoad.fmu",
            "resources/Environment.fmu"} <= names
    assert set(ssds) == {"SystemStructure.ssd", "SystemStructure_gm0.5.ssd", "SystemStructure_gm3.0.ssd"}
    for text in ssds.values():  # SSP 1.0 schema (fmpy's copy)
        validate_tree(etree.fromstring(text.encode()), "SystemStructureDescription.xsd")
    default = ssds["SystemStructure.ssd"].splitlines()
    for gm in ("0.5", "3.0"):
        diff = [(a, b) for a, b in zip(default, ssds[f"SystemStructure_gm{gm}.ssd"].splitlines()) if a != b]
        assert diff == [(a, a.replace("gm0.3.ssv", f"gm{gm}.ssv")) for a, _ in diff] and len(diff) == 1
    for gm in build_ssp.GM_SETS:
        ps = read_ssv(str(ssp), resource=f"resources/gm{gm}.ssv")  # validated against SSP 1.0
        assert {p.name: float(p.value) for p in ps.parameters} == {"GM": float(gm), "rpm": 70.0}


def test_fmpy_parameter_set_is_the_bindings_with_component_prefixes(ssp):
    ps = run_ssp.fmpy_parameter_set(ssp, "SystemStructure_gm3.0.ssd")
    values = {p.name: p.value for p in ps.parameters}
    assert values["ship.GM"] == "3.0" and values["autopilot.t_change"] == "60"
    assert values["environment.gust_seed"] == "1" and values["current.F_east"] == "150000"


@pytest.mark.parametrize("gm", build_ssp.GM_SETS)
def test_fmpy_ssp_run_gives_the_osp_tracks(ssp, osp_runs, gm):
    osp = osp_runs[gm]
    res = run_ssp.run_fmpy(ssp, gm, STOP)
    every = int(round(SAMPLE / H))
    idx = np.arange(every - 1, len(osp["time"]) * every, every)  # rows at t = 1, 2, ... s
    assert np.allclose(res["time"][idx], osp["time"], atol=1e-9)
    for n in run_ssp.TRACKED:
        tol = TOL_M if n in ("x", "y") else TOL_RAD
        assert np.max(np.abs(res[n][idx] - osp[n])) <= tol, n
    assert abs(math.degrees(osp["psi"][-1]) - 30.0) < 2.0, "the course change happened"


@pytest.mark.parametrize("gm", build_ssp.GM_SETS)
def test_libcosim_ssp_run_gives_the_osp_tracks_exactly(ssp, osp_runs, gm):
    """libcosim from the SSP applies the bindings and the step itself: the run is the OSP run, bit for bit."""
    osp = osp_runs[gm]
    res = run_ssp.run_libcosim(ssp, gm, STOP, sample_every=SAMPLE)
    assert np.array_equal(res["time"], osp["time"])
    for n in run_ssp.TRACKED:
        assert np.array_equal(res[n], osp[n]), n


def test_the_gm_sets_are_applied(osp_runs):
    """A stiffer ship heels less in the same wind, load and turn: the sets reach the FMU."""
    heel = {gm: np.max(np.abs(r["phi"])) for gm, r in osp_runs.items()}
    assert heel["0.3"] > heel["0.5"] > 3 * heel["3.0"] > 0


def test_build_help_names_the_file_it_writes(ssp):
    """--help and the build agree on where the .ssp goes: OUT/sr108.ssp, by default out/ssp/sr108.ssp."""
    import subprocess
    r = subprocess.run([sys.executable, str(EXAMPLES / "ssp" / "build_ssp.py"), "--help"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    text = " ".join(r.stdout.split())
    assert ssp == ssp.parent / build_ssp.SSP_NAME  # the fixture built into its own OUT
    assert f"OUT/{build_ssp.SSP_NAME}" in text and f"default {build_ssp.DEFAULT_OUT / build_ssp.SSP_NAME}" in text
    assert "out/sr108.ssp" not in text
    assert run_ssp.DEFAULT_SSP == build_ssp.DEFAULT_OUT / build_ssp.SSP_NAME  # where run_ssp.py looks by default
