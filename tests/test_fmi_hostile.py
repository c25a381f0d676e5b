"""A hostile host: wrong value references and types, calls out of order, out-of-range values,
crafted FMU states, random call sequences. The process survives, every refusal names what was
wrong, and nothing non-finite or unphysical comes back under fmi2OK.

pythonfmu 0.7.0 can return only fmi2OK from every function but fmi2DoStep (OK or Discard): a
usage error is an fmi2OK with an fmi2Error log line, and the instance stays usable
(shipfmu.fmu.slave's module docstring)."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy.fmi1 import FMICallException
from hypothesis import HealthCheck, given, settings, strategies as st

from fmihost import Host
from shipfmu.fmu.slave import STATE_SIZE
from shipfmu.model.simulator import MAX_SUBSTEPS
from shipfmu.fmu.variables import BY_NAME, OUTPUTS, PARAMETERS, VARIABLES, value_reference as vr

HERE = Path(__file__).parent
fmi2Terminated = 3  # fmi2StatusKind


def errors(h, start=0):
    return [m for s, m in h.msgs[start:] if s == 3]


def physical(o: dict, rudder_max=math.radians(35)) -> bool:
    """Outputs a ship can have: finite, |phi| <= 90 deg, rudder and shaft within their limits."""
    return (all(math.isfinite(v) for v in o.values()) and abs(o["phi"]) <= math.pi / 2
            and abs(o["rudder_angle"]) <= rudder_max * (1 + 1e-9) and abs(o["shaft_rpm"]) <= 160 * (1 + 1e-9)
            and o["U"] < 30.0)


def test_probe_of_a_hostile_host_in_a_fresh_process(fmu):
    """The calls that crashed the host (rc 139): bad value references and types, then the calls
    every host makes while cleaning up, with the heap churned in between."""
    code = f"""
import gc, json, sys
sys.path.insert(0, {str(HERE)!r})
from fmihost import Host
h = Host(sys.argv[1])
s = h.s
bad = [s.getReal([99999]), s.getReal([{vr('start_steady')}]), s.getInteger([{vr('x')}]),
       s.getBoolean([{vr('h_max')}])]
