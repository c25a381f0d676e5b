"""Run a sweep: serially in this process, or as one dask task per run on any dask.distributed
cluster (a LocalCluster by default), writing the table as rows arrive and skipping rows that an
earlier, interrupted or smaller, sweep already computed.

Everything a spec can get wrong is refused by `plan` before the first run (trial, parameter
names and value types, metric names, the number of runs, the output file). Ctrl-C stops the
sweep: the rows done stay in the table, the run in progress writes no row, and run_sweep raises
SweepInterrupted (a KeyboardInterrupt); rerunning the same command resumes.
"""
from __future__ import annotations

import _thread
import difflib
import hashlib
import os
import signal
import socket
import sys
import threading
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence

from . import DASHBOARD
from .spec import DEFAULT_MAX_RUNS, Run, Spec, SpecError
from .table import TableLock, TableWriter, check_lock, check_output, check_parquet_twin, columns, read_rows, to_python
from .trials import get_trial

# One run at a time per process: pythonfmu FMUs run in the host's Python interpreter, and a
# worker started with several threads must not interleave two of them.
_RUN_LOCK = threading.Lock()


@dataclass(frozen=True)
class FmuRef:
    """How a task finds the FMU file: the copy a dask worker plugin wrote (cluster runs), else `path`."""

    path: str
    sha256: str
    plugin: Optional[str] = None

    def local_path(self) -> str:
        if self.plugin:
            from ._dask import plugin_path
            p = plugin_path(self.plugin)
            if p:
                return p
        return self.path


def execute(trial_name: str, fmu: FmuRef, params: Mapping[str, Any], metrics: Sequence[str]) -> dict:
    """One run, in the calling process (a dask task or the serial loop): the trial's metrics kept,
    status 'ok' or 'failed' with the error, wall time [s] and the worker host:pid. Never raises."""
    row: dict = {}
    wall = None
    try:
        trial = get_trial(trial_name)
        if trial.name in ("turning", "zigzag", "straight"):
            from .trials import prepare
            prepare(fmu.local_path())  # the once-per-process set-up, not in this run's wall time
        with _RUN_LOCK, warnings.catch_warnings():
            # numpy's empty-window warnings would flood worker logs; the NaN in the table says it
            warnings.simplefilter("ignore", RuntimeWarning)
            t0 = time.perf_counter()
            try:
                result = trial.func(fmu.local_path(), dict(params))
            finally:
                wall = time.perf_counter() - t0
        row.update({m: to_python(result.get(m)) for m in metrics})
        row.update(status="ok", error="")
    except Exception as e:  # a failed run is data, not the end of the sweep
        row.update(status="failed", error=_error_text(e))
    row["wall_time_s"] = None if wall is None else round(wall, 6)
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row


def execute_many(trial_name: str, fmu: FmuRef, params: Sequence[Mapping[str, Any]], metrics: Sequence[str]) -> list:
    """`execute` for each of `params` in turn (one dask task for several short runs); never raises."""
    return [execute(trial_name, fmu, p, metrics) for p in params]


