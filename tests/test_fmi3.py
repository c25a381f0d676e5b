"""The FMI 3.0 FMU (dist/ship-fmi3.fmu, shipfmu build --fmi3): its modelDescription from the variable table, its
archive, its runs against the FMI 2.0 native FMU (the same C core and instance layer: the same numbers), early
return from fmi3DoStep, the FMI 3.0 state machine's refusals and the FMU states (docs/FMI3.md)."""
from __future__ import annotations

import math
import shutil
import subprocess
import zipfile

import numpy as np
import pytest

from fmi3_helpers import LOAD_C, build_from_sources
from native_helpers import build_once, needs_compiler
from shipfmu.fmu import native, native3
from shipfmu.fmu.variables import VARIABLES

pytestmark = needs_compiler
STATES = native.STATES


@pytest.fixture(scope="session")
def fmi3_fmu(tmp_path_factory):
    return native3.build_fmi3(tmp_path_factory.mktemp("fmi3") / "ship-fmi3.fmu", platforms=["x86_64-linux"],
                              log=lambda *a: None)


@pytest.fixture(scope="session")
def fmi2_fmu(tmp_path_factory):
    return build_once(tmp_path_factory)


@pytest.fixture(scope="session")
def md(fmi3_fmu):
    from fmpy import read_model_description
    return read_model_description(str(fmi3_fmu))


@pytest.fixture(scope="session")
def unzipped3(fmi3_fmu, tmp_path_factory):
    from fmpy import extract
    return extract(str(fmi3_fmu), str(tmp_path_factory.mktemp("fmi3-unzipped")))


VR = {v.name: i for i, v in enumerate(VARIABLES)}
VR_TIME = len(VARIABLES) + len(STATES)


class Log(list):
    """the FMU's messages: (status, category, text)"""

    def __call__(self, env, status, category, message):
        self.append((status, category.decode(), message.decode()))

    def texts(self):
        return [m for _, _, m in self]


def slave(md, unzipped, log, early=False, name="s"):
    from fmpy.fmi3 import FMU3Slave
    s = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="ShipNative", instanceName=name)
    s.instantiate(loggingOn=True, earlyReturnAllowed=early, logMessage=log)
    return s


def started(md, unzipped, log, early=False, params=None):
    s = slave(md, unzipped, log, early)
    s.enterInitializationMode(startTime=0.0)
    for k, v in (params or {}).items():
        if isinstance(v, bool):
            s.setBoolean([VR[k]], [v])
        elif isinstance(v, int):
            s.setInt32([VR[k]], [v])
        else:
            s.setFloat64([VR[k]], [v])
    s.exitInitializationMode()
    return s


# ------------------------------------------------------------------------------------------ the FMU itself

def test_fmpy_validate_is_clean(fmi3_fmu):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(fmi3_fmu)) == []


def test_the_xml_files_are_valid_against_the_fmi3_schemas(fmi3_fmu):
    """modelDescription.xml, sources/buildDescription.xml and terminalsAndIcons/terminalsAndIcons.xml against the
    FMI 3.0 XSDs (fmpy's copy of the standard's schema/)."""
    from pathlib import Path
    import fmpy
    from lxml import etree
    schemas = Path(fmpy.__file__).parent / "schema" / "fmi3"
    with zipfile.ZipFile(fmi3_fmu) as z:
        for name, xsd in (("modelDescription.xml", "fmi3ModelDescription.xsd"),
                          ("sources/buildDescription.xml", "fmi3BuildDescription.xsd"),
                          ("terminalsAndIcons/terminalsAndIcons.xml", "fmi3TerminalsAndIcons.xsd")):
            schema = etree.XMLSchema(etree.parse(str(schemas / xsd)))
            ok = schema.validate(etree.fromstring(z.read(name)))
            assert ok, (name, [str(e) for e in schema.error_log][:3])


