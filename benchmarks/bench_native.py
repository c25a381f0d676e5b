"""Benchmark: the native FMU beside the pythonfmu FMU, measured in the same run, and both against the cost
of their own right-hand side.

  1. FMU2Slave.doStep loops (fmpy, ctypes) at 0.1 s and 0.01 s communication steps, without and with a
     getReal of the 7 outputs x, y, psi, phi, u, v, r after each step (µs per doStep; interleaved, best of
     --repeat);
  2. the 1200 s 35° turning circle through fmpy.simulate_fmu (shipfmu.tools.drivers.simulate_turn, 0.1 s step);
  3. the plain C host (examples/c_host/host.c, cc -O2, run under `env -i`; the pythonfmu FMU with
     LD_PRELOAD of libpython and PYTHONHOME, the native one with nothing), its step loop timed inside the
     process (`host -t K`), with a getReal of the 7 outputs after every step or none; and the native FMU in
     a JONSWAP sea of 200 components (`host -s`, wave_Hs 4 m), beside its calm doStep of the same run;
  4. the right-hand side alone: the C core (benchmarks/rhs_timing.c, compiled with the FMU's flags and
     sources) and the Python core (shipfmu.model.simulator.Simulator.rhs), per evaluation and per
     simulator advance; a 0.1 s step is two RK4 steps of 0.05 s = 8 evaluations, a 0.01 s step 4.

    python benchmarks/bench_native.py [--repeat 3] [--fmu dist/ship.fmu] [--native-fmu dist/ship-native.fmu]
    python benchmarks/bench_native.py --against OLD_NATIVE.fmu [--repeat 7]

With --against, only a side-by-side of two native FMUs (an older build kept before a change, and --native-fmu): the
C host (as 3.) and the core alone (as 4., rhs_timing compiled from each FMU's own sources/), old and new alternated
in one run, each figure the median and best of --repeat, their ratio, and whether both gave the same last rows to
the last bit (the host prints them).
"""
from __future__ import annotations

import argparse
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
import zipfile
from pathlib import Path
from typing import Optional

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from shipfmu.fmu import native
from shipfmu.fmu.ensure import script_fmu
from shipfmu.tools.drivers import simulate_turn
from shipfmu.fmu.variables import value_reference as vr

OUT7 = [vr(n) for n in ("x", "y", "psi", "phi", "u", "v", "r")]
ROOT = Path(__file__).resolve().parent.parent
RUDDER = math.radians(35.0)
#: right-hand-side evaluations per communication step (RK4: 4 per internal step of h_max = 0.05 s)
EVALS = {0.1: 8, 0.01: 4}


class Loop:
    def __init__(self, fmu):
        self.dir = extract(str(fmu))
        md = read_model_description(self.dir)
        self.s = FMU2Slave(guid=md.guid, unzipDirectory=self.dir, modelIdentifier=md.coSimulation.modelIdentifier,
                           instanceName="bench")
        self.s.instantiate()
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        self.s.exitInitializationMode()
        self.s.setReal([vr("rudder")], [RUDDER])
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
        from shipfmu.tools.drivers import release
        release(self.s)  # (resets pythonfmu's interpreter holder: no exit-time crash)


def turning(fmu) -> float:
    """Seconds for the 1200 s turning circle through fmpy.simulate_fmu (0.1 s step)."""
    t0 = time.perf_counter()
    simulate_turn(fmu, rudder_deg=35.0, stop_time=1200.0, step=0.1)
    return time.perf_counter() - t0


def c_programs(tmp: Path):
    """(host, rhs_timing) compiled with the system cc, or None when there is none."""
    cc = native.system_cc()
    if cc is None:
        return None
    host = tmp / "host"
    subprocess.run([cc, "-O2", "-o", str(host), str(ROOT / "examples/c_host/host.c"), "-ldl"], check=True)
    src = native._sources_dir(tmp / "core", native.C_CORE)  # the core without the FMI layer
    rhs = tmp / "rhs_timing"
    subprocess.run([cc, *[f for f in native.CFLAGS if f not in ("-fPIC", "-fvisibility=hidden")], "-I", str(src),
                    str(ROOT / "benchmarks/rhs_timing.c"), *[str(src / f) for f in native.C_CORE],
                    "-o", str(rhs), "-lm"], check=True)
    return host, rhs