def chunk_size(n_runs: int, n_workers: int, native: bool) -> int:
    """Runs per dask task: 1 for the pythonfmu FMU (a run is a second or more: the scheduler's 1-3 ms per task
    are nothing, and a Ctrl-C or a lost worker loses one run); for the native FMU's 20-40 ms runs, up to 8
    (a task of 0.2-0.3 s: the scheduler's share about 1 %, and a Ctrl-C loses what the running tasks had
    done), at least 4 tasks per worker so that the workers end together."""
    if not native:
        return 1
    return max(1, min(8, -(-n_runs // (4 * max(1, n_workers)))))


def _error_text(e: BaseException) -> str:
    text = f"{type(e).__name__}: {e}".replace("\r", " ").replace("\n", " ")
    return text if len(text) <= 1000 else text[:997] + "..."


@dataclass
class SweepResult:
    """What run_sweep did: output paths, counts and timings [s]."""

    csv: Path
    parquet: Optional[Path]
    n_runs: int
    n_reused: int
    n_ran: int
    n_ok: int
    n_failed: int
    elapsed_s: float  # first task submitted to last result (cluster start-up excluded)
    startup_s: float  # connecting to or starting the cluster (0 for serial runs)
    where: str

    @property
    def runs_per_second(self) -> float:
        return self.n_ran / self.elapsed_s if self.elapsed_s > 0 else float("nan")


@dataclass
class Plan:
    """The runs of a spec against an existing table: what is reused and what is still to run."""

    spec: Spec
    metrics: list
    columns: list
    runs: list
    done: dict  # run_id -> row (text) reused from the table
    todo: list


def _show(v: Any) -> str:
    return {True: "true", False: "false"}.get(v, repr(v)) if isinstance(v, bool) else repr(v)


def _check_values(spec: Spec, trial) -> list:
    """Messages for parameter values of the wrong type or range (`GM = true`), checked on the
    spec's values (grid, fixed, choices); continuous draws are numbers."""
    if trial.check_value is None:
        return []
    problems = []
    for name, where, values in spec.value_sources():
        if values is None:  # uniform, normal, ...: floats
            msg = trial.check_value(name, 1.0)
            if msg:
                problems.append(f"random.{name} ({spec.random[name]['dist']} draws numbers): {msg}")
            continue
        for v in values:
            msg = trial.check_value(name, v)
            if msg:
                problems.append(f"{where}.{name} = {_show(v)}: {msg}")
    return problems


def plan(spec: Spec, output, fresh: bool = False, retry_failed: bool = False,
         max_runs: int = DEFAULT_MAX_RUNS) -> Plan:
    """Resolve the trial and metrics, list the runs and match them with rows already in `output`.

    Raises SpecError, before anything runs, for: an unknown trial (names are looked up in the
    registry, never imported), no metrics or an unknown metric, an unknown parameter name, a
    value of the wrong type or range, more than `max_runs` runs, an output that is not a sweep
    table, and a table of another sweep (other columns, or runs this spec does not have).
    """
    try:
        trial = get_trial(spec.trial)
    except KeyError as e:
        raise SpecError(str(e.args[0])) from None
    metrics = list(spec.metrics or trial.default_metrics)
    if not metrics:
        raise SpecError(f"trial {spec.trial!r} has no default metrics: list them in [sweep] metrics")
    known = trial.known_metrics(spec)
    unknown = [m for m in metrics if m not in known]
    if unknown:
        hints = [f"{m!r} (did you mean {close[0]!r}?)" if close else repr(m)
                 for m in unknown for close in [difflib.get_close_matches(m, known, n=1)]]
        raise SpecError(f"trial {spec.trial!r} has no metric {', '.join(hints)}; its metrics: {', '.join(sorted(known))}")
    if trial.check_names:
        problems = trial.check_names(spec.parameter_names)
        if problems:
            raise SpecError(f"trial {spec.trial!r}: " + "; ".join(problems))
    problems = _check_values(spec, trial)
    if problems:
        more = f" (and {len(problems) - 5} more)" if len(problems) > 5 else ""
        raise SpecError(f"trial {spec.trial!r}: " + "; ".join(problems[:5]) + more)
    if spec.n_runs > max_runs:
        raise SpecError(f"the sweep has {spec.n_runs} runs, more than the limit of {max_runs}; "
                        "make it smaller or raise the limit (shipfmu sweep --max-runs N)")
    runs = spec.runs()
    if trial.check_run:
        bad = [(r, m) for r in runs for m in [trial.check_run(r.params)] if m]
        if bad:
            raise SpecError(f"trial {spec.trial!r}: run {bad[0][0].index}: {bad[0][1]}"
                            + (f" (and {len(bad) - 1} more runs)" if len(bad) > 1 else ""))
    cols = columns(spec.parameter_names, metrics, sampled=bool(spec.random))
    done: dict = {}
    output = Path(output)
    check_output(output)
    if output.is_file() and not fresh:
        rows, header, dropped = read_rows(output)
        if rows and header != cols:
            raise SpecError(f"{output} is the table of another sweep (columns {header}); "
                            "choose another output or pass --fresh to overwrite it")
        index = {r.run_id: r.index for r in runs}
        stray = [k for k in rows if k not in index]
        if stray:
            raise SpecError(f"{output} holds {len(stray)} run(s) that this spec does not have (another "
                            "spec or seed?); choose another output or pass --fresh to overwrite it")
        for rid, row in rows.items():
            if retry_failed and row["status"] == "failed":
                continue
            done[rid] = {**row, "run": str(index[rid])}  # the spec may list its axes in a new order
    todo = [r for r in runs if r.run_id not in done]
    return Plan(spec, metrics, cols, runs, done, todo)


def runs(n: int) -> str:
    """`n` run(s), in words: "1 run", "20 runs"."""
    return f"{n} run" if n == 1 else f"{n} runs"


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C ended the sweep; the table keeps the rows done (`n_rows` of `n_runs`) at `csv`."""

    def __init__(self, csv: Path, n_rows: int, n_runs: int):
        super().__init__(f"interrupted: {n_rows} of {runs(n_runs)} in {csv}")
        self.csv, self.n_rows, self.n_runs = csv, n_rows, n_runs


def _inside_fmu(frame) -> bool:
    """Whether the main thread is executing the FMU's own Python code (a pythonfmu slave runs
    in the host's interpreter, called from C inside an FMI call) or a callback from it (the
    FMU's logger). A KeyboardInterrupt raised there would become an FMI error status, i.e. a
    spurious failed run (and pythonfmu frees the slave on it), instead of stopping the sweep."""
    inner = None
    while frame is not None:
        g = frame.f_globals
        if "Fmi2Slave" in g:  # pythonfmu's slave class, or a slave module built on it
            return True
        mod = g.get("__name__") or ""
        if mod.startswith("fmpy") and inner is not None and not inner.startswith("fmpy"):
            return True  # fmpy called back into Python: the FMU's logger or its code
        inner, frame = mod, frame.f_back
    return False


class _CtrlC:
    """SIGINT in the serial loop: KeyboardInterrupt at once when the main thread is outside the
    FMU's code, else as soon as the FMU returns (re-checked every 10 ms by a helper thread that
    re-delivers the interrupt). `requested` tells the loop not to record the run it interrupted."""

    def __init__(self):
        self.requested = False
        self._done = threading.Event()
        self._poller: Optional[threading.Thread] = None

    def handler(self, signum, frame):
        if self._done.is_set():
            return
        self.requested = True
        if not _inside_fmu(frame):
            self._done.set()
            raise KeyboardInterrupt
        if self._poller is None:
            self._poller = threading.Thread(target=self._poll, name="shipfmu-sweep-ctrl-c", daemon=True)
            self._poller.start()

    def _poll(self):
        while not self._done.wait(0.01):
            _thread.interrupt_main()  # runs handler() again in the main thread

    def close(self):
        self._done.set()
        if self._poller is not None:
            self._poller.join()


@contextmanager
def _ctrl_c():
    """The _CtrlC handler for SIGINT while the block runs (main thread only; elsewhere a dummy)."""
    guard = _CtrlC()
    if threading.current_thread() is not threading.main_thread():
        yield guard
        return
    old = signal.signal(signal.SIGINT, guard.handler)
    try:
        yield guard
    finally:
        guard.close()
        signal.signal(signal.SIGINT, old)


def _progress(total: int, initial: int, enabled: bool):
    try:
        from tqdm.auto import tqdm
    except ImportError:
        tqdm = None
    if tqdm is not None:
        # disable=None: a bar on a terminal, silence in logs and CI
        return tqdm(total=total, initial=initial, unit="run", desc="sweep", disable=None if enabled else True,
                    file=sys.stderr, smoothing=0.1)
    return _PlainProgress(total, initial, enabled)


class _PlainProgress:
    """Without tqdm: a line at every 10 % of the runs."""

    def __init__(self, total, initial, enabled):
        self.total, self.n, self.enabled, self._shown = total, initial, enabled, -1

    def update(self, k=1):
        self.n += k
        tenth = 10 * self.n // max(self.total, 1)
        if self.enabled and tenth != self._shown:
            self._shown = tenth
            print(f"sweep: {self.n}/{self.total} runs", file=sys.stderr)

    def close(self):
        pass


def _row(run: Run, result: Mapping[str, Any]) -> dict:
    return {"run": run.index, "run_id": run.run_id, "sample": run.sample, **run.params, **result}


def run_sweep(spec: Spec, fmu, output, *, serial: bool = False, client=None, scheduler: Optional[str] = None,
              scheduler_file: Optional[str] = None, n_workers: Optional[int] = None, fresh: bool = False,
              retry_failed: bool = False, progress: bool = True, parquet: Optional[bool] = None,
              cluster_kwargs: Optional[dict] = None, max_runs: int = DEFAULT_MAX_RUNS,
              log: Callable[[str], None] = print) -> SweepResult:
    """Run `spec`'s runs not yet in `output` (CSV) with the FMU file `fmu`; return a SweepResult.

    serial: in this process, no dask. Otherwise on `client` (an open dask Client, left open),
    or the scheduler at `scheduler` / `scheduler_file`, or a new LocalCluster of `n_workers`
    single-threaded processes (default: one per core; dashboard on 127.0.0.1:8787, see
    _dask.connect). The FMU's bytes go to every worker once (a worker plugin); each run
    instantiates the FMU in its worker. fresh: ignore the existing table; retry_failed: rerun its
    failed rows. parquet: None = also write .parquet if pyarrow is installed. A failed run is a
    row with status 'failed' and its error; it never stops the sweep.

    Raises SpecError before running anything (see `plan`; also OutputBusy while another sweep
    writes `output`), and SweepInterrupted on Ctrl-C, after the rows done are on disk.
    """
    fmu = Path(fmu).resolve()
    if not fmu.is_file():
        raise SpecError(f"no FMU at {fmu} (build one with `shipfmu build`)")
    output = Path(output)
    if parquet is None:
        try:
            import pyarrow  # noqa: F401
            parquet = True
        except ImportError:
            parquet = False
    # a refused spec or output leaves no trace (not even the lock file or its directory): every file the
    # sweep writes (table, Parquet twin, lock) is checked first; the table is then read again under the
    # lock, where no other sweep can be changing it
    inputs = [(fmu, "the FMU")]
    check_output(output, inputs)
    plan(spec, output, fresh=fresh, retry_failed=retry_failed, max_runs=max_runs)
    if parquet:
        check_parquet_twin(output.with_suffix(".parquet"), inputs)
    lock = TableLock(output.resolve())  # resolved: two names of one file (a hard link's dir) share the lock
    check_lock(lock.path)
    with lock:
        p = plan(spec, output, fresh=fresh, retry_failed=retry_failed, max_runs=max_runs)
        if parquet:
            check_parquet_twin(output.with_suffix(".parquet"), inputs)
        data = fmu.read_bytes()
        return _run(p, fmu, data, output, serial=serial, client=client, scheduler=scheduler,
                    scheduler_file=scheduler_file, n_workers=n_workers, progress=progress, parquet=parquet,
                    cluster_kwargs=cluster_kwargs, log=log)


def _run(p: Plan, fmu: Path, data: bytes, output: Path, *, serial, client, scheduler, scheduler_file, n_workers,
         progress, parquet, cluster_kwargs, log) -> SweepResult:
    spec = p.spec
    sha = hashlib.sha256(data).hexdigest()
    writer = TableWriter(output, p.columns, keep=p.done.values())
    bar = None
    startup = 0.0
    where = "serial (this process)"
    t_start = time.perf_counter()
    try:
        if not p.todo:
            where = "nothing to run"
        elif serial:
            ref = FmuRef(str(fmu), sha)
            bar = _progress(len(p.runs), len(p.done), progress)
            t_start = time.perf_counter()
            with _ctrl_c() as ctrl_c:
                for run in p.todo:
                    result = execute(spec.trial, ref, run.params, p.metrics)
                    if ctrl_c.requested:  # the run Ctrl-C interrupted: no row, it reruns next time
                        raise KeyboardInterrupt
                    writer.add(_row(run, result))
                    bar.update(1)
        else:
            from contextlib import nullcontext
            from . import _dask
            ctx = nullcontext((client, "the given dask client")) if client is not None else _dask.connect(
                scheduler, scheduler_file, n_workers, **(cluster_kwargs or {}))
            t0 = time.perf_counter()
            with ctx as (cl, where):
                ref = FmuRef(str(fmu), sha, _dask.register_fmu(cl, data, sha, fmu.name))
                trial = get_trial(spec.trial)
                if trial.source is not None:  # a --trials-from file's trial: the workers load the file too
                    _dask.register_trials(cl, *trial.source)
                startup = time.perf_counter() - t0
                local = client is None and getattr(cl, "cluster", None) is not None
                link = None if local and (cluster_kwargs or {}).get("dashboard_address", DASHBOARD) is None \
                    else dashboard_link(cl)
                log(f"sweep {spec.name}: {len(p.todo)} of {runs(len(p.runs))} to do on {where}"
                    + (f", dashboard {link}" if link else ""))
                bar = _progress(len(p.runs), len(p.done), progress)  # after the log line, which it would overwrite
                t_start = time.perf_counter()
                _run_on_cluster(cl, p, ref, writer, bar)
        elapsed = time.perf_counter() - t_start
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()
            bar = None
        if writer.opened:  # the rows done, in run order; the Parquet twin waits for a whole sweep
            writer.finish(parquet=False)
        raise SweepInterrupted(output, len(writer.rows), len(p.runs)) from None
    finally:
        if bar is not None:
            bar.close()
        writer.close()  # rows so far are on disk: a rerun resumes from them
    pq = writer.finish(parquet)
    rows = writer.rows.values()
    n_ok = sum(r["status"] == "ok" for r in rows)
    n_failed = sum(r["status"] == "failed" for r in rows)
    for m in p.metrics:
        if n_ok and not any(r["status"] == "ok" and r.get(m, "") != "" for r in rows):
            log(f"warning: metric {m!r} is empty in every successful run (the trial too short to reach it?)")
    res = SweepResult(output, pq, len(p.runs), len(p.done), len(p.todo), n_ok, n_failed, elapsed, startup, where)
    rate = f", {res.runs_per_second:.2f} runs/s" if res.n_ran else ""
    log(f"sweep {spec.name}: {runs(res.n_runs)}, {res.n_ok} ok, {res.n_failed} failed; {res.n_reused} reused, "
        f"{res.n_ran} run in {elapsed:.1f} s{rate} ({where})")
    log(f"table: {res.csv}" + (f" and {res.parquet}" if res.parquet else ""))
    return res


def dashboard_link(client) -> Optional[str]:
    """The scheduler's dashboard link when its HTTP server runs, else None. (A LocalCluster started with
    `--dashboard none` runs the HTTP server with its health and metrics routes but no dashboard, and
    Client.dashboard_link still names it: _run does not ask then.)"""
    try:
        if not client.scheduler_info().get("services", {}).get("dashboard"):
            return None
        return getattr(client, "dashboard_link", None) or None
    except Exception:
        return None


def _run_on_cluster(client, p: Plan, ref: FmuRef, writer: TableWriter, bar) -> None:
    from distributed import as_completed
    if not p.todo:
        return
    n = len(p.todo)
    # one map, one graph: the scheduler sees all runs at once and queues them (a task reaches a
    # worker when a thread is free), so a dying worker takes only its running task with it. A task is
    # one run, or a few short runs of the native FMU (chunk_size). The key names the run(s) in the
    # dashboard; the run_id makes it unique within the sweep.
    from ..fmu.archive import is_native
    try:
        n_workers = max(1, sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values()))
    except Exception:  # a scheduler that does not say: count one
        n_workers = 1
    size = chunk_size(n, n_workers, is_native(ref.path))
    chunks = [p.todo[i:i + size] for i in range(0, n, size)]
    keys = [f"shipfmu-run-{c[0].index}-{c[0].run_id}" if len(c) == 1 else
            f"shipfmu-runs-{c[0].index}-{c[-1].index}-{c[0].run_id}" for c in chunks]
    futures = client.map(execute_many, [p.spec.trial] * len(chunks), [ref] * len(chunks),
                         [[run.params for run in c] for c in chunks], [p.metrics] * len(chunks), key=keys)
    by_key = dict(zip(keys, chunks))
    pending = as_completed(futures)
    after: dict = {}  # key of a run resubmitted alone -> the runs of its dead chunk still to resubmit

    def alone(runs_left: list) -> None:
        run, rest = runs_left[0], runs_left[1:]
        k = f"shipfmu-run-{run.index}-{run.run_id}"
        by_key[k], after[k] = [run], rest
        f = client.submit(execute_many, p.spec.trial, ref, [run.params], p.metrics, key=k)
        futures.append(f)
        pending.add(f)
    try:
        for fut in pending:
            chunk = by_key[fut.key]
            try:
                results = fut.result()
            except Exception as e:  # the task itself died (e.g. its worker was killed)
                if len(chunk) > 1:
                    # its runs again, one task each and one after the other: only the run that kills its worker
                    # fails, none of its chunk is a bystander of that death
                    alone(chunk)
                    fut.release()
                    continue
                results = [{"status": "failed", "error": _error_text(e), "wall_time_s": None, "worker": ""}]
            for run, result in zip(chunk, results):
                writer.add(_row(run, result))
            bar.update(len(chunk))
            if after.get(fut.key):
                alone(after.pop(fut.key))
            fut.release()
    finally:
        client.cancel([f for f in futures if not f.done()])

