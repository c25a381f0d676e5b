"""`shipfmu sweep SPEC`: the command-line front of shipfmu.sweep.runner."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

#: exit codes of `shipfmu sweep`
EXIT_OK, EXIT_FAILED_RUNS, EXIT_REFUSED, EXIT_INTERRUPTED = 0, 1, 2, 130

EPILOG = """\
exit status: 0 every run ok; 1 the table has failed runs (see its error column); 2 nothing ran:
the spec, an option, the output file or the FMU was refused (or another sweep is writing the
table); 130 interrupted by Ctrl-C (the rows done are kept: rerun the same command to resume).
A spec names a registered trial only (turning, zigzag, a shipfmu.trials trial); your own
trials come from a Python file given with --trials-from, never from the spec."""


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {n}")
    return n


def _dashboard(text: str):
    """'none' (no dashboard), or [HOST]:PORT with PORT 0-65535 (0: any free port)."""
    if text.lower() in ("none", "off", ""):
        return None
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or not 0 <= int(port) <= 65535 or any(c.isspace() for c in host):
        raise argparse.ArgumentTypeError(f"expected [HOST]:PORT (PORT 0-65535, e.g. 127.0.0.1:8787 or :8787) or "
                                         f"'none', got {text!r}")
    return text


def add_arguments(p: argparse.ArgumentParser) -> None:
    from .spec import DEFAULT_MAX_RUNS
    from . import DASHBOARD
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = EPILOG
    p.add_argument("spec", help="sweep specification (TOML; format in shipfmu/sweep/spec.py and the README)")
    p.add_argument("-o", "--output", help="table (CSV; a .parquet twin is written when pyarrow is installed); "
                                          "default out/sweeps/<spec name>.csv. Only a sweep table is ever replaced")
    p.add_argument("--fmu", help="FMU file to run (default: dist/ship.fmu, built or rebuilt when stale)")
    p.add_argument("--trials-from", metavar="FILE", action="append", default=[],
                   help="Python file whose @shipfmu.sweep.register_trial(name, metrics=[...]) functions the "
                        "spec may name (it is run; give only files you trust). Repeatable")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="dask scheduler to run on, e.g. tcp://head-node:8786 (default: a LocalCluster here; "
                            "DASK_SCHEDULER_ADDRESS is honoured too)")
    where.add_argument("--scheduler-file", metavar="FILE", help="dask scheduler file (dask-mpi, dask-jobqueue, ...)")
    where.add_argument("--serial", action="store_true", help="run in this process, without dask")
    p.add_argument("--workers", type=_positive_int, help="LocalCluster worker processes (default: one per core)")
    p.add_argument("--dashboard", metavar="ADDRESS", type=_dashboard, default=DASHBOARD,
                   help=f"LocalCluster dashboard address (default {DASHBOARD}, this machine only; "
                        "':8787' for every interface, 'none' for no dashboard)")
    p.add_argument("--seed", type=int, help="override the spec's seed (random draws)")
    p.add_argument("--max-runs", type=_positive_int, default=DEFAULT_MAX_RUNS,
                   help=f"refuse a spec of more runs than this (default {DEFAULT_MAX_RUNS})")
    p.add_argument("--fresh", action="store_true", help="recompute everything, overwriting the sweep table")
    p.add_argument("--retry-failed", action="store_true", help="rerun the runs the table records as failed")
    p.add_argument("--no-parquet", action="store_true", help="write the CSV only")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--dry-run", action="store_true", help="check the spec, print the plan (runs, reused, to do) "
                                                          "and stop")


def _say(text: str) -> None:
    print(f"shipfmu sweep: {text}", file=sys.stderr)


def main(args: argparse.Namespace) -> int:
    from .runner import SweepInterrupted, plan, run_sweep, runs
    from .spec import SpecError, load_spec
    from .trials import load_trials_file
    try:
        for f in args.trials_from:
            load_trials_file(f)
        spec = load_spec(args.spec, max_runs=args.max_runs)
        if args.seed is not None:
            if args.seed < 0:
                raise SpecError(f"--seed must be >= 0, got {args.seed}")
            spec.seed = args.seed
        output = Path(args.output or Path("out") / "sweeps" / f"{spec.name}.csv")
        if args.dry_run:
            p = plan(spec, output, fresh=args.fresh, retry_failed=args.retry_failed, max_runs=args.max_runs)
            print(f"sweep {spec.name}: trial {spec.trial}, {runs(len(p.runs))} ({len(p.done)} already in {output}, "
                  f"{len(p.todo)} to do); metrics: {', '.join(p.metrics)}")
            for r in p.todo[:10]:
                print(f"  run {r.index:5d}  " + ", ".join(f"{k}={v!r}" for k, v in r.params.items()))
            if len(p.todo) > 10:
                print(f"  ... {len(p.todo) - 10} more")
            return EXIT_OK
        if args.fmu:
            from ..fmu.archive import FMUPathError, our_fmu
            fmu = Path(args.fmu)  # the user's FMU, run as it is: one of ours, or nothing runs
            try:
                if not fmu.is_file():
                    raise FMUPathError(f"{fmu}: {'not a file' if fmu.exists() else 'no such file'}")
                our_fmu(fmu)
            except FMUPathError as e:
                _say(f"--fmu {e}")
                return EXIT_REFUSED
        else:
            from ..fmu.ensure import ensure_fmu
            fmu = ensure_fmu("dist/ship.fmu")
        res = run_sweep(spec, fmu, output, serial=args.serial, scheduler=args.scheduler,
                        scheduler_file=args.scheduler_file, n_workers=args.workers, fresh=args.fresh,
                        retry_failed=args.retry_failed, progress=not args.no_progress,
                        parquet=False if args.no_parquet else None, max_runs=args.max_runs,
                        cluster_kwargs={"dashboard_address": args.dashboard})
    except SpecError as e:
        _say(str(e))
        return EXIT_REFUSED
    except SweepInterrupted as e:
        _say(f"interrupted: {e.n_rows} of {runs(e.n_runs)} are in {e.csv}; the same command resumes")
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        _say("interrupted before any run")
        return EXIT_INTERRUPTED
    except OSError as e:  # the output directory or the FMU file: one line, not a traceback
        _say(f"{e.filename}: {e.strerror or e}" if e.filename else str(e))
        return EXIT_REFUSED
    if res.n_failed:
        _say(f"{res.n_failed} of {runs(res.n_runs)} failed (their error column says why)")
        return EXIT_FAILED_RUNS
    return EXIT_OK
