"""NULL pointers, freed and foreign FMU-state handles and bad fmi2Instantiate arguments, from a C host
(tests/c/null_host.c), one case per process, on both FMUs (docs/FMI-BEHAVIOUR.md, "NULL pointers and
freed handles").

The native FMU must never crash and must answer a NULL argument with fmi2Error and a log line (where it
has a logger). The pythonfmu FMU's answers are pythonfmu 0.7.0's C++ layer (fmi2.cpp,
PySlaveInstance.cpp), which reads and writes the host's pointers before or after calling the slave
without checking them: what was measured is asserted, crash included, so that a change (a pythonfmu
upgrade, a guard of ours) is noticed. Each `case_*` function's docstring says why its answer is what it
is; it returns the expected outcome on each FMU.
"""
from __future__ import annotations

import math

import os
import shutil
import signal
import subprocess
import sys
import sysconfig
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

from native_helpers import REASON, build_once, unzipped

SRC = Path(__file__).resolve().parent / "c" / "null_host.c"
SEGV, ABRT = -signal.SIGSEGV, -signal.SIGABRT
INIT_DONE = "call fmi2ExitInitializationMode 0"  # the last line of an instance made ready for the case
OK, DISCARD, ERROR, FATAL = 0, 2, 3, 4


@dataclass(frozen=True)
class Crash:
    """Killed by `signal` (a negative return code); `after` starts the last line printed ("" = none)."""
    signal: int
    after: str
    stderr: str = ""


@dataclass(frozen=True)
class Ran:
    """Ran to its end; `calls`, (name, status), in this order among the calls; each of `logs`,
    (status, text), in a log line; each of `lines` printed; `quiet`: no log line at all."""
    calls: tuple = ()
    logs: tuple = ()
    lines: tuple = ()
    quiet: bool = False


def refused(call, text):
    """The native FMU's answer to a NULL argument: fmi2Error and a log line that says so."""
    return Ran(calls=((call, ERROR),), logs=((ERROR, text),))


# --- the cases: pythonfmu's answer (measured) and the native FMU's ---------------------------------------

def case_instantiate_name_null():
    """pythonfmu builds std::string(instanceName) outside any try block: the logic_error ends the
    process (std::terminate). The native FMU names the instance "ShipNative" and goes on."""
    return Crash(ABRT, "", "basic_string"), Ran(lines=("inst ok", INIT_DONE))


def case_instantiate_guid_null():
    """pythonfmu never reads fmuGUID. The native FMU compares it with its own: NULL instance and a line."""
    return Ran(lines=("inst ok", INIT_DONE)), Ran(lines=("inst NULL",), logs=((ERROR, "GUID NULL does not match"),))


def case_instantiate_guid_wrong():
    """As with NULL: pythonfmu instantiates a model description from another build; the native FMU refuses."""
    return (Ran(lines=("inst ok", INIT_DONE)),
            Ran(lines=("inst NULL",), logs=((ERROR, "GUID {00000000-0000-0000-0000-000000000000} does not match"),)))


def case_instantiate_resources_null():
    """pythonfmu builds std::string(fmuResourceLocation) outside its try block: terminate. The native
    FMU needs no resources (its free-surface table is compiled in) and ignores the argument."""
    return Crash(ABRT, "", "basic_string"), Ran(lines=("inst ok", INIT_DONE))


def case_instantiate_resources_http():
    """Not a file URI: pythonfmu finds no slavemodule.txt, its findClass returns NULL with no Python
    error set, so its check passes and it calls the NULL class (SIGSEGV) before any code of ours."""
    return Crash(SEGV, ""), Ran(lines=("inst ok", INIT_DONE))


def case_instantiate_resources_plain_path():
    """A plain path instead of a URI: pythonfmu strips "file://" only if present, so a path works."""
    return Ran(lines=("inst ok", INIT_DONE)), Ran(lines=("inst ok", INIT_DONE))


def case_instantiate_callbacks_null():
    """pythonfmu keeps the NULL callbacks pointer and calls functions->logger at the first log line
    (here an unknown value reference), with logging on. The native FMU returns NULL: nowhere to log."""
    return Crash(SEGV, INIT_DONE), Ran(lines=("inst NULL",), quiet=True)


