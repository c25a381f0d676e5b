"""Parameter sweeps and Monte-Carlo runs of the FMU, serially or on dask.distributed.

    shipfmu sweep SPEC.toml [--scheduler tcp://host:8786] [-o table.csv] [--trials-from my_trials.py]

A spec (shipfmu.sweep.spec) names a trial (shipfmu.sweep.trials), the parameters (fixed, a grid,
random draws) and the metrics to keep; shipfmu.sweep.runner runs one task per parameter set and
writes one tidy table. Importing this package is cheap: dask, numpy and fmpy load when a sweep runs
(shipfmu's CLI imports it on every command).
"""
from __future__ import annotations

import importlib

#: the LocalCluster's dashboard: this machine only (dask's own default, ":8787", is every
#: interface, and the dashboard has no authentication); `shipfmu sweep --dashboard` changes it
DASHBOARD = "127.0.0.1:8787"

#: public names -> submodule, loaded on first use
_API = {
    "Spec": "spec", "SpecError": "spec", "load_spec": "spec", "Run": "spec",
    "run_sweep": "runner", "plan": "runner", "execute": "runner", "FmuRef": "runner", "SweepResult": "runner",
    "SweepInterrupted": "runner", "DEFAULT_MAX_RUNS": "spec", "OutputBusy": "table",
    "Trial": "trials", "TrialError": "trials", "get_trial": "trials", "register_trial": "trials",
    "available_trials": "trials", "load_trials_file": "trials",
    "read_table": "table", "connect": "_dask",
}


def __getattr__(name):
    if name in _API:
        return getattr(importlib.import_module(f"{__name__}.{_API[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def register(subparsers) -> None:
    """Add the `sweep` sub-command to shipfmu's CLI (its parser sets func(args) -> int)."""
    from . import command
    p = subparsers.add_parser("sweep", help="run a parameter sweep or Monte-Carlo sample of a trial "
                                            "(serially or on dask.distributed) into one table")
    command.add_arguments(p)
    p.set_defaults(func=command.main)


__all__ = sorted(_API) + ["DASHBOARD", "register"]