s.setReal([{vr('x')}], [5.0]); s.setReal([99999], [1.0]); s.setInteger([{vr('rudder')}], [3])
s.setBoolean([{vr('GM')}], [True]); s.setString([{vr('rudder')}], ["x"])
junk = [dict(a=i, b=[i] * 3) for i in range(20000)]
gc.collect()
s.doStep(0.0, 1.0)
out = h.out()
s.terminate(); s.freeInstance()
print(json.dumps({{"bad": [list(b) for b in bad], "x": out["x"], "errors": [m for st, m in h.msgs if st == 3]}}))
"""
    r = subprocess.run([sys.executable, "-c", code, str(fmu)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    got = json.loads(r.stdout.strip().splitlines()[-1])
    assert math.isnan(got["bad"][0][0]) and math.isnan(got["bad"][1][0]) and got["bad"][2] == [0]
    assert got["x"] > 5.0, "stepped on normally"
    text = "\n".join(got["errors"])
    for needle in ("getReal: unknown value reference 99999", "is start_steady, a Boolean variable, not Real",
                   "getInteger: value reference 7 is x, a Real variable", "setReal: x (value reference 7) is an output",
                   "setReal: unknown value reference 99999", "setInteger: value reference 0 is rudder",
                   "setBoolean: value reference 2 is GM", "setString: this FMU has no String variables"):
        assert needle in text, needle


def test_fixed_parameters_cannot_change_after_initialisation(fmu):
    h = Host(fmu)
    h.run(10.0, 1.0)
    a = h.out()
    for name, value in (("h_max", -1.0), ("roll_model", 2), ("start_steady", False), ("u0", 3.0)):
        n = len(h.msgs)
        h.set(name, value)
        assert any(f"{name} = " in m and "refused: a fixed parameter" in m for m in errors(h, n)), h.msgs[n:]
    assert h.s.getReal([vr("h_max")]) == [0.05] and h.s.getInteger([vr("roll_model")]) == [1]
    state = h.s.getFMUstate()
    h.run(10.0, 1.0)
    h.s.setFMUstate(state)  # the old bug: a refused value took effect at the next state restore
    h.t = 10.0
    b = h.run(10.0, 1.0)
    c = Host(fmu)
    c.run(20.0, 1.0)
    assert b == c.out() and b["x"] > a["x"]
    h.close(), c.close()


@pytest.mark.parametrize("name, value, needle", [
    ("h_max", 5e-324, "h_max = 5e-324 s must be in [0.0001, 0.5] s"),
    ("h_max", 1e308, "h_max = 1e+308 s must be in [0.0001, 0.5] s"),
    ("h_max", -1.0, "h_max = -1.0 s"),
    ("rudder0", 100.0, "rudder0 = 100.0 rad must be in"),
    ("rudder0", 0.7, "rudder0 = 0.7 rad must be within +-rudder_max"),
    ("rudder_rate_max", math.inf, "rudder_rate_max = inf is not finite"),
    ("U_min", 0.0, "U_min = 0.0 m/s must be in [0.01, 3] m/s"),
    ("u0", 1e9, "u0 = 1000000000.0 m/s must be in [0, 20] m/s"),
    ("Fn_ref", 0.9, "Fn_ref = 0.9 must be in [0.05, 0.6]"),
    ("Y_vphi", 5.0, "Y_vphi = 5.0 must be in [-0.03, 0.03]"),
    ("psi0", math.nan, "psi0 = nan is not finite"),
    ("roll_model", 0, "roll_model = 0 must be in [1, 3] (1 sohn_kim, 2 son_nomoto, 3 frozen_roll)"),
    ("GM", 50.0, "GM = 50.0 m must be in (0, 10] m"),
    ("rudder", math.nan, "rudder = nan is not finite"),
])
def test_out_of_range_start_values_are_refused_at_exit_initialization(fmu, name, value, needle):
    h = Host(fmu, {name: value})
    init = [m for m in errors(h) if "initialisation refused" in m]
    assert len(init) == 1 and needle in init[0], h.msgs
    for t in (0.0, 0.0):
        with pytest.raises(FMICallException, match="discard"):
            h.s.doStep(t, 1.0)
    assert needle in errors(h)[-1] and "step refused" in errors(h)[-1]
    assert physical(h.out())
    h.close()


def test_rpm_start_value_is_saturated_like_at_run_time(fmu):
    hi, top = Host(fmu, {"rpm": 400.0}), Host(fmu, {"rpm": 160.0})
    assert hi.out() == top.out() and 16.0 < hi.out()["u"] < 18.0 and hi.out()["shaft_rpm"] == 160.0
    assert hi.run(100.0, 1.0) == top.run(100.0, 1.0)
    assert sum("rpm = 400 saturated at 160 rpm" in m for s, m in hi.msgs if s == 1) == 1
    hi.close(), top.close()
    huge = Host(fmu, {"rpm": 1e300})  # ZeroDivisionError in the shaft model before
    o = huge.run(10.0, 1.0)
    assert physical(o) and o["shaft_rpm"] == 160.0
    huge.close()


def test_no_single_step_can_hang_the_host(fmu):
    h = Host(fmu)
    before = h.out()
    for t, dt in ((0.0, 1e308), (0.0, 1e9), (0.0, MAX_SUBSTEPS * 0.05 * 1.01)):
        with pytest.raises(FMICallException, match="discard"):
            h.s.doStep(t, dt)
        assert f"more than the {MAX_SUBSTEPS} allowed per doStep" in errors(h)[-1]
    assert h.out() == before
    h.s.doStep(0.0, 600.0)  # 12 000 internal steps: allowed
    assert physical(h.out())
    h.close()
    fine = Host(fmu, {"h_max": 1e-4})
    with pytest.raises(FMICallException, match="discard"):
        fine.s.doStep(0.0, MAX_SUBSTEPS * 1e-4 * 1.1)  # 10 % more steps of 1e-4 s than allowed
    fine.s.doStep(0.0, 0.1)
    fine.close()


def test_capsize_is_refused_and_the_state_kept(fmu):
    h = Host(fmu)
    t, last = 0.0, h.out()
    upright = h.s.getFMUstate()
    h.set("K_ext", 2e9)  # the largest heeling moment allowed: 20 times the righting moment at 90 deg
    with pytest.raises(FMICallException, match="discard"):
        for _ in range(600):
            h.s.doStep(t, 1.0)
            t += 1.0
            last = h.out()
            assert abs(last["phi"]) <= math.pi / 2
    assert "capsizes" in errors(h)[-1] and "state kept" in errors(h)[-1]
    assert h.out() == last and physical(last)
    h.s.setFMUstate(upright)  # rolling past 90 deg, the ship cannot be caught: go back
    h.set("K_ext", 0.0)
    h.s.doStep(0.0, 1.0)
    assert physical(h.out())
    h.s.freeFMUstate(upright)
    h.close()


def test_call_order_is_checked(fmu):
    h = Host(fmu)
    s = h.s
    s.reset()  # back to instantiated
    with pytest.raises(FMICallException, match="discard"):
        s.doStep(0.0, 1.0)
    assert "fmi2DoStep called in instantiated: refused" in errors(h)[-1]
    s.enterInitializationMode()
    s.enterInitializationMode()
    assert "fmi2EnterInitializationMode called in initialization mode" in errors(h)[-1]
    with pytest.raises(FMICallException, match="discard"):
        s.doStep(0.0, 1.0)
    s.exitInitializationMode()
    s.doStep(0.0, 1.0)
    s.terminate()
    with pytest.raises(FMICallException, match="discard"):
        s.doStep(1.0, 1.0)
    assert "fmi2DoStep called in terminated" in errors(h)[-1]
    s.setReal([vr("rudder")], [0.1])
    assert "refused: the FMU is terminated" in errors(h)[-1]
    s.reset()
    n = len(h.msgs)
    s.setupExperiment(startTime=math.nan)
    s.enterInitializationMode()
    s.exitInitializationMode()
    with pytest.raises(FMICallException, match="discard"):
        s.doStep(math.nan, 1.0)  # NaN used to pass the time check
    assert any("startTime = nan s is not finite" in m for m in errors(h, n))
    s.freeInstance()


def test_after_a_discard_pythonfmu_reports_terminated_but_the_retry_works(fmu):
    """pythonfmu sets fmi2Terminated = true on its first Discard, for the instance's life (even
    after fmi2Reset): standard-following masters stop there. Masters that retry (fmpy's
    FMU2Slave loop, libcosim, our tools) go on from the kept state."""
    h = Host(fmu)
    assert h.s.getBooleanStatus(fmi2Terminated) is False
    h.set("rudder", math.nan)
    with pytest.raises(FMICallException, match="discard"):
        h.s.doStep(0.0, 1.0)
    assert h.s.getRealStatus(2) == 0.0  # fmi2LastSuccessfulTime
    assert h.s.getBooleanStatus(fmi2Terminated) is True
    h.set("rudder", 0.1)
    h.s.doStep(0.0, 1.0)
    assert physical(h.out())
    h.s.reset()
    h.initialize()
    assert h.s.getBooleanStatus(fmi2Terminated) is True, "pythonfmu keeps it after fmi2Reset"
    h.close()


def _crafted_states(good: bytes):
    yield "empty", b""
    yield "truncated", good[:-9]
    yield "random", os.urandom(len(good))
    yield "random long", os.urandom(100_000)
    yield "json of the old layout", json.dumps({"values": {}, "time": 0}).encode()
    flipped = bytearray(good)
    flipped[100] ^= 0x40
    yield "one bit flipped", bytes(flipped)


def test_crafted_serialized_states_are_refused_and_nothing_changes(fmu):
    h, twin = Host(fmu), Host(fmu)
    h.run(20.0, 1.0), twin.run(20.0, 1.0)
    good = h.s.serializeFMUstate(h.s.getFMUstate())
    assert len(good) == STATE_SIZE
    for what, blob in _crafted_states(good):
        n = len(h.msgs)
        state = h.s.deSerializeFMUstate(blob)
        h.s.setFMUstate(state)
        h.s.freeFMUstate(state)
        assert any("fmi2SetFMUstate: state refused, nothing changed" in m for m in errors(h, n)), what
    assert h.run(10.0, 1.0) == twin.run(10.0, 1.0), "the run goes on as if nothing had been sent"
    h.close(), twin.close()


def test_states_out_of_range_are_refused(fmu):
    """A state with a valid checksum but out-of-range content (built the way the FMU builds its
    own) is validated like any input."""
    import struct
    import zlib
    from shipfmu.fmu import slave as fs
    h = Host(fmu)
    h.run(5.0, 1.0)
    good = h.s.serializeFMUstate(h.s.getFMUstate())
    body = list(fs._BODY.unpack_from(good, fs._HEAD.size))
    k = len(fs._SETTABLE)

    def forged(i, x):
        b = list(body)
        b[i] = x
        blob = good[:fs._HEAD.size] + fs._BODY.pack(*b)
        return blob + struct.pack("<I", zlib.crc32(blob))
    cases = {"h_max": (fs._SETTABLE.index("h_max"), -1.0), "roll_model": (fs._SETTABLE.index("roll_model"), 7.0),
             "phase": (k + 2, 9.0), "time": (k, math.nan), "phi": (k + 4 + 7, 2.0), "u": (k + 4, math.inf),
             "u huge": (k + 4, 1e300), "r": (k + 4 + 2, 1e10), "x": (k + 4 + 3, 1e300), "psi": (k + 4 + 5, 1e300),
             "shaft": (k + 4 + 9, 500.0), "Fn_lin": (k + 4 + 18, 0.3)}
    other_build = good[:8] + struct.pack("<II", fs._VERSION, fs._build_tag() ^ 1) + good[16:-4]
    for what, (i, x) in [*cases.items(), ("another build", (None, other_build + struct.pack(
            "<I", zlib.crc32(other_build))))]:
        n = len(h.msgs)
        st_ = h.s.deSerializeFMUstate(x if i is None else forged(i, x))
        h.s.setFMUstate(st_)
        h.s.freeFMUstate(st_)
        assert any("state refused" in m for m in errors(h, n)), what
    h.s.doStep(5.0, 1.0)
    assert physical(h.out())
    h.close()


def test_reusing_a_state_handle_leaks_little(fmu):
    """pythonfmu's fmi2GetFMUstate overwrites a reused handle without freeing what it held, so
    the old state is lost: the FMU keeps its states small (one byte string) to bound that."""
    code = f"""