def libpython_env() -> Optional[list]:
    """`env -i` plus what a C host needs for the pythonfmu FMU: LD_PRELOAD of libpython, PYTHONHOME."""
    lib = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
    if not (sysconfig.get_config_var("Py_ENABLE_SHARED") and lib.is_file()):
        return None
    return ["env", "-i", f"LD_PRELOAD={lib}", f"PYTHONHOME={sys.base_prefix}"]


#: the sea of the waves rows: a JONSWAP of 200 components (the default count), Hs 4 m, Tp 10 s (the defaults)
WAVES = {"wave_Hs": 4.0}


def c_host(host: Path, unz: Path, guid: str, H: float, every: int, repeat: int, steps: int = 200_000,
           env=("env", "-i"), starts: Optional[dict] = None) -> float:
    """µs per doStep of H in the C host, the step loop timed inside the process; best of both instances
    of `repeat` runs of `steps` steps; `starts` {name: value} Reals set in initialisation mode."""
    sets = [a for k, x in (starts or {}).items() for a in ("-s", f"{vr(k)}={x!r}")]
    cmd = [*env, str(host), *sets, "-t", str(every), str(unz), guid, repr(steps * H), repr(H), str(vr("rudder")),
           repr(RUDDER), *map(str, OUT7)]
    best = math.inf
    for _ in range(repeat):
        # (not checked: pythonfmu 0.7.0 may abort at exit in a C host, README "Known pythonfmu exit crash")
        out = subprocess.run(cmd, capture_output=True, text=True).stdout
        best = min([best] + [float(m) for m in re.findall(r"([\d.]+) us per doStep", out)])
    return best


def host_run(host: Path, unz: Path, guid: str, H: float, every: int, steps: int, starts=None):
    """(µs per doStep of the first instance, the host's output less its timing lines): one run of the C host."""
    sets = [a for k, x in (starts or {}).items() for a in ("-s", f"{vr(k)}={x!r}")]
    cmd = ["env", "-i", str(host), *sets, "-t", str(every), str(unz), guid, repr(steps * H), repr(H),
           str(vr("rudder")), repr(RUDDER), *map(str, OUT7)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return (float(re.findall(r"([\d.]+) us per doStep", out)[0]),
            [line for line in out.splitlines() if not line.startswith("# timed")])


def rhs_program(tmp: Path, sources: Path, name: str) -> Path:
    """benchmarks/rhs_timing.c compiled with the FMU's flags against the core in `sources` (an FMU's sources/)."""
    exe = tmp / name
    subprocess.run([native.system_cc(), *[f for f in native.CFLAGS if f not in ("-fPIC", "-fvisibility=hidden")],
                    "-I", str(sources), str(ROOT / "benchmarks/rhs_timing.c"), *[str(sources / f) for f in native.C_CORE],
                    "-o", str(exe), "-lm"], check=True)
    return exe


def callgrind_ir(host: Path, unz: Path, guid: str, fn: str, tmp: Path) -> int:
    """Instructions executed inside `fn` (inclusive) over a 1200 s turning circle of 0.1 s steps with a getReal of
    the 7 outputs after each, both instances of the host (valgrind --tool=callgrind --toggle-collect)."""
    out = tmp / f"callgrind.{fn}"
    r = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", f"--toggle-collect={fn}",
                        str(host), "-t", "1", str(unz), guid, "1200.0", "0.1", str(vr("rudder")), repr(RUDDER),
                        *map(str, OUT7)], capture_output=True, text=True, check=True)
    return int(re.search(r"Collected : (\d+)", r.stderr).group(1))


