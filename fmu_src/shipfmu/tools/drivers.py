"""Drive the built FMU with fmpy (tooling for the demo, examples and tests; not part of the FMU).

Every instance is opened with FMI logging on and our own logger callback, so the FMU's reason
for refusing a call reaches the user (with logging off, pythonfmu forwards no message at all):
a refusal raises `FMURefused` quoting the FMU's error lines, and its warnings are returned with
the run. Instances are released with `release()`, which also keeps pythonfmu 0.7.0's exit-time
heap corruption out of the process (see `release`).
"""
from __future__ import annotations

import math
import shutil
import threading
from pathlib import Path
from typing import Mapping, Optional

import numpy as np
from fmpy.fmi1 import FMICallException

from ..fmu.variables import BY_NAME, OUTPUTS, value_reference

ROLL_MODEL = {"sohn_kim": 1, "son_nomoto": 2, "frozen_roll": 3}
RESTORING = {"linear": 1, "wall_sided": 2, "cross_curves": 3}  #: the FMU parameter restoring (docs/MODEL.md §3a)
#: FMI status codes (fmi2Status)
OK, WARNING, DISCARD, ERROR, FATAL = range(5)
#: the log categories a driver asks for: everything but fmi2OK chatter
HOST_CATEGORIES = ("logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal")
#: pythonfmu's native calls that touch its process-wide interpreter holder (see `release`)
_NATIVE = threading.Lock()


class FMURefused(FMICallException):
    """The FMU refused a call (fmi2Discard, fmi2Error or fmi2Fatal) and the run ended.

    str() is one line that quotes the FMU's reason; `messages` are its error lines, `warnings`
    its warning lines, `time` the FMU time [s] where the run stopped, `function` and `status`
    the refused FMI call (as fmpy's FMICallException, which callers may catch instead).
    """

    def __init__(self, what: str, log: "FMULog", time: Optional[float] = None,
                 function: str = "fmi2DoStep", status: int = DISCARD, since: int = 0):
        Exception.__init__(self, f"{what}: {log.reason(since)}")
        self.function, self.status = function, status
        self.messages, self.warnings, self.time = log.errors(since), log.warnings(), time


class FMULog:
    """The FMI logger callback: keeps the FMU's warning and error lines (status, message), the
    first `limit` of them (a host that retries refused steps for hours keeps a bounded log)."""

    def __init__(self, limit: int = 10_000):
        self.records: list = []
        self.limit, self.dropped = limit, 0

    def __call__(self, env, instance, status, category, message):  # fmi2CallbackLogger
        if status >= WARNING:
            if len(self.records) < self.limit:
                # FMI 2.0 messages are printf formats: a literal % is written %%
                text = (message or b"").decode("utf-8", "replace").replace("%%", "%")
                self.records.append((int(status), text))
            else:
                self.dropped += 1

    def mark(self) -> int:
        """A position in the log: `errors(since=mark)` are the lines logged after it."""
        return len(self.records)

    def errors(self, since: int = 0) -> list:
        """Distinct error lines (fmi2Discard and worse), in order."""
        return list(dict.fromkeys(m for s, m in self.records[since:] if s >= DISCARD))

    def warnings(self) -> list:
        """Distinct warning lines, in order."""
        return list(dict.fromkeys(m for s, m in self.records if s == WARNING))

    def reason(self, since: int = 0) -> str:
        """The error lines as one line, without repeats: "cannot step: X" after X is X, and so is
        "step refused: X" after "initialisation refused, every doStep will be refused: X"."""
        kept: list = []
        for m in self.errors(since):
            m = " ".join(m.split())
            tail = m.split(": ", 1)[-1]  # the reason after the line's own prefix
            if not any(k in m or tail in k for k in kept):
                kept.append(m)
        return "; ".join(kept) or "the FMU logged no reason"


def _columns(names, rows) -> dict:
    a = np.asarray(rows, float)
    out = {n: a[:, i] for i, n in enumerate(names)}
    out["delta"] = out["rudder_angle"]  # the metrics' name for the actual rudder angle
    return out