import json, sys, tracemalloc
sys.path.insert(0, {str(HERE)!r})
from fmihost import Host
h = Host(sys.argv[1]); s = h.s
state = s.getFMUstate()
res = {{}}
for mode in ("reuse", "free first"):
    tracemalloc.start(); a = tracemalloc.get_traced_memory()[0]
    for k in range(5000):
        if mode == "free first":
            s.freeFMUstate(state)
            state = type(state)()
        s.fmi2GetFMUstate(s.component, __import__('ctypes').byref(state))
    res[mode] = (tracemalloc.get_traced_memory()[0] - a) / 5000
    tracemalloc.stop()
s.freeFMUstate(state); h.close()
print(json.dumps(res))
"""
    r = subprocess.run([sys.executable, "-c", code, str(fmu)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    per_call = json.loads(r.stdout.strip().splitlines()[-1])
    assert per_call["reuse"] < STATE_SIZE + 100, per_call  # one state per call, nothing more
    assert per_call["free first"] < 16, per_call


def test_astern_and_overspeed_stay_physical(fmu):
    """Sternway is resisted (X_uu u'|u'|): full astern settles at a steady speed; a push beyond
    the model's data (Fn > 0.6) is refused, never integrated to absurd speeds."""
    h = Host(fmu)
    o = h.run(1500.0, 1.0, rpm=-70.0)
    o2 = h.run(300.0, 1.0)
    assert -8.0 < o2["u"] < -1.0 and abs(o2["u"] - o["u"]) < 0.05 and physical(o2), (o, o2)
    h.close()
    p = Host(fmu)
    p.set("X_ext", 1e7)  # 10 MN ahead: would drive SR-108 to about 40 m/s
    with pytest.raises(FMICallException, match="discard"):
        for k in range(3000):
            p.s.doStep(k * 1.0, 1.0)
            assert physical(p.out())
    assert "beyond Fn 0.6" in errors(p)[-1] and p.out()["U"] <= 0.6 * math.sqrt(9.81 * 175) * (1 + 1e-9)
    p.close()