def test_model_description_is_the_variable_table(md, fmi3_fmu):
    assert md.fmiVersion == "3.0" and md.coSimulation and md.modelExchange
    assert md.coSimulation.modelIdentifier == md.modelExchange.modelIdentifier == "ShipNative"
    types = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
    by_vr = {v.valueReference: v for v in md.modelVariables}
    for i, v in enumerate(VARIABLES):
        m = by_vr[i]
        assert (m.name, m.type, m.causality) == (v.name, types[v.type], v.causality)
        if v.type == "Real":
            assert m.unit == v.unit
        if v.causality != "output":
            start = {"true": 1.0, "false": 0.0}.get(str(m.start), m.start)
            assert float(start) == float(v.start), v.name
    # the independent variable, and the derivatives pointing at their states
    assert by_vr[VR_TIME].name == "time" and by_vr[VR_TIME].causality == "independent"
    ders = [d.variable for d in md.derivatives]
    assert [d.name for d in ders] == [f"der({s})" for s in STATES]
    assert [d.derivative.name for d in ders] == list(STATES)
    assert {u.variable.name for u in md.outputs} == {v.name for v in VARIABLES if v.causality == "output"}
    # the capabilities this layer implements, no more
    assert md.coSimulation.mightReturnEarlyFromDoStep and not md.coSimulation.hasEventMode
    with zipfile.ZipFile(fmi3_fmu) as z:
        xml = z.read("modelDescription.xml").decode()
    assert xml.count('providesDirectionalDerivatives="true"') == 2 and xml.count('providesAdjointDerivatives="true"') == 2
    assert xml.count('canGetAndSetFMUState="true"') == 2 and xml.count('canSerializeFMUState="true"') == 2
    assert md.numberOfEventIndicators == 0 and md.numberOfContinuousStates == len(STATES)


def test_archive_exports_only_fmi3_and_its_sources_build_alone(fmi3_fmu, unzipped3, tmp_path):
    with zipfile.ZipFile(fmi3_fmu) as z:
        names = set(z.namelist())
        build = z.read("sources/buildDescription.xml").decode()
        terms = z.read("terminalsAndIcons/terminalsAndIcons.xml").decode()
    assert {"binaries/x86_64-linux/ShipNative.so", "documentation/index.html", "sources/buildDescription.xml"} <= names
    assert 'fmiVersion="3.0"' in terms and "<Terminal " in terms
    srcs = list(native3.C_SOURCES3)
    assert all(f"sources/{f}" in names for f in srcs) and all(f'SourceFile name="{f}"' in build for f in srcs)
    syms = subprocess.run(["nm", "-D", "--defined-only", f"{unzipped3}/binaries/x86_64-linux/ShipNative.so"],
                          capture_output=True, text=True, check=True).stdout.split()
    exported = {s for s in syms if s.startswith(("fmi", "ship"))}
    assert exported and all(s.startswith("fmi3") for s in exported), sorted(exported)[:5]
    assert {"fmi3DoStep", "fmi3GetFloat64", "fmi3UpdateDiscreteStates", "fmi3SerializeFMUState"} <= exported
    # an importer builds sources/ with what buildDescription.xml says and nothing else (no fmpy headers)
    cc = native.system_cc()
    if cc is None:
        pytest.skip("no system cc")
    out = build_from_sources(cc, unzipped3 / "sources", tmp_path / "rebuilt.so")
    assert out.stat().st_size > 10000
    subprocess.run([cc, "-x", "c", "-", "-o", str(tmp_path / "load"), "-ldl"], check=True, capture_output=True,
                   input=LOAD_C.encode())
    r = subprocess.run([str(tmp_path / "load"), str(out)], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout == "3.0\n", r.stdout + r.stderr  # it loads and answers


# ------------------------------------------------------------------------------------------ the same runs as FMI 2

def _cs_run(path, fmi_type, stop=600.0, dt=0.5, rudder=35.0, zigzag=False):
    """A 35 deg turning circle (or a 10/10 zigzag: rudder to -+10 deg when the heading passes +-10 deg) through
    fmpy's FMU2Slave or FMU3Slave, one doStep of dt at a time; the track [x, y, psi]."""
    from fmpy import extract, read_model_description
    md = read_model_description(str(path))
    d = extract(str(path))
    if fmi_type == 3:
        from fmpy.fmi3 import FMU3Slave
        s = FMU3Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="ShipNative", instanceName="run")
        s.instantiate()
        s.enterInitializationMode(startTime=0.0)
        get, put = s.getFloat64, s.setFloat64
    else:
        from fmpy.fmi2 import FMU2Slave
        s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="ShipNative", instanceName="run")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        get, put = s.getReal, s.setReal
    s.exitInitializationMode()
    delta = math.radians(10.0 if zigzag else rudder)
    track = []
    t = 0.0
    for _ in range(int(round(stop / dt))):
        put([VR["rudder"]], [delta])
        if fmi_type == 3:
            s.doStep(t, dt)
        else:
            s.doStep(t, dt)
        t += dt
        x, y, psi = get([VR["x"], VR["y"], VR["psi"]])
        track.append((x, y, psi))
        if zigzag and abs(psi) > math.radians(10.0) and math.copysign(1.0, psi) == math.copysign(1.0, delta):
            delta = -delta
    s.terminate()
    s.freeInstance()
    shutil.rmtree(d, ignore_errors=True)
    return np.array(track)


