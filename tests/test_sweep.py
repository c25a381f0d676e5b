"""Sweeps (shipfmu.sweep): spec parsing and sampling, the trial registry, serial runs through the
built FMU with failing runs recorded, resuming, the CLI and the GM example. Cluster runs:
test_sweep_dask.py."""
from __future__ import annotations

import csv
import dataclasses
import datetime
import importlib.util
import math
import os
import sys
import types
from pathlib import Path

import pytest

from shipfmu.tools.metrics import TURNING_SUMMARY, ZIGZAG_SUMMARY
from shipfmu.sweep import Spec, SpecError, get_trial, plan, read_table, run_sweep
from shipfmu.sweep.spec import load_spec
from shipfmu.sweep.trials import available_trials, turning, zigzag

ROOT = Path(__file__).resolve().parent.parent
SWEEPS = ROOT / "examples" / "sweeps"
QUIET = {"progress": False, "log": lambda s: None}


def spec(trial="turning", metrics=None, fixed=None, grid=None, random=None, **sweep) -> Spec:
    d = {"sweep": {"trial": trial, **({"metrics": metrics} if metrics is not None else {}), **sweep}}
    for k, v in (("fixed", fixed), ("grid", grid), ("random", random)):
        if v is not None:
            d[k] = v
    return Spec.from_dict(d)


def text_rows(path, drop=("wall_time_s", "worker")) -> list:
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k not in drop} for r in csv.DictReader(f)]


# --- spec: grids, random draws, validation (no FMU) ------------------------------------------

def test_grid_is_a_full_factorial_in_spec_order():
    s = spec(grid={"roll_model": ["sohn_kim", "son_nomoto"], "GM": {"start": 0.2, "stop": 1.0, "num": 3}},
             fixed={"stop_time": 300.0})
    runs = s.runs()
    assert s.n_runs == len(runs) == 6
    assert [r.index for r in runs] == list(range(6))
    assert [(r.params["roll_model"], r.params["GM"]) for r in runs] == [
        ("sohn_kim", 0.2), ("sohn_kim", 0.6), ("sohn_kim", 1.0),
        ("son_nomoto", 0.2), ("son_nomoto", 0.6), ("son_nomoto", 1.0)]
    assert all(r.params["stop_time"] == 300.0 for r in runs)
    assert s.parameter_names == ["roll_model", "GM", "stop_time"]
    ids = [r.run_id for r in runs]
    assert len(set(ids)) == 6 and ids == [r.run_id for r in s.runs()]  # unique and stable
    log = spec(grid={"GM": {"start": 0.1, "stop": 10.0, "num": 3, "log": True}}).runs()
    assert [r.params["GM"] for r in log] == pytest.approx([0.1, 1.0, 10.0])


def test_random_draws_are_reproducible_and_independent_of_the_rest_of_the_spec():
    rnd = {"GM": {"dist": "uniform", "low": 0.2, "high": 3.0},
           "Y_vphi": {"dist": "normal", "mean": 0.0033, "std": 0.001, "low": 0.0031, "high": 0.0040},
           "roll_model": {"dist": "choice", "values": ["sohn_kim", "son_nomoto"], "weights": [3, 1]}}
    a = [r.params for r in spec(random=rnd, samples=400, seed=3).runs()]
    assert a == [r.params for r in spec(random=rnd, samples=400, seed=3).runs()]
    assert a != [r.params for r in spec(random=rnd, samples=400, seed=4).runs()]
    # more samples keep the first ones; another parameter leaves the draws of the others alone
    assert [r.params for r in spec(random=rnd, samples=500, seed=3).runs()][:400] == a
    more = {**rnd, "rpm": {"dist": "uniform", "low": 60, "high": 80}}
    b = [r.params for r in spec(random=more, samples=400, seed=3).runs()]
    assert [{k: p[k] for k in rnd} for p in b] == a
    gm = [p["GM"] for p in a]
    assert 0.2 <= min(gm) and max(gm) <= 3.0 and abs(sum(gm) / len(gm) - 1.6) < 0.15
    yv = [p["Y_vphi"] for p in a]
    assert 0.0031 <= min(yv) and max(yv) <= 0.0040  # truncated
    share = sum(p["roll_model"] == "sohn_kim" for p in a) / len(a)
    assert 0.65 < share < 0.85  # weights 3:1