def test_setup_experiment_edges(fmu):
    h = Host(fmu, start=-10000.0)
    h.s.reset()
    h.s.setupExperiment(startTime=-10000.0, stopTime=-20000.0)  # refused...
    h.s.setupExperiment(startTime=-10000.0, stopTime=-5000.0)  # ...and replaced by a good call
    h.s.enterInitializationMode()
    h.s.exitInitializationMode()
    for k in range(50):  # the last step lands exactly on a negative stop time
        h.s.doStep(-10000.0 + 100.0 * k, 100.0)
    with pytest.raises(FMICallException, match="discard"):
        h.s.doStep(-5000.0, 0.1)
    assert "goes past stopTime = -5000.0 s" in errors(h)[-1]
    h.close()


def test_value_references_are_named_as_the_host_sent_them_and_floods_are_capped(fmu):
    h = Host(fmu)
    n = len(h.msgs)
    h.s.getReal([2 ** 32 - 1, 2 ** 31])
    assert "unknown value reference 4294967295" in errors(h, n)[0] and "2147483648" in errors(h, n)[1]
    n = len(h.msgs)
    h.s.getReal(list(range(1000, 6000)))
    lines = errors(h, n)
    assert len(lines) == 11 and "4990 more errors in this call not logged" in lines[-1]
    h.close()


