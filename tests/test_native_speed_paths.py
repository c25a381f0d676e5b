"""The native FMU's fast paths (docs/NATIVE.md "Per-step cost") cannot be told apart from the slow ones: the inputs
are checked once per change of the values, not at every doStep, and a cached pass must not let a bad input through
by any path that writes the values (fmi2SetReal, fmi2SetFMUstate, fmi2Reset); a getReal of states only reads them
from the state, bit for bit what the full outputs give."""
from __future__ import annotations

import ctypes
import math
import struct

import pytest
from fmpy.fmi1 import FMICallException

from native_helpers import Host, build_once, needs_compiler
from shipfmu.fmu.variables import OUTPUTS, value_reference as vr

pytestmark = needs_compiler
TERMINATED = 3  # fmi2StatusKind fmi2Terminated
#: the outputs that are states (OUT_x .. OUT_shaft_rpm of the C core)
STATE_OUTPUTS = ("x", "y", "psi", "phi", "u", "v", "r", "p", "rudder_angle", "shaft_rpm")


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    return build_once(tmp_path_factory)


def refused(h, name, value, again=False):
    """The next doStep is refused (Discard, terminated, the state kept) and its one error line names name = value
    (`again`: the same refused step once more, whose reason is not logged twice)."""
    before = h.out()
    n = len(h.errors())
    with pytest.raises(FMICallException, match="discard"):
        h.s.doStep(h.t, 0.1)
    assert h.s.getBooleanStatus(TERMINATED) is True
    assert h.out() == before
    new = h.errors()[n:]
    if again:
        assert new == []
        return
    assert len(new) == 1 and f"input {name} = {value!r}" in new[0], new


# a good step first (its inputs checked and the pass remembered), then an input out of range or not finite
BAD = [("wind_speed", 80.0), ("current_speed", -1.0), ("GM", -1.0), ("rudder", math.nan), ("X_ext", math.inf),
       ("wave_height_factor", 2.5)]


@pytest.mark.parametrize("name, bad", BAD)
def test_an_input_set_bad_after_a_good_step_is_refused_at_the_next_step(native_fmu, name, bad):
    h = Host(native_fmu)
    try:
        for _ in range(3):
            h.step(0.1)
        good = h.s.getReal([vr(name)])[0]
        h.set(name, bad)
        refused(h, name, bad)
        refused(h, name, bad, again=True)  # and again: a failed check is not remembered as a pass
        h.set(name, good)
        h.step(0.1)
        assert h.s.getBooleanStatus(TERMINATED) is False
        # a set of several values where only the last is bad, after the pass was remembered again
        h.s.setReal([vr("rudder"), vr(name)], [0.2, bad])
        refused(h, name, bad)
    finally:
        h.close()


def test_a_restored_state_is_checked_again(native_fmu):
    """A state taken with a bad input set (not yet stepped) and restored after good steps: the restored bad value is
    refused at the next doStep, though the last check before the restore passed; a good restored state steps."""
    h = Host(native_fmu)
    try:
        h.step(0.1)
        good_state = h.s.getFMUstate()
        h.set("wind_speed", 80.0)
        bad_state = h.s.getFMUstate()
        blob = bytes(h.s.serializeFMUstate(bad_state))
        h.set("wind_speed", 5.0)
        t0 = h.t
        h.step(0.1)
        h.step(0.1)
        h.s.setFMUstate(bad_state)
        h.t = t0
        refused(h, "wind_speed", 80.0)
        h.s.setFMUstate(good_state)
        h.step(0.1)
        h.step(0.1)
        # the same through a serialized copy, restored into the instance that last passed its check
        h.s.setFMUstate(h.s.deSerializeFMUstate(blob))
        h.t = t0
        refused(h, "wind_speed", 80.0)
    finally:
        h.close()


def test_reset_then_a_bad_input_is_refused(native_fmu):
    h = Host(native_fmu)
    try:
        h.step(0.1)
        h.s.reset()
        h.initialize()
        h.step(0.1)  # the defaults, checked again
        h.set("current_speed", 11.0)
        refused(h, "current_speed", 11.0)
        h.s.reset()  # the bad value is gone with the reset: the defaults step
        h.initialize()
        h.step(0.1)
        assert h.s.getBooleanStatus(TERMINATED) is False
    finally:
        h.close()


def test_model_exchange_sees_a_bad_input_after_a_good_one(native_fmu):
    """Model Exchange checks its inputs at the event and at each completed integrator step: also once the pass of
    the same values was remembered by a getReal of an output (of the inputs last accepted while one is bad)."""
    h = Host(native_fmu, me=True)
    try:
        h.s.enterContinuousTimeMode()
        h.set("wind_speed", 10.0)
        w10 = h.s.getReal([vr("X_wind")])[0]
        assert w10 != 0.0
        h.s.completedIntegratorStep()
        h.set("wind_speed", 80.0)
        # out of range: the outputs are those of the inputs last accepted
        assert h.s.getReal([vr("X_wind")])[0] == w10
        with pytest.raises(FMICallException):
            h.s.completedIntegratorStep()
        assert any("input wind_speed = 80.0" in m for m in h.errors())
    finally:
        h.close()


