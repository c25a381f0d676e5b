"""Benchmark: sweep throughput in runs per CPU-second, against its baselines measured in the same run.

    python benchmarks/bench_sweep.py [--runs 100] [--zigzags 100] [--workers 2] [--scaling-runs 400]
                                     [--fmu dist/ship.fmu] [--native-fmu dist/ship-native.fmu] [--no-dask]
                                     [--scheduler tcp://head-node:8786]

1. Turning circles of 1200 s (35 deg, GM spread over the runs, 0.1 s communication step, the default metrics),
   serially with shipfmu.sweep.run_sweep (this process's CPU time, start-up of each run, the metrics and the
   table included), with the native FMU (shipfmu.tools.fastrun: its C loop) and the pythonfmu FMU; the
   baselines in the same run: the same trial through fmpy.simulate_fmu (drivers.simulate_turn, the driver the
   sweep used before: the FMU extracted per run), a plain fmpy loop (FMU2Slave.doStep + getReal of the 8 outputs
   the metrics read, the FMU extracted once), and the C host (examples/c_host/host.c: its step loop alone,
   instantiation and process start excluded: the floor).
2. Zigzags 20/20 of 600 s (0.01 s step): the same, with and without strides, against the step-by-step
   Python driver (drivers.simulate_zigzag); the metrics' largest relative difference to it.
3. Scaling on a real dask scheduler (`dask scheduler` and `dask worker` processes, one thread each, started
   here on loopback): 1 to --workers workers, runs per wall-second and each worker's runs per CPU-second
   (the worker process's own CPU time, dask's share included); --scheduler: also on that cluster.
Every ratio is against a figure of this run. The metrics of the fast runs are compared with the baselines'
(turning: to the bit; zigzag with strides: the largest relative difference is printed).
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from shipfmu.fmu import native
from shipfmu.fmu.ensure import script_fmu
from shipfmu.fmu.variables import value_reference as vr
from shipfmu.sweep import Spec, run_sweep
from shipfmu.tools import fastrun
from shipfmu.tools.metrics import TURNING_SUMMARY, ZIGZAG_SUMMARY

ROOT = Path(__file__).resolve().parent.parent
OUT8 = fastrun.TURN_OUTPUTS
QUIET = {"progress": False, "log": lambda s: None}


def load() -> str:
    return "load average %.2f %.2f %.2f" % os.getloadavg() if hasattr(os, "getloadavg") else "load n/a"


def spec(trial: str, n: int, fixed: dict) -> Spec:
    metrics = list(TURNING_SUMMARY if trial == "turning" else ZIGZAG_SUMMARY)
    return Spec.from_dict({"sweep": {"trial": trial, "name": f"bench_{trial}", "metrics": metrics},
                           "fixed": fixed, "grid": {"GM": {"start": 0.3, "stop": 3.0, "num": n}}})


TURN = {"rudder_deg": 35.0, "stop_time": 1200.0, "roll_model": "sohn_kim"}
ZIG = {"A_deg": 20.0, "stop_time": 600.0}


def serial(trial: str, n: int, fmu: Path, tmp: Path, fixed: dict, repeat: int = 1) -> tuple:
    """(runs per CPU-second of this process, per wall-second, the table's rows) of a serial sweep, the best of
    `repeat` after a warm-up sweep of 2 runs (the process's one-time set-up: the FMU extracted and bound, the
    loops loaded; a new process's start-up is measured apart, cli_serial)."""
    run_sweep(spec(trial, 2, fixed), fmu, tmp / "warm.csv", serial=True, fresh=True, parquet=False, **QUIET)
    out = tmp / f"{trial}-{fmu.stem}-{len(fixed)}.csv"
    best = (0.0, 0.0)
    for _ in range(repeat):
        c0, w0 = time.process_time(), time.perf_counter()
        res = run_sweep(spec(trial, n, fixed), fmu, out, serial=True, fresh=True, parquet=False, **QUIET)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        if res.n_failed:
            raise SystemExit(f"{res.n_failed} of {n} runs failed: see {out}")
        best = max(best, (n / cpu, n / wall))
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    return best[0], best[1], rows


def cli_serial(n: int, fmu: Path, tmp: Path) -> tuple:
    """(runs per CPU-second, per wall-second) of `shipfmu sweep SPEC --serial` as a user runs it: a new process,
    its imports, the FMU's extraction and the loop library's loading included."""
    import resource
    spec_file = tmp / "cli.toml"
    spec_file.write_text(
        '[sweep]\ntrial = "turning"\nname = "bench_cli"\n'
        f'[fixed]\nrudder_deg = 35.0\nstop_time = 1200.0\n[grid]\nGM = {{ start = 0.3, stop = 3.0, num = {n} }}\n')
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "shipfmu.cli", "sweep", str(spec_file), "--serial", "--fmu", str(fmu),
                    "-o", str(tmp / "cli.csv"), "--fresh", "--no-parquet"], check=True, capture_output=True)
    wall = time.perf_counter() - w0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return n / cpu, n / wall