def test_ctrl_c_in_a_python_host_reaches_the_host_and_the_instance_survives(fmu):
    """SIGINT while the host loops over doStep: the host's own code gets KeyboardInterrupt, no
    fmi2Fatal, and the instance steps on afterwards."""
    import signal
    import time
    code = f"""
import math, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # a host that takes Ctrl-C, whatever it inherited
sys.path.insert(0, {str(HERE)!r})
from fmihost import Host
h = Host(sys.argv[1]); s = h.s; t = 0.0
print("looping", flush=True)
try:
    while True:
        try:
            s.doStep(t, 100.0); t += 100.0
        except Exception as e:  # a refused step (the interrupt caught inside the FMU) is not the end
            print("refused:", e, flush=True)
except KeyboardInterrupt:
    print("KeyboardInterrupt in the host", flush=True)
s.doStep(t, 1.0)
assert all(math.isfinite(v) for v in h.out().values())
assert not [m for st, m in h.msgs if st == 4 or "Fatal" in m], h.msgs
h.close()
print("survived", flush=True)
"""
    # Where the signal lands is the point of the test, and under load the hand-back can land in the FMU
    # again (refused, handed back once more: "refused:" lines): a run passes when the host's code got it
    # within 120 s; one pass in three runs is required, and no child outlives its run.
    results = []
    for attempt in range(3):
        p = subprocess.Popen([sys.executable, "-c", code, str(fmu)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        try:
            assert p.stdout.readline().strip() == "looping"
            time.sleep(0.5 + attempt)  # in the loop
            p.send_signal(signal.SIGINT)
            out, err = p.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            p.kill()
            out, err = p.communicate()
            results.append(("timeout", out[-500:]))
            continue
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        assert "Fatal" not in out + err, (out, err[-2000:])
        if p.returncode == 0 and "KeyboardInterrupt in the host" in out and "survived" in out:
            return
        results.append((p.returncode, out[-500:], err[-1000:]))
    raise AssertionError(f"the host never got its KeyboardInterrupt: {results}")


# --- random call sequences -----------------------------------------------------------------------

REAL_VRS = [i for i, v in enumerate(VARIABLES) if v.type == "Real"]
calls = st.one_of(
    st.tuples(st.just("doStep"), st.sampled_from([0.01, 0.1, 1.0, 7.3, 0.0, -1.0, math.nan, 1e12]),
              st.sampled_from([True, True, True, False])),  # False: a wrong communication point
    st.tuples(st.just("setReal"), st.integers(-2, len(VARIABLES) + 3),
              st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1.0, 1.0))),
    st.tuples(st.just("setInteger"), st.integers(-2, len(VARIABLES) + 3), st.integers(-2 ** 31, 2 ** 31 - 1)),
    st.tuples(st.just("setBoolean"), st.integers(-2, len(VARIABLES) + 3), st.booleans()),
    st.tuples(st.just("getReal"), st.lists(st.integers(-2, len(VARIABLES) + 3), max_size=5), st.none()),
    st.tuples(st.just("getInteger"), st.lists(st.integers(-2, len(VARIABLES) + 3), max_size=3), st.none()),
    st.tuples(st.just("state"), st.sampled_from(["save", "restore", "serialize", "random"]), st.binary(max_size=600)),
    st.tuples(st.just("lifecycle"), st.sampled_from(["terminate", "reset", "enter", "exit", "setup"]), st.none()),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(seq=st.lists(calls, min_size=1, max_size=40))
def test_random_call_sequences_never_crash_nor_return_garbage(fmu, seq):
    h = Host(fmu)
    s, t, saved = h.s, 0.0, []
    try:
        for kind, a, b in seq:
            if kind == "doStep":
                try:
                    s.doStep(t if b else t + 3.0, a)
                    t += a
                    assert physical(h.out(), rudder_max=s.getReal([vr("rudder_max")])[0]), h.out()
                except FMICallException:
                    pass  # a refused step: Discard
            elif kind == "setReal":
                s.setReal([a], [b])
            elif kind == "setInteger":
                s.setInteger([a], [b])
            elif kind == "setBoolean":
                s.setBoolean([a], [b])
            elif kind == "getReal":
                s.getReal(a)
            elif kind == "getInteger":
                s.getInteger(a)
            elif kind == "state":
                if a == "save":
                    saved.append((s.getFMUstate(), t))
                elif a == "restore" and saved:
                    state, t = saved[-1]
                    s.setFMUstate(state)
                elif a == "serialize" and saved:
                    blob = s.serializeFMUstate(saved[-1][0])
                    saved.append((s.deSerializeFMUstate(blob), saved[-1][1]))
                elif a == "random":
                    junk = s.deSerializeFMUstate(b)
                    s.setFMUstate(junk)
                    s.freeFMUstate(junk)
            else:
                {"terminate": s.terminate, "reset": s.reset, "enter": s.enterInitializationMode,
                 "exit": s.exitInitializationMode, "setup": lambda: s.setupExperiment(startTime=t)}[a]()
                if a == "reset":
                    t = 0.0
        # whatever happened, every status but a step's was OK and the outputs are a ship's
        o = h.out()
        assert all(math.isfinite(v) for v in o.values())
        assert [m for st_, m in h.msgs if st_ == 4] == [], "no fmi2Fatal"
    finally:
        for state, _ in saved:
            s.freeFMUstate(state)
        s.terminate()
        s.freeInstance()


def test_plain_fmpy_process_exits_without_touching_freed_memory(fmu):
    """pythonfmu's exit-time double release (shipfmu.fmu.slave._defuse_pythonfmu_exit_crash): a plain fmpy
    run under valgrind shows no invalid access in finalizePythonInterpreter."""
    import shutil
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed (Debian: apt-get install valgrind)")
    code = ("from fmpy import simulate_fmu\n"
            "r = simulate_fmu(__import__('sys').argv[1], start_values={'rudder': 0.6}, stop_time=5)\n"
            "print('x', r['x'][-1])\n")
    r = subprocess.run(["valgrind", "--error-exitcode=0", sys.executable, "-c", code, str(fmu)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0 and r.stdout.startswith("x "), (r.returncode, r.stderr[-3000:])
    assert "ERROR SUMMARY" in r.stderr and "finalizePythonInterpreter" not in r.stderr, r.stderr[-3000:]