def side_by_side(old_fmu: Path, new_fmu: Path, repeat: int) -> None:
    """Two native FMUs alternated in one run: the C host's µs per doStep and the core's µs per evaluation."""
    import statistics
    if native.system_cc() is None:
        raise SystemExit("--against needs the system C compiler (the C host and rhs_timing)")
    load = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    print(f"side by side, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}: {platform.machine()}, "
          f"{os.cpu_count()} cores; uptime: {load}")
    print(f"  old {old_fmu}, new {new_fmu}; alternated, median (best) of {repeat}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        host = tmp / "host"
        subprocess.run([native.system_cc(), "-O2", "-o", str(host), str(ROOT / "examples/c_host/host.c"), "-ldl", "-lm"],
                       check=True)
        dirs, guids, rhs = {}, {}, {}
        for k, f in (("old", old_fmu), ("new", new_fmu)):
            dirs[k] = tmp / k
            with zipfile.ZipFile(f) as z:
                z.extractall(dirs[k])
            guids[k] = read_model_description(str(f)).guid
            rhs[k] = rhs_program(tmp, dirs[k] / "sources", f"rhs_{k}")
        cases = [("doStep 0.1 s + getReal(7 outputs)", 0.1, 1, None, 12000),
                 ("doStep 0.1 s", 0.1, 0, None, 12000),
                 ("doStep 0.01 s + getReal(7 outputs)", 0.01, 1, None, 60000),
                 ("in waves, 200 components, + getReal", 0.1, 1, WAVES, 3000)]
        print(f"  {'C host (host.c -t), µs per doStep':48s}{'old':>9s}{'new':>9s}{'new/old':>9s}  same bits")
        for label, H, every, starts, steps in cases:
            us = {"old": [], "new": []}
            rows = {}
            for _ in range(repeat):
                for k in ("old", "new"):
                    t, rows[k] = host_run(host, dirs[k], guids[k], H, every, steps, starts)
                    us[k].append(t)
            med = {k: statistics.median(v) for k, v in us.items()}
            print(f"  {label:48s}{med['old']:9.3f}{med['new']:9.3f}{med['new'] / med['old']:9.3f}  "
                  f"{'yes' if rows['old'] == rows['new'] else 'NO'}")
            print(f"  {'  best':48s}{min(us['old']):9.3f}{min(us['new']):9.3f}{min(us['new']) / min(us['old']):9.3f}")
            if (H, every, starts) == (0.1, 1, None):
                print(f"  {'  = 1200 s turning circles per CPU-second':48s}{1e6 / (12000 * med['old']):9.1f}"
                      f"{1e6 / (12000 * med['new']):9.1f}   (target >= 50)")
        if shutil.which("valgrind"):  # instructions: what the load does not move
            print(f"  {'instructions (valgrind callgrind), per call':48s}{'old':>9s}{'new':>9s}{'new/old':>9s}")
            ir = {}
            for k in ("old", "new"):
                for fn in ("fmi2DoStep", "fmi2GetReal"):
                    ir[k, fn] = callgrind_ir(host, dirs[k], guids[k], fn, tmp) / 24000  # 2 instances x 12000
            for fn in ("fmi2DoStep", "fmi2GetReal"):
                label = f"{fn} (0.1 s; of the 7 outputs)" if fn == "fmi2GetReal" else f"{fn} (0.1 s)"
                print(f"  {label:48s}{ir['old', fn]:9.0f}{ir['new', fn]:9.0f}{ir['new', fn] / ir['old', fn]:9.3f}")
            o, n = (ir[k, "fmi2DoStep"] + ir[k, "fmi2GetReal"] for k in ("old", "new"))
            print(f"  {'  doStep + getReal':48s}{o:9.0f}{n:9.0f}{n / o:9.3f}")
        core = {"old": [], "new": []}
        for _ in range(max(1, repeat // 2)):
            for k in ("old", "new"):
                core[k].append(c_rhs(rhs[k], 400000, 40000))
        print(f"  {'the core alone (rhs_timing), µs':48s}{'old':>9s}{'new':>9s}{'new/old':>9s}")
        for key, label in (("rhs", "one right-hand side"), (0.1, "advance(0.1)"), (0.01, "advance(0.01)"),
                           ("waves", "advance(0.1) + outputs, 200 wave components")):
            o = statistics.median(r[key] for r in core["old"])
            n = statistics.median(r[key] for r in core["new"])
            print(f"  {label:48s}{o:9.4f}{n:9.4f}{n / o:9.3f}")


def c_rhs(rhs: Path, n_rhs: int = 2000000, n_steps: int = 200000) -> dict:
    out = subprocess.run([str(rhs), str(n_rhs), str(n_steps)], check=True, capture_output=True, text=True).stdout
    vals = dict(line.rsplit(" ", 1) for line in out.splitlines())
    return {"rhs": float(vals["rhs"]), 0.1: float(vals["advance 0.1"]), 0.01: float(vals["advance 0.01"]),
            "waves": float(vals["waves200 0.1"]), "waves_no_fk": float(vals["waves200_calm_restoring 0.1"])}


def python_rhs(repeat: int) -> dict:
    """The Python core's µs per rhs evaluation and per advance(0.1), advance(0.01), in the same steady turn."""
    from shipfmu.model.simulator import Setup, Simulator
    s = Simulator(Setup(), rpm=70.0, rudder=RUDDER)
    for _ in range(3000):
        s.advance(0.1)
    best = {"rhs": math.inf, 0.1: math.inf, 0.01: math.inf}
    for _ in range(repeat):
        xs = list(s.state)
        n = 20000
        t0 = time.perf_counter()
        for _ in range(n):
            s.rhs(xs)
        best["rhs"] = min(best["rhs"], (time.perf_counter() - t0) / n * 1e6)
        for H in (0.1, 0.01):
            n = 2000
            t0 = time.perf_counter()
            for _ in range(n):
                s.advance(H)
            best[H] = min(best[H], (time.perf_counter() - t0) / n * 1e6)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--fmu", default="dist/ship.fmu")
    ap.add_argument("--native-fmu", default="dist/ship-native.fmu")
    ap.add_argument("--against", metavar="OLD_NATIVE_FMU", help="only the side-by-side of this native FMU and --native-fmu")
    a = ap.parse_args()
    if a.against:
        side_by_side(Path(a.against), script_fmu(ap.prog, a.native_fmu), a.repeat)
        return
    py_fmu, nat_fmu = script_fmu(ap.prog, a.fmu), script_fmu(ap.prog, a.native_fmu)
    if native.model_identifier(nat_fmu) != native.MODEL_IDENTIFIER:
        raise SystemExit(f"--native-fmu {a.native_fmu}: not the native FMU (modelIdentifier "
                         f"{native.model_identifier(nat_fmu)})")
    print(f"host: CPython {platform.python_version()} on {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f} at the start; best of {a.repeat}, pythonfmu and native interleaved")
    print(f"FMU2Slave loops (fmpy), µs per doStep{'':13s}{'pythonfmu':>10s}{'native':>10s}{'ratio':>9s}")
    loops = {"py": Loop(py_fmu), "nat": Loop(nat_fmu)}
    fmpy_us = {}
    try:
        for H in (0.1, 0.01):
            for get in (False, True):
                best = {"py": math.inf, "nat": math.inf}
                for _ in range(a.repeat):
                    best["py"] = min(best["py"], loops["py"].run(H, 2000, get))
                    best["nat"] = min(best["nat"], loops["nat"].run(H, 20000, get))
                fmpy_us[H, get] = best
                label = f"doStep {H:g} s" + (" + getReal(7 outputs)" if get else "")
                print(f"  {label:48s}{best['py']:10.2f}{best['nat']:10.2f}{best['py'] / best['nat']:8.1f}x")
    finally:
        for lp in loops.values():
            lp.close()
    turn = {"py": math.inf, "nat": math.inf}
    for _ in range(a.repeat):
        turn["py"] = min(turn["py"], turning(py_fmu))
        turn["nat"] = min(turn["nat"], turning(nat_fmu))
    print(f"  {'1200 s turning circle, fmpy.simulate_fmu [s]':48s}{turn['py']:10.3f}{turn['nat']:10.3f}"
          f"{turn['py'] / turn['nat']:8.1f}x")
    print(f"  {'  = µs per 0.1 s step':48s}{turn['py'] / 12000 * 1e6:10.2f}{turn['nat'] / 12000 * 1e6:10.2f}")
    pyr = python_rhs(a.repeat)
    with tempfile.TemporaryDirectory() as tmp:
        progs = c_programs(Path(tmp))
        if progs is None:
            print("C host and C right-hand side: skipped (no system C compiler)")
            cr = host_us = None
        else:
            host, rhs = progs
            dirs = {}
            for k, f in (("nat", nat_fmu), ("py", py_fmu)):
                dirs[k] = Path(tmp) / k
                with zipfile.ZipFile(f) as z:
                    z.extractall(dirs[k])
            guids = {"nat": read_model_description(str(nat_fmu)).guid, "py": read_model_description(str(py_fmu)).guid}
            pyenv = libpython_env()
            host_us = {}
            for H in (0.1, 0.01):
                for every in (0, 1):
                    host_us[H, every] = {
                        "nat": c_host(host, dirs["nat"], guids["nat"], H, every, a.repeat),
                        "py": c_host(host, dirs["py"], guids["py"], H, every, a.repeat, 20_000, pyenv)
                        if pyenv else math.nan}
            waves_us = c_host(host, dirs["nat"], guids["nat"], 0.1, 1, a.repeat, 50_000, starts=WAVES)
            cr = c_rhs(rhs)
    if host_us:
        print("C host (examples/c_host/host.c, cc -O2, env -i; pythonfmu: + LD_PRELOAD libpython, PYTHONHOME),")
        print("  the step loop timed in the process, µs per doStep")
        for H in (0.1, 0.01):
            for every in (0, 1):
                label = f"doStep {H:g} s" + (" + getReal(7 outputs)" if every else "")
                b = host_us[H, every]
                target = "   (target <= 1.5)" if (H, every) == (0.1, 1) else ""
                print(f"  {label:48s}{b['py']:10.2f}{b['nat']:10.2f}{b['py'] / b['nat']:8.1f}x{target}")
        calm = host_us[0.1, 1]["nat"]
        print(f"  {'in waves, 200 components (Hs 4 m, Tp 10 s)':48s}{'':10s}{waves_us:10.2f}{waves_us / calm:8.1f}x"
              f" the calm doStep   (target <= 10)")
    print(f"right-hand side alone (no FMI), µs{'':26s}{'Python':>10s}{'C':>10s}")
    c = cr or {"rhs": math.nan, 0.1: math.nan, 0.01: math.nan}
    print(f"  {'one evaluation':48s}{pyr['rhs']:10.3f}{c['rhs']:10.4f}{pyr['rhs'] / c['rhs']:8.1f}x")
    for H in (0.1, 0.01):
        print(f"  {f'{EVALS[H]} evaluations (a {H:g} s step)':48s}{EVALS[H] * pyr['rhs']:10.2f}"
              f"{EVALS[H] * c['rhs']:10.3f}")
        print(f"  {f'core advance({H:g}) (RK4, guards)':48s}{pyr[H]:10.2f}{c[H]:10.3f}{pyr[H] / c[H]:8.1f}x")
    print(f"  {'core advance(0.1) + outputs, 200 wave components':48s}{'':10s}{c.get('waves', math.nan):10.3f}"
          f"{c.get('waves', math.nan) / c[0.1]:8.1f}x calm")
    print(f"  {'  the same, wave_restoring 0 (no righting lever in waves)':48s}{'':10s}"
          f"{c.get('waves_no_fk', math.nan):10.3f}   with it: "
          f"{c.get('waves', math.nan) / c.get('waves_no_fk', math.nan):.2f}x")
    print(f"how far from the right-hand side: µs per doStep / ({EVALS[0.1]} or {EVALS[0.01]} evaluations)"
          f"{'':6s}{'pythonfmu':>10s}{'native':>10s}")
    for H in (0.1, 0.01):
        for get in (False, True):
            b = fmpy_us[H, get]
            label = f"FMU2Slave doStep {H:g} s" + (" + getReal" if get else "")
            print(f"  {label:48s}{b['py'] / (EVALS[H] * pyr['rhs']):9.1f}x{b['nat'] / (EVALS[H] * c['rhs']):9.1f}x")
    if host_us:
        for H in (0.1, 0.01):
            for every in (0, 1):
                label = f"C host doStep {H:g} s" + (" + getReal" if every else "")
                b = host_us[H, every]
                print(f"  {label:48s}{b['py'] / (EVALS[H] * pyr['rhs']):9.1f}x{b['nat'] / (EVALS[H] * c['rhs']):9.1f}x")
    print(f"  {'simulate_fmu, per 0.1 s step':48s}{turn['py'] / 12000 * 1e6 / (8 * pyr['rhs']):9.1f}x"
          f"{turn['nat'] / 12000 * 1e6 / (8 * c['rhs']):9.1f}x")


if __name__ == "__main__":
    main()
