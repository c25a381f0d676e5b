"""The trial drivers at the native FMU's speed: the same FMI calls as shipfmu.tools.drivers, looped in C.

A 1200 s turning circle is 12 000 communication steps. Through fmpy (`simulate_fmu`, or a Python loop of
FMU2Slave.doStep and getReal) each step costs 10-50 µs of Python against the native FMU's 1.5-2 µs, and every
run extracts the FMU afresh (0.1 s for its 5 MB) and builds fmpy's ctypes bindings (4 ms). Here:

- the FMU is extracted (what an instance needs of it) and its binary bound once per process (`_Binary`, keyed
  by the file's path, inode, size, mtime and ctime), each run instantiating it through those bindings (50 µs
  for the whole FMI life cycle);
- the step loops are C (steploop.c, compiled on first use with the compiler that builds the native FMU and
  kept in the user's cache), making the calls of the Python loops in the same order with the same arguments:
  `turn` (the loop of fmpy.simulate_fmu that `drivers.simulate_turn` uses) gives the same values to the last
  bit; `zigzag` gives those of `drivers.simulate_zigzag` to the bit without strides and, with strides (several
  communication steps as one doStep where no rudder reversal and no kink of the steering gear can fall: see
  steploop.c; in calm water without the free-surface correction only), its metrics within 5e-8 relative
  (tests/test_fastrun.py asserts 1e-6);
- only the outputs the metrics need are read (the native FMU reads state outputs straight from the state).

Only the native FMU takes this path (`native_binary`): the pythonfmu FMU keeps fmpy's drivers and its results
(its doStep is 50-100 µs of Python, so fmpy's loop is not what limits it). Without a C compiler the callers
fall back to the fmpy drivers, with the same results, slower.
"""
from __future__ import annotations

import atexit
import ctypes
import hashlib
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
import zipfile
from pathlib import Path
from typing import Mapping, Optional, Sequence

import numpy as np

from ..fmu.variables import value_reference
from .drivers import DISCARD, ERROR, HOST_CATEGORIES, WARNING, FMULog, FMURefused, _STATUS, check_span, start_values

SOURCE = Path(__file__).with_name("steploop.c")
#: steploop.c's Result.outcome and Result.function
DONE, REFUSED, STRIDE_MISSED, FULL, PAUSED = range(5)
#: doSteps per call of a C loop: a few milliseconds of the native FMU, then Python again (Ctrl-C is seen there)
BUDGET = 5000
_FUNCTIONS = {1: "fmi2DoStep", 2: "fmi2GetReal", 3: "fmi2SetReal"}
#: the outputs the turning-circle and zigzag metrics read (shipfmu.tools.metrics), all of them states
TURN_OUTPUTS = ("x", "y", "psi", "phi", "u", "v", "r", "rudder_angle")
ZIGZAG_OUTPUTS = ("psi", "phi", "r", "rudder_angle", "u", "v", "shaft_rpm")
#: a zigzag's strides: at most this long [s] (a 0.1 s stride is two RK4 steps of the default h_max)
STRIDE_MAX_S = 0.1
#: and only while the heading is more than 3 |r| S + this [rad] from the switching heading (S the stride [s]):
#: 0.001 rad is 40x what the SR-108's largest yaw acceleration (about 0.005 rad/s^2) turns it in 0.1 s
STRIDE_MARGIN = 1e-3

_LOCK = threading.Lock()
_BINARIES: dict = {}
_LOOP: Optional[ctypes.CDLL] = None
_LOOP_ERROR: Optional[str] = None


class _Result(ctypes.Structure):
    _fields_ = [("rows", ctypes.c_long), ("steps", ctypes.c_long), ("t_end", ctypes.c_double),
                ("outcome", ctypes.c_int), ("status", ctypes.c_int), ("function", ctypes.c_int),
                ("terminated", ctypes.c_int), ("reversals", ctypes.c_long), ("strides", ctypes.c_long),
                ("started", ctypes.c_int), ("k", ctypes.c_long), ("time", ctypes.c_double), ("cmd", ctypes.c_double)]


