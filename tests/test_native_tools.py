"""The tools on the native FMU: `shipfmu trial`, `sweep`, `bench` and the examples take either FMU with
--fmu, and give the pythonfmu FMU's numbers (the two cores are bit-identical)."""
from __future__ import annotations

import csv
import importlib.util
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from native_helpers import build_once, needs_compiler
from shipfmu.fmu import native

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
REL = 1e-12


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    if native.have_compiler():
        pytest.skip(f"native FMU not buildable here: {native.have_compiler()}")
    return build_once(tmp_path_factory)


def shipfmu(*args, timeout=300):
    r = subprocess.run([sys.executable, "-m", "shipfmu.cli", *map(str, args)], capture_output=True, text=True,
                       timeout=timeout)
    return r


def same(a, b, where=""):
    """Equal numbers to REL (relative), equal everything else; dicts and lists recursively."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert a == pytest.approx(b, rel=REL, abs=1e-300), where
    else:
        assert a == b, where


def test_trial_cli_gives_the_pythonfmu_metrics(native_fmu, fmu, tmp_path):
    got = {}
    for name, f in (("native", native_fmu), ("python", fmu)):
        r = shipfmu("trial", "zigzag", "--rudder", "20", "--duration", "200", "--step", "0.05", "--json",
                    "--no-progress", "--fmu", f, "--out", tmp_path / f"{name}.png")
        assert r.returncode == 0, r.stderr
        got[name] = json.loads(r.stdout)
        assert got[name].pop("plot") == str(tmp_path / f"{name}.png")
    assert got["native"]["first_overshoot_deg"] > 1.0
    same(got["native"], got["python"])


def test_sweep_cli_gives_the_pythonfmu_table(native_fmu, fmu, tmp_path):
    """Two good runs and a refused one (h_max = 0.6 s, beyond the FMU's 0.5 s): the same metrics, statuses and reasons."""
    spec = tmp_path / "check.toml"
    spec.write_text('[sweep]\nname = "check"\ntrial = "turning"\n'
                    'metrics = ["tactical_diameter_180_m", "steady_heel_deg", "advance_90_m"]\n'
                    "[fixed]\nstop_time = 300.0\n[grid]\nrudder_deg = [20.0, 35.0]\nh_max = [0.05, 0.6]\n")
    tables = {}
    for name, f in (("native", native_fmu), ("python", fmu)):
        out = tmp_path / f"{name}.csv"
        r = shipfmu("sweep", spec, "--fmu", f, "--serial", "--no-progress", "--no-parquet", "-o", out)
        assert r.returncode == 1, r.stderr  # the refused run: a table with a failed run
        with open(out, newline="") as fh:
            tables[name] = [{k: v for k, v in row.items() if k not in ("wall_time_s", "worker")}
                            for row in csv.DictReader(fh)]
    n, p = tables["native"], tables["python"]
    assert [r["status"] for r in n] == ["ok", "failed", "ok", "failed"]
    assert "h_max = 0.6 s must be in [0.0001, 0.5] s" in n[1]["error"]
    for a, b in zip(n, p):
        for k in a:
            if k.endswith(("_m", "_deg")) and a[k]:
                assert float(a[k]) == pytest.approx(float(b[k]), rel=REL), k
            elif k != "error":
                assert a[k] == b[k], k
    # the pythonfmu FMU refuses the first doStep, the native one fmi2ExitInitializationMode: the same reason
    why = "initialisation refused, every doStep will be refused: parameter h_max = 0.6 s must be in [0.0001, 0.5] s"
    for t in (n, p):
        assert [why in r["error"] for r in t] == [False, True, False, True]
    assert "the FMU refused its start values (fmi2ExitInitializationMode, fmi2Error)" in n[1]["error"]


def test_bench_afap_gives_the_pythonfmu_track(native_fmu, fmu, tmp_path):
    rows = {}
    for name, f in (("native", native_fmu), ("python", fmu)):
        rec, stats = tmp_path / f"{name}.csv", tmp_path / f"{name}.json"
        r = subprocess.run([sys.executable, "-m", "shipfmu.bench", "--fmu", str(f), "--afap", "--duration", "120",
                            "--rudder", "20", "--cmd-in", "off", "--nmea-out", "127.0.0.1:9", "--record", str(rec),
                            "--stats-json", str(stats), "--start-utc", "2026-03-01T12:00:00Z"],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        with open(rec, newline="") as fh:
            rows[name] = [{k: v for k, v in row.items() if k not in ("wall", "late")} for row in csv.DictReader(fh)]
        s = json.loads(stats.read_text())
        assert s["steps"] == 1201 and s["misses"] == 0
    assert len(rows["native"]) == 1201 and rows["native"][-1]["time"] == "120"  # a row per release, and the last instant
    assert float(rows["native"][-1]["psi"]) > 0.5
    assert rows["native"] == rows["python"]  # the record's 9 digits


def load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_examples_give_the_pythonfmu_metrics(native_fmu, fmu, tmp_path, capsys):
    ex = load("zigzag")
    a = ex.run(fmu=native_fmu, out=tmp_path / "n.png", stop_time=200.0)
    b = ex.run(fmu=fmu, out=tmp_path / "p.png", stop_time=200.0)
    assert a["reversals"] == b["reversals"] and len(a["reversals"]) >= 2
    same(a["metrics"], b["metrics"])
    r = subprocess.run([sys.executable, str(EXAMPLES / "turning_circle.py"), "--fmu", str(native_fmu), "--out",
                        str(tmp_path / "t.png")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "tactical_diameter_180_m" in r.stdout and (tmp_path / "t.png").stat().st_size > 20_000


def ident(path) -> str:
    return native.model_identifier(path)


def test_a_stale_native_fmu_is_rebuilt_native(native_fmu, tmp_path):
    """ensure_fmu (what trial, report and the examples call) never turns the native FMU into the pythonfmu one."""
    from shipfmu.fmu.ensure import ensure_fmu
    f = tmp_path / "mine.fmu"
    f.write_bytes(native_fmu.read_bytes())
    os.utime(f, (0, 0))  # older than every source
    assert native.is_native(f) and native.stale(f)
    assert ensure_fmu(f) == f.resolve() and ident(f) == "ShipNative" and not native.stale(f)
    with zipfile.ZipFile(f) as z:  # the platforms the old file had (linux64 only)
        assert [n for n in z.namelist() if n.startswith("binaries/")] == ["binaries/linux64/ShipNative.so"]
    g = tmp_path / "new" / "ship-native.fmu"  # missing, named as the native build (in a directory that exists)
    g.parent.mkdir()
    assert native.is_native(g) and ensure_fmu(g) == g.resolve() and ident(g) == "ShipNative"
    with zipfile.ZipFile(g) as z:  # missing: built for this machine only (shipfmu build --native cross-compiles)
        assert [n for n in z.namelist() if n.startswith("binaries/")] == ["binaries/linux64/ShipNative.so"]
    assert not native.is_native(tmp_path / "ship.fmu")


@needs_compiler
def test_a_stale_native_fmu_without_compiler_is_used_as_it_is(native_fmu, tmp_path, monkeypatch):
    from shipfmu.fmu.ensure import ensure_fmu
    f = tmp_path / "old.fmu"
    f.write_bytes(native_fmu.read_bytes())
    os.utime(f, (0, 0))
    monkeypatch.setattr(native, "system_cc", lambda: None)
    monkeypatch.setattr(native, "zig_cc", lambda: None)
    assert ensure_fmu(f) == f.resolve() and f.stat().st_mtime == 0 and ident(f) == "ShipNative"


def test_trial_on_a_missing_native_fmu_without_compiler_says_which(tmp_path, monkeypatch, capsys):
    from shipfmu.cli import main
    monkeypatch.setattr(native, "system_cc", lambda: None)
    monkeypatch.setattr(native, "zig_cc", lambda: None)
    f = tmp_path / "ship-native.fmu"
    assert main(["trial", "turning", "--fmu", str(f), "--no-progress", "--out", str(tmp_path / "t.png")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"shipfmu trial turning: error: --fmu {f}: cannot build binaries")
    assert "no system C compiler (cc) and the ziglang wheel is not installed" in err[0]
    assert not f.exists()


def test_drivers_read_the_model_identifier_and_release_either_fmu(native_fmu, fmu):
    """shipfmu.tools.drivers opens ShipNative.so by the modelDescription's identifier; release() resets pythonfmu's
    interpreter holder only where the binary has one (the native binary does not)."""
    from shipfmu.tools.drivers import FMURefused, Stepper
    errors = {}
    for name, f in (("native", native_fmu), ("python", fmu)):
        with Stepper(f, {"rudder": 0.3}) as s:
            assert Path(s.slave.dll._name).name == ("ShipNative.so" if name == "native" else "Ship.so")
            assert hasattr(s.slave.dll, "finalizePythonInterpreter") == (name == "python")
            s.step(1.0)
            assert s.outputs()["r"] > 0
        with pytest.raises(FMURefused) as e:
            Stepper(f, {"h_max": 0.0})
        errors[name] = (str(e.value), e.value.function)
    assert errors["native"][0] == errors["python"][0]  # the same reason, in the same words
    assert errors["native"][0].startswith("the FMU refused its start values: initialisation refused")
    assert errors["native"][1] == errors["python"][1] == "fmi2ExitInitializationMode"


def test_a_mistyped_fmu_path_is_an_error_not_a_fresh_build(tmp_path, capsys):
    """`--fmu dist/ship-nativ.fmu` must not quietly build and run the pythonfmu FMU there."""
    from shipfmu.fmu.ensure import ensure_fmu
    from shipfmu.cli import main
    bad = tmp_path / "ship-nativ.fmu"
    from shipfmu.fmu.archive import FMUPathError
    with pytest.raises(FMUPathError, match="no such file"):
        ensure_fmu(bad)
    with pytest.raises(SystemExit) as e:
        main(["trial", "turning", "--fmu", str(bad), "--duration", "200"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and f"--fmu {bad}: no such file" in err and len(err.strip().splitlines()) == 1
    assert not bad.exists()