def per_cpu(fn, n: int) -> float:
    c0 = time.process_time()
    for i in range(n):
        fn(i)
    return n / (time.process_time() - c0)


def gm(i: int, n: int) -> float:
    return float(np.linspace(0.3, 3.0, n)[i])


def fmpy_loop(fmu: Path, n: int, runs: int) -> float:
    """Runs per CPU-second of a plain FMU2Slave loop (doStep 0.1 s + getReal of the 8 outputs), extracted once."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    d = extract(str(fmu))
    md = read_model_description(d, validate=False)
    vrs = [vr(k) for k in OUT8]

    def one(i):
        s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="bench")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([vr("GM")], [gm(i, runs)])
        s.exitInitializationMode()
        s.setReal([vr("rudder")], [math.radians(35.0)])
        rows = [s.getReal(vrs)]
        for k in range(n):
            s.doStep(currentCommunicationPoint=k * 0.1, communicationStepSize=0.1)
            rows.append(s.getReal(vrs))
        s.terminate()
        s.freeInstance()
    return per_cpu(one, runs)


def c_host_turn_s(fmu: Path, tmp: Path) -> float:
    """The C host's step loop of a 1200 s turn (12 000 doSteps of 0.1 s + getReal of the 8 outputs) [s], best
    of 5; nan without a system cc."""
    cc = native.system_cc()
    if cc is None:
        return math.nan
    host = tmp / "host"
    if not host.exists():
        subprocess.run([cc, "-O2", "-o", str(host), str(ROOT / "examples/c_host/host.c"), "-ldl", "-lm"], check=True)
    from fmpy import extract, read_model_description
    d = extract(str(fmu))
    guid = read_model_description(d, validate=False).guid
    cmd = ["env", "-i", str(host), "-t", "1", d, guid, "1200", "0.1", str(vr("rudder")), repr(math.radians(35.0)),
           *[str(vr(k)) for k in OUT8]]
    best = math.inf
    for _ in range(5):
        out = subprocess.run(cmd, capture_output=True, text=True).stdout
        best = min([best] + [float(m) for m in re.findall(r"doStep[^:]*: ([\d.]+) s", out)])
    return best


def rel_diff(a: dict, b: dict, keys) -> float:
    worst = 0.0
    for k in keys:
        x, y = a.get(k), b.get(k)
        if isinstance(x, float) and isinstance(y, float) and math.isfinite(x) and x != 0.0:
            worst = max(worst, abs(y - x) / abs(x))
        elif x != y and not (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)):
            return math.inf
    return worst


# ------------------------------------------------------------------------------------------ dask scaling

@contextmanager
def dask_processes(n_workers: int, tmp: Path):
    """A `dask scheduler` and n `dask worker` processes (one thread each, no nanny) on loopback."""
    sf = tmp / f"scheduler-{n_workers}.json"
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--no-dashboard", "--scheduler-file", str(sf)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(600):
            if sf.exists() and sf.stat().st_size:
                break
            time.sleep(0.05)
        for _ in range(n_workers):
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file",
                                           str(sf), "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                           "--local-directory", str(tmp / "workers")],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        with Client(scheduler_file=str(sf)) as client:
            client.wait_for_workers(n_workers, timeout=120)
            yield client
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()


def _cpu_s() -> float:
    """This process's CPU time [s] (run in each worker by client.run)."""
    t = os.times()
    return t.user + t.system


def on_dask(client, trial: str, n: int, fmu: Path, tmp: Path, fixed: dict) -> tuple:
    """(runs per wall-second, [runs per CPU-second of each worker]) of a sweep on the client's workers (each
    worker's own CPU time, dask's share included, asked from the worker itself)."""
    k = len(client.scheduler_info()["workers"])
    # warm-up: each worker loads the FMU and the loop library once, as in any long sweep
    run_sweep(spec(trial, 2 * k, fixed), fmu, tmp / f"warm-{trial}-{k}.csv", client=client, fresh=True,
              parquet=False, **QUIET)
    pid_of = client.run(os.getpid)  # {worker address: its process id}
    cpu0 = client.run(_cpu_s)
    w0 = time.perf_counter()
    out = tmp / f"dask-{trial}-{k}.csv"
    res = run_sweep(spec(trial, n, fixed), fmu, out, client=client, fresh=True, parquet=False, **QUIET)
    wall = time.perf_counter() - w0
    cpu1 = client.run(_cpu_s)
    if res.n_failed:
        raise SystemExit(f"{res.n_failed} of {n} runs failed on dask: see {out}")
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    done: dict = {}
    for r in rows:
        done[r["worker"]] = done.get(r["worker"], 0) + 1
    per = []
    for a, pid in pid_of.items():
        runs = sum(v for w, v in done.items() if w.endswith(f":{pid}"))
        cpu = cpu1[a] - cpu0[a]
        if runs and cpu > 0:
            per.append(runs / cpu)
    return n / wall, per, rows