# ------------------------------------------------------------------------------------------- the C loops

def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "shipfmu"


def _compile(out: Path) -> None:
    """Compile steploop.c into `out` with the system cc, else zig (for the baseline CPU of this architecture:
    zig's default is the build machine's own, and the cache may be a home directory other machines share), and
    write `out`.sha256 beside it (a library whose bytes do not match it is compiled again, never loaded)."""
    from ..fmu.native import system_cc, zig_cc
    cc, zig = system_cc(), zig_cc()
    compilers = ([[cc]] if cc else []) + ([[*zig, "-mcpu=baseline"]] if zig else [])
    if not compilers:
        raise OSError("no C compiler (cc, or the ziglang wheel) to build the trial loops")
    tmp = out.with_name(f"{out.name}.{os.getpid()}.tmp")
    why = []
    try:
        for cmd in compilers:
            args = [*cmd, "-std=c99", "-O2", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math", "-o",
                    str(tmp), str(SOURCE), "-lm"]
            try:
                p = subprocess.run(args, capture_output=True, text=True, timeout=300)
            except (OSError, subprocess.SubprocessError) as e:
                why.append(f"{cmd[0]}: {e}")
                continue
            if p.returncode == 0 and tmp.is_file():
                digest = hashlib.sha256(tmp.read_bytes()).hexdigest()
                os.replace(tmp, out)  # whole or absent: two workers compiling at once both end with a good file
                side = out.with_name(f"{out.name}.sha256.{os.getpid()}.tmp")
                side.write_text(digest)
                os.replace(side, out.with_name(out.name + ".sha256"))
                return
            why.append(f"{' '.join(cmd)} exited with {p.returncode}: {(p.stderr or p.stdout).strip()[:300] or 'no message'}")
        raise OSError(f"compiling {SOURCE.name} failed: " + "; ".join(why))
    finally:
        if tmp.exists():
            tmp.unlink()


def _verified(path: Path) -> bool:
    """Whether the library at `path` is the one compiled there: its sidecar digest matches, and the file is ours
    and nobody else's to write."""
    try:
        st = path.stat()
        if hasattr(os, "getuid") and st.st_uid != os.getuid() or st.st_mode & 0o022:
            return False
        want = path.with_name(path.name + ".sha256").read_text().strip()
        return hashlib.sha256(path.read_bytes()).hexdigest() == want
    except OSError:
        return False


def _own_dir(d: Path) -> Path:
    """`d`, created 0700 if missing, refused unless it is a directory of ours that nobody else may write: the
    library loaded from it is code (a shared /tmp would let another user put theirs there)."""
    d.mkdir(mode=0o700, parents=True, exist_ok=True)
    st = d.lstat()
    import stat
    if not stat.S_ISDIR(st.st_mode) or (hasattr(os, "getuid") and st.st_uid != os.getuid()) or st.st_mode & 0o022:
        raise PermissionError(f"{d}: not a directory of this user's that only this user may write")
    return d