def start_values(roll_model="sohn_kim", GM=0.3, rudder_max_deg=35.0, restoring="linear", **extra) -> dict:
    """FMU start values from friendly arguments (angles in degrees where the name says so); restoring
    linear (the default) is left at the FMU's start value, so that a default run sets what it always set."""
    sv = {"roll_model": ROLL_MODEL.get(roll_model, roll_model), "GM": GM,
          "rudder_max": math.radians(rudder_max_deg)}
    if restoring not in ("linear", 1):
        sv["restoring"] = RESTORING.get(restoring, restoring)
    sv.update(extra)
    return sv


def check_span(stop_time: float, step: float, max_steps: int = 10_000_000) -> None:
    """Refuse a run length or communication step that is not finite and > 0, a step longer than
    the run, and more than `max_steps` steps (a hang, not a run). Raises ValueError."""
    for name, v in (("stop_time", stop_time), ("step", step)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} s must be finite and > 0")
    if step > stop_time:
        raise ValueError(f"step = {step!r} s is longer than the run, stop_time = {stop_time!r} s")
    if stop_time / step > max_steps:
        raise ValueError(f"stop_time / step = {stop_time / step:.3g} communication steps: more than {max_steps:g}")


def _log_categories(md, unzipdir) -> set:
    """The LogCategories the FMU declares (fmpy < 0.3.22, the newest on Python 3.9, does not read them)."""
    if hasattr(md, "logCategories"):
        return {c.name for c in md.logCategories}
    import xml.etree.ElementTree as ET
    root = ET.parse(Path(unzipdir) / "modelDescription.xml").getroot()
    return {c.get("name") for c in root.iter("Category")}


#: extractions of native FMUs shared by their instances: file key -> [unzipdir, model description, instances]
_SHARED: dict = {}
_SHARED_LOCK = threading.Lock()


def _unpack(fmu):
    """(unzipdir, model description) of `fmu`. The native FMU is extracted once per file and process for all its
    instances (a fleet of 1 000 ships would otherwise unpack 14 MB each); the pythonfmu FMU once per instance (its
    binary keeps process-wide state per loaded copy: each instance keeps its own copy, as before)."""
    from fmpy import extract, read_model_description
    from ..fmu.archive import is_native
    path = Path(fmu).resolve()
    if is_native(path):
        st = path.stat()
        key = (str(path), st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)
        with _SHARED_LOCK:
            entry = _SHARED.get(key)
            if entry is None:
                d = extract(str(path))
                try:
                    entry = _SHARED[key] = [d, read_model_description(d, validate=False), 0]
                except BaseException:
                    shutil.rmtree(d, ignore_errors=True)
                    raise
            entry[2] += 1
            return entry[0], entry[1]
    d = extract(str(fmu))
    try:
        return d, read_model_description(d, validate=False)
    except BaseException:
        shutil.rmtree(d, ignore_errors=True)
        raise


def discard(unzipdir) -> None:
    """Done with an instance's extraction: removed, or for a shared one when its last instance is done."""
    with _SHARED_LOCK:
        for key, entry in list(_SHARED.items()):
            if entry[0] == unzipdir:
                entry[2] -= 1
                if entry[2] > 0:
                    return
                del _SHARED[key]
                break
    shutil.rmtree(unzipdir, ignore_errors=True)


