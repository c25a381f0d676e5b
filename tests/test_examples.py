"""Each example is a function run(...) -> result; the tests run them through the FMU and check the result."""
from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from shipfmu.tools.metrics import TURNING_SUMMARY, ZIGZAG_SUMMARY

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_turning_circle_example(fmu, tmp_path, capsys):
    res = load("turning_circle").run(fmu=fmu, out=tmp_path / "turn.png")
    text = capsys.readouterr().out
    for k in TURNING_SUMMARY:
        assert k in text
    m = res["metrics"]
    assert 3.5 * 175 < m["tactical_diameter_180_m"] < 4.6 * 175 and m["steady_heel_deg"] < 0
    assert Path(res["plot"]).stat().st_size > 20_000


def test_zigzag_example_port_first(fmu, tmp_path, capsys):
    res = load("zigzag").run(fmu=fmu, out=tmp_path / "zz.png", first=-1, stop_time=300.0)
    text = capsys.readouterr().out
    for k in ZIGZAG_SUMMARY:
        assert k in text
    m = res["metrics"]
    assert len(res["reversals"]) >= 2
    assert res["run"]["psi"][res["run"]["time"] < 60].min() < 0, "port first"
    assert 3.0 < m["first_overshoot_deg"] < 10.0 and m["time_to_first_execute_s"] == pytest.approx(41.0, abs=2.0)
    assert Path(res["plot"]).stat().st_size > 20_000


def test_cli_build_and_modeldescription(tmp_path):
    out = tmp_path / "x.fmu"
    r = subprocess.run([sys.executable, "-m", "shipfmu.cli", "build", "-o", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert out.is_file()
    xml = tmp_path / "md.xml"
    r = subprocess.run([sys.executable, "-m", "shipfmu.cli", "modeldescription", "-o", str(xml)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    from shipfmu.fmu.modeldescription import render
    assert xml.read_text() == render()


def test_free_surface_example(tmp_path):
    res = load("free_surface").run(out=tmp_path / "fs.png", n=201)
    assert Path(res["plot"]).stat().st_size > 20_000
    # the paper's finding that the simplified forms suffice to Fn 0.4: within 2 %
    assert max(res["max_rel_diff"].values()) < 0.02


def test_environment_example(fmu, tmp_path, capsys):
    """The environment figures of docs/INTERFACE.md: the circle drifts by V_c t, the beam wind heels to leeward."""
    res = load("environment").run(fmu=fmu, out_dir=tmp_path)
    assert "drift after 900 s 900.0 m" in capsys.readouterr().out
    beam = res["beam"]
    assert max(beam["phi"]) > 0.05 and min(beam["v"][5:]) > 0.0  # leeward: starboard down, drifting to starboard
    assert all(Path(p).stat().st_size > 20_000 for p in res["plots"])