def case_instantiate_logger_null():
    """As above for a NULL logger in the callbacks; the native FMU checks the logger before each line."""
    return Crash(SEGV, INIT_DONE), Ran(calls=(("fmi2GetReal", ERROR),), quiet=True)


def case_component_null_dostep():
    """pythonfmu casts c and dereferences it in every function but fmi2FreeInstance; the native FMU
    answers fmi2Error (no instance, so no logger to write to)."""
    return Crash(SEGV, ""), Ran(calls=(("fmi2DoStep", ERROR),), quiet=True)


def case_component_null_getreal():
    """As for fmi2DoStep."""
    return Crash(SEGV, ""), Ran(calls=(("fmi2GetReal", ERROR),), quiet=True)


def case_component_null_free():
    """fmi2FreeInstance(NULL) is a no-op on both (pythonfmu checks c there, and only there)."""
    return Ran(lines=("call fmi2FreeInstance returned",)), Ran(lines=("call fmi2FreeInstance returned",))


def case_getreal_vr_null():
    """pythonfmu reads vr[i] to build the Python list before calling the slave."""
    return Crash(SEGV, INIT_DONE), refused("fmi2GetReal", "fmi2GetReal: vr or value is NULL")


def case_getreal_value_null():
    """The slave answers; pythonfmu then writes the values into value[i] (after our code: no guard)."""
    return Crash(SEGV, INIT_DONE), refused("fmi2GetReal", "fmi2GetReal: vr or value is NULL")


def case_setreal_vr_null():
    """pythonfmu reads vr[i] before calling the slave."""
    return Crash(SEGV, INIT_DONE), refused("fmi2SetReal", "fmi2SetReal: vr or value is NULL")


def case_setreal_value_null():
    """pythonfmu reads value[i] before calling the slave."""
    return Crash(SEGV, INIT_DONE), refused("fmi2SetReal", "fmi2SetReal: vr or value is NULL")


def case_getinteger_value_null():
    """As for fmi2GetReal: the write into value[i] follows the slave's answer."""
    return Crash(SEGV, INIT_DONE), refused("fmi2GetInteger", "fmi2GetInteger: vr or value is NULL")


def case_setinteger_value_null():
    """As for fmi2SetReal."""
    return Crash(SEGV, INIT_DONE), refused("fmi2SetInteger", "fmi2SetInteger: vr or value is NULL")


def case_getstring_value_null():
    """The slave answers [""] (no String variables) and pythonfmu writes it into value[0]. The native
    FMU refuses any String reference before touching the array."""
    return (Crash(SEGV, INIT_DONE),
            refused("fmi2GetString", "fmi2GetString: this FMU has no String variables (value reference 0)"))


def case_setstring_value_null():
    """pythonfmu reads value[i] before calling the slave."""
    return (Crash(SEGV, INIT_DONE),
            refused("fmi2SetString", "fmi2SetString: this FMU has no String variables (value reference 0)"))


def case_setstring_element_null():
    """A NULL string in the array: pythonfmu's Py_BuildValue("s", NULL) gives None, so it reaches the
    slave, which refuses the call (no String variables) without raising; stepping goes on."""
    return (Ran(calls=(("fmi2SetString", OK), ("fmi2DoStep", OK)),
                logs=((ERROR, "setString: this FMU has no String variables (value references [0]); nothing set"),)),
            Ran(calls=(("fmi2SetString", ERROR), ("fmi2DoStep", OK)),
                logs=((ERROR, "fmi2SetString: this FMU has no String variables (value reference 0)"),)))


def case_nvr0_arrays_null():
    """NULL arrays with nvr = 0 are no error (nothing to read or write): fmi2OK and no line on both."""
    calls = tuple((n, OK) for n in ("fmi2GetReal", "fmi2SetReal", "fmi2GetInteger", "fmi2SetBoolean",
                                    "fmi2GetString", "fmi2SetString", "fmi2DoStep"))
    return Ran(calls=calls, quiet=True), Ran(calls=calls, quiet=True)


def case_debuglogging_categories_null():
    """pythonfmu reads categories[i] for i < nCategories."""
    return Crash(SEGV, INIT_DONE), refused("fmi2SetDebugLogging", "fmi2SetDebugLogging: categories is NULL")


def case_debuglogging_category_element_null():
    """pythonfmu builds std::string(categories[i]) with no try block in fmi2SetDebugLogging: terminate."""
    return (Crash(ABRT, INIT_DONE, "basic_string"),
            refused("fmi2SetDebugLogging", "fmi2SetDebugLogging: unknown log category NULL"))