def test_grid_points_see_the_same_random_draws():
    s = spec(grid={"roll_model": ["sohn_kim", "son_nomoto"]},
             random={"GM": {"dist": "lognormal", "mean": math.log(0.5), "sigma": 0.2}}, samples=5, seed=1)
    runs = s.runs()
    assert len(runs) == 10
    assert [r.params["GM"] for r in runs[:5]] == [r.params["GM"] for r in runs[5:]]
    assert [r.sample for r in runs] == [0, 1, 2, 3, 4] * 2
    assert len({r.params["GM"] for r in runs}) == 5
    assert len({r.run_id for r in runs}) == 10
    # two samples that draw the same values are still two runs
    coin = spec(random={"roll_model": {"dist": "choice", "values": ["sohn_kim", "son_nomoto"]}}, samples=20).runs()
    assert len({r.run_id for r in coin}) == 20 and len({r.params["roll_model"] for r in coin}) == 2


@pytest.mark.parametrize("d, needle", [
    ({"sweep": {"trial": "turning"}, "grids": {}}, "unknown table"),
    ({"sweep": {"trial": "turning", "metric": ["x"]}}, "unknown key"),
    ({"sweep": {}}, "trial"),
    ({"sweep": {"trial": "turning"}, "random": {"GM": {"dist": "uniform", "low": 1, "high": 2}}}, "samples"),
    ({"sweep": {"trial": "turning", "samples": 3}}, "no [random]"),
    ({"sweep": {"trial": "turning", "samples": 3}, "random": {"GM": {"dist": "beta", "a": 1}}}, "unknown dist"),
    ({"sweep": {"trial": "turning", "samples": 3}, "random": {"GM": {"dist": "uniform", "low": 2, "high": 1}}},
     "low must be < high"),
    ({"sweep": {"trial": "turning", "samples": 3}, "random": {"GM": {"dist": "normal", "mean": 1}}}, "takes"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": []}}, "empty"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": [0.3, 0.5, 0.3]}}, "the list repeats 0.3"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": [1, 1.0]}}, "the list repeats"),  # one value for a Real
    ({"sweep": {"trial": "turning"}, "grid": {"GM": {"start": 0.3, "stop": 0.3, "num": 2}}}, "repeats 0.3"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": {"start": 0.3, "stop": 0.3000000000001, "num": 3}}},
     "at 12 significant digits repeats 0.3"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": {"start": 0, "stop": 1}}}, "start, stop, num"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": {"start": "a", "stop": 1, "num": 2}}}, "start must be a finite"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": {"start": 0, "stop": math.inf, "num": 2}}}, "stop must be a finite"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": {"start": 0, "stop": 1, "num": True}}}, "num must be"),
    ({"sweep": {"trial": "turning", "samples": 3}, "random": {"GM": {"dist": "uniform", "low": "a", "high": 1}}},
     "low must be a finite number"),
    ({"sweep": {"trial": "turning", "samples": True}, "random": {"GM": {"dist": "uniform", "low": 1, "high": 2}}},
     "samples must be an integer"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": [1.0]}, "fixed": {"GM": 2.0}}, "more than one"),
    ({"sweep": {"trial": "turning"}, "fixed": {"status": 1}}, "the table's own columns"),
    ({"sweep": {"trial": "turning", "metrics": ["GM"]}, "fixed": {"GM": 1.0}}, "both a parameter and a metric"),
    ({"sweep": {"trial": "turning", "seed": -1}}, "seed"),
    ({"sweep": {"trial": "turning", "seed": True}}, "seed"),
    ({"sweep": {"trial": "turning"}, "fixed": {"echo hi > x": 1}}, "parameter name(s)"),
    ({"sweep": {"trial": "turning", "metrics": ["a b"]}}, "metric name(s)"),
    ({"sweep": {"trial": "turning"}, "fixed": {"GM": datetime.date(2026, 1, 1)}}, "not a date"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": [0.3, datetime.time(12, 0)]}}, "not a time"),
    ({"sweep": {"trial": "turning", "name": "../../etc/x"}}, "never a path"),
    ({"sweep": {"trial": "turning", "name": "/tmp/x"}}, "never a path"),
    ({"sweep": {"trial": "turning", "name": ".hidden"}}, "never a path"),
    ({"sweep": {"trial": "turning"}, "grid": {"GM": {"start": 0.1, "stop": 3, "num": 1000},
                                             "rpm": {"start": 60, "stop": 80, "num": 1000},
                                             "h_max": {"start": 0.01, "stop": 0.05, "num": 1000}}},
     "1000000000 runs (GM 1000 x rpm 1000 x h_max 1000), more than the limit of 100000"),
    ({"sweep": {"trial": "turning", "samples": 10**12}, "random": {"GM": {"dist": "uniform", "low": 1, "high": 2}}},
     "more than the limit"),
])
def test_malformed_specs_are_refused(d, needle):
    with pytest.raises(SpecError) as e:
        Spec.from_dict(d)
    assert needle in str(e.value)


