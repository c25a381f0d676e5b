"""Benchmark: CVode (fmpy's bundled SUNDIALS, BDF, dense linear solver) on the native FMU's Model Exchange with the
exact Jacobian (fmi2GetDirectionalDerivative, one column per state) against CVode's own difference-quotient
Jacobian (one right-hand side per column), in the same run, interleaved, best of --repeat.

The manoeuvre: the 35 deg turning circle from steady 7.3 m/s with the wind on (12 m/s from 60 deg) and a 1 m/s
current, son_nomoto, --stop s. Printed: the steps, the Jacobian evaluations, the right-hand sides (the solver's
and the difference quotients', fmi2GetDerivatives calls), the wall times and their ratios, and the largest
difference of the final states between the two runs against the solver's tolerance.

    python benchmarks/bench_jacobian.py [--stop 600] [--rtol 1e-6] [--repeat 3] [--native-fmu dist/ship-native.fmu]
"""
from __future__ import annotations

import argparse
import ctypes
import math
import os
import platform
import time
from ctypes import POINTER, byref, c_double, c_int, c_long, c_void_p

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model

from fmpy.sundials import (CV_BDF, CV_NORMAL, CVode, CVodeCreate, CVodeFree, CVodeInit, CVodeSetLinearSolver,
                           CVodeSetMaxNumSteps, CVodeSVtolerances, CVRhsFn, N_VNew_Serial, NV_DATA_S, SUNContext,
                           SUNContext_Create, SUNDenseMatrix, SUNLinSol_Dense, SUN_COMM_NULL)
from fmpy.sundials.libraries import sundials_cvode, sundials_sunmatrixdense
from fmpy.sundials.sundials_nvector import N_Vector
from fmpy.sundials.sundials_types import realtype

N = 10
STATES = ("u", "v", "r", "x", "y", "psi", "p", "phi", "rudder_angle", "shaft_rpm")
CVLsJacFn = ctypes.CFUNCTYPE(c_int, realtype, N_Vector, N_Vector, c_void_p, c_void_p, N_Vector, N_Vector, N_Vector)
sundials_cvode.CVodeSetJacFn.argtypes = [c_void_p, CVLsJacFn]
sundials_sunmatrixdense.SUNDenseMatrix_Cols.argtypes = [c_void_p]
sundials_sunmatrixdense.SUNDenseMatrix_Cols.restype = POINTER(POINTER(c_double))
for _f in ("CVodeGetNumRhsEvals", "CVodeGetNumLinRhsEvals", "CVodeGetNumJacEvals", "CVodeGetNumSteps"):
    getattr(sundials_cvode, _f).argtypes = [c_void_p, POINTER(c_long)]


def _counter(mem, name):
    n = c_long(0)
    getattr(sundials_cvode, name)(mem, byref(n))
    return n.value


