"""Shared by the tests of the native FMU: building it once, and a small logging host for either FMU."""
from __future__ import annotations

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Model, FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)

from shipfmu import native
from shipfmu.variables import BY_NAME, OUTPUTS, value_reference as vr

REASON = native.have_compiler()
needs_compiler = pytest.mark.skipif(REASON is not None, reason=f"native FMU not buildable here: {REASON}")
_UNZIPPED: dict = {}


def build_once(tmp_path_factory, platforms=("linux64",)):
    return native.build_native(tmp_path_factory.mktemp("native") / "ship-native.fmu", platforms=list(platforms),
                               log=lambda *a: None)


def unzipped(fmu) -> str:
    return _UNZIPPED.get(str(fmu)) or _UNZIPPED.setdefault(str(fmu), extract(str(fmu)))


class Host:
    """One instance of either FMU (CS by default); `msgs` collects (status, message) of its logger."""

    def __init__(self, fmu, params=None, name="host", start=0.0, me=False, logging=True, init=True):
        self.msgs = []
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, st, cat, msg: self.msgs.append((st, msg.decode())))
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._cb = cb
        d = unzipped(fmu)
        md = read_model_description(d)
        kind = md.modelExchange if me else md.coSimulation
        cls = FMU2Model if me else FMU2Slave
        self.s = cls(guid=md.guid, unzipDirectory=d, modelIdentifier=kind.modelIdentifier, instanceName=name)
        self.s.instantiate(callbacks=cb, loggingOn=logging)
        self.t = start
        if init:
            self.initialize(params, start)

    def initialize(self, params=None, start=0.0):
        self.s.setupExperiment(startTime=start)
        self.s.enterInitializationMode()
        for k, v in (params or {}).items():
            self.set(k, v)
        self.s.exitInitializationMode()
        self.t = start

    def set(self, name, value):
        t = BY_NAME[name].type
        if t == "Boolean":
            self.s.setBoolean([vr(name)], [bool(value)])
        elif t in ("Integer", "Enumeration"):
            self.s.setInteger([vr(name)], [int(value)])
        else:
            self.s.setReal([vr(name)], [float(value)])

    def out(self):
        return dict(zip(OUTPUTS, self.s.getReal([vr(n) for n in OUTPUTS])))

    def step(self, h):
        self.s.doStep(self.t, h)
        self.t += h

    def errors(self):
        return [m for st, m in self.msgs if st >= 2]

    def close(self):
        self.s.terminate()
        self.s.freeInstance()