def case_getstate_pointer_null():
    """The slave makes the state; pythonfmu then stores it through the NULL FMUstate pointer."""
    return Crash(SEGV, INIT_DONE), refused("fmi2GetFMUstate", "fmi2GetFMUstate: FMUstate is NULL")


def case_getstate_handle_foreign():
    """*FMUstate points to a host buffer (not NULL, not a state of the FMU): both put a new state in
    the handle and leave the buffer alone (pythonfmu never reads *FMUstate; the native FMU looks for its
    header there). Not a NULL case: a control of the handle cases."""
    lines = ("handle set", "host buffer untouched")
    return Ran(calls=(("fmi2GetFMUstate", OK),), lines=lines), Ran(calls=(("fmi2GetFMUstate", OK),), lines=lines)


def case_setstate_null():
    """pythonfmu passes the NULL as a Python object: Py_BuildValue fails before the slave is called,
    so pythonfmu's handler logs and returns fmi2Fatal after releasing the slave (cleanPyObject)."""
    return (Ran(calls=(("fmi2SetFMUstate", FATAL),), logs=((FATAL, "NULL object passed to Py_BuildValue"),)),
            refused("fmi2SetFMUstate", "fmi2SetFMUstate: NULL is not an FMU state of this instance"))


def case_setstate_null_then_step():
    """After that fmi2Fatal the instance still answers (measured, 5 steps): pythonfmu released its
    reference to the slave, but the slave's own reference cycles keep it alive until Python's cyclic
    collector runs (next case). The native FMU refused the call and the instance is as before."""
    steps = tuple(("fmi2DoStep", OK) for _ in range(5))
    return (Ran(calls=(("fmi2SetFMUstate", FATAL),) + steps),
            Ran(calls=(("fmi2SetFMUstate", ERROR),) + steps, logs=((ERROR, "NULL is not an FMU state of this instance"),)))


def case_setstate_null_then_gc():
    """The use-after-free: once a full collection frees the released slave (the host calls
    PyGC_Collect, as Python does sooner or later), pythonfmu's next call on the instance crashes."""
    return (Crash(SEGV, "gc "),
            Ran(calls=(("fmi2SetFMUstate", ERROR), ("fmi2DoStep", OK)), lines=("gc none: no Python in this process",)))


def case_gc_then_step():
    """The control of the case above: a full collection without the fmi2Fatal harms nothing."""
    return (Ran(calls=(("fmi2DoStep", OK), ("fmi2DoStep", OK))),
            Ran(calls=(("fmi2DoStep", OK), ("fmi2DoStep", OK)), lines=("gc none: no Python in this process",)))


def case_setstate_null_then_free():
    """fmi2FreeInstance after that fmi2Fatal returned here, though pythonfmu's destructor releases the
    slave's objects a second time (cleanPyObject again): measured, not safe (FMI 2.0 allows no call
    after fmi2Fatal)."""
    return (Ran(calls=(("fmi2SetFMUstate", FATAL),), lines=("call fmi2FreeInstance returned",)),
            Ran(calls=(("fmi2SetFMUstate", ERROR),), lines=("call fmi2FreeInstance returned",)))


def case_setstate_foreign():
    """A handle to a zeroed host buffer: pythonfmu hands it to Python as an object (type pointer NULL)."""
    return (Crash(SEGV, INIT_DONE),
            refused("fmi2SetFMUstate", "fmi2SetFMUstate: the handle is not an FMU state of this instance"))


def case_freestate_pointer_null():
    """pythonfmu reads *FMUstate through the NULL pointer before anything else."""
    return Crash(SEGV, INIT_DONE), refused("fmi2FreeFMUstate", "fmi2FreeFMUstate: FMUstate is NULL")


def case_freestate_handle_null():
    """*FMUstate == NULL: FMI 2.0 says the call is ignored; both return fmi2OK without a line."""
    return Ran(calls=(("fmi2FreeFMUstate", OK),), quiet=True), Ran(calls=(("fmi2FreeFMUstate", OK),), quiet=True)


def case_freestate_handle_kept():
    """pythonfmu releases the state and leaves the dangling pointer in the handle (FMI 2.0 asks for
    NULL); the native FMU sets it to NULL."""
    return Ran(calls=(("fmi2FreeFMUstate", OK),), lines=("handle same",)), Ran(lines=("handle NULL",))


