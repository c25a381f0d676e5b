"""Benchmark: µs per doStep of the native FMU against the pythonfmu FMU, in the same run.

FMU2Slave.doStep loops (fmpy, ctypes) at 0.1 s and 0.01 s communication steps, without and with a
getReal of 7 outputs (x, y, psi, phi, u, v, r) after each step; runs interleaved, best of --repeat.
Then the plain C host (examples/c_host/host.c, no Python in the process) on the native FMU.

    python benchmarks/bench_native.py [--repeat 3]
"""
from __future__ import annotations

import argparse
import math
import platform
import subprocess
import tempfile
import time
import zipfile
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from shipfmu import native
from shipfmu.build import ensure_fmu
from shipfmu.variables import value_reference as vr

OUT7 = [vr(n) for n in ("x", "y", "psi", "phi", "u", "v", "r")]
ROOT = Path(__file__).resolve().parent.parent


def ensure_native(path="dist/ship-native.fmu") -> Path:
    path = Path(path)
    newest = max(p.stat().st_mtime for p in list(native.NATIVE_SRC.iterdir()) + [Path(native.__file__)])
    if not path.is_file() or path.stat().st_mtime < newest:
        native.build_native(path, platforms=["linux64"], log=lambda *a: None)
    return path.resolve()


class Loop:
    def __init__(self, fmu):
        d = extract(str(fmu))
        md = read_model_description(d)
        self.s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                           instanceName="bench")
        self.s.instantiate()
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        self.s.exitInitializationMode()
        self.s.setReal([vr("rudder")], [math.radians(35.0)])
        self.t = 0.0

    def run(self, H: float, n: int, get: bool) -> float:
        """µs per step of n steps of H."""
        step, getReal, t = self.s.doStep, self.s.getReal, self.t
        t0 = time.perf_counter()
        if get:
            for k in range(n):
                step(t + k * H, H)
                getReal(OUT7)
        else:
            for k in range(n):
                step(t + k * H, H)
        dt = time.perf_counter() - t0
        self.t = t + n * H
        return dt / n * 1e6

    def close(self):
        self.s.terminate()
        self.s.freeInstance()


def c_host(fmu: Path, stop: float = 20000.0, H: float = 0.1):
    """µs per doStep in the C host (two instances of stop/H steps, getReal every 10 s), process start included."""
    cc = native.system_cc()
    if cc is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "host"
        subprocess.run([cc, "-O2", "-o", str(exe), str(ROOT / "examples/c_host/host.c"), "-ldl"], check=True)
        unz = Path(tmp) / "fmu"
        with zipfile.ZipFile(fmu) as z:
            z.extractall(unz)
        guid = read_model_description(str(fmu)).guid
        cmd = ["env", "-i", str(exe), str(unz), guid, str(stop), str(H), str(vr("rudder")), "0.6109",
               *map(str, OUT7)]
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True)
            best = min(best, time.perf_counter() - t0)
    return best / (2 * stop / H) * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    py_fmu, nat_fmu = ensure_fmu("dist/ship.fmu"), ensure_native()
    print(f"CPython {platform.python_version()}, {platform.machine()}; FMU2Slave loops, best of {a.repeat}, "
          "interleaved (µs per doStep)")
    print(f"  {'':38s}{'pythonfmu':>12s}{'native':>10s}{'ratio':>9s}")
    loops = {"py": Loop(py_fmu), "nat": Loop(nat_fmu)}
    try:
        for H in (0.1, 0.01):
            for get in (False, True):
                best = {"py": math.inf, "nat": math.inf}
                for _ in range(a.repeat):
                    best["py"] = min(best["py"], loops["py"].run(H, 2000, get))
                    best["nat"] = min(best["nat"], loops["nat"].run(H, 20000, get))
                label = f"doStep {H:g} s" + (" + getReal(7 outputs)" if get else "")
                print(f"  {label:38s}{best['py']:12.2f}{best['nat']:10.2f}{best['py'] / best['nat']:8.1f}x")
    finally:
        for lp in loops.values():
            lp.close()
    us = c_host(nat_fmu)
    if us is not None:
        print(f"  C host (env -i, examples/c_host/host.c), 0.1 s doStep, getReal every 10 s: {us:.2f} µs per doStep "
              "(process start included)")


if __name__ == "__main__":
    main()