def loop_library() -> Optional[ctypes.CDLL]:
    """steploop.c compiled (once per machine, in ~/.cache/shipfmu, named by the source's hash) and loaded;
    None when it cannot be built here (`loop_unavailable()` says why, and it is said once on stderr)."""
    global _LOOP, _LOOP_ERROR
    with _LOCK:
        if _LOOP is not None or _LOOP_ERROR is not None:
            return _LOOP
        digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:16]
        name = f"steploop-{digest}-{sys.platform}-{platform.machine()}.so"
        uid = os.getuid() if hasattr(os, "getuid") else 0
        path, why = None, []
        try:
            for d in (_cache_dir(), Path(tempfile.gettempdir()) / f"shipfmu-{uid}"):
                try:
                    path = _own_dir(d) / name
                    if not _verified(path):  # missing, truncated, replaced: compiled again
                        _compile(path)
                        if not _verified(path):
                            raise OSError(f"{path}: the compiled library does not verify")
                    break
                except OSError as e:  # read-only, full, not a directory, not ours: the next place
                    why.append(str(e))
                    path = None
            if path is None:
                raise OSError("; ".join(why))
            lib = ctypes.CDLL(str(path))
        except (OSError, subprocess.SubprocessError) as e:
            _LOOP_ERROR = str(e)
            print(f"shipfmu: the native FMU's trial loops cannot be built here ({e}): its runs go through fmpy "
                  "(the same results, about 12x slower: docs/PERFORMANCE.md, Sweeps)", file=sys.stderr)
            return None
        P, D, L, I, S = ctypes.c_void_p, ctypes.c_double, ctypes.c_long, ctypes.c_int, ctypes.c_size_t
        u32p, dp = ctypes.POINTER(ctypes.c_uint), ctypes.POINTER(ctypes.c_double)
        lib.shipfmu_record.argtypes = [P, P, P, P, P, D, D, D, I, u32p, S, dp, L, L, ctypes.POINTER(_Result)]
        lib.shipfmu_record.restype = I
        lib.shipfmu_zigzag.argtypes = [P, P, P, P, D, L, L, u32p, S, S, S, S, ctypes.c_uint, ctypes.c_uint, D, D, L,
                                       D, D, D, dp, L, dp, L, L, ctypes.POINTER(_Result)]
        lib.shipfmu_zigzag.restype = I
        _LOOP = lib
        return lib


def loop_unavailable() -> Optional[str]:
    """Why the C loops cannot be used here (None when they can, or were not tried yet)."""
    return _LOOP_ERROR


# ---------------------------------------------------------------------------------------- the native FMU

class _Binary:
    """The native FMU of one file, extracted and its binary loaded and bound once per process."""

    def __init__(self, fmu: Path):
        from fmpy import read_model_description
        from fmpy import sharedLibraryExtension
        from fmpy import platform as fmpy_platform
        self.unzipdir = _extract(fmu, fmpy_platform)
        try:
            self._bind(fmu, read_model_description, sharedLibraryExtension, fmpy_platform)
        except BaseException:
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            raise
        atexit.register(shutil.rmtree, self.unzipdir, True)

    def _bind(self, fmu, read_model_description, sharedLibraryExtension, fmpy_platform) -> None:
        md = read_model_description(str(self.unzipdir), validate=False)
        self.md = md
        ident = md.coSimulation.modelIdentifier
        self.lib = ctypes.CDLL(str(self.unzipdir / "binaries" / fmpy_platform / (ident + sharedLibraryExtension)))
        self.guid = md.guid.encode()
        self.resources = self.unzipdir.joinpath("resources").as_uri().encode()
        self.variable_step = bool(md.coSimulation.canHandleVariableCommunicationStepSize)
        self.variables = {v.name: v for v in md.modelVariables}
        self.categories = [c for c in HOST_CATEGORIES if c in {c.name for c in getattr(md, "logCategories", [])}]
        from fmpy.fmi2 import fmi2CallbackFunctions
        P, D, I, S = ctypes.c_void_p, ctypes.c_double, ctypes.c_int, ctypes.c_size_t
        u32p = ctypes.POINTER(ctypes.c_uint)
        f = self.lib
        f.fmi2Instantiate.argtypes = [ctypes.c_char_p, I, ctypes.c_char_p, ctypes.c_char_p,
                                      ctypes.POINTER(fmi2CallbackFunctions), I, I]
        f.fmi2Instantiate.restype = P
        f.fmi2SetDebugLogging.argtypes = [P, I, S, ctypes.POINTER(ctypes.c_char_p)]
        f.fmi2SetupExperiment.argtypes = [P, I, D, D, I, D]
        for n in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate"):
            getattr(f, n).argtypes = [P]
        f.fmi2FreeInstance.argtypes = [P]
        f.fmi2FreeInstance.restype = None
        f.fmi2SetReal.argtypes = [P, u32p, S, ctypes.POINTER(ctypes.c_double)]
        f.fmi2SetInteger.argtypes = [P, u32p, S, ctypes.POINTER(ctypes.c_int)]
        f.fmi2SetBoolean.argtypes = [P, u32p, S, ctypes.POINTER(ctypes.c_int)]
        f.fmi2GetReal.argtypes = [P, u32p, S, ctypes.POINTER(ctypes.c_double)]
        f.fmi2GetBoolean.argtypes = [P, u32p, S, ctypes.POINTER(ctypes.c_int)]
        for n in ("fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2GetReal", "fmi2GetBoolean",
                  "fmi2EnterInitializationMode",
                  "fmi2ExitInitializationMode", "fmi2SetupExperiment", "fmi2Terminate", "fmi2SetDebugLogging"):
            getattr(f, n).restype = I
        self.ptr = {n: ctypes.cast(getattr(f, n), ctypes.c_void_p).value
                    for n in ("fmi2DoStep", "fmi2GetReal", "fmi2SetReal", "fmi2GetBooleanStatus", "fmi2GetRealStatus")}


