"""The OSP example system in libcosim (libcosimpy): ship + heading autopilot + earth-fixed load FMU."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from fmihost import Host
from shipfmu import native

OSP = Path(__file__).resolve().parent.parent / "examples" / "osp"
sys.path.insert(0, str(OSP))
import run_osp  # noqa: E402

STOP, H = 600.0, 0.01


@pytest.fixture(scope="module")
def system(tmp_path_factory):
    d = run_osp.build(tmp_path_factory.mktemp("osp"))
    return d, run_osp.run(d, STOP, sample_every=10.0)


def replica(fmu, stop=STOP, h=H):
    """The same system stepped by a plain Python master in libcosim's fixed-step order:
    outputs at t_k are copied to the connected inputs, then every model steps t_k -> t_k + h."""
    from autopilot_fmu import Autopilot
    from current_fmu import CurrentLoad
    ap, load = Autopilot(instance_name="ap"), CurrentLoad(instance_name="load")
    ap.psi_order1, ap.t_change, load.F_east = math.radians(30.0), 60.0, 1.5e5
    ship = Host(fmu)
    samples = {}
    for k in range(int(round(stop / h))):
        o = ship.out()
        ship.set("rudder", ap.rudder)
        ship.set("X_ext", load.X_ext)
        ship.set("Y_ext", load.Y_ext)
        ap.psi, ap.r, load.psi = o["psi"], o["r"], o["psi"]
        t = k * h
        ship.s.doStep(t, h)
        ap.do_step(t, h)
        load.do_step(t, h)
        if (k + 1) % 1000 == 0:
            samples[round((k + 1) * h)] = ship.out()
    ship.close()
    return samples


def test_autopilot_course_change_under_side_load(system):
    _, res = system
    psi = [math.degrees(p) for p in res["psi"]]
    assert abs(psi[-1] - 30.0) < 0.5, "settled on the new course"
    assert max(psi) < 40.0, "overshoot bounded"
    assert abs(psi[4]) < 0.5, "held the old course before t_change = 60 s"
    # 150 kN from the West: the ship is set to the East of its heading line and holds starboard rudder
    assert res["rudder_angle"][-1] > math.radians(0.3)
    heading_line_y = res["x"][-1] * math.tan(math.radians(30.0))
    assert res["y"][-1] > 0.5 * heading_line_y


def test_libcosim_run_matches_a_plain_python_master(system, fmu):
    """libcosim's data exchange reproduced by hand: the same track to rounding."""
    _, res = system
    ref = replica(fmu, stop=200.0)  # through the course change; the hand loop is slow
    for t, o in ref.items():
        i = res["time"].index(float(t))
        assert res["x"][i] == pytest.approx(o["x"], abs=1e-6)
        assert res["y"][i] == pytest.approx(o["y"], abs=1e-6)
        assert res["psi"][i] == pytest.approx(o["psi"], abs=1e-9)


def test_osp_model_description_groups_the_ship_variables():
    from xml.etree import ElementTree as ET
    from shipfmu.variables import BY_NAME
    root = ET.parse(OSP / "Ship_OspModelDescription.xml").getroot()
    ns = {"o": "https://open-simulation-platform.com/OspModelDescription/1.0.0"}
    groups = {g.get("name"): (g.tag.split("}")[1], [v.get("ref") for v in g.findall("o:Variable", ns)])
              for g in root.find("o:VariableGroups", ns)}
    for kind in ("LinearDisplacement", "AngularDisplacement", "LinearVelocity", "AngularVelocity", "ShaftSpeed",
                 "Force", "Torque"):
        assert kind in {k for k, _ in groups.values()}
    for _, refs in groups.values():
        assert 1 <= len(refs) <= 3 and all(r in BY_NAME for r in refs)
    assert groups["position"][1] == ["x", "y"] and groups["shaft_speed"][1] == ["shaft_rpm"]


@pytest.mark.skipif(native.have_compiler() is not None, reason=f"native FMU not buildable here: {native.have_compiler()}")
def test_the_native_ship_in_libcosim_sails_the_same_track(system, tmp_path):
    """run_osp.py --native: the ship is the native FMU (ShipNative, no Python in it). The example runs as a
    command without LD_PRELOAD or PYTHONHOME, and the system's track equals the pythonfmu ship's."""
    d = tmp_path / "osp_native"
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONHOME")}
    r = subprocess.run([sys.executable, str(OSP / "run_osp.py"), "--native", "--dir", str(d), "--stop", "100"],
                       capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[-1].startswith("t = 100 s: x = ")  # (libcosim logs to stdout before it)
    assert native.model_identifier(d / "Ship.fmu") == "ShipNative"
    res = run_osp.run(d, STOP, sample_every=10.0)
    _, ref = system
    assert res["time"] == ref["time"]
    for n in run_osp.TRACKED:
        assert res[n] == pytest.approx(ref[n], rel=1e-12, abs=1e-12), n
    assert abs(math.degrees(res["psi"][-1]) - 30.0) < 0.5