def case_setstate_after_free():
    """So a host that restores from its (freed) handle passes pythonfmu freed memory as a Python object;
    the native FMU gets NULL and refuses it."""
    return (Crash(SEGV, "handle same"),
            Ran(calls=(("fmi2SetFMUstate", ERROR), ("fmi2DoStep", OK)), logs=((ERROR, "NULL is not an FMU state of this instance"),)))


def case_freestate_twice():
    """A second free of the kept handle: pythonfmu releases freed memory again (Py_XDECREF on it) and
    returns fmi2OK; no crash was measured here, but the heap is written after free. The native FMU
    ignores the NULL handle of the second call."""
    calls = (("fmi2FreeFMUstate", OK), ("fmi2FreeFMUstate", OK), ("fmi2DoStep", OK))
    return Ran(calls=calls), Ran(calls=calls, quiet=True)


def case_freestate_handle_itself_twice():
    """fmusim's fmi2FreeFMUstate(c, s) (the handle where its address belongs), twice. The native FMU
    recognises the live state by its address and frees it (a warning), then recognises the freed state's
    address and refuses it without reading the freed memory it points to (it read it before: a
    heap-use-after-free under AddressSanitizer). pythonfmu reads the handle as the address of a PyObject
    pointer and releases what it finds there: a crash at the first call."""
    return (Crash(SEGV, "call fmi2GetFMUstate 0"),
            Ran(calls=(("fmi2FreeFMUstate", OK), ("fmi2FreeFMUstate", ERROR), ("fmi2DoStep", OK)),
                logs=((ERROR, "fmi2FreeFMUstate: given an FMU state this instance has freed already"),)))


def case_statesize_state_null():
    """As fmi2SetFMUstate(NULL): Py_BuildValue fails before the slave's _fmu_state_to_bytes: fmi2Fatal."""
    return (Ran(calls=(("fmi2SerializedFMUstateSize", FATAL),),
                logs=((FATAL, "[SerializedFMUstateSize] PyObject_CallMethod 'NULL object passed to Py_BuildValue'"),)),
            refused("fmi2SerializedFMUstateSize", "fmi2SerializedFMUstateSize: NULL is not an FMU state of this instance"))


def case_statesize_size_null():
    """pythonfmu writes the size through the NULL pointer after the slave answered."""
    return (Crash(SEGV, "call fmi2GetFMUstate 0"),
            refused("fmi2SerializedFMUstateSize", "fmi2SerializedFMUstateSize: size is NULL"))


def case_serialize_state_null():
    """As fmi2SetFMUstate(NULL): fmi2Fatal before the slave is called."""
    return (Ran(calls=(("fmi2SerializeFMUstate", FATAL),),
                logs=((FATAL, "[SerializeFMUstate] PyObject_CallMethod 'NULL object passed to Py_BuildValue'"),)),
            refused("fmi2SerializeFMUstate", "fmi2SerializeFMUstate: NULL is not an FMU state of this instance"))


def case_serialize_buffer_null():
    """pythonfmu copies the slave's bytes into the NULL buffer."""
    return (Crash(SEGV, "call fmi2SerializedFMUstateSize 0"),
            refused("fmi2SerializeFMUstate", "fmi2SerializeFMUstate: the buffer is NULL"))


def case_deserialize_bytes_null():
    """pythonfmu makes a byte string of `size` uninitialised bytes (PyBytes_FromStringAndSize(NULL, size))
    and hands it to the slave, which cannot tell it from a real one. Right after a state of that size
    was freed the allocator gives its memory back, contents intact: fmi2SetFMUstate then restores the
    freed state (x of t = 1 s at t = 2 s), all fmi2OK, or, where the allocator has reused part of that memory
    (it depends on the heap's layout: the process's paths and environment), the slave finds the state's checksum
    wrong and refuses it with a line, nothing changed (test_deserialized_null_bytes_restore_the_freed_state
    tells which). The native FMU refuses the NULL."""
    return (Ran(calls=(("fmi2DeSerializeFMUstate", OK), ("fmi2SetFMUstate", OK)), lines=("handle set",)),
            Ran(calls=(("fmi2DeSerializeFMUstate", ERROR),), lines=("handle NULL",),
                logs=((ERROR, "fmi2DeSerializeFMUstate: the FMU state is NULL"),)))