def test_run_limit_can_be_raised_and_names_come_from_the_file():
    d = {"sweep": {"trial": "turning"}, "grid": {"GM": {"start": 0.2, "stop": 3.0, "num": 400},
                                                 "rpm": {"start": 60.0, "stop": 80.0, "num": 400}}}
    with pytest.raises(SpecError, match="160000 runs"):
        Spec.from_dict(d)
    assert Spec.from_dict(d, max_runs=200_000).n_runs == 160_000
    with pytest.raises(SpecError, match="limit of 10;"):
        Spec.from_dict({"sweep": {"trial": "turning"}, "grid": {"GM": [0.1 * i for i in range(1, 12)]}}, max_runs=10)
    from shipfmu.sweep.spec import default_name
    assert default_name("my sweep (v2)") == "my_sweep__v2_" and default_name(".x") == "sweep_.x"


def test_example_specs_load_and_plan(tmp_path):
    from shipfmu.sweep import load_trials_file
    assert load_trials_file(SWEEPS / "my_trials.py") == ["turning_in_ship_lengths"]
    files = sorted(SWEEPS.glob("*.toml"))
    assert len(files) >= 4
    for f in files:
        s = load_spec(f)
        p = plan(s, tmp_path / f"{f.stem}.csv")  # resolves the trial, the metrics and every parameter name
        assert len(p.todo) == s.n_runs > 0 and p.metrics
    assert load_spec(SWEEPS / "gm_roll_models.toml").n_runs == 20
    assert load_spec(SWEEPS / "roll_coupling_mc.toml").n_runs == 200


def test_unknown_trial_or_parameter_name_is_refused_before_running(tmp_path):
    with pytest.raises(SpecError, match="unknown trial 'no_such_trial'.*turning.*zigzag"):
        plan(spec(trial="no_such_trial"), tmp_path / "t.csv")
    with pytest.raises(SpecError, match="unknown parameter 'gm'"):
        plan(spec(grid={"gm": [0.3]}), tmp_path / "t.csv")
    with pytest.raises(SpecError, match="'rudder' is the trial's own command.*A_deg"):
        plan(spec(trial="zigzag", fixed={"rudder": 0.3}), tmp_path / "t.csv")
    with pytest.raises(SpecError, match="no default metrics"):
        plan(spec(trial="pullout"), tmp_path / "t.csv")  # a library trial: the spec lists its metrics