def _count(text: str) -> int:
    n = int(text)
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {n}")
    return n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=_count, default=100, help="turning circles of the native FMU's serial sweep")
    ap.add_argument("--zigzags", type=_count, default=100, help="zigzags of the native FMU's serial sweep")
    ap.add_argument("--baseline-runs", type=_count, default=5, help="runs of each slow baseline (fmpy, pythonfmu)")
    ap.add_argument("--workers", type=_count, default=2, help="dask workers to scale to (1, 2, ... this)")
    ap.add_argument("--scaling-runs", type=_count, default=400, help="turning circles of each dask sweep")
    ap.add_argument("--no-dask", action="store_true", help="skip the dask scaling")
    ap.add_argument("--scheduler", help="also measure on this dask cluster (e.g. tcp://head-node:8786), all its workers")
    ap.add_argument("--fmu", default="dist/ship.fmu")
    ap.add_argument("--native-fmu", default="dist/ship-native.fmu")
    a = ap.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # numpy's BLAS threads would spin on the other core
    py = script_fmu(ap.prog, a.fmu) if a.fmu == "dist/ship.fmu" else Path(a.fmu)
    nat = script_fmu(ap.prog, a.native_fmu) if a.native_fmu == "dist/ship-native.fmu" else Path(a.native_fmu)
    print(f"bench_sweep {time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC, {platform.python_implementation()} "
          f"{platform.python_version()} on {platform.machine()}, {os.cpu_count()} cores, {load()}")
    if fastrun.native_binary(nat) is None:
        print(f"  the C loops are not available here ({fastrun.loop_unavailable()}): the native FMU runs "
              "through fmpy")
    for f in (py, nat):
        if not Path(f).is_file():
            raise SystemExit(f"{ap.prog}: error: no FMU at {f}")
    if a.scaling_runs < 400 and not a.no_dask:
        print(f"  (--scaling-runs {a.scaling_runs}: a sweep of a few seconds, where the cluster's own overhead shows in "
              "the scaling; 400 or more for its figures)")
    nb = a.baseline_runs
    with tempfile.TemporaryDirectory(prefix="shipfmu_bench_sweep_") as tmpdir:
        tmp = Path(tmpdir)
        # 1. turning circles
        fast, fast_wall, rows = serial("turning", a.runs, nat, tmp, TURN, repeat=3)
        cli, cli_wall = cli_serial(a.runs, nat, tmp)
        host_s = c_host_turn_s(nat, tmp)
        simfmu = per_cpu(lambda i: _old_turn_metrics(nat, gm(i, nb)), nb)
        loop = fmpy_loop(nat, 12000, nb)
        pyfmu, _, _ = serial("turning", nb, py, tmp, TURN)
        # the metrics: the fast runs against simulate_turn's, to the bit
        ref = [_old_turn_metrics(nat, float(r["GM"])) for r in rows[:3]]
        same = all(float(r[k]) == v or (math.isnan(v) and r[k] in ("nan", "")) for r, m in zip(rows, ref)
                   for k, v in m.items() if k in r and isinstance(v, float))
        print(f"\n1200 s turning circles (35 deg, 0.1 s step), runs per CPU-second, {load()}:")
        print(f"  {'native FMU, shipfmu sweep --serial (C loop)':52s} {fast:8.1f}   x1.00   ({fast_wall:.1f} per wall-s, "
              f"{a.runs} runs, best of 3)")
        print(f"  {'the same, `shipfmu sweep --serial` in a new process':52s} {cli:8.1f}   x{cli / fast:.2f}   "
              f"({cli_wall:.1f} per wall-s, start-up included)")
        if math.isfinite(host_s):
            print(f"  {'C host step loop alone (best of 5, no metrics)':52s} {1 / host_s:8.1f}   "
                  f"x{(1 / host_s) / fast:.2f}")
        print(f"  {'native FMU, fmpy.simulate_fmu (the old sweep driver)':52s} {simfmu:8.1f}   x{simfmu / fast:.3f}")
        print(f"  {'native FMU, plain fmpy loop (doStep + getReal)':52s} {loop:8.1f}   x{loop / fast:.3f}")
        print(f"  {'pythonfmu FMU, shipfmu sweep --serial (fmpy)':52s} {pyfmu:8.2f}   x{pyfmu / fast:.4f}")
        print(f"  metrics of the first 3 runs equal to simulate_turn's to the bit: {'yes' if same else 'NO'}")
        # 2. zigzags
        zfast, zwall, zrows = serial("zigzag", a.zigzags, nat, tmp, ZIG, repeat=3)
        zstep, _, zsrows = serial("zigzag", min(a.zigzags, 20), nat, tmp, {**ZIG, "strides": False})
        zold = per_cpu(lambda i: _old_zigzag_metrics(nat, gm(i, nb)), nb)
        zpy, _, _ = serial("zigzag", max(2, nb // 2), py, tmp, ZIG)
        worst = 0.0
        for r in zrows[:5]:
            m = _old_zigzag_metrics(nat, float(r["GM"]))
            worst = max(worst, max(abs(float(r[k]) - v) / abs(v) for k, v in m.items()
                                   if k in r and isinstance(v, float) and v))
        print(f"\n600 s zigzags 20/20 (0.01 s step), runs per CPU-second, {load()}:")
        print(f"  {'native FMU, sweep --serial, strides (C loop)':52s} {zfast:8.1f}   x1.00   ({zwall:.1f} per wall-s, "
              "best of 3)")
        print(f"  {'native FMU, sweep --serial, strides = false':52s} {zstep:8.1f}   x{zstep / zfast:.3f}")
        print(f"  {'native FMU, drivers.simulate_zigzag (Python loop)':52s} {zold:8.1f}   x{zold / zfast:.3f}")
        print(f"  {'pythonfmu FMU, sweep --serial (Python loop)':52s} {zpy:8.2f}   x{zpy / zfast:.4f}")
        print(f"  metrics with strides against simulate_zigzag's: largest relative difference {worst:.2g}")
        # 3. dask
        if not a.no_dask:
            print(f"\ndask: `dask scheduler` + k `dask worker` processes (1 thread each), {a.scaling_runs} turning "
                  f"circles, native FMU, {load()}:")
            base = None
            for k in range(1, a.workers + 1):
                with dask_processes(k, tmp) as client:
                    rate, per_worker, _ = on_dask(client, "turning", a.scaling_runs, nat, tmp, TURN)
                    if k == a.workers:
                        zrate, zper, _ = on_dask(client, "zigzag", a.scaling_runs, nat, tmp, ZIG)
                base = base or rate
                print(f"  {k} worker{'s' if k > 1 else ' '}: {rate:7.1f} runs per wall-second  x{rate / base:.2f}   "
                      f"per worker: {', '.join(f'{x:.1f}' for x in per_worker)} runs per CPU-second   ({load()})")
            print(f"  zigzags, {a.workers} workers: {zrate:7.1f} runs per wall-second, per worker: "
                  f"{', '.join(f'{x:.1f}' for x in zper)} runs per CPU-second")
        if a.scheduler:
            from distributed import Client
            with Client(a.scheduler) as client:
                rate, per_worker, _ = on_dask(client, "turning", a.scaling_runs, nat, tmp, TURN)
            print(f"  {a.scheduler}: {rate:7.1f} runs per wall-second, per worker: "
                  f"{', '.join(f'{x:.1f}' for x in per_worker)} runs per CPU-second")
    if not same or worst > 1e-6:
        raise SystemExit(1)


def _old_turn(fmu: Path, GM: float):
    from shipfmu.tools.drivers import simulate_turn
    return simulate_turn(fmu, rudder_deg=35.0, stop_time=1200.0, step=0.1, GM=GM)


def _old_turn_metrics(fmu: Path, GM: float) -> dict:
    from shipfmu.tools.metrics import turning_metrics
    return turning_metrics(_old_turn(fmu, GM))


def _old_zigzag(fmu: Path, GM: float):
    from shipfmu.tools.drivers import simulate_zigzag
    return simulate_zigzag(fmu, A_deg=20.0, stop_time=600.0, GM=GM)


def _old_zigzag_metrics(fmu: Path, GM: float) -> dict:
    from shipfmu.tools.metrics import zigzag_metrics
    return zigzag_metrics(*_old_zigzag(fmu, GM), 20.0)


if __name__ == "__main__":
    main()