def case_deserialize_handle_null():
    """pythonfmu stores the slave's new state through the NULL FMUstate pointer."""
    return (Crash(SEGV, "call fmi2SerializeFMUstate 0"),
            refused("fmi2DeSerializeFMUstate", "fmi2DeSerializeFMUstate: FMUstate is NULL"))


def case_getrealstatus_value_null():
    """pythonfmu writes lastSuccessfulTime through the NULL pointer (no Python involved)."""
    return (Crash(SEGV, "call fmi2DoStep 0"),
            refused("fmi2GetRealStatus", "fmi2GetRealStatus: value is NULL"))


def case_getbooleanstatus_value_null():
    """pythonfmu writes fmi2Terminated through the NULL pointer."""
    return (Crash(SEGV, "call fmi2DoStep 0"),
            refused("fmi2GetBooleanStatus", "fmi2GetBooleanStatus: value is NULL"))


def case_getstatus_value_null():
    """Neither FMU writes *value for these inquiries: pythonfmu says "not supported" (fmi2Error,
    fmi2Discard); the native FMU answers fmi2Discard (no pending step, no string status), without a line."""
    return (Ran(calls=(("fmi2GetStatus", ERROR), ("fmi2GetStringStatus", DISCARD)),
                logs=((ERROR, "FMI function not supported: fmi2GetStatus"),
                      (DISCARD, "FMI function not supported: fmi2GetStringStatus"))),
            Ran(calls=(("fmi2GetStatus", DISCARD), ("fmi2GetStringStatus", DISCARD)), quiet=True))


def case_directionalderivative_null():
    """pythonfmu does not provide it and refuses before looking at the arrays; the native FMU provides it and
    refuses the NULL arrays."""
    return (Ran(calls=(("fmi2GetDirectionalDerivative", ERROR),),
                logs=((ERROR, "FMI function not supported: fmi2GetDirectionalDerivative"),)),
            refused("fmi2GetDirectionalDerivative",
                    "fmi2GetDirectionalDerivative: NULL array with nUnknown = 1, nKnown = 1"))


def _me(fn, text):
    """pythonfmu exports no Model Exchange function; the native FMU refuses the NULL."""
    return Ran(lines=(f"absent {fn}",)), refused(fn, f"{fn}: {text}")


def case_me_newdiscretestates_null():
    """fmi2EventInfo* NULL in event mode (Model Exchange)."""
    return _me("fmi2NewDiscreteStates", "fmi2EventInfo is NULL")


def case_me_completedintegratorstep_null():
    """Both output pointers NULL."""
    return _me("fmi2CompletedIntegratorStep", "NULL argument")


def case_me_getcontinuousstates_null():
    """x NULL with nx = 10."""
    return _me("fmi2GetContinuousStates", "x is NULL")


def case_me_setcontinuousstates_null():
    """x NULL with nx = 10."""
    return _me("fmi2SetContinuousStates", "x is NULL")


def case_me_getderivatives_null():
    """derivatives NULL with nx = 10."""
    return _me("fmi2GetDerivatives", "derivatives is NULL")


def case_me_getnominals_null():
    """x_nominal NULL with nx = 10."""
    return _me("fmi2GetNominalsOfContinuousStates", "x_nominal is NULL")


CASES = {name[5:]: fn for name, fn in sorted(globals().items()) if name.startswith("case_")}


# --- running them ------------------------------------------------------------------------------------------

@dataclass
class Outcome:
    rc: int
    lines: list
    stderr: str

    def calls(self):
        return [(w[1], int(w[2])) for w in (line.split() for line in self.lines) if w[0] == "call" and len(w) == 3
                and w[2].isdigit()]

    def logs(self):
        return [(int(line.split(" ", 2)[1]), line.split(" ", 2)[2]) for line in self.lines if line.startswith("log ")]


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.fail("a C compiler is needed for the C host (Debian: apt-get install gcc)")
    exe = tmp_path_factory.mktemp("nullhost") / "null_host"
    subprocess.run([cc, "-O1", "-Wall", "-Wextra", "-Werror", "-o", str(exe), str(SRC), "-ldl"], check=True,
                   timeout=300)
    return exe


