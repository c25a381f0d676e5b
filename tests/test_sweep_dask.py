"""Sweeps on dask.distributed LocalClusters (2 worker processes, 1 thread each): the same table
as a serial run, failed runs and a dying worker recorded, the FMU carried to the workers."""
from __future__ import annotations

import csv
import json
import os
import re
import sys
import textwrap

import pytest

pytest.importorskip("distributed")

import dask  # noqa: E402
from shipfmu.sweep import Spec, load_trials_file, read_table, run_sweep  # noqa: E402
from shipfmu.sweep._dask import connect  # noqa: E402

QUIET = {"progress": False, "log": lambda s: None}


def rows_without_timing(path) -> list:
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k not in ("wall_time_s", "worker")} for r in csv.DictReader(f)]


def test_local_cluster_gives_the_serial_table(fmu, tmp_path, monkeypatch):
    # what pythonfmu leaves behind after an FMU ran in this process: a resources/ directory with
    # the FMU's trimmed copy of shipfmu in front of sys.path, which spawned workers inherit
    shadow = tmp_path / "resources"
    (shadow / "shipfmu").mkdir(parents=True)
    (shadow / "shipfmu" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(shadow))
    spec = Spec.from_dict({
        "sweep": {"trial": "turning", "samples": 2, "seed": 11,
                  "metrics": ["tactical_diameter_180_m", "advance_90_m", "max_outward_heel_deg"]},
        "fixed": {"stop_time": 300.0, "step": 0.5},
        "grid": {"roll_model": ["sohn_kim", "son_nomoto", 7], "h_max": [0.05, 0.6]},
        "random": {"GM": {"dist": "uniform", "low": 0.3, "high": 1.0}},
    })
    serial = run_sweep(spec, fmu, tmp_path / "serial.csv", serial=True, **QUIET)
    # run_sweep's own LocalCluster, as `shipfmu sweep` makes it (dashboard off for the tests)
    dist = run_sweep(spec, fmu, tmp_path / "cluster.csv", n_workers=2, cluster_kwargs={"dashboard_address": None},
                     **QUIET)
    assert (dist.n_runs, dist.n_ok, dist.n_failed) == (serial.n_runs, serial.n_ok, serial.n_failed) == (12, 4, 8)
    assert "LocalCluster, 2 worker processes x 1 thread" in dist.where
    assert str(shadow) in sys.path  # put back once the cluster is closed
    assert rows_without_timing(dist.csv) == rows_without_timing(serial.csv)
    rows = read_table(dist.csv)
    workers = {r["worker"] for r in rows}
    assert f":{os.getpid()}" not in " ".join(workers)  # every run ran in a worker process
    assert all(r["wall_time_s"] > 0 for r in rows)
    assert [r["sample"] for r in rows] == [0, 1] * 6
    failed = [r for r in rows if r["status"] == "failed"]
    assert all(r["roll_model"] == 7 or r["h_max"] == 0.6 for r in failed)
    assert all(("roll_model = 7" in r["error"]) == (r["roll_model"] == 7) for r in failed)
    if dist.parquet is not None:
        import pyarrow.parquet as pq
        assert pq.read_table(dist.parquet).column("run_id").to_pylist() == [r["run_id"] for r in rows]


CRASH = '''
"""A trial that kills its worker process when asked to, else runs a short turning circle."""
import os
from shipfmu.sweep import register_trial
from shipfmu.sweep.trials import turning

@register_trial("die_or_turn", metrics=["u_steady_m_s", "fmu_path"])
def die_or_turn(fmu_path, params):
    if params["die"]:
        os._exit(3)
    m = turning(fmu_path, {"stop_time": 20.0, "rudder_deg": params["rudder_deg"]})
    return {"u_steady_m_s": m["u_steady_m_s"], "fmu_path": fmu_path}
'''


def test_dying_worker_is_recorded_and_the_fmu_reaches_new_workers(fmu, tmp_path):
    mod = tmp_path / "sweep_crash_trials.py"
    mod.write_text(textwrap.dedent(CRASH))
    load_trials_file(mod)  # as --trials-from does; run_sweep sends the file's text to the workers
    spec = Spec.from_dict({"sweep": {"trial": "die_or_turn", "metrics": ["u_steady_m_s", "fmu_path"]},
                           "grid": {"rudder_deg": [10.0, 20.0, 30.0], "die": [False, True]}})
    # a task whose worker dies fails at once; one task per worker, so only the guilty one is blamed
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0}):
        with connect(n_workers=2, dashboard_address=None) as (client, _):
            res = run_sweep(spec, fmu, tmp_path / "crash.csv", client=client, **QUIET)
            assert client.status == "running"  # the caller's client is left open
    rows = read_table(res.csv)
    assert [r["status"] for r in rows] == ["ok", "failed"] * 3
    for r in rows:
        if r["die"]:
            assert "KilledWorker" in r["error"] and r["u_steady_m_s"] is None
        else:
            assert r["u_steady_m_s"] > 5.0
            # the FMU was written into the worker's own directory from the bytes sent, not read from ours
            assert r["fmu_path"] != str(fmu) and "shipfmu-fmu" in r["fmu_path"]
    assert not os.path.exists(rows[0]["fmu_path"])  # gone with the closed workers' directories


LISTENERS = '''
"""Reports, from a worker, every listening socket of the sweep's processes (client and workers)."""
import os
import psutil
from shipfmu.sweep import register_trial

@register_trial("listeners", metrics=["addresses"])
def listeners(fmu_path, params):
    client = psutil.Process(os.getppid())  # LocalCluster workers are spawned by the client's nannies
    found = []
    for p in [client, *client.children(recursive=True)]:
        conns = p.net_connections("inet") if hasattr(p, "net_connections") else p.connections("inet")
        found += [f"{c.laddr.ip} {c.laddr.port}" for c in conns if c.status == psutil.CONN_LISTEN]
    return {"addresses": sorted(found)}
'''


def test_local_cluster_and_its_dashboard_listen_on_loopback_only(fmu, tmp_path, capsys):
    pytest.importorskip("psutil")
    from shipfmu.cli import main
    trials = tmp_path / "listeners.py"
    trials.write_text(LISTENERS)
    spec = tmp_path / "l.toml"
    spec.write_text('[sweep]\ntrial = "listeners"\n[fixed]\nx = 1\n')
    out = tmp_path / "l.csv"
    rc = main(["sweep", str(spec), "--trials-from", str(trials), "--workers", "1", "--fmu", str(fmu), "-o", str(out),
               "--no-progress", "--no-parquet"])
    text = capsys.readouterr().out
    assert rc == 0, text
    dashboard = re.search(r"dashboard http://127\.0\.0\.1:(\d+)/status", text)
    assert dashboard, text
    addresses = json.loads(read_table(out)[0]["addresses"])
    assert f"127.0.0.1 {dashboard.group(1)}" in addresses  # the dashboard is on, on loopback
    assert [a for a in addresses if not a.startswith(("127.0.0.1 ", "::1 "))] == [], addresses
    assert len(addresses) >= 3  # scheduler, dashboard, worker (all of them seen)