def _extract(fmu: Path, plat: str) -> Path:
    """What an instance needs of the FMU (modelDescription.xml, binaries/<plat>/, resources/) in a new temporary
    directory: a third of the time of extracting all 14 MB (three platforms' binaries, the sources)."""
    d = Path(tempfile.mkdtemp(prefix="shipfmu_fastrun_"))
    try:
        with zipfile.ZipFile(fmu) as z:
            for name in z.namelist():
                parts = Path(name).parts
                if not parts or name.startswith(("/", "\\")) or ".." in parts or ":" in parts[0]:
                    raise ValueError(f"{fmu}: member {name!r} would land outside the extraction directory")
                if name == "modelDescription.xml" or name.startswith((f"binaries/{plat}/", "resources/")):
                    z.extract(name, d)
    except BaseException:
        shutil.rmtree(d, ignore_errors=True)
        raise
    return d


def native_binary(fmu) -> Optional[_Binary]:
    """The native FMU at `fmu`, ready to instantiate, when it is the native FMU (modelIdentifier ShipNative)
    with a binary for this platform and the C loops build here; else None (use shipfmu.tools.drivers)."""
    from ..fmu.archive import NATIVE_IDENTIFIER, model_identifier
    path = Path(fmu).resolve()
    try:
        st = path.stat()
    except OSError:
        return None
    # a file rewritten in place changes its ctime (which no one can set) even when size and mtime are kept
    key = (str(path), st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)
    with _LOCK:
        if key in _BINARIES:
            return _BINARIES[key]
    b = None
    if model_identifier(path) == NATIVE_IDENTIFIER and loop_library() is not None:
        try:
            b = _Binary(path)
        except (OSError, AttributeError, ValueError, KeyError, zipfile.BadZipFile):
            b = None  # no binary for this platform (or not a readable FMU): fmpy's drivers say why
    with _LOCK:
        _BINARIES[key] = b  # also a None: not tried (and extracted) again for every run
    return b