def _target(fmu):
    from fmpy import read_model_description
    d = Path(unzipped(fmu))
    md = read_model_description(str(d))
    return d / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so", d.as_uri() + "/resources", md.guid


@pytest.fixture(scope="module")
def outcomes(host, fmu, tmp_path_factory):
    """Every case on both FMUs, a process each, several at a time: {(kind, case): Outcome}."""
    if REASON is not None:
        pytest.skip(f"native FMU not buildable here: {REASON}")
    assert sysconfig.get_config_var("Py_ENABLE_SHARED"), "this Python has no shared libpython to preload"
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    envs = {"pythonfmu": {"LD_PRELOAD": str(libpython), "PYTHONHOME": sys.base_prefix, "PATH": os.defpath},
            "native": {}}  # the native FMU needs nothing: an empty environment
    targets = {"pythonfmu": _target(fmu), "native": _target(build_once(tmp_path_factory))}

    def run(job):
        kind, case = job
        so, uri, guid = targets[kind]
        r = subprocess.run([str(host), str(so), uri, guid, case], env=envs[kind], capture_output=True, text=True,
                           timeout=180)  # ~0.4 s each for pythonfmu when idle; generous for a loaded machine
        return job, Outcome(r.returncode, r.stdout.splitlines(), r.stderr)

    jobs = [(kind, case) for case in CASES for kind in envs]
    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(pool.map(run, jobs))


def check(o: Outcome, want, what: str) -> None:
    shown = f"{what}: rc {o.rc}\n" + "\n".join(o.lines[-12:]) + "\n" + o.stderr[-1500:]
    if isinstance(want, Crash):
        assert o.rc == want.signal, shown
        assert "end" not in o.lines, shown
        last = o.lines[-1] if o.lines else ""
        assert last.startswith(want.after) if want.after else last == "", shown
        assert want.stderr in o.stderr, shown
        return
    assert o.rc == 0 and o.lines and o.lines[-1] == "end", shown
    calls, it = o.calls(), iter(o.calls())
    assert all(c in it for c in want.calls), f"calls {want.calls} not in order in {calls}\n{shown}"
    for status, text in want.logs:
        assert any(s == status and text in m for s, m in o.logs()), f"no log line ({status}, {text!r})\n{shown}"
    for line in want.lines:
        assert line in o.lines, f"no line {line!r}\n{shown}"
    if want.quiet:
        assert not o.logs(), shown


@pytest.mark.parametrize("case", CASES)
def test_case(case, outcomes):
    want_py, want_native = CASES[case]()
    check(outcomes["native", case], want_native, f"native {case}")
    check(outcomes["pythonfmu", case], want_py, f"pythonfmu {case}")


def test_native_never_crashes_and_refuses_nulls_with_a_line(outcomes):
    """Whatever each case expects in detail: the native process always runs to its end, and no case
    that it answers with fmi2Error goes without an fmi2Error line, except where it has no logger."""
    no_logger = {"instantiate_callbacks_null", "instantiate_logger_null", "component_null_dostep",
                 "component_null_getreal"}
    for case in CASES:
        o = outcomes["native", case]
        assert o.rc == 0 and o.lines[-1] == "end", (case, o.rc, o.lines[-5:], o.stderr[-500:])
        if any(s == ERROR for _, s in o.calls()) and case not in no_logger:
            assert any(s == ERROR for s, _ in o.logs()), (case, o.lines)


def test_deserialized_null_bytes_restore_the_freed_state(outcomes):
    """case_deserialize_bytes_null in numbers: either the freed state's bytes were intact, and the x after
    fmi2SetFMUstate is the freed state's (t = 1 s), with no line; or they were not, and the slave refused them by
    their checksum with a line, the instance's x (t = 2 s) kept. Never anything else (no third x, no silence
    with a changed x)."""
    o = outcomes["pythonfmu", "deserialize_bytes_null"]
    lines = o.lines
    saved = [line.split()[2] for line in lines if line.startswith("state x ")]
    after = [line.split()[1] for line in lines if line.startswith("x ")]
    assert len(saved) == 1 and len(after) == 1, lines
    refusals = [m for s, m in o.logs() if "state refused, nothing changed" in m]
    if not o.logs():
        assert after == saved, lines
    else:
        assert refusals and len(o.logs()) == len(refusals), lines
        assert after != saved and math.isfinite(float(after[0])) and float(after[0]) > float(saved[0]), lines