def open_instance(fmu, log: FMULog, instance_name: str = "ship"):
    """Extract `fmu` (see _unpack) and instantiate it as an fmpy FMU2Slave with logging on and `log` as the
    logger (categories HOST_CATEGORIES). Returns (slave, unzipdir, model description); `discard(unzipdir)` when
    the instance is released."""
    from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)
    unzipdir, md = _unpack(fmu)
    try:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=instance_name)
        cb = fmi2CallbackFunctions()
        # A plain ctypes callback, not fmpy's formatting proxy: the message arrives as the FMU wrote
        # it (pythonfmu passes it as the format string, so a '%' in it would be read as a format).
        cb.logger = fmi2CallbackLoggerTYPE(log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        slave._shipfmu_callbacks = cb  # alive as long as the instance
        with _NATIVE:
            slave.instantiate(callbacks=cb, loggingOn=True)
    except BaseException:
        discard(unzipdir)
        raise
    declared = _log_categories(md, unzipdir)
    cats = [c for c in HOST_CATEGORIES if c in declared]
    if cats:
        slave.setDebugLogging(True, cats)
    return slave, unzipdir, md


def release(slave, terminate: bool = True) -> None:
    """fmi2Terminate (optional, errors ignored), fmi2FreeInstance, then unload.

    Between the two, reset pythonfmu's process-wide interpreter holder (its exported
    `finalizePythonInterpreter`). Why: pythonfmu 0.7.0 keeps a static std::shared_ptr<PyState>
    in its binary, which stays loaded until exit (it is NODELETE: fmpy's dlclose does not unload
    it). At exit, that shared_ptr's destructor frees the PyState block, and then the library's
    destructor calls finalizePythonInterpreter(), which releases the same shared_ptr again and
    decrements a counter inside the freed block: a write into freed heap memory that glibc
    later reports as "corrupted double-linked list" or "free(): corrupted unsorted chunks"
    (SIGABRT, exit code 134), depending on where that block sits in the heap. Resetting it
    while the process runs (in a Python host the interpreter holder owns nothing: the host
    initialised Python) leaves both exit-time calls with nothing to release.
    """
    try:
        if terminate:
            try:
                slave.terminate()
            except FMICallException:
                pass
        slave.fmi2FreeInstance(slave.component)
    finally:
        with _NATIVE:
            reset = getattr(slave.dll, "finalizePythonInterpreter", None)
            if reset is not None:
                reset.argtypes, reset.restype = [], None
                reset()
        slave.freeLibrary()


def simulate_turn(fmu, rudder_deg: float = 35.0, stop_time: float = 1200.0, step: float = 0.1,
                  output_interval: Optional[float] = None, **params) -> dict:
    """Turning circle through fmpy.simulate_fmu: rudder command stepped at t = 0, held.

    Returns the output columns, `delta` (= rudder_angle) and `fmu_warnings` (the FMU's distinct
    warning lines). Raises FMURefused, quoting the FMU's reason, when it refuses the run.
    """
    from fmpy import simulate_fmu
    check_span(stop_time, step)
    if output_interval is not None:
        check_span(stop_time, output_interval)
    sv = start_values(**params)
    sv["rudder"] = math.radians(rudder_deg)
    log = FMULog()
    slave, unzipdir, md = open_instance(fmu, log)
    last = {"t": -math.inf}

    def step_finished(t, recorder) -> bool:
        # fmpy retries a discarded step for ever unless the FMU reports fmi2Terminated: stop on
        # any error line or when time did not advance
        moved, last["t"] = t > last["t"], t
        return moved and not log.errors()
    try:
        try:
            res = simulate_fmu(unzipdir, start_values=sv, stop_time=stop_time, step_size=step,
                               output_interval=output_interval or step, output=list(OUTPUTS), validate=False,
                               model_description=md, fmu_instance=slave, step_finished=step_finished)
        except FMICallException as e:
            status = _STATUS.get(e.status, e.status)
            what = (f"the FMU refused its start values ({e.function}, {status})"  # the native FMU
                    if e.function == "fmi2ExitInitializationMode" else f"the FMU refused {e.function} ({status})")
            raise FMURefused(what, log, function=e.function, status=e.status) from None
    finally:
        release(slave, terminate=False)  # simulate_fmu terminated it (or it failed on the way)
        discard(unzipdir)
    out = {n: np.asarray(res[n], float) for n in res.dtype.names}
    t_end = float(out["time"][-1])
    if t_end < stop_time - 1e-6 * max(1.0, stop_time) or log.errors():
        raise FMURefused(f"the FMU refused a step (fmi2Discard) at t = {t_end:g} s of {stop_time:g} s", log, t_end)
    out["delta"] = out["rudder_angle"]
    out["fmu_warnings"] = log.warnings()
    return out


_STATUS = {OK: "fmi2OK", WARNING: "fmi2Warning", DISCARD: "fmi2Discard", ERROR: "fmi2Error", FATAL: "fmi2Fatal"}


class Stepper:
    """The FMU as an fmpy FMU2Slave, stepped by hand (for closed-loop drivers such as zigzags).

    Logging is on: a refused call raises FMURefused with the FMU's reason; `warnings()` lists
    the FMU's warning lines so far. Use as a context manager or call close().
    """

    def __init__(self, fmu, start: Optional[Mapping[str, float]] = None, instance_name: str = "ship"):
        self.log = FMULog()
        self.t = 0.0
        self.slave, self.unzipdir, _ = open_instance(fmu, self.log, instance_name)
        self._open = True
        try:
            mark = self.log.mark()
            self._call("setupExperiment", startTime=0.0)
            self._call("enterInitializationMode")
            for name, val in (start or {}).items():
                self.set(name, val)
            try:
                self._call("exitInitializationMode")
            except FMURefused as e:  # the native FMU returns fmi2Error here, with the same message
                raise FMURefused("the FMU refused its start values", self.log, 0.0, function=e.function,
                                 status=e.status, since=mark) from None
            if self.log.errors(mark):  # pythonfmu returns fmi2OK here whatever the slave found
                raise FMURefused("the FMU refused its start values", self.log, 0.0,
                                 function="fmi2ExitInitializationMode", status=ERROR, since=mark)
        except BaseException:
            self.close()
            raise
        self._out_vr = [value_reference(n) for n in OUTPUTS]

    def _call(self, name: str, *args, **kw):
        mark = self.log.mark()
        try:
            return getattr(self.slave, name)(*args, **kw)
        except FMICallException as e:
            raise FMURefused(f"the FMU refused {e.function} ({_STATUS.get(e.status, e.status)}) at t = {self.t:g} s",
                             self.log, self.t, function=e.function, status=e.status, since=mark) from None

    def set(self, name: str, value) -> None:
        """Set a variable with the FMI type the table declares (70 and 70.0 both set a Real)."""
        vr, kind = [value_reference(name)], BY_NAME[name].type
        if kind == "Boolean":
            self._call("setBoolean", vr, [bool(value)])
        elif kind in ("Integer", "Enumeration"):
            self._call("setInteger", vr, [int(value)])
        else:
            self._call("setReal", vr, [float(value)])

    def outputs(self) -> dict:
        return dict(zip(OUTPUTS, self._call("getReal", self._out_vr)))

    def step(self, h: float) -> None:
        self._call("doStep", currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def warnings(self) -> list:
        return self.log.warnings()

    def close(self) -> None:
        if getattr(self, "_open", False):
            self._open = False
            try:
                release(self.slave)
            finally:
                discard(self.unzipdir)

    def __enter__(self) -> "Stepper":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def simulate_zigzag(fmu, A_deg: float = 20.0, stop_time: float = 600.0, step: float = 0.01,
                    record_every: int = 10, first: int = 1, **params) -> tuple[dict, list]:
    """A/A zigzag, switching the rudder on heading after each communication step (reference rule).

    `first` = +1 starts to starboard, −1 to port. Returns the run (every `record_every` steps,
    plus `fmu_warnings`) and the rudder reversal times. Raises FMURefused when the FMU refuses.
    """
    check_span(stop_time, step)
    A = math.radians(A_deg)
    names = ["time", *OUTPUTS]
    rows, reversals = [], []
    with Stepper(fmu, start_values(**params)) as s:
        cmd = first * A
        s.set("rudder", cmd)
        o = s.outputs()
        rows.append([0.0, *o.values()])
        n = int(round(stop_time / step))
        for k in range(1, n + 1):
            s.step(step)
            t = k * step
            s.t = t  # the communication point is k·step, not a sum of floats
            o = s.outputs()
            if cmd > 0 and o["psi"] >= A or cmd < 0 and o["psi"] <= -A:
                cmd = -cmd
                s.set("rudder", cmd)
                reversals.append(t)
            if k % record_every == 0:
                rows.append([t, *o.values()])
        warnings = s.warnings()
    out = _columns(names, rows)
    out["fmu_warnings"] = warnings
    return out, reversals