def bits(xs):
    return [struct.pack("<d", x) for x in xs]


@pytest.mark.parametrize("me", [False, True], ids=["cs", "me"])
@pytest.mark.parametrize("sea", [False, True], ids=["calm", "waves"])
def test_a_getreal_of_states_only_equals_the_full_outputs_bit_for_bit(native_fmu, me, sea):
    params = {"wave_Hs": 3.0, "wave_components": 40} if sea else {}
    h = Host(native_fmu, params=params, me=me)
    try:
        states = [vr(n) for n in STATE_OUTPUTS]
        every = [vr(n) for n in OUTPUTS]
        where = [OUTPUTS.index(n) for n in STATE_OUTPUTS]
        if me:
            h.s.enterContinuousTimeMode()
        h.set("rudder", 0.6)
        h.set("wind_speed", 12.0)
        h.set("current_speed", 1.0)
        for k in range(40):
            if me:  # explicit Euler steps of 0.1 s through the ME interface
                x, dx = (ctypes.c_double * 10)(), (ctypes.c_double * 10)()
                h.s.getContinuousStates(x, 10)
                h.s.getDerivatives(dx, 10)
                h.s.setTime(0.1 * (k + 1))
                h.s.setContinuousStates((ctypes.c_double * 10)(*[a + 0.1 * b for a, b in zip(x, dx)]), 10)
                h.s.completedIntegratorStep()
            else:
                h.step(0.5)
            alone = h.s.getReal(states)
            full = h.s.getReal(every)
            assert bits(alone) == bits([full[i] for i in where])
            # one state among other outputs, and in another order
            mixed = h.s.getReal([vr("U"), vr("shaft_rpm"), vr("x")])
            assert bits(mixed) == bits([full[OUTPUTS.index("U")], full[OUTPUTS.index("shaft_rpm")],
                                        full[OUTPUTS.index("x")]])
    finally:
        h.close()


def test_states_only_in_initialization_mode(native_fmu):
    """Before the first step (initialization mode, the preview of the values set so far) a states-only getReal is
    the full outputs' states too."""
    h = Host(native_fmu, init=False)
    try:
        h.s.setupExperiment(startTime=0.0)
        h.s.enterInitializationMode()
        h.set("psi0", 0.5)
        h.set("x0", 100.0)
        alone = h.s.getReal([vr(n) for n in STATE_OUTPUTS])
        full = h.s.getReal([vr(n) for n in OUTPUTS])
        assert bits(alone) == bits([full[OUTPUTS.index(n)] for n in STATE_OUTPUTS])
        assert alone[STATE_OUTPUTS.index("x")] == 100.0 and alone[STATE_OUTPUTS.index("psi")] == 0.5
        h.s.exitInitializationMode()
    finally:
        h.close()


def test_the_u_min_warning_decides_as_the_exact_hypot(native_fmu):
    """check_validity decides hypot(u, v) < U_min from u² + v² away from U_min and by CPython's exact hypot within
    1e-9 of it: on the circle U = U_min (a few ulps either side) and 1e-8 off it, the warning comes exactly when
    math.hypot(u, v) < U_min."""
    U_min = 0.5
    cases = []
    for th in (0.1, 0.4, 0.7854, 1.1, 1.4):
        for rel in (-1e-8, -1e-15, 0.0, 1e-15, 1e-8):
            R = U_min * (1.0 + rel)
            cases.append((R * math.cos(th), R * math.sin(th)))
    u, v = cases[0]
    cases += [(math.nextafter(u, 0.0), v), (math.nextafter(u, 1.0), v), (U_min, 0.0), (math.nextafter(U_min, 0.0), 0.0)]
    below = []
    for u, v in cases:
        h = Host(native_fmu, params={"U_min": U_min}, me=True)
        try:
            h.s.enterContinuousTimeMode()
            x = (ctypes.c_double * 10)()
            h.s.getContinuousStates(x, 10)
            x[0], x[1] = u, v
            h.s.setContinuousStates(x, 10)
            h.s.completedIntegratorStep()
            warned = any("fell below U_min" in m for st, m in h.msgs)
            assert warned == (math.hypot(u, v) < U_min), (u, v)
            below.append(warned)
        finally:
            h.close()
    assert 0 < sum(below) < len(below)  # both answers among the cases


def test_directional_derivatives_see_a_bad_input_after_a_good_call(native_fmu):
    h = Host(native_fmu)
    try:
        h.step(0.1)
        unknowns = [vr("x"), vr("u")]
        good = h.s.getDirectionalDerivative(unknowns, [vr("rudder")], [1.0])
        h.set("rpm", math.inf)
        with pytest.raises(FMICallException):
            h.s.getDirectionalDerivative(unknowns, [vr("rudder")], [1.0])
        assert any("input rpm = inf is not finite" in m for m in h.errors())
        h.set("rpm", 70.0)
        assert h.s.getDirectionalDerivative(unknowns, [vr("rudder")], [1.0]) == good
    finally:
        h.close()
