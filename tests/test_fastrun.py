"""shipfmu.tools.fastrun: the trial drivers' C loops on the native FMU give the fmpy drivers' values.

The turning-circle loop makes fmpy.simulate_fmu's calls (drivers.simulate_turn): every recorded value equal to the
bit, also with wind, current, waves, another roll model, an output interval and a stop time off the grid; its
refusals are the drivers' (the same messages). The zigzag loop without strides is drivers.simulate_zigzag to the
bit; with strides it takes the same reversal steps and its metrics agree within 1e-6 relative (the issue's bound;
measured 2e-8), and a stride that would pass the switching heading makes it rerun step by step.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from native_helpers import REASON, build_once
from shipfmu.tools import fastrun
from shipfmu.tools.drivers import FMURefused, simulate_turn, simulate_zigzag
from shipfmu.tools.metrics import TURNING_SUMMARY, turning_metrics, zigzag_metrics

pytestmark = pytest.mark.skipif(REASON is not None, reason=f"native FMU not buildable here: {REASON}")


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    return build_once(tmp_path_factory)


@pytest.fixture(scope="module")
def binary(native):
    b = fastrun.native_binary(native)
    if b is None:
        pytest.skip(f"the C loops cannot be built here: {fastrun.loop_unavailable()}")
    return b


def _same(ref: dict, fast: dict) -> None:
    for k, v in fast.items():
        if k in ("fmu_warnings", "strides", "stride_missed"):
            continue
        assert np.array_equal(ref[k], v), k
    assert fast["fmu_warnings"] == ref["fmu_warnings"]


CASES = {
    "default": dict(stop_time=300.0),
    "son_nomoto_GM1": dict(stop_time=300.0, roll_model="son_nomoto", GM=1.0, rudder_deg=-20.0),
    "frozen_roll": dict(stop_time=200.0, roll_model="frozen_roll"),
    "wind_current": dict(stop_time=300.0, wind_speed=15.0, wind_direction=1.0, current_speed=1.0,
                         current_direction=0.5, rudder_deg=10.0),
    "waves": dict(stop_time=120.0, wave_Hs=3.0, wave_Tp=9.0, wave_direction=0.7, rudder_deg=0.0),
    "free_surface_cross_curves": dict(stop_time=200.0, free_surface=True, restoring="cross_curves", GM=0.5),
    "interval_off_grid": dict(stop_time=123.45, step=0.1, output_interval=0.7),
}


@pytest.mark.parametrize("case", list(CASES))
def test_turn_equals_simulate_turn_to_the_bit(native, binary, case):
    kw = dict(CASES[case])
    outputs = fastrun.TURN_OUTPUTS + (("wave_elevation", "heave", "X_drift", "U", "sog", "X_wind")
                                      if case in ("waves", "wind_current") else ())
    ref = simulate_turn(native, **kw)
    fast = fastrun.turn(binary, outputs=outputs, **kw)
    assert len(fast["time"]) == len(ref["time"]) > 100
    _same(ref, fast)


def test_turn_metrics_of_the_1200_s_circle_are_the_same(native, binary):
    assert turning_metrics(fastrun.turn(binary, GM=0.5)) == turning_metrics(simulate_turn(native, GM=0.5))


def test_refused_start_value_is_the_drivers_refusal(native, binary):
    with pytest.raises(FMURefused) as ref:
        simulate_turn(native, stop_time=10.0, GM=-1.0)
    with pytest.raises(FMURefused) as fast:
        fastrun.turn(binary, stop_time=10.0, GM=-1.0)
    assert str(fast.value) == str(ref.value) and "GM" in str(fast.value)
    assert fast.value.function == ref.value.function


def test_refused_step_ends_where_the_drivers_end(native, binary):
    """A heel moment that capsizes the ship: the step is refused (fmi2Discard, terminated) at the same time."""
    kw = dict(stop_time=200.0, K_ext=2e9, rudder_deg=0.0)
    with pytest.raises(FMURefused) as ref:
        simulate_turn(native, **kw)
    with pytest.raises(FMURefused) as fast:
        fastrun.turn(binary, **kw)
    assert str(fast.value) == str(ref.value)
    assert fast.value.time == ref.value.time < 200.0
    assert "capsizes" in str(fast.value)


def test_many_instances_in_turn_leave_nothing_behind(binary):
    """The binary is loaded once; each run instantiates and frees its own instance: runs repeat to the bit."""
    a = fastrun.turn(binary, stop_time=50.0, GM=0.7)
    for _ in range(20):
        fastrun.turn(binary, stop_time=50.0, GM=2.0)
    b = fastrun.turn(binary, stop_time=50.0, GM=0.7)
    _same(a, b)


def test_pythonfmu_fmu_is_not_taken(fmu):
    assert fastrun.native_binary(fmu) is None  # it keeps fmpy's drivers and its results


ZIGZAGS = {"20/20": dict(A_deg=20.0), "10/10 port first GM 1": dict(A_deg=10.0, first=-1, GM=1.0),
           "son_nomoto 15/15": dict(A_deg=15.0, roll_model="son_nomoto", stop_time=400.0),
           "slow rudder, record every 5": dict(A_deg=20.0, rudder_rate_max=math.radians(2.32), record_every=5,
                                              stop_time=400.0)}


@pytest.mark.parametrize("case", list(ZIGZAGS))
def test_zigzag_without_strides_equals_simulate_zigzag_to_the_bit(native, binary, case):
    kw = ZIGZAGS[case]
    ref, rev_ref = simulate_zigzag(native, **kw)
    fast, rev = fastrun.zigzag(binary, strides=False, **kw)
    assert rev == rev_ref and len(rev) >= 3
    _same(ref, fast)
    assert fast["strides"] == 0


@pytest.mark.parametrize("case", list(ZIGZAGS))
def test_zigzag_with_strides_reverses_at_the_same_steps_metrics_within_1e6(native, binary, case):
    kw = ZIGZAGS[case]
    A = kw["A_deg"]
    ref, rev_ref = simulate_zigzag(native, **kw)
    fast, rev = fastrun.zigzag(binary, strides=True, **kw)
    assert rev == rev_ref
    assert fast["strides"] > 0.8 * len(fast["time"])  # strides taken almost everywhere: the test can fail
    np.testing.assert_array_equal(fast["time"], ref["time"])
    m_ref, m = zigzag_metrics(ref, rev_ref, A), zigzag_metrics(fast, rev, A)
    assert m.keys() == m_ref.keys()
    for k, v in m_ref.items():
        if isinstance(v, float):
            assert m[k] == pytest.approx(v, rel=1e-6, abs=1e-12), k
    for e, e_ref in zip(m["heading_extrema"], m_ref["heading_extrema"]):
        assert e["overshoot_deg"] == pytest.approx(e_ref["overshoot_deg"], rel=1e-6)
    # the heading everywhere within 1e-6 deg: the strides are not only right at the metrics
    assert np.max(np.abs(fast["psi"] - ref["psi"])) < math.radians(1e-6)


def test_zigzag_strides_off_below_the_shaft_switch(binary):
    """Below 1.5 x 18 rpm (the shaft's 0.3 rev/s switch) the loop steps one communication step at a time."""
    run, rev = fastrun.zigzag(binary, A_deg=10.0, stop_time=60.0, rpm=20.0)
    assert run["strides"] == 0


def test_a_stride_past_the_switching_heading_reruns_step_by_step(native, binary, monkeypatch):
    """No physical input turns the SR-108 fast enough to beat the stride test's margin (3 |r| S + 1e-3 rad: 40x its
    largest yaw acceleration), so the margin is made negative: strides then run past +-A, the loop notices, and
    reruns step by step; the reversals and the run are simulate_zigzag's to the bit."""
    monkeypatch.setattr(fastrun, "STRIDE_MARGIN", -1.0)
    kw = dict(A_deg=10.0, stop_time=120.0)
    ref, rev_ref = simulate_zigzag(native, **kw)
    fast, rev = fastrun.zigzag(binary, strides=True, **kw)
    assert fast["stride_missed"] and fast["strides"] == 0
    assert rev == rev_ref
    _same(ref, fast)


# --- through the sweep ------------------------------------------------------------------------------------

QUIET = {"progress": False, "log": lambda s: None}


def _spec(trial: str, n: int, fixed: dict):
    from shipfmu.sweep import Spec
    from shipfmu.tools.metrics import TURNING_SUMMARY, ZIGZAG_SUMMARY
    return Spec.from_dict({"sweep": {"trial": trial, "name": f"fast_{trial}",
                                     "metrics": list(TURNING_SUMMARY if trial == "turning" else ZIGZAG_SUMMARY)},
                           "fixed": fixed, "grid": {"GM": {"start": 0.3, "stop": 2.0, "num": n}}})


def test_turning_sweep_of_the_native_fmu_holds_simulate_turns_metrics(native, binary, tmp_path):
    from shipfmu.sweep import read_table, run_sweep
    res = run_sweep(_spec("turning", 3, {"stop_time": 400.0}), native, tmp_path / "t.csv", serial=True, **QUIET)
    rows = read_table(res.csv)
    assert [r["status"] for r in rows] == ["ok"] * 3
    for r in rows:
        m = turning_metrics(simulate_turn(native, stop_time=400.0, GM=r["GM"]))
        for k in TURNING_SUMMARY:
            assert r[k] == pytest.approx(m[k], rel=1e-15, abs=0), k  # the CSV's 17 digits: the same double


def test_chunks_of_native_runs_per_dask_task():
    from shipfmu.sweep.runner import chunk_size
    assert chunk_size(1000, 2, native=False) == 1  # pythonfmu: one run per task, as before
    assert chunk_size(1000, 2, native=True) == 8
    assert chunk_size(40, 2, native=True) == 5  # at least 4 tasks per worker
    assert chunk_size(3, 8, native=True) == 1


def test_zigzag_sweep_on_two_dask_workers_is_the_serial_table(native, binary, tmp_path):
    """Chunks of native runs on a LocalCluster: the rows, in order, as serial; no dashboard link when none."""
    pytest.importorskip("distributed")
    import csv
    from shipfmu.sweep import run_sweep
    spec = _spec("zigzag", 12, {"stop_time": 150.0, "A_deg": 10.0})
    serial = run_sweep(spec, native, tmp_path / "s.csv", serial=True, **QUIET)
    lines: list = []
    dist = run_sweep(spec, native, tmp_path / "d.csv", n_workers=2, cluster_kwargs={"dashboard_address": None},
                     progress=False, log=lines.append)

    def rows(p):
        with open(p, newline="") as f:
            return [{k: v for k, v in r.items() if k not in ("wall_time_s", "worker")} for r in csv.DictReader(f)]
    assert dist.n_ok == serial.n_ok == 12
    assert rows(dist.csv) == rows(serial.csv)
    assert not any("dashboard" in line for line in lines), lines


# --- after the hostile review ------------------------------------------------------------------------------

@pytest.mark.parametrize("kw", [dict(wave_Hs=3.0, wave_Tp=9.0), dict(free_surface=True)], ids=["waves", "free_surface"])
def test_no_strides_where_substeps_do_not_stand_for_steps(native, binary, kw):
    """In waves (loads held over a substep) and with the free-surface correction (set per internal step) a 0.1 s
    stride is not ten 0.01 s steps (1e-3 in the metrics): strides are off there, the run is simulate_zigzag's."""
    ref, rev_ref = simulate_zigzag(native, A_deg=10.0, stop_time=120.0, **kw)
    fast, rev = fastrun.zigzag(binary, A_deg=10.0, stop_time=120.0, strides=True, **kw)
    assert fast["strides"] == 0 and rev == rev_ref
    _same(ref, fast)


def test_strides_with_h_max_at_the_step_are_the_steps(native, binary):
    ref, rev_ref = simulate_zigzag(native, A_deg=10.0, stop_time=120.0, h_max=0.01, wave_Hs=2.0)
    fast, rev = fastrun.zigzag(binary, A_deg=10.0, stop_time=120.0, strides=True, h_max=0.01, wave_Hs=2.0)
    assert fast["strides"] > 0 and rev == rev_ref
    assert np.max(np.abs(fast["psi"] - ref["psi"])) < 1e-12


def test_a_refused_stride_gives_the_step_by_step_refusal(native, binary):
    """A capsize inside a stride would end the run at the stride's start: it reruns step by step instead, and the
    refusal (time, message) is simulate_zigzag's."""
    kw = dict(A_deg=20.0, stop_time=60.0, K_ext=2e9, GM=0.3)
    with pytest.raises(FMURefused) as ref:
        simulate_zigzag(native, **kw)
    with pytest.raises(FMURefused) as fast:
        fastrun.zigzag(binary, strides=True, **kw)
    assert str(fast.value) == str(ref.value) and fast.value.time == ref.value.time


@pytest.mark.parametrize("which", ["turn", "zigzag"])
def test_ctrl_c_stops_a_long_c_loop_at_once(binary, which):
    """The loops hand back to Python every BUDGET doSteps: a KeyboardInterrupt is raised within milliseconds, not
    at the end of a run of 10^6 steps."""
    import _thread
    import threading
    import time
    timer = threading.Timer(0.3, _thread.interrupt_main)
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            if which == "turn":
                fastrun.turn(binary, stop_time=100_000.0, step=0.1)  # 10^6 steps, 2-4 s of FMU
            else:
                fastrun.zigzag(binary, stop_time=10_000.0, step=0.01, strides=False)
    finally:
        timer.cancel()
    assert time.monotonic() - t0 < 1.5


def test_output_interval_counts_in_the_step_limit(tmp_path):
    from shipfmu.sweep import Spec, SpecError, run_sweep
    spec = Spec.from_dict({"sweep": {"trial": "turning", "metrics": ["advance_90_m"]},
                           "fixed": {"stop_time": 1200.0, "output_interval": 1e-4}, "grid": {"GM": [0.3]}})
    with pytest.raises(SpecError, match="output_interval"):
        run_sweep(spec, __file__, tmp_path / "x.csv", serial=True, **QUIET)  # refused before the FMU is looked at


def test_a_damaged_loop_library_is_compiled_again(tmp_path, monkeypatch):
    """A truncated or replaced library in the cache does not verify against its sidecar digest: compiled again
    (a truncated one would be a bus error when loaded)."""
    import subprocess
    import sys
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    code = ("from shipfmu.tools import fastrun; assert fastrun.loop_library() is not None, fastrun.loop_unavailable();"
            "print(next(__import__('pathlib').Path(fastrun._cache_dir()).glob('steploop-*.so')))")
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    lib = first.stdout.strip()
    with open(lib, "r+b") as f:
        f.truncate(100)
    again = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert __import__("os").path.getsize(lib) > 1000


def test_a_cache_directory_that_is_not_a_directory_falls_back_to_a_private_tmp(tmp_path, monkeypatch):
    import subprocess
    import sys
    (tmp_path / "shipfmu").write_text("not a directory")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    code = "from shipfmu.tools import fastrun; lib = fastrun.loop_library(); print(lib is not None, lib and lib._name)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.startswith("True"), r.stdout + r.stderr
    assert str(tmp_path) not in r.stdout


def test_a_native_fmu_without_this_platforms_binary_is_tried_once(native, tmp_path):
    import zipfile
    from fmpy import platform as plat
    stripped = tmp_path / "nobin-native.fmu"
    with zipfile.ZipFile(native) as zin, zipfile.ZipFile(stripped, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith(f"binaries/{plat}/"):
                zout.writestr(item, zin.read(item.filename))
    import glob
    import tempfile
    before = set(glob.glob(tempfile.gettempdir() + "/shipfmu_fastrun_*"))
    for _ in range(5):
        assert fastrun.native_binary(stripped) is None
    assert set(glob.glob(tempfile.gettempdir() + "/shipfmu_fastrun_*")) == before  # nothing left behind


def test_dying_worker_fails_only_its_own_run_of_a_chunk(native, binary, tmp_path):
    """Native runs go in chunks; a worker that dies takes its chunk down, whose runs are then run again one per task:
    only the run that kills its worker is recorded as failed."""
    pytest.importorskip("distributed")
    import textwrap
    import dask
    from shipfmu.sweep import Spec, load_trials_file, read_table, run_sweep
    from shipfmu.sweep._dask import connect
    mod = tmp_path / "fast_crash_trials.py"
    mod.write_text(textwrap.dedent('''
        import os
        from shipfmu.sweep import register_trial
        from shipfmu.sweep.trials import turning

        @register_trial("die_or_turn_fast", metrics=["u_steady_m_s"])
        def die_or_turn_fast(fmu_path, params):
            if params["rudder_deg"] in (3.0, 11.0):
                os._exit(3)
            return {"u_steady_m_s": turning(fmu_path, {"stop_time": 20.0, "rudder_deg": params["rudder_deg"]})["u_steady_m_s"]}
    '''))
    load_trials_file(mod)
    spec = Spec.from_dict({"sweep": {"trial": "die_or_turn_fast", "metrics": ["u_steady_m_s"]},
                           "grid": {"rudder_deg": [float(x) for x in range(1, 17)]}})
    # allowed-failures 1: a run is failed when two workers died running it (dask's default is 3); a task that
    # only waited on a dying worker (a bystander) is retried once, as dask does
    with dask.config.set({"distributed.scheduler.allowed-failures": 1, "distributed.scheduler.worker-saturation": 1.0}):
        with connect(n_workers=2, dashboard_address=None) as (client, _):
            res = run_sweep(spec, native, tmp_path / "crash.csv", client=client, **QUIET)
    rows = read_table(res.csv)
    assert len(rows) == 16  # in chunks of 2 (16 runs, 2 workers)
    failed = {r["rudder_deg"] for r in rows if r["status"] == "failed"}
    assert failed == {3.0, 11.0}, [(r["rudder_deg"], r["error"][:120]) for r in rows if r["status"] == "failed"]
    assert all("KilledWorker" in r["error"] for r in rows if r["status"] == "failed")


def test_fresh_sweep_whose_cluster_fails_to_start_keeps_the_table(native, binary, tmp_path):
    """--fresh replaces the table when rows come, not before: a cluster that does not start loses nothing."""
    pytest.importorskip("distributed")
    from shipfmu.sweep import run_sweep
    spec = _spec("turning", 2, {"stop_time": 50.0})
    out = tmp_path / "keep.csv"
    run_sweep(spec, native, out, serial=True, **QUIET)
    before = out.read_text()
    with pytest.raises(Exception):
        run_sweep(spec, native, out, fresh=True, n_workers=1, cluster_kwargs={"dashboard_address": "bogus"}, **QUIET)
    assert out.read_text() == before


def test_native_instances_share_one_extraction_removed_with_the_last(native, fmu):
    """A fleet of native Steppers unpacks the FMU once (14 MB a ship before: 14 GB for 1 000 ships), and its
    directory goes with the last instance; each pythonfmu instance keeps its own copy (its binary's state)."""
    import os
    from shipfmu.tools import drivers
    ships = [drivers.Stepper(native, instance_name=f"s{i}") for i in range(5)]
    try:
        assert len({s.unzipdir for s in ships}) == 1
        for s in ships:
            s.step(0.1)
        assert len({s.outputs()["x"] for s in ships}) == 1  # five instances, one library: independent, equal
    finally:
        for s in ships[:-1]:
            s.close()
    assert os.path.isdir(ships[-1].unzipdir)  # the last one still uses it
    ships[-1].close()
    assert not os.path.exists(ships[-1].unzipdir)
    py = [drivers.Stepper(fmu, instance_name=f"p{i}") for i in range(2)]
    try:
        assert py[0].unzipdir != py[1].unzipdir
    finally:
        for s in py:
            s.close()
    assert not any(os.path.exists(s.unzipdir) for s in py)