def test_a_module_path_is_an_unknown_trial_and_is_never_imported(tmp_path, monkeypatch):
    marker = tmp_path / "imported"
    (tmp_path / "sweep_marker_mod.py").write_text(f"open({str(marker)!r}, 'w').close()\ndef run(f, p): return {{}}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in ("sweep_marker_mod:run", "sweep_marker_mod.run", "trials.sweep_marker_mod", "pydoc:pipepager"):
        with pytest.raises(SpecError, match="unknown trial") as e:
            plan(spec(trial=name, metrics=["x"]), tmp_path / "t.csv")
        assert "--trials-from" in str(e.value)
        with pytest.raises(KeyError):
            get_trial(name)
    assert not marker.exists() and "sweep_marker_mod" not in sys.modules


@pytest.mark.parametrize("trial, fixed, needle", [
    ("turning", {"GM": True}, "fixed.GM = true: expected a number, got a boolean"),
    ("turning", {"stop_time": "long"}, "fixed.stop_time = 'long': expected a number, got text"),
    ("turning", {"stop_time": -5.0}, "expected a finite number > 0"),
    ("turning", {"step": math.nan}, "expected a finite number > 0"),
    ("turning", {"rudder_deg": math.inf}, "expected a finite number"),
    ("turning", {"roll_model": "sohn"}, "expected one of sohn_kim, son_nomoto, frozen_roll"),
    ("turning", {"roll_model": 2.0}, "or an integer, got a number"),
    ("turning", {"free_surface": 1}, "expected true or false, got a number"),
    ("turning", {"rpm": [70.0]}, "expected a number, got a list"),
    ("zigzag", {"first": 2}, "expected 1 (starboard first) or -1"),
    ("zigzag", {"record_every": 0}, "expected an integer >= 1"),
    ("turning", {"stop_time": 1e9}, "communication steps, more than 1000000 per run"),
    ("zigzag", {"step": 1e-4}, "communication steps"),
    ("pullout", {"GM": False}, "fixed.GM = false: expected a number"),
    ("pullout", {"roll_model": 1}, "expected one of"),
    ("spiral", {"rudders_deg": 5.0}, "expected a non-empty list of finite numbers"),
    ("zigzag", {"GM": "0.3"}, "expected a number, got text"),
])
def test_values_of_the_wrong_type_are_refused_before_running(tmp_path, trial, fixed, needle):
    s = spec(trial=trial, fixed=fixed, metrics=["rpm"] if trial in ("pullout", "spiral") else None)
    with pytest.raises(SpecError) as e:
        plan(s, tmp_path / "t.csv")
    assert needle in str(e.value)


def test_values_in_grids_choices_and_draws_are_checked(tmp_path):
    out = tmp_path / "t.csv"
    with pytest.raises(SpecError, match=r"grid\.GM = true: expected a number"):
        plan(spec(grid={"GM": [0.3, True]}), out)
    with pytest.raises(SpecError, match=r"random\.free_surface = 'yes': expected true or false"):
        plan(spec(random={"free_surface": {"dist": "choice", "values": [False, "yes"]}}, samples=2), out)
    with pytest.raises(SpecError, match=r"random\.free_surface \(uniform draws numbers\): expected true or false"):
        plan(spec(random={"free_surface": {"dist": "uniform", "low": 0, "high": 1}}, samples=2), out)


def test_unknown_metric_is_refused_before_running(tmp_path):
    with pytest.raises(SpecError, match=r"no metric 'advance_90_mm' \(did you mean 'advance_90_m'\?\)"):
        plan(spec(metrics=["advance_90_m", "advance_90_mm"]), tmp_path / "t.csv")
    with pytest.raises(SpecError, match="no metric 'overshoot_1'"):
        plan(spec(trial="zigzag", metrics=["overshoot_1"]), tmp_path / "t.csv")
    # the library's initial turning names its metrics after the heading change
    ok = plan(spec(trial="initial_turning", metrics=["time_to_5deg_s", "time_to_10deg_s"],
                   grid={"heading_deg": [5.0, 10.0]}), tmp_path / "t.csv")
    assert ok.metrics == ["time_to_5deg_s", "time_to_10deg_s"]
    with pytest.raises(SpecError, match="no metric 'time_to_20deg_s'"):
        plan(spec(trial="initial_turning", metrics=["time_to_20deg_s"]), tmp_path / "t.csv")


def test_declared_metrics_are_what_the_trials_return(fmu):
    """The names plan() accepts are the names the trials return (full runs reach every one)."""
    from shipfmu.sweep.trials import TURNING_METRICS, ZIGZAG_METRICS
    assert set(turning(str(fmu), {"stop_time": 300.0, "step": 0.2})) == set(TURNING_METRICS)
    assert set(zigzag(str(fmu), {"stop_time": 300.0, "step": 0.05, "record_every": 2})) == set(ZIGZAG_METRICS)
    cases = {
        "trials.turning": {"duration": 300.0, "step": 0.2},
        "trials.zigzag": {"duration": 300.0, "step": 0.05},
        "spiral": {"rudders_deg": [5.0, -5.0], "hold_min": 30.0, "hold_max": 60.0},
        "pullout": {"hold": 150.0, "after": 150.0},
        "initial_turning": {"duration": 100.0, "heading_deg": 5.0},
        "stopping": {"max_time": 1500.0},
    }
    for name, params in cases.items():
        trial = get_trial(name)
        s = spec(trial=name, fixed=params, metrics=["rpm"])
        returned = set(trial.func(str(fmu), dict(params)))
        assert returned <= trial.known_metrics(s), (name, returned - trial.known_metrics(s))


# --- trial registry -----------------------------------------------------------------------------

def test_registry_builtins_and_the_trials_library(monkeypatch):
    assert get_trial("turning").func is turning and get_trial("turning").default_metrics == TURNING_SUMMARY
    assert get_trial("zigzag").func is zigzag and get_trial("zigzag").default_metrics == ZIGZAG_SUMMARY
    for name in ("no_such_trial", "shipfmu.sweep.trials:zigzag", "trials.no_such"):
        with pytest.raises(KeyError, match="unknown trial"):
            get_trial(name)

    # a stand-in for shipfmu.trials: functions of the library's own convention,
    # fn(fmu, setup=TrialSetup(...), **keywords, plot=...) -> .metrics, for the names it declares
    calls = []

    @dataclasses.dataclass(frozen=True)
    class TrialSetup:
        GM: float = 0.3
        roll_model: str = "sohn_kim"

    def spiral_trial(fmu, setup=None, rudders_deg=(15.0, -15.0), hold_min=300.0, out=None, plot=True):
        calls.append((fmu, setup, rudders_deg, hold_min, plot))
        return types.SimpleNamespace(metrics={"n_points": len(rudders_deg)})

    def interrupted_trial(fmu, setup=None, plot=True):
        return types.SimpleNamespace(metrics={}, interrupted=True)
    lib = types.ModuleType("shipfmu.trials")
    lib.TrialSetup, lib.spiral_trial, lib.turning_trial = TrialSetup, spiral_trial, spiral_trial
    lib.pullout_trial = interrupted_trial
    lib.unlisted_trial = spiral_trial  # a function whose metrics the sweep does not know: not a sweep trial
    monkeypatch.setitem(sys.modules, "shipfmu.trials", lib)
    names = set(available_trials())  # (plus trials other tests loaded from files)
    assert {"pullout", "spiral", "turning", "zigzag"} <= names and not names & {"unlisted", "stopping"}
    with pytest.raises(KeyError):
        get_trial("unlisted")
    sp = get_trial("spiral")
    assert sp.func("ship.fmu", {"GM": 1.0, "hold_min": 60.0}) == {"n_points": 2}
    assert calls == [("ship.fmu", TrialSetup(GM=1.0), (15.0, -15.0), 60.0, False)]  # no PNG per run
    assert sp.check_names(["GM", "roll_model", "rudders_deg"]) == []
    assert "unknown parameter 'plot'" in sp.check_names(["plot"])[0]
    assert sp.check_value("hold_min", True) == "expected a number, got a boolean"
    assert sp.check_value("rudders_deg", [1.0, 2]) is None and sp.check_value("GM", 2) is None
    assert "n_points" in sp.known_metrics() and "loop_height_deg_s" in sp.known_metrics()
    assert get_trial("turning").func is turning  # a built-in keeps its name; the library's is "trials.turning"
    lib_turning = get_trial("trials.turning")
    assert lib_turning.func is not turning and lib_turning.func("f.fmu", {"GM": 2.0}) == {"n_points": 2}
    assert calls[-1] == ("f.fmu", TrialSetup(GM=2.0), (15.0, -15.0), 300.0, False)
    with pytest.raises(KeyboardInterrupt):  # its own Ctrl-C handler ended the run: not a result
        get_trial("pullout").func("f.fmu", {})


TRIALS_FILE = '''
"""Trials of a user, registered for sweeps (shipfmu sweep --trials-from this file)."""
from shipfmu.sweep import register_trial

def check(name, value):
    return None if isinstance(value, (int, float)) and not isinstance(value, bool) else "expected a number"

@register_trial("double", metrics=["twice", "half"], default_metrics=["twice"], check_value=check)
def double(fmu_path, params):
    return {"twice": 2 * params["x"], "half": params["x"] / 2}
'''


def test_trials_from_a_file_given_by_the_user(tmp_path):
    from shipfmu.sweep import load_trials_file
    f = tmp_path / "my_trials.py"
    f.write_text(TRIALS_FILE)
    assert load_trials_file(f) == ["double"] and load_trials_file(f) == ["double"]  # loading twice: the same
    t = get_trial("double")
    assert t.func("x.fmu", {"x": 3}) == {"twice": 6, "half": 1.5} and t.default_metrics == ("twice",)
    assert t.source == (str(f), TRIALS_FILE)  # what a dask worker is sent
    p = plan(spec(trial="double", grid={"x": [1, 2]}), tmp_path / "t.csv")
    assert p.metrics == ["twice"] and len(p.todo) == 2
    with pytest.raises(SpecError, match="no metric 'third'"):
        plan(spec(trial="double", metrics=["third"], fixed={"x": 1}), tmp_path / "t.csv")
    with pytest.raises(SpecError, match="fixed.x = 'a': expected a number"):
        plan(spec(trial="double", fixed={"x": "a"}), tmp_path / "t.csv")
    bad = {"taken.py": "from shipfmu.sweep import register_trial\n"
                       "@register_trial('turning', metrics=['a'])\ndef t(f, p): return {}\n",
           "none.py": "def t(f, p): return {}\n",
           "boom.py": "x = 1\ny = x / 0\n",
           "syntax.py": "def (:\n",
           "nometrics.py": "from shipfmu.sweep import register_trial\n@register_trial('nm')\ndef t(f, p): return {}\n"}
    needles = {"taken.py": "'turning' is taken", "none.py": "registers no trial", "boom.py": "line 2: ZeroDivisionError",
               "syntax.py": "SyntaxError", "nometrics.py": "declare the metric names"}
    for name, text in bad.items():
        (tmp_path / name).write_text(text)
        with pytest.raises(SpecError, match=needles[name]):
            load_trials_file(tmp_path / name)
    with pytest.raises(SpecError, match="--trials-from"):
        load_trials_file(tmp_path / "missing.py")
    assert "turning" in available_trials() and get_trial("turning").func is turning


# --- serial runs through the FMU ------------------------------------------------------------

def test_serial_sweep_records_failed_runs_and_goes_on(fmu, tmp_path, reference_metrics):
    ref = reference_metrics["turning"]["turn_d35_gm0.3"]  # son_nomoto, GM 0.3 m, 35 deg
    s = spec(metrics=["tactical_diameter_180_m", "advance_90_m", "time_to_180deg_s", "steady_heel_deg"],
             grid={"roll_model": ["son_nomoto", 7], "h_max": [0.05, 0.0]}, fixed={"stop_time": 300.0, "GM": 0.3})
    out = tmp_path / "t.csv"
    res = run_sweep(s, fmu, out, serial=True, **QUIET)
    assert (res.n_runs, res.n_ran, res.n_ok, res.n_failed) == (4, 4, 1, 3)
    rows = read_table(out)
    assert [(r["roll_model"], r["h_max"], r["status"]) for r in rows] == [
        ("son_nomoto", 0.05, "ok"), ("son_nomoto", 0.0, "failed"), (7, 0.05, "failed"), (7, 0.0, "failed")]
    ok = rows[0]
    assert ok["tactical_diameter_180_m"] == pytest.approx(ref["tactical_diameter_180_m"], rel=5e-4)
    assert ok["advance_90_m"] == pytest.approx(ref["advance_90_m"], rel=5e-4)
    assert ok["error"] is None and ok["wall_time_s"] > 0 and ok["worker"].endswith(f":{os.getpid()}")
    for r in rows[1:]:
        assert all(r[m] is None for m in s.metrics), r
        if r["h_max"] == 0.0:  # refused as `shipfmu trial` refuses it, before the FMU runs
            assert r["error"] == "TrialError: h_max = 0 s must be > 0", r
        else:
            assert "discard" in r["error"].lower() and r["error"].startswith("TrialError")
    assert "h_max = 0 s" in rows[1]["error"] and "roll_model" not in rows[1]["error"]
    assert "roll_model = 7" in rows[2]["error"] and "h_max" not in rows[2]["error"]
    assert "h_max = 0 s" in rows[3]["error"]  # refused before the FMU, which would judge roll_model


def test_zigzag_trial_and_its_failures(fmu, tmp_path, reference_metrics):
    ref = reference_metrics["zigzag"]["zigzag_20_gm0.3"]
    s = spec(trial="zigzag", grid={"roll_model": ["son_nomoto", 7]}, fixed={"A_deg": 20, "GM": 0.3, "stop_time": 100})
    res = run_sweep(s, fmu, tmp_path / "z.csv", serial=True, **QUIET)
    rows = read_table(res.csv)
    assert res.n_ok == 1 and rows[0]["status"] == "ok" and rows[1]["status"] == "failed"
    assert rows[0]["first_overshoot_deg"] == pytest.approx(ref["first_overshoot_deg"], rel=5e-3)
    assert rows[0]["time_to_first_execute_s"] == pytest.approx(ref["time_to_first_execute_s"], abs=0.02)
    assert rows[0]["period_s"] is None  # 100 s is less than one period: missing, not a failure
    assert "roll_model = 7" in rows[1]["error"]


def test_parquet_twin_holds_the_same_table(fmu, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    s = spec(metrics=["advance_90_m", "turn_direction"], grid={"rudder_deg": [-35.0, 35.0], "h_max": [0.05, 0.0]},
             fixed={"stop_time": 150.0})
    res = run_sweep(s, fmu, tmp_path / "p.csv", serial=True, **QUIET)
    assert res.parquet == tmp_path / "p.parquet"
    t = pq.read_table(res.parquet).to_pylist()
    rows = read_table(res.csv)
    assert [r["run_id"] for r in t] == [r["run_id"] for r in rows]
    assert [r["status"] for r in t] == ["ok", "failed", "ok", "failed"]
    assert [r["turn_direction"] for r in t] == ["port", None, "starboard", None]
    assert t[0]["advance_90_m"] == rows[0]["advance_90_m"] == pytest.approx(t[2]["advance_90_m"], rel=1e-9)
    assert run_sweep(s, fmu, tmp_path / "q.csv", serial=True, parquet=False, **QUIET).parquet is None


def test_rerun_skips_computed_rows_and_resumes_an_interrupted_table(fmu, tmp_path):
    fixed = {"stop_time": 150.0}
    metrics = ["advance_90_m", "transfer_90_m"]
    out = tmp_path / "r.csv"
    s2 = spec(metrics=metrics, grid={"GM": [0.3, 0.5], "h_max": [0.05, 0.0]}, fixed=fixed)
    first = run_sweep(s2, fmu, out, serial=True, **QUIET)
    assert (first.n_ran, first.n_reused, first.n_failed) == (4, 0, 2)
    text = out.read_text()

    again = run_sweep(s2, fmu, out, serial=True, **QUIET)
    assert (again.n_ran, again.n_reused) == (0, 4)
    assert out.read_text() == text  # byte for byte: same wall times, so nothing was recomputed

    s3 = spec(metrics=metrics, grid={"GM": [0.3, 0.5, 1.0], "h_max": [0.05, 0.0]}, fixed=fixed)
    grown = run_sweep(s3, fmu, out, serial=True, **QUIET)
    assert (grown.n_ran, grown.n_reused) == (2, 4)
    old = {r["run_id"]: r for r in text_rows(tmp_path / "r.csv", drop=())}
    before = {r["run_id"]: r for r in csv.DictReader(text.splitlines())}
    assert all(old[k] == v for k, v in before.items())
    full = text_rows(out)

    # an interrupted sweep: the last row half written, another missing
    lines = out.read_text().splitlines(keepends=True)
    out.write_text("".join(lines[:-2]) + lines[-1][: len(lines[-1]) // 2])
    resumed = run_sweep(s3, fmu, out, serial=True, **QUIET)
    assert (resumed.n_ran, resumed.n_reused) == (2, 4)
    assert text_rows(out) == full

    retried = run_sweep(s3, fmu, out, serial=True, retry_failed=True, **QUIET)
    assert (retried.n_ran, retried.n_reused, retried.n_failed) == (3, 3, 3)
    assert text_rows(out) == full

    with pytest.raises(SpecError, match="another sweep"):
        run_sweep(spec(metrics=["advance_90_m"], grid={"GM": [0.3]}, fixed=fixed), fmu, out, serial=True, **QUIET)
    with pytest.raises(SpecError, match="does not have"):
        run_sweep(s2, fmu, out, serial=True, **QUIET)
    fresh = run_sweep(s2, fmu, out, serial=True, fresh=True, **QUIET)
    assert (fresh.n_ran, fresh.n_reused) == (4, 0) and len(read_table(out)) == 4


def test_a_trial_input_that_shipfmu_trial_refuses_is_a_failed_row_naming_it(fmu, tmp_path):
    """rpm = 1e200 ran at the FMU's 160 rpm saturation and was recorded ok with those results; the sweep
    checks the inputs as `shipfmu trial` does (TrialSetup's ranges): a failed row naming parameter and value."""
    s = spec(metrics=["u_steady_m_s"], fixed={"stop_time": 120.0, "step": 0.5}, grid={"rpm": [70.0, 1e200, 0.0]})
    res = run_sweep(s, fmu, tmp_path / "rpm.csv", serial=True, parquet=False, **QUIET)
    rows = read_table(tmp_path / "rpm.csv")
    assert (res.n_ok, res.n_failed) == (1, 2) and [r["status"] for r in rows] == ["ok", "failed", "failed"]
    assert rows[1]["error"] == ("TrialError: rpm = 1e+200 rpm must be in (0, 160]: the approach runs ahead and the "
                                "FMU saturates the order at 160 rpm") and rows[1]["u_steady_m_s"] is None
    assert rows[2]["error"].startswith("TrialError: rpm = 0 rpm must be in (0, 160]")
    with pytest.raises(Exception, match=r"h_max = -1 s must be > 0"):
        turning(str(fmu), {"h_max": -1.0})


# --- command line and the example --------------------------------------------------------------

def test_cli_sweep(fmu, tmp_path, capsys):
    from shipfmu.cli import main
    f = tmp_path / "s.toml"
    f.write_text('[sweep]\ntrial = "turning"\nmetrics = ["advance_90_m"]\n[fixed]\nstop_time = 150.0\n'
                 '[grid]\nroll_model = ["sohn_kim", 7]\n')
    out = tmp_path / "cli.csv"
    assert main(["sweep", str(f), "--dry-run", "-o", str(out)]) == 0
    assert "2 runs (0 already" in capsys.readouterr().out and not out.exists()
    assert main(["sweep", str(f), "--serial", "--fmu", str(fmu), "-o", str(out), "--no-progress",
                 "--no-parquet"]) == 1  # a failed run
    text = capsys.readouterr().out
    assert "2 runs, 1 ok, 1 failed" in text
    assert [r["status"] for r in read_table(out)] == ["ok", "failed"]
    assert not out.with_suffix(".parquet").exists()
    f.write_text('[sweep]\ntrial = "turning"\n[grid]\ngm = [0.3]\n')
    assert main(["sweep", str(f), "--serial", "--fmu", str(fmu), "-o", str(tmp_path / "x.csv")]) == 2
    assert "unknown parameter 'gm'" in capsys.readouterr().err


def test_gm_sweep_example(fmu, tmp_path, capsys):
    spec_ = importlib.util.spec_from_file_location("gm_sweep", ROOT / "examples" / "gm_sweep.py")
    mod = importlib.util.module_from_spec(spec_)
    spec_.loader.exec_module(mod)
    res = mod.run(fmu=fmu, out=tmp_path, GM=[0.3, 3.0], stop_time=300.0, serial=True, progress=False)
    assert "warning" not in capsys.readouterr().out
    t = {(r["roll_model"], r["GM"]): r for r in res["table"]}
    # the roll-coupled models at both GMs; frozen_roll (which does not use GM) once
    assert sorted(t) == [("frozen_roll", 0.3), ("sohn_kim", 0.3), ("sohn_kim", 3.0), ("son_nomoto", 0.3),
                         ("son_nomoto", 3.0)]
    assert all(r["status"] == "ok" for r in t.values())
    td = {k: r["tactical_diameter_180_m"] for k, r in t.items()}
    # the table of docs/VALIDATION.md (1200 s runs; the 180 deg point is reached well before 300 s)
    assert td["sohn_kim", 0.3] == pytest.approx(725.2, abs=0.1) and td["sohn_kim", 3.0] == pytest.approx(757.8, abs=0.1)
    assert td["son_nomoto", 0.3] == pytest.approx(727.8, abs=0.1)
    assert td["frozen_roll", 0.3] == pytest.approx(761.4, abs=0.1)
    heel = {k: r["steady_heel_deg"] for k, r in t.items()}
    assert heel["frozen_roll", 0.3] == 0.0
    assert heel["sohn_kim", 0.3] < heel["sohn_kim", 3.0] < 0  # outward, smaller at large GM
    assert Path(res["plot"]).stat().st_size > 30_000


def test_gm_sweep_example_reuses_rows_only_from_the_same_fmu(fmu, tmp_path, capsys):
    """shipfmu.sweep's run ids do not hash the FMU: the example keeps the FMU's SHA-256 beside each
    table and runs afresh for another FMU file (or a rebuilt one); --fresh always runs afresh."""
    import shutil
    import zipfile
    spec_ = importlib.util.spec_from_file_location("gm_sweep", ROOT / "examples" / "gm_sweep.py")
    mod = importlib.util.module_from_spec(spec_)
    spec_.loader.exec_module(mod)
    assert mod.L == 175.0
    kw = dict(out=tmp_path, GM=[0.3], stop_time=300.0, serial=True, progress=False)
    first = mod.run(fmu=fmu, **kw)["result"]
    assert (first.n_ran, first.n_reused) == (2, 0)
    text = capsys.readouterr().out
    assert "gm_roll_models_frozen_roll: 1 run, 1 ok" in text and ": 1 runs" not in text  # (not the rate, "3.11 runs/s")
    again = mod.run(fmu=fmu, **kw)["result"]
    assert (again.n_ran, again.n_reused) == (0, 2) and "afresh" not in capsys.readouterr().out
    other = tmp_path / "other" / "ship.fmu"  # our FMU, another file (as after a rebuild)
    other.parent.mkdir()
    shutil.copyfile(fmu, other)
    with zipfile.ZipFile(other, "a") as z:
        z.writestr("documentation/note.txt", "another build")
    redone = mod.run(fmu=other, **kw)["result"]
    text = capsys.readouterr().out
    assert (redone.n_ran, redone.n_reused) == (2, 0)
    assert f"gm_roll_models_custom.csv was made by another FMU ({mod.fmu_sha256(fmu)[:12]}), not by {other}" in text
    assert "gm_roll_models_frozen_roll_custom.csv was made by another FMU" in text
    fresh = mod.run(fmu=other, fresh=True, **kw)["result"]
    assert (fresh.n_ran, fresh.n_reused) == (2, 0)
    assert (tmp_path / "gm_roll_models_custom.csv.fmu-sha256").read_text().strip() == mod.fmu_sha256(other)