class Instance:
    """One FMI 2 co-simulation instance of a _Binary, initialised with start values as fmpy.simulate_fmu sets
    them (those settable while instantiated first, then the others in initialisation mode, each in the model
    description's order; `stepper`: as drivers.Stepper does, all in initialisation mode in the order given,
    no stop time). Raises FMURefused as the drivers do. Use as a context manager."""

    def __init__(self, b: _Binary, start: Mapping[str, object], stop_time: Optional[float], name: str = "ship",
                 stepper: bool = False):
        from fmpy.fmi2 import (calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)
        self.b, self.log, self.t, self.stepper = b, FMULog(), 0.0, stepper
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(self.log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._cb = cb  # alive as long as the instance
        self.c = b.lib.fmi2Instantiate(name.encode(), 1, b.guid, b.resources, ctypes.byref(cb), 0, 1)
        if not self.c:
            raise FMURefused("the FMU refused fmi2Instantiate", self.log, 0.0, function="fmi2Instantiate",
                             status=ERROR)
        try:
            if b.categories:
                cats = (ctypes.c_char_p * len(b.categories))(*[c.encode() for c in b.categories])
                b.lib.fmi2SetDebugLogging(self.c, 1, len(b.categories), cats)
            self._call("fmi2SetupExperiment", 0, 0.0, 0.0, 0 if stop_time is None else 1,
                       0.0 if stop_time is None else float(stop_time))
            if stepper:
                self._call("fmi2EnterInitializationMode")
                for name_, value in start.items():
                    self._set(self.b.variables[name_], value)
                mark = self.log.mark()
                try:
                    self._call("fmi2ExitInitializationMode")
                except FMURefused as e:  # the Stepper's words
                    raise FMURefused("the FMU refused its start values", self.log, 0.0, function=e.function,
                                     status=e.status, since=mark) from None
            else:
                from fmpy.simulation import settable_in_initialization_mode, settable_in_instantiated
                left = dict(start)
                self._apply(left, settable_in_instantiated)
                self._call("fmi2EnterInitializationMode")
                self._apply(left, settable_in_initialization_mode)
                self._call("fmi2ExitInitializationMode")
        except BaseException:
            self.close(terminate=False)
            raise

    def _call(self, fn: str, *args) -> int:
        mark = self.log.mark()
        st = getattr(self.b.lib, fn)(self.c, *args)
        if st > WARNING:
            if fn == "fmi2ExitInitializationMode" and not self.stepper:  # simulate_fmu's words (fmi2Error here)
                what = f"the FMU refused its start values ({fn}, {_STATUS.get(st, st)})"
            else:
                what = f"the FMU refused {fn} ({_STATUS.get(st, st)})" + (f" at t = {self.t:g} s" if self.stepper else "")
            raise FMURefused(what, self.log, self.t, function=fn, status=st, since=mark)
        return st

    def _apply(self, left: dict, settable) -> None:
        for v in self.b.md.modelVariables:
            if v.name not in left or not settable(v):
                continue
            self._set(v, left.pop(v.name))

    def _set(self, v, value) -> None:
        """Set variable v (a model description's) with its FMI type, converted as fmpy converts."""
        vr = (ctypes.c_uint * 1)(v.valueReference)
        if v.type == "Real":
            self._call("fmi2SetReal", vr, 1, (ctypes.c_double * 1)(float(value)))
        elif v.type in ("Integer", "Enumeration"):
            self._call("fmi2SetInteger", vr, 1, (ctypes.c_int * 1)(int(value)))
        elif v.type == "Boolean":
            self._call("fmi2SetBoolean", vr, 1, (ctypes.c_int * 1)(1 if value else 0))
        else:
            raise ValueError(f"{v.name}: cannot set a {v.type}")

    def get_boolean(self, name: str) -> bool:
        vr = (ctypes.c_uint * 1)(value_reference(name))
        out = (ctypes.c_int * 1)()
        self._call("fmi2GetBoolean", vr, 1, out)
        return bool(out[0])

    def get(self, names: Sequence[str]) -> list:
        vr = (ctypes.c_uint * len(names))(*[value_reference(n) for n in names])
        out = (ctypes.c_double * len(names))()
        self._call("fmi2GetReal", vr, len(names), out)
        return list(out)

    def close(self, terminate: bool = True) -> None:
        if self.c:
            c, self.c = self.c, None
            if terminate:
                self.b.lib.fmi2Terminate(c)
            self.b.lib.fmi2FreeInstance(c)

    def __enter__(self) -> "Instance":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _vrs(names: Sequence[str]):
    return (ctypes.c_uint * len(names))(*[value_reference(n) for n in names])


def _refused(inst: Instance, res: _Result, stop_time: float):
    fn = _FUNCTIONS.get(res.function, "fmi2DoStep")
    if fn == "fmi2DoStep" and res.status == DISCARD:
        return FMURefused(f"the FMU refused a step (fmi2Discard) at t = {res.t_end:g} s of {stop_time:g} s",
                          inst.log, res.t_end)
    return FMURefused(f"the FMU refused {fn} ({_STATUS.get(res.status, res.status)})", inst.log, res.t_end,
                      function=fn, status=res.status)


# ------------------------------------------------------------------------------------------------ the runs

def turn(b: _Binary, rudder_deg: float = 35.0, stop_time: float = 1200.0, step: float = 0.1,
         output_interval: Optional[float] = None, outputs: Sequence[str] = TURN_OUTPUTS, **params) -> dict:
    """drivers.simulate_turn on the native FMU `b`, the same calls looped in C: the columns `outputs` (the
    turning metrics' by default), time, delta and fmu_warnings, equal to simulate_turn's to the last bit.
    Raises FMURefused (the same messages) when the FMU refuses the run."""
    check_span(stop_time, step)
    if output_interval is not None:
        check_span(stop_time, output_interval)
    interval = float(output_interval or step)
    sv = start_values(**params)
    sv["rudder"] = math.radians(rudder_deg)
    names = list(outputs)
    n_rows = int(stop_time / interval * (1.0 + 1e-9)) + 3
    out = np.empty((n_rows, len(names) + 1))
    res = _Result()
    p = b.ptr
    vrs = _vrs(names)
    data = out.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    with Instance(b, sv, stop_time) as inst:
        while _LOOP.shipfmu_record(p["fmi2DoStep"], p["fmi2GetReal"], p["fmi2GetBooleanStatus"],
                                   p["fmi2GetRealStatus"], inst.c, 0.0, float(stop_time), interval,
                                   int(b.variable_step), vrs, len(names), data, n_rows, BUDGET,
                                   ctypes.byref(res)) == PAUSED:
            pass  # Python's turn between the pieces: a pending KeyboardInterrupt is raised here
        if res.outcome == FULL:
            raise RuntimeError(f"fastrun.turn: {n_rows} rows were not enough")  # a bug here, not the FMU
        if res.outcome == REFUSED:
            raise _refused(inst, res, stop_time)
        t_end = float(out[res.rows - 1, 0])
        if t_end < stop_time - 1e-6 * max(1.0, stop_time) or inst.log.errors():
            raise FMURefused(f"the FMU refused a step (fmi2Discard) at t = {t_end:g} s of {stop_time:g} s",
                             inst.log, t_end)
        warnings = inst.log.warnings()
    rows = out[:res.rows]
    run = {"time": rows[:, 0].copy(), **{n: rows[:, i + 1].copy() for i, n in enumerate(names)}}
    if "rudder_angle" in run:
        run["delta"] = run["rudder_angle"]
    run["fmu_warnings"] = warnings
    return run


def zigzag(b: _Binary, A_deg: float = 20.0, stop_time: float = 600.0, step: float = 0.01, record_every: int = 10,
           first: int = 1, strides: bool = True, outputs: Sequence[str] = ZIGZAG_OUTPUTS, **params) -> tuple:
    """drivers.simulate_zigzag on the native FMU `b`, looped in C: (run, reversal times), the run holding
    `outputs` (at least psi, r and rudder_angle), time, delta and fmu_warnings. Without strides the values
    are simulate_zigzag's to the last bit; with them (up to STRIDE_MAX_S per doStep where steploop.c finds it
    safe) the reversals are the same steps and the metrics agree to 1e-7 (tests/test_fastrun.py). Strides are
    used only where their substeps of h_max stand for the steps (`_strides_exact_enough`: calm water, no
    free-surface correction, away from the shaft's and U_min's kinks); a stride that ends past the switching
    heading, or is refused, reruns the zigzag step by step."""
    check_span(stop_time, step)
    if not (isinstance(record_every, int) and record_every >= 1):
        raise ValueError(f"record_every = {record_every!r} must be an integer >= 1")
    A = math.radians(A_deg)
    names = list(dict.fromkeys([*outputs, "psi", "r", "rudder_angle"]))
    n = int(round(stop_time / step))
    m = max(1, int(STRIDE_MAX_S / step * (1.0 + 1e-9))) if strides else 1
    n_rows = n // record_every + 2
    max_rev = n + 1
    missed = False
    while True:
        out = np.empty((n_rows, len(names) + 1))
        rev = np.empty(max_rev)
        res = _Result()
        p = b.ptr
        vrs = _vrs(names)
        with Instance(b, start_values(**params), None, stepper=True) as inst:
            inst._set(b.variables["rudder"], first * A)  # after initialisation, as simulate_zigzag sets it
            use = m if m > 1 and _strides_exact_enough(inst, step) else 1
            rate, dmax = inst.get(["rudder_rate_max", "rudder_max"])
            while _LOOP.shipfmu_zigzag(p["fmi2DoStep"], p["fmi2GetReal"], p["fmi2SetReal"], inst.c, float(step), n,
                                       int(record_every), vrs, len(names), names.index("psi"), names.index("r"),
                                       names.index("rudder_angle"), value_reference("psi"), value_reference("rudder"),
                                       A, first * A, use, STRIDE_MARGIN, dmax, rate,
                                       out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), n_rows,
                                       rev.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), max_rev, BUDGET,
                                       ctypes.byref(res)) == PAUSED:
                pass  # Python's turn between the pieces: a pending KeyboardInterrupt is raised here
            if res.outcome == STRIDE_MISSED and use > 1:
                m = 1  # a stride passed the switching heading, or was refused: the whole run again, step by step
                missed = True
                continue
            if res.outcome == FULL:
                raise RuntimeError("fastrun.zigzag: the arrays were too small")  # a bug here, not the FMU
            if res.outcome == REFUSED:
                inst.t = res.t_end
                raise _refused_step(inst, res)
            warnings = inst.log.warnings()
        break
    rows = out[:res.rows]
    run = {"time": rows[:, 0].copy(), **{k: rows[:, i + 1].copy() for i, k in enumerate(names)}}
    run["delta"] = run["rudder_angle"]
    run["fmu_warnings"] = warnings
    run["strides"] = int(res.strides)
    run["stride_missed"] = missed
    return run, [float(x) for x in rev[:res.reversals]]