@pytest.mark.parametrize("zigzag", [False, True], ids=["turning_circle_35", "zigzag_10_10"])
def test_cs_runs_agree_with_the_fmi2_native_fmu(fmi3_fmu, fmi2_fmu, zigzag):
    a = _cs_run(fmi3_fmu, 3, zigzag=zigzag)
    b = _cs_run(fmi2_fmu, 2, zigzag=zigzag)
    assert np.max(np.abs(a[:, :2] - b[:, :2])) <= 1e-9  # m (the same C code: in fact to the bit)
    assert np.max(np.abs(a[:, 2] - b[:, 2])) <= 1e-12
    if zigzag:  # it zigzags: the heading changes sign several times, within +-30 deg
        assert np.sum(np.diff(np.sign(a[:, 2])) != 0) >= 4 and np.max(np.abs(a[:, 2])) < math.radians(30)
    else:  # it turns: a full circle in 600 s, a tactical diameter of a few ship lengths (175 m)
        assert a[-1, 2] > 2 * math.pi and 300.0 < np.max(a[:, 1]) < 1500.0


def test_me_with_cvode_agrees_with_fmi2_me_and_with_cs(fmi3_fmu, fmi2_fmu):
    import fmpy
    kw = dict(stop_time=300.0, output_interval=1.0, start_values={"rudder": math.radians(35)},
              output=["x", "y", "psi", "phi"])
    me3 = fmpy.simulate_fmu(str(fmi3_fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8, **kw)
    me2 = fmpy.simulate_fmu(str(fmi2_fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8, **kw)
    cs3 = fmpy.simulate_fmu(str(fmi3_fmu), fmi_type="CoSimulation", step_size=1.0, **kw)
    for k in ("x", "y", "psi", "phi"):
        assert np.max(np.abs(me3[k] - me2[k])) <= 1e-9, k  # the same right-hand side, the same CVode
    assert np.max(np.hypot(me3["x"] - cs3["x"], me3["y"] - cs3["y"])) < 1e-3  # m: RK4 at h_max vs CVode 1e-8
    # fmpy's explicit Euler: first order at 0.01 s, over the first 100 s (over 300 s its growing roll error capsizes
    # the ship at 268 s: fmi3CompletedIntegratorStep then ends the run, as it should)
    euler = fmpy.simulate_fmu(str(fmi3_fmu), fmi_type="ModelExchange", solver="Euler", step_size=0.01,
                              **dict(kw, stop_time=100.0))
    n = len(euler["x"])
    # m: 8.1 m measured, 1.5 % of the 530 m sailed
    assert n == 101 and np.max(np.hypot(euler["x"] - cs3["x"][:n], euler["y"] - cs3["y"][:n])) < 20.0


# ------------------------------------------------------------------------------------------ early return

CAPSIZE = {"K_ext": 2e9, "GM": 0.05}  # N.m, m: the largest heeling moment on the least stable ship


def test_capsize_returns_early_at_the_last_good_internal_step(md, unzipped3, fmi2_fmu):
    log = Log()
    s = started(md, unzipped3, log, early=True)
    s.setFloat64([VR[k] for k in CAPSIZE], list(CAPSIZE.values()))
    ev, term, early, last = s.doStep(0.0, 5.0)
    assert (ev, term, early) == (False, True, True) and 0.0 < last < 5.0
    phi, t = s.getFloat64([VR["phi"], VR_TIME])
    assert t == last and math.radians(45) < abs(phi) <= math.pi / 2  # s, rad: heeled far, not capsized
    texts = log.texts()
    assert any("the ship capsizes" in m for m in texts)
    assert any(m.startswith("fmi3DoStep: the step of 5.0 s from t = 0.0 s cannot be completed: returned early at "
                            f"lastSuccessfulTime = {last!r} s") for m in texts), texts
    # the state at lastSuccessfulTime is the FMI 2 FMU's after as many internal steps of h = H / n
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md2, d2 = read_model_description(str(fmi2_fmu)), extract(str(fmi2_fmu))
    b = FMU2Slave(guid=md2.guid, unzipDirectory=d2, modelIdentifier="ShipNative", instanceName="b")
    b.instantiate()
    b.setupExperiment(startTime=0.0)
    b.enterInitializationMode()
    b.exitInitializationMode()
    b.setReal([VR[k] for k in CAPSIZE], list(CAPSIZE.values()))
    tb = 0.0
    h = 5.0 / 100  # ship_substeps(5 s, h_max 0.05 s)
    while tb < last - 1e-12:
        b.doStep(tb, h)
        tb += h
    assert b.getReal([VR["phi"]])[0] == phi
    b.terminate()
    b.freeInstance()
    # after terminateSimulation: a step is refused with the reason; fmi3Reset goes on
    with pytest.raises(Exception):
        s.doStep(last, 0.1)
    assert "the run ended at t = " in log.texts()[-1] and "call fmi3Terminate" in log.texts()[-1]
    s.reset()
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    assert s.doStep(0.0, 1.0) == (False, False, False, 1.0)
    s.terminate()
    s.freeInstance()


def test_without_early_return_the_step_is_refused_whole(md, unzipped3):
    log = Log()
    s = started(md, unzipped3, log, early=False)
    s.setFloat64([VR[k] for k in CAPSIZE], list(CAPSIZE.values()))
    with pytest.raises(Exception, match="status 2"):  # fmi3Discard: the state before the call kept
        s.doStep(0.0, 5.0)
    assert s.getFloat64([VR_TIME, VR["phi"]]) == [0.0, 0.0]
    assert "step from t = 0.0 s rejected" in log.texts()[-1] and "capsizes" in log.texts()[-1]
    s.freeInstance()


def test_a_step_beyond_the_internal_step_cap_returns_early_and_goes_on(md, unzipped3):
    log = Log()
    s = started(md, unzipped3, log, early=True, params={"h_max": 0.001})  # s: 50000 internal steps are 50 s
    ev, term, early, last = s.doStep(0.0, 80.0)
    assert (ev, term, early) == (False, False, True) and last == pytest.approx(50.0, abs=1e-9)
    assert any("needs more than 50000 internal steps" in m for m in log.texts())
    ev, term, early, last2 = s.doStep(last, 80.0 - last)  # the rest of the step
    assert (term, early) == (False, False) and last2 == pytest.approx(80.0, abs=1e-9)
    s.freeInstance()


@pytest.mark.parametrize("h_max", [0.001 + 31 * 0.0013, 0.0244])
def test_a_capped_step_never_claims_the_whole_step(md, unzipped3, h_max):
    """A hostile host's finding: where 50000 h_max rounds so that its quotient by h_max exceeds the cap by an ulp
    (h_max 0.041299999999999996), the capped part was refused, retried internal step by internal step, and
    returned as the whole step (OK, no earlyReturn, the FMU 1e6 s behind the host). The part now fits the cap,
    and a part taken step by step is an early return too."""
    log = Log()
    s = started(md, unzipped3, log, early=True, params={"h_max": h_max})
    for H in (1e6, 50000 * h_max * (1 + 1e-9)):
        s.reset()
        s.enterInitializationMode(startTime=0.0)
        s.setFloat64([VR["h_max"]], [h_max])
        s.exitInitializationMode()
        ev, term, early, last = s.doStep(0.0, H)
        assert (term, early) == (False, True) and 0.0 < last < H, (H, last)
        assert s.getFloat64([VR_TIME])[0] == last
        ev, term, early, last2 = s.doStep(last, 1.0)  # the host goes on from lastSuccessfulTime
        assert (term, early) == (False, False) and last2 == pytest.approx(last + 1.0, abs=1e-9)
    s.freeInstance()


# ------------------------------------------------------------------------------------------ the state machine

def test_calls_out_of_order_are_refused_with_fmi3_names(md, unzipped3):
    log = Log()
    s = slave(md, unzipped3, log)
    with pytest.raises(Exception):
        s.doStep(0.0, 1.0)  # before initialisation
    assert log.texts()[-1] == ("fmi3DoStep called in state instantiated: not allowed there (FMI 3.0 state "
                               "machine)")
    with pytest.raises(Exception):
        s.getFloat64([VR["x"]])
    assert log.texts()[-1].startswith("fmi3GetFloat64 called in state instantiated")
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    with pytest.raises(Exception):
        s.setFloat64([VR["x"]], [1.0])  # an output
    assert log.texts()[-1].startswith("fmi3SetFloat64: variable x (value reference")
    with pytest.raises(Exception):
        s.setFloat64([VR["h_max"]], [0.01])  # a parameter after initialisation
    assert "before fmi3ExitInitializationMode" in log.texts()[-1]
    with pytest.raises(Exception):
        s.setFloat64([VR_TIME], [3.0])
    assert "independent variable" in log.texts()[-1]
    with pytest.raises(Exception):
        s.getInt32([VR["rudder"]])
    assert log.texts()[-1] == (f"fmi3GetInt32: variable rudder (value reference {VR['rudder']}) is of type Float64, "
                               "not Int32")
    with pytest.raises(Exception):
        s.fmi3EnterEventMode(s.component)
    assert "has no event mode" in log.texts()[-1]
    assert s.getInt32([VR["roll_model"]]) == [1] and s.getBoolean([VR["start_steady"]]) == [True]
    with pytest.raises(Exception):
        s.setFloat64([VR["rudder"]], [float("nan")])  # accepted as a value, refused at the step
        s.doStep(0.0, 1.0)
    assert "input rudder = nan is not finite" in log.texts()[-1]
    s.terminate()
    with pytest.raises(Exception):
        s.doStep(0.0, 1.0)
    assert log.texts()[-1].startswith("fmi3DoStep called in state terminated")
    assert not any("fmi2" in m or "FMI 2.0" in m for m in log.texts()), log.texts()
    s.freeInstance()


def test_model_exchange_event_mode_checks_and_holds_the_inputs(md, unzipped3):
    from fmpy.fmi3 import FMU3Model
    log = Log()
    m = FMU3Model(guid=md.guid, unzipDirectory=unzipped3, modelIdentifier="ShipNative", instanceName="me")
    m.instantiate(loggingOn=True, logMessage=log)
    m.enterInitializationMode(startTime=0.0)
    m.exitInitializationMode()
    assert m.updateDiscreteStates() == (False, False, False, False, False, 0.0)
    m.enterContinuousTimeMode()
    from ctypes import c_double
    x = (c_double * len(STATES))()
    m.fmi3GetContinuousStates(m.component, x, len(STATES))
    assert list(x) == m.getFloat64([VR[k] for k in STATES])
    dx = (c_double * len(STATES))()
    m.fmi3GetContinuousStateDerivatives(m.component, dx, len(STATES))
    dx0 = np.array(dx)
    # an input jump at an event: the rudder rate shows at once in der(rudder_angle)
    m.enterEventMode()
    m.setFloat64([VR["rudder"]], [0.5])
    m.updateDiscreteStates()
    m.enterContinuousTimeMode()
    m.fmi3GetContinuousStateDerivatives(m.component, dx, len(STATES))
    dx1 = np.array(dx)
    assert dx0[8] == 0.0 and dx1[8] > 0.0  # rad/s
    m.enterEventMode()
    m.setFloat64([VR["GM"]], [-1.0])
    with pytest.raises(Exception):
        m.updateDiscreteStates()
    assert log.texts()[-1].startswith("fmi3UpdateDiscreteStates: event at t = 0.0 s refused, state kept: input GM")
    m.terminate()
    m.freeInstance()


def test_fmu_states_serialize_and_restore_and_foreign_blobs_are_refused(md, unzipped3):
    log = Log()
    s = started(md, unzipped3, log)
    s.setFloat64([VR["rudder"]], [0.3])
    for k in range(50):
        s.doStep(k * 1.0, 1.0)
    st = s.getFMUState()
    blob = s.serializeFMUState(st)
    x50 = s.getFloat64([VR["x"], VR["y"], VR["psi"]])
    for k in range(50, 80):
        s.doStep(k * 1.0, 1.0)
    x80 = s.getFloat64([VR["x"], VR["y"], VR["psi"]])
    s.setFMUState(st)
    assert s.getFloat64([VR["x"], VR["y"], VR["psi"], VR_TIME]) == x50 + [50.0]
    for k in range(50, 80):
        s.doStep(k * 1.0, 1.0)
    assert s.getFloat64([VR["x"], VR["y"], VR["psi"]]) == x80  # the same path again, to the bit
    s.freeFMUState(st)
    # into another instance, through the bytes
    other = started(md, unzipped3, Log())
    st2 = other.deserializeFMUState(blob)
    other.setFMUState(st2)
    assert other.getFloat64([VR["x"], VR["y"], VR["psi"]]) == x50
    bad = bytearray(blob)
    bad[len(bad) // 2] ^= 0xFF
    with pytest.raises(Exception):
        s.deserializeFMUState(bytes(bad))
    assert log.texts()[-1] == ("fmi3DeserializeFMUState: FMU state checksum mismatch (corrupted): refused, current "
                               "state kept")
    other.freeInstance()
    s.freeInstance()


def me3_at_a_turn(md, unzipped3, log, fmi2=None):
    """an FMI 3 (or, given fmpy's FMU2Model class, FMI 2) ME instance at a heeled turning state in a wind"""
    from fmpy.fmi3 import FMU3Model
    if fmi2 is None:
        m = FMU3Model(guid=md.guid, unzipDirectory=unzipped3, modelIdentifier="ShipNative", instanceName="me")
        m.instantiate(loggingOn=True, logMessage=log)
        m.enterInitializationMode(startTime=0.0)
        setf = m.setFloat64
    else:
        m = fmi2
        m.instantiate()
        m.setupExperiment(startTime=0.0)
        m.enterInitializationMode()
        setf = m.setReal
    setf([VR["rudder"], VR["rpm"], VR["GM"], VR["wind_speed"], VR["wind_direction"], VR["current_speed"]],
         [0.3, 70.0, 0.8, 15.0, 1.2, 0.5])
    m.exitInitializationMode()
    if fmi2 is None:
        m.updateDiscreteStates()
    else:
        m.newDiscreteStates()
    m.enterContinuousTimeMode()
    from ctypes import c_double
    x = (c_double * len(STATES))(7.0, -0.4, 0.006, 10.0, 20.0, 0.7, 0.002, 0.05, 0.3, 70.0)
    (m.fmi3SetContinuousStates if fmi2 is None else m.fmi2SetContinuousStates)(m.component, x, len(STATES))
    return m


def test_directional_and_adjoint_derivatives_are_the_fmi2_fmus(md, unzipped3, fmi2_fmu, tmp_path):
    """fmi3GetDirectionalDerivative is the FMI 2 FMU's fmi2GetDirectionalDerivative (one instance layer: the same
    bits), fmi3GetAdjointDerivative its transpose (seedᵀ·J by forward columns), each length checked."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model
    N = len(VARIABLES)
    ders = [N + i for i in range(len(STATES))]
    unknowns = ders + [VR[k] for k in ("x", "U", "sog", "cog", "X_wind", "wind_angle_rel")]
    knowns = [VR[k] for k in STATES] + [VR[k] for k in ("rudder", "rpm", "GM", "N_ext", "wind_speed",
                                                          "current_direction")]
    log = Log()
    m3 = me3_at_a_turn(md, unzipped3, log)
    d2 = extract(str(fmi2_fmu), str(tmp_path / "fmi2"))
    md2 = read_model_description(d2)
    m2 = me3_at_a_turn(md2, None, None, FMU2Model(guid=md2.guid, unzipDirectory=d2, modelIdentifier="ShipNative",
                                                  instanceName="me2"))
    J3 = np.array([m3.getDirectionalDerivative(unknowns, [q], [1.0]) for q in knowns]).T
    J2 = np.array([m2.getDirectionalDerivative(unknowns, [q], [1.0]) for q in knowns]).T
    assert np.array_equal(J3, J2) and np.count_nonzero(J3) > 60
    seed = np.linspace(-1.0, 2.0, len(knowns))
    assert np.array_equal(m3.getDirectionalDerivative(unknowns, knowns, list(seed)),
                          m2.getDirectionalDerivative(unknowns, knowns, list(seed)))
    w = np.linspace(0.5, -1.5, len(unknowns))
    adj = np.array(m3.getAdjointDerivative(unknowns, knowns, list(w), nSensitivity=len(knowns)))
    assert np.allclose(adj, J3.T @ w, rtol=1e-12, atol=1e-12 * np.abs(J3).max())
    # the lengths FMI 3 adds are checked: nothing written, a line naming them
    with pytest.raises(Exception):
        m3.getDirectionalDerivative(unknowns, knowns, list(seed), nSensitivity=len(unknowns) + 1)
    assert "nSeed = 16 and nSensitivity = 17" in log.texts()[-1] and "fmi3GetDirectionalDerivative" in log.texts()[-1]
    with pytest.raises(Exception):
        m3.getAdjointDerivative(unknowns, knowns[:-1], list(w))  # fmpy's default nSensitivity: len(unknowns)
    assert log.texts()[-1].startswith("fmi3GetAdjointDerivative: nSeed = 16 and nSensitivity = 16, but the seed "
                                      "runs over the unknowns (16) and the sensitivity over the knowns (15)")
    # a known that is an output is refused with its name (the instance layer's line, in FMI 3 words)
    with pytest.raises(Exception):
        m3.getDirectionalDerivative(ders, [VR["U"]], [1.0])
    assert "fmi3GetDirectionalDerivative: known U" in log.texts()[-1]
    assert not any("fmi2" in t for t in log.texts())
    for m in (m3, m2):
        m.terminate()
        m.freeInstance()


# ------------------------------------------------------------------------------------------ reference results

def test_reference_results_per_fmi_ls_ref_are_the_fmi2_fmus_runs(fmi3_fmu, fmi2_fmu):
    """extra/org.fmi-standard.fmi-ls-ref/ (FMI-LS-REF 1.0.0-alpha.1, as the Reference-FMUs ship theirs): a manifest
    naming each file with a role of its schema, and results the FMI 2 native FMU gives to the bit."""
    import re
    import xml.etree.ElementTree as ET
    import fmpy
    d = "extra/org.fmi-standard.fmi-ls-ref/"
    with zipfile.ZipFile(fmi3_fmu) as z:
        names = set(z.namelist())
        root = ET.fromstring(z.read(d + "fmi-ls-manifest.xml"))
        files = {n[len(d):]: z.read(n).decode() for n in names if n.startswith(d)}
    ns = "{http://fmi-standard.org/fmi-ls-manifest}"
    assert root.tag == "fmiReferences" and root.get(ns + "fmi-ls-name") == "org.fmi-standard.fmi-ls-ref"
    assert root.get(ns + "fmi-ls-description") == ("Layered Standard providing information on related files included "
                                                   "in an FMU.")
    rel = {r.get("source"): r.get("role") for r in root.iter("Related")}
    assert set(rel) == set(files) - {"fmi-ls-manifest.xml"} and all(r in ("result", "testcase") for r in rel.values())
    assert rel["Ship_out.csv"] == "result" and rel["Ship_turn35_in.csv"] == "testcase"
    out = np.genfromtxt(files["Ship_turn35_out.csv"].splitlines(), delimiter=",", names=True)
    inp = np.genfromtxt(files["Ship_turn35_in.csv"].splitlines(), delimiter=",", names=True)
    assert len(out) == 601 and out["time"][-1] == 600.0 and set(inp["rudder"]) == {math.radians(35)}
    ref = fmpy.simulate_fmu(str(fmi2_fmu), fmi_type="CoSimulation", stop_time=600.0, step_size=0.1,
                            output_interval=1.0, start_values={"rudder": float(inp["rudder"][0])},
                            output=list(out.dtype.names[1:]))
    for k in out.dtype.names[1:]:
        assert np.array_equal(out[k], ref[k]), k
    assert re.match(r"362\.55\d*$", repr(float(out["x"][-1]))) and out["psi"][-1] > 2 * math.pi  # as test_native_c_host
    dflt = np.genfromtxt(files["Ship_out.csv"].splitlines(), delimiter=",", names=True)
    assert len(dflt) == 1201 and np.all(dflt["y"] == 0.0)  # the default experiment: straight ahead at 70 rpm


def test_early_return_allowed_changes_nothing_in_a_step_that_completes(md, unzipped3):
    """The same run with and without earlyReturnAllowed: the same numbers and the same log lines (the validity
    warnings of a step that completes are sent, not swallowed by the trial of the whole step)."""
    runs = []
    for early in (False, True):
        log = Log()
        s = started(md, unzipped3, log, early=early)
        s.setFloat64([VR["rudder"], VR["K_ext"]], [0.6, 3e7])  # rad, N.m: heels it to 47 deg, no capsize
        t, out = 0.0, []
        for _ in range(60):
            ev, term, er, t = s.doStep(t, 1.0)
            assert not (term or er)
            out.append(s.getFloat64([VR["x"], VR["y"], VR["phi"]]))
        runs.append((out, log.texts()))
        s.freeInstance()
    (a, la), (b, lb) = runs
    assert a == b and la == lb
    assert any("outside the model's validity" in m for m in lb), lb


def test_cli_builds_the_fmi3_fmu_and_refuses_mixed_platforms(tmp_path, capsys):
    from shipfmu.cli import main
    assert main(["build", "--fmi3", "--platform", "darwin64", "-o", str(tmp_path / "a.fmu")]) == 1
    assert "x86_64-darwin and aarch64-darwin" in capsys.readouterr().err
    assert main(["build", "--native", "--platform", "x86_64-linux", "-o", str(tmp_path / "b.fmu")]) == 1
    assert "the FMI 3 tuples are for --fmi3" in capsys.readouterr().err
    assert not (tmp_path / "a.fmu").exists() and not (tmp_path / "b.fmu").exists()
    assert main(["build", "--fmi3", "--platform", "linux64", "-o", str(tmp_path / "c.fmu")]) == 0
    assert str(tmp_path / "c.fmu") in capsys.readouterr().out
    with zipfile.ZipFile(tmp_path / "c.fmu") as z:
        assert "binaries/x86_64-linux/ShipNative.so" in z.namelist()
    # the tools run the FMI 2 FMUs: given the FMI 3 one, they say so and leave it as it is
    from shipfmu.fmu.ensure import ensure_fmu
    before = (tmp_path / "c.fmu").read_bytes()
    with pytest.raises(native.NativeBuildError, match="is the FMI 3.0 FMU"):
        ensure_fmu(tmp_path / "c.fmu")
    assert (tmp_path / "c.fmu").read_bytes() == before


def test_a_capsize_beyond_the_internal_step_cap_is_logged_once(md, unzipped3):
    """A step beyond the cap in which the ship capsizes: one reason line, the early return at the last good step."""
    log = Log()
    s = started(md, unzipped3, log, early=True, params={"h_max": 0.001})  # s
    s.setFloat64([VR[k] for k in CAPSIZE], list(CAPSIZE.values()))
    ev, term, early, last = s.doStep(0.0, 80.0)
    assert (term, early) == (True, True) and 0.0 < last < 5.0
    assert sum("the ship capsizes" in m for m in log.texts()) == 1, log.texts()
    s.freeInstance()


def test_model_structure_is_the_fmi2_fmus(md, fmi2_fmu):
    """The FMI 3 ModelStructure declares what the FMI 2 one does (the exact Jacobian's pattern, which
    tests/test_directional_derivatives.py checks on the FMI 2 FMU), by name and kind."""
    from fmpy import read_model_description
    md2 = read_model_description(str(fmi2_fmu))

    def pattern(m, unknowns):
        return {u.variable.name: sorted(zip([d.name for d in u.dependencies], u.dependenciesKind or []))
                for u in unknowns}
    assert pattern(md, md.outputs) == pattern(md2, md2.outputs)
    assert pattern(md, md.derivatives) == pattern(md2, md2.derivatives)
    assert pattern(md, md.derivatives)["der(phi)"] == [("p", "constant")]


def test_model_exchange_terminate_simulation_holds_once_returned(md, unzipped3):
    """A hostile host's finding: after fmi3CompletedIntegratorStep said terminateSimulation (a capsize), an event's
    fmi3UpdateDiscreteStates said false. It now holds, as a CS run's end does, until fmi3Reset; and every line
    names its FMI 3 function."""
    from ctypes import byref, c_double
    from fmpy.fmi3 import FMU3Model, fmi3Boolean
    log = Log()
    m = FMU3Model(guid=md.guid, unzipDirectory=unzipped3, modelIdentifier="ShipNative", instanceName="me")
    m.instantiate(loggingOn=True, logMessage=log)
    m.enterInitializationMode(startTime=0.0)
    m.setFloat64([VR["GM"], VR["K_ext"]], [0.05, 2e9])
    m.exitInitializationMode()
    m.updateDiscreteStates()
    m.enterContinuousTimeMode()
    x, dx = (c_double * len(STATES))(), (c_double * len(STATES))()
    ev, term, t = fmi3Boolean(), fmi3Boolean(), 0.0
    for _ in range(2000):  # explicit Euler at 0.01 s until the FMU says the run cannot go on
        m.fmi3GetContinuousStates(m.component, x, len(STATES))
        m.fmi3GetContinuousStateDerivatives(m.component, dx, len(STATES))
        t += 0.01
        m.setTime(t)
        m.fmi3SetContinuousStates(m.component, (c_double * len(STATES))(*[a + 0.01 * b for a, b in zip(x, dx)]),
                                  len(STATES))
        m.fmi3CompletedIntegratorStep(m.component, fmi3Boolean(True), byref(ev), byref(term))
        if term.value:
            break
    assert term.value and t < 20.0
    m.enterEventMode()
    assert m.updateDiscreteStates()[1] is True  # terminateSimulation
    m.enterContinuousTimeMode()
    m.fmi3CompletedIntegratorStep(m.component, fmi3Boolean(True), byref(ev), byref(term))
    assert term.value
    assert all(text.startswith("fmi3") for text in log.texts()), log.texts()
    m.reset()
    m.enterInitializationMode(startTime=0.0)
    m.exitInitializationMode()
    assert m.updateDiscreteStates()[1] is False
    m.freeInstance()