def run(fmu: str, exact: bool, stop: float = 600.0, rtol: float = 1e-6, unzipped: str | None = None) -> dict:
    """One CVode run of the turning circle; the solver's counters, the FMU's right-hand sides and the wall time."""
    d = unzipped or extract(fmu)
    md = read_model_description(d)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ders = [md.derivatives[i].variable.valueReference for i in range(N)]
    states = [vr[s] for s in STATES]
    m = FMU2Model(guid=md.guid, unzipDirectory=d, modelIdentifier=md.modelExchange.modelIdentifier,
                  instanceName="bench_jacobian")
    m.instantiate()
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.setInteger([vr["roll_model"]], [2])
    m.setReal([vr["rudder"], vr["wind_speed"], vr["wind_direction"], vr["current_speed"]],
              [math.radians(35.0), 12.0, math.radians(60.0), 1.0])
    m.exitInitializationMode()
    m.newDiscreteStates()
    m.enterContinuousTimeMode()
    calls = {"rhs": 0, "jac": 0}
    unknowns = (ctypes.c_uint * N)(*ders)

    def f(t, y, ydot, _):
        m.setTime(t)
        m.setContinuousStates(NV_DATA_S(y), N)
        m.getDerivatives(NV_DATA_S(ydot), N)
        calls["rhs"] += 1
        return 0

    def jac(t, y, fy, J, _, t1, t2, t3):
        m.setTime(t)
        m.setContinuousStates(NV_DATA_S(y), N)
        cols = sundials_sunmatrixdense.SUNDenseMatrix_Cols(J)
        one = (c_double * 1)(1.0)
        for j in range(N):
            known = (ctypes.c_uint * 1)(states[j])
            if m.fmi2GetDirectionalDerivative(m.component, unknowns, N, known, 1, one, cols[j]) != 0:
                return -1
        calls["jac"] += 1
        return 0

    ctx = SUNContext()
    SUNContext_Create(SUN_COMM_NULL, byref(ctx))
    x, atol = N_VNew_Serial(N, ctx), N_VNew_Serial(N, ctx)
    m.getContinuousStates(NV_DATA_S(x), N)
    m.getNominalsOfContinuousStates(NV_DATA_S(atol), N)
    np.ctypeslib.as_array(NV_DATA_S(atol), (N,))[:] *= rtol
    mem = CVodeCreate(CV_BDF, ctx)
    f_, jac_ = CVRhsFn(f), CVLsJacFn(jac)
    CVodeInit(mem, f_, 0.0, x)
    CVodeSVtolerances(mem, rtol, atol)
    A = SUNDenseMatrix(N, N, ctx)
    CVodeSetLinearSolver(mem, SUNLinSol_Dense(x, A, ctx), A)
    CVodeSetMaxNumSteps(mem, 100000)
    if exact:
        sundials_cvode.CVodeSetJacFn(mem, jac_)
    tret = realtype(0.0)
    t0 = time.perf_counter()
    for k in range(1, int(stop) + 1):  # output every second, as a host would
        if CVode(mem, float(k), x, byref(tret), CV_NORMAL) < 0:
            raise RuntimeError(f"CVode failed at t = {tret.value}")
        m.setContinuousStates(NV_DATA_S(x), N)
        m.completedIntegratorStep()
    wall = time.perf_counter() - t0
    out = dict(exact=exact, steps=_counter(mem, "CVodeGetNumSteps"), jac=_counter(mem, "CVodeGetNumJacEvals"),
               rhs_solver=_counter(mem, "CVodeGetNumRhsEvals"), rhs_dq=_counter(mem, "CVodeGetNumLinRhsEvals"),
               rhs_fmu=calls["rhs"], jac_fmu=calls["jac"], wall=wall,
               x=np.ctypeslib.as_array(NV_DATA_S(x), (N,)).copy(), nominal=np.ctypeslib.as_array(NV_DATA_S(atol), (N,)) / rtol)
    CVodeFree(byref(c_void_p(mem)))
    m.terminate()
    m.freeInstance()
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--native-fmu", default="dist/ship-native.fmu")
    ap.add_argument("--stop", type=float, default=600.0)
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    d = extract(a.native_fmu)
    best = {}
    for _ in range(a.repeat):
        for exact in (False, True):
            r = run(a.native_fmu, exact, a.stop, a.rtol, d)
            if exact not in best or r["wall"] < best[exact]["wall"]:
                best[exact] = r
    dq, ex = best[False], best[True]
    print(f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.machine()} {os.cpu_count()} cores, "
          f"load {os.getloadavg()[0]:.2f}; turning circle 35 deg, wind 12 m/s, current 1 m/s, {a.stop:g} s, "
          f"rtol {a.rtol:g}, best of {a.repeat}")
    print(f"{'Jacobian':<22}{'steps':>7}{'J evals':>9}{'rhs (solver)':>14}{'rhs (DQ)':>10}{'rhs total':>11}{'wall s':>9}")
    for name, r in (("difference quotients", dq), ("exact (directional)", ex)):
        print(f"{name:<22}{r['steps']:>7}{r['jac']:>9}{r['rhs_solver']:>14}{r['rhs_dq']:>10}{r['rhs_fmu']:>11}"
              f"{r['wall']:>9.3f}")
    print(f"ratio exact/DQ: right-hand sides {ex['rhs_fmu'] / dq['rhs_fmu']:.3f}, wall time {ex['wall'] / dq['wall']:.3f}")
    dev = np.max(np.abs(ex["x"] - dq["x"]) / (a.rtol * (np.abs(dq["x"]) + dq["nominal"])))
    print(f"final states: largest difference {dev:.2f} x (rtol |x| + atol)")


if __name__ == "__main__":
    main()
