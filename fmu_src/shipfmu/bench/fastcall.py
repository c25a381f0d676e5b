"""A ship's three FMI calls of every step (fmi2GetReal of the outputs it uses, fmi2SetReal of its orders,
fmi2DoStep) straight to the FMU's C functions through arrays built once.

fmpy's FMU2Slave.getReal builds two ctypes arrays and a list at each call and its `_call` wrapper looks
the function up by name: at a 0.1 s step of 1000 ships that wrapper costs more than the native FMU's
doStep (about 2 us). Here each call is one ctypes call on prebuilt arguments. A refused call
(fmi2Discard, fmi2Error, fmi2Fatal) raises the Stepper's FMURefused with the FMU's reason, as the
wrapper does (shipfmu.tools.drivers.Stepper._call).

The outputs read are those the ship's sentences, AIS reports and steering use (`needed`), all of them
when it records a CSV: the values are the same as the full read's, names as in the variable table.
"""
from __future__ import annotations

import ctypes

from ..fmu.variables import OUTPUTS, value_reference
from . import nmea

#: outputs every ship uses whatever its sentences: position (AIS, RMB's here(), the track controller),
#: heading and its rate (AIS, autopilot), the over-ground and through-water velocity (AIS, autopilot),
#: and the ones whose presence changes a fallback (sog, cog, U: nmea.over_ground, water_speed)
ALWAYS = ("x", "y", "psi", "phi", "r", "u", "v", "sog", "cog", "U")

_OK_OR_WARNING = 1  # fmi2Warning: what fmpy's wrapper lets pass


def needed(sentences, record: bool) -> tuple:
    """The outputs (table order) a ship with these sentence kinds reads each step (all when it records)."""
    if record:
        return tuple(OUTPUTS)
    want = set(ALWAYS)
    for kind in sentences:
        want.update(nmea._USES[kind])
    for alt in nmea._INSTEAD.values():
        want.update(alt)
    return tuple(n for n in OUTPUTS if n in want)


def _typed(dll, name: str):
    """The FMI 2.0 function `name` of the FMU's binary with its C signature (fmi2Functions.h)."""
    P, u32p, S, dp = ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t, ctypes.POINTER(ctypes.c_double)
    f = getattr(dll, name)
    f.argtypes = {"fmi2GetReal": [P, u32p, S, dp], "fmi2SetReal": [P, u32p, S, dp],
                  "fmi2DoStep": [P, ctypes.c_double, ctypes.c_double, ctypes.c_int]}[name]
    f.restype = ctypes.c_int
    return f


class Calls:
    """The step's FMI calls of one Stepper (shipfmu.tools.drivers) on prebuilt ctypes arguments."""

    def __init__(self, stepper, names: tuple, inputs: tuple = ("rudder", "rpm")):
        self.stepper = stepper
        slave = stepper.slave
        # the FMU's ctypes functions with their argtypes and restype: fmpy's table (fmpy >= 0.3.26), else the
        # binary's own symbols, typed here (fmpy 0.3.20-0.3.25: the newest on Python 3.9 is 0.3.21)
        fns = getattr(slave, "_functions", None)
        if fns:
            self._get, self._set, self._step = fns["fmi2GetReal"], fns["fmi2SetReal"], fns["fmi2DoStep"]
        else:
            self._get, self._set, self._step = (_typed(slave.dll, n) for n in ("fmi2GetReal", "fmi2SetReal",
                                                                                 "fmi2DoStep"))
        self.component = slave.component
        self.names = tuple(names)
        n = len(self.names)
        self.out_vrs = [value_reference(x) for x in self.names]
        self._out_vr = (ctypes.c_uint * n)(*self.out_vrs)
        self._out = (ctypes.c_double * n)()
        self._n_out = n
        self.in_vrs = [value_reference(x) for x in inputs]
        self._in_vr = (ctypes.c_uint * len(inputs))(*self.in_vrs)
        self._in = (ctypes.c_double * len(inputs))()
        self._n_in = len(inputs)
        self._last = None  # the values of the last fmi2SetReal that succeeded

    def _refused(self, function: str, status: int, mark: int, at: float):
        from ..tools.drivers import _STATUS, FMURefused
        return FMURefused(f"the FMU refused {function} ({_STATUS.get(status, status)}) at t = {at:g} s",
                          self.stepper.log, at, function=function, status=status, since=mark)

    def outputs(self) -> dict:
        """{name: value} of the outputs `names` now (one fmi2GetReal)."""
        mark = len(self.stepper.log.records)
        status = self._get(self.component, self._out_vr, self._n_out, self._out)
        if status > _OK_OR_WARNING:
            raise self._refused("fmi2GetReal", status, mark, self.stepper.t)
        return dict(zip(self.names, self._out))

    def set_inputs(self, *values: float) -> None:
        """fmi2SetReal of the inputs (rudder [rad], rpm [1/min]) in one call; none when they are what was set
        last (an FMU's inputs keep their values between steps: FMI 2.0.4 section 4.2.1)."""
        if values == self._last:
            return
        a = self._in
        for i, v in enumerate(values):
            a[i] = v
        self._last = None  # unknown until the call has succeeded
        mark = len(self.stepper.log.records)
        status = self._set(self.component, self._in_vr, self._n_in, a)
        if status > _OK_OR_WARNING:
            raise self._refused("fmi2SetReal", status, mark, self.stepper.t)
        self._last = values

    def step(self, t: float, h: float) -> None:
        """fmi2DoStep(t, h), the Stepper's time then t + h (what Stepper.step does)."""
        st = self.stepper
        mark = len(st.log.records)
        status = self._step(self.component, t, h, 1)
        if status > _OK_OR_WARNING:
            raise self._refused("fmi2DoStep", status, mark, t)
        st.t = t + h