def _strides_exact_enough(inst: Instance, step: float) -> bool:
    """Whether a stride's RK4 substeps of h_max may stand for the run's steps of `step` to 1e-7: in calm water
    with the free-surface correction off (the wave loads are held over a substep and the correction is set per
    internal step: both first order in the substep, 1e-3 in a zigzag's metrics), unless h_max <= step (then the
    substeps are the steps); and away from the other kinks of the right-hand side: the shaft above its 0.3 rev/s
    switch and the speed above U_min (1.5x margins: a zigzag at a steady order moves both by a few percent)."""
    h_max, Hs, U_min, rpm, u, v = inst.get(["h_max", "wave_Hs", "U_min", "rpm", "u", "v"])
    smooth = h_max <= step or (Hs == 0.0 and not inst.get_boolean("free_surface"))
    return smooth and abs(rpm) > 1.5 * 18.0 and math.hypot(u, v) > 1.5 * U_min


def _refused_step(inst: Instance, res: _Result) -> FMURefused:
    """The Stepper's FMURefused for a refused call at the instance's time."""
    fn = _FUNCTIONS.get(res.function, "fmi2DoStep")
    return FMURefused(f"the FMU refused {fn} ({_STATUS.get(res.status, res.status)}) at t = {inst.t:g} s",
                      inst.log, inst.t, function=fn, status=res.status)