def test_every_case_of_the_host_is_checked(host):
    listed = subprocess.run([str(host), "-l"], capture_output=True, text=True, timeout=60).stdout.split()
    assert sorted(listed) == sorted(CASES)
    bad = subprocess.run([str(host), "x.so", "file:///", "{}", "no_such_case"], capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 2 and "unknown case no_such_case" in bad.stderr


def test_native_state_cases_are_clean_under_address_sanitizer(host, tmp_path_factory):
    """The FMU-state cases on the native FMU rebuilt from its sources/ with -fsanitize=address,undefined: no
    read or write of freed or foreign memory (the second fmusim-style free read the freed state before)."""
    if REASON is not None:
        pytest.skip(f"native FMU not buildable here: {REASON}")
    cc = shutil.which("gcc")
    if cc is None:
        pytest.skip("no gcc (AddressSanitizer's runtime is gcc's libasan here)")
    libs = [subprocess.run([cc, f"-print-file-name={n}"], capture_output=True, text=True).stdout.strip()
            for n in ("libasan.so", "libubsan.so")]
    if not all(os.path.isabs(p) and os.path.exists(p) for p in libs):
        pytest.skip("gcc has no libasan/libubsan here")
    import xml.etree.ElementTree as ET
    from shipfmu.fmu import native
    so, uri, guid = _target(build_once(tmp_path_factory))
    src = so.parents[2] / "sources"
    files = [f.get("name") for f in ET.parse(src / "buildDescription.xml").iter("SourceFile")]
    lib = tmp_path_factory.mktemp("asan") / "ShipNative.so"
    subprocess.run([cc, "-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover=undefined", "-shared",
                    "-fPIC", "-ffp-contract=off", "-I", str(native.fmi_headers()), "-I", str(src),
                    *[str(src / f) for f in files], "-o", str(lib), "-lm"], check=True, timeout=600)
    env = {"LD_PRELOAD": " ".join(libs), "ASAN_OPTIONS": "detect_leaks=0", "PATH": os.defpath}
    cases = [c for c in CASES if "state" in c and not c.startswith("me_")]
    assert "freestate_handle_itself_twice" in cases
    for case in cases:
        r = subprocess.run([str(host), str(lib), uri, guid, case], env=env, capture_output=True, text=True,
                           timeout=180)
        assert r.returncode == 0 and r.stdout.splitlines()[-1:] == ["end"], (case, r.returncode, r.stderr[-3000:])
        assert "AddressSanitizer" not in r.stderr and "runtime error" not in r.stderr, (case, r.stderr[-3000:])


def _doc_rows():
    """(cases, native cell) of each row of the NULL-pointer table of docs/FMI-BEHAVIOUR.md."""
    import fnmatch
    import re
    doc = (Path(__file__).resolve().parents[1] / "docs" / "FMI-BEHAVIOUR.md").read_text(encoding="utf-8")
    for line in doc.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not line.startswith("|") or len(cells) < 4:
            continue
        names = set()
        for group in re.findall(r"\(([a-z0-9_*;,: ]+)\)", cells[0] + " " + cells[-1]):
            for word in re.findall(r"[a-z0-9_*]+", group):
                names |= {c for c in CASES if fnmatch.fnmatchcase(c, word)}
        if names:
            yield sorted(names), cells[2]


def test_the_documented_native_messages_are_what_it_logs(outcomes):
    """Each message the table of docs/FMI-BEHAVIOUR.md quotes for the native FMU (a `quoted` text of three
    words or more in its column; "…" and "(...)" stand for any text) is in a log line of one of the row's
    cases: the table cannot go stale against the FMU."""
    import re
    rows, checked = list(_doc_rows()), 0
    assert {c for cases, _ in rows for c in cases} == set(CASES), "every case has its row"
    for cases, cell in rows:
        for quote in re.findall(r"`([^`]+)`", cell):
            if quote.count(" ") < 2:
                continue  # a name (`s` = NULL, `*FMUstate`), not a message
            parts = [p.strip() for p in re.split(r"…|\(\.\.\.\)", quote) if p.strip()]
            logs = [m for c in cases for _, m in outcomes["native", c].logs()]
            assert any(all(p in m for p in parts) for m in logs), (cases, quote, logs)
            checked += 1
    assert checked > 20, checked
