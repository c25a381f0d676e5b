"""Several ships in one bench loop (--scenario), through the real FMUs (pythonfmu and native together).

No assertion depends on the machine's speed or load: the runs are --afap, or wait for counted
events (an order accepted, simulated time gone by) and then check the record and the counters.

- a two-ship scenario end to end: both start where the scenario says (x0/y0 or position), each
  record has lat, lon, each ship's NMEA goes to its own port only, pynmea2 decodes every sentence;
- AIS on both ships' ports (own !AIVDO, the other's !AIVDM) and on the AIS port (both !AIVDM), pyais
  decodes every message to the record's values at AIS resolution (test_bench_ais.py has the units);
- each ship obeys orders on its own port only;
- a bad scenario (unknown key, bad value, duplicate name / MMSI / port, bad TOML) is one line naming
  the ship, the key and the value, exit 2, nothing run.
"""
from __future__ import annotations

import datetime as dt
import json
import math
import socket
import threading
import time
from pathlib import Path

import nmea_iec  # noqa: F401 - registers HTC and HTD with pynmea2 (split() decodes every sentence)
import numpy as np
import pyais
import pynmea2
import pytest

from shipfmu.bench import __main__ as bench_main
from shipfmu.bench import scenario
from shipfmu.bench.autopilot import Autopilot
from shipfmu.bench.nmea import KNOT, radii, xy_to_latlon
from shipfmu.bench.config import BenchConfig, ShipConfig
from shipfmu.bench.runner import Bench
from bench_helpers import load_csv, receiver

LOCAL = "127.0.0.1"
GIVE_UP = 120.0
START = "2026-03-01T12:00:00Z"
START_UTC = dt.datetime(2026, 3, 1, 12, 0, 0, tzinfo=dt.timezone.utc).timestamp()


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    from native_helpers import REASON, build_once
    if REASON is not None:
        pytest.skip(f"native FMU not buildable here: {REASON}")
    return build_once(tmp_path_factory)


def drain(rx) -> list:
    out = []
    while True:
        try:
            out.append(rx.recv(512).decode("ascii"))
        except socket.timeout:
            return out


def split(datagrams: list) -> tuple[list, list]:
    """(NMEA sentences decoded by pynmea2, AIS messages decoded by pyais (talker, fragments assembled))."""
    sentences, ais, pending = [], [], []
    for d in datagrams:
        assert d.endswith("\r\n") and d.count("\r\n") == 1, d  # one sentence per datagram
        if d.startswith("$"):
            sentences.append(pynmea2.parse(d, check=True))
            continue
        assert d.startswith(("!AIVDO", "!AIVDM")), d
        fields = d.split(",")
        pending.append(d.strip())
        if fields[1] == fields[2]:  # the last fragment
            ais.append((d[1:6], pyais.decode(*pending)))
            pending = []
    assert not pending
    return sentences, ais


def write_scenario(path, ports, extra_a="", extra_b="", head=""):
    """ALPHA runs the "python" FMU, BRAVO the "native" one: the files come from --fmu and --native-fmu."""
    path.write_text(f"""
step = 0.1
duration = 40
origin = [57.5, 11.5]
ais_out = ["{LOCAL}:{ports['ais']}"]
{head}
[[ship]]
name = "ALPHA"
mmsi = 265000001
call_sign = "SALPH"
destination = "GOTEBORG"
fmu = "python"
x0 = 0.0
y0 = -3000.0
psi0 = 90.0
nmea_out = ["{LOCAL}:{ports['a']}"]
cmd_in = "off"
{extra_a}
[[ship]]
name = "BRAVO"
mmsi = 265000002
call_sign = "SBRAV"
fmu = "native"
position = [57.47, 11.5]
psi0 = 0.0
rpm = 60
nmea_out = ["{LOCAL}:{ports['b']}"]
cmd_in = "off"
{extra_b}
""")
    return path


def test_a_two_ship_scenario_end_to_end(fmu, native_fmu, tmp_path):
    """ALPHA (pythonfmu) and BRAVO (native), 40 s as fast as possible: each starts where the scenario says,
    each ship's NMEA reaches its port only, AIS goes where it should, and decodes to the record's values."""
    rx = {k: receiver() for k in ("a", "b", "ais")}
    ports = {k: s.getsockname()[1] for k, s in rx.items()}
    toml = write_scenario(tmp_path / "two.toml", ports)
    rec, js = tmp_path / "rec", tmp_path / "two.json"
    try:
        assert bench_main.main(["--scenario", str(toml), "--fmu", str(fmu), "--native-fmu", str(native_fmu), "--afap", "--start-utc", START, "--sentences",
                                "RMC:1,HDT:1", "--record-dir", str(rec), "--stats-json", str(js)]) == 0
        got = {k: drain(s) for k, s in rx.items()}
    finally:
        for s in rx.values():
            s.close()
    a, b = load_csv(rec / "ALPHA.csv"), load_csv(rec / "BRAVO.csv")
    # where the scenario says: ALPHA at x0, y0; BRAVO at position = [57.47, 11.5] about the origin
    assert (a["x"][0], a["y"][0], math.degrees(a["psi"][0])) == pytest.approx((0.0, -3000.0, 90.0), abs=1e-6)
    assert b["lat"][0] == pytest.approx(57.47, abs=1e-9) and b["lon"][0] == pytest.approx(11.5, abs=1e-9)
    assert b["x"][0] == pytest.approx(-math.radians(0.03) * radii(57.5)[0], abs=1e-4)  # 0.03 deg South
    assert a["shaft_rpm"][-1] == pytest.approx(70.0) and b["shaft_rpm"][-1] == pytest.approx(60.0)
    for r in (a, b):  # the record's lat, lon are the sentences' position
        assert len(r["time"]) == 401 and r["time"][-1] == pytest.approx(40.0)
        lat, lon = xy_to_latlon(r["x"][-1], r["y"][-1], 57.5, 11.5)
        assert (r["lat"][-1], r["lon"][-1]) == pytest.approx((lat, lon), abs=1e-9)
    assert a["y"][-1] > -3000.0 + 250.0 and b["x"][-1] > b["x"][0] + 200.0  # East, and North
    s = json.loads(js.read_text())
    assert [sh["name"] for sh in s["ships"]] == ["ALPHA", "BRAVO"] and s["steps"] == 401

    # NMEA: every sentence decodes; each ship's position on its own port only (41 RMC, t = 0..40 s)
    for key, r in (("a", a), ("b", b)):
        nm, _ = split(got[key])
        rmc = [m for m in nm if m.sentence_type == "RMC"]
        assert len(rmc) == 41 and len([m for m in nm if m.sentence_type == "HDT"]) == 41
        t = np.round(r["time"], 6)
        for n, m in enumerate(rmc):
            i = int(np.flatnonzero(t == n)[0])
            assert m.latitude == pytest.approx(r["lat"][i], abs=1e-7)
            assert m.longitude == pytest.approx(r["lon"][i], abs=1e-7)
    assert not [d for d in got["ais"] if d.startswith("$")]  # the AIS port has AIS only

    # AIS: own ship !AIVDO, the other !AIVDM on each ship's port; both !AIVDM on the AIS port
    mm = {"ALPHA": 265000001, "BRAVO": 265000002}
    _, on_a = split(got["a"])
    _, on_b = split(got["b"])
    _, on_ais = split(got["ais"])
    assert {(t, m.mmsi) for t, m in on_a} == {("AIVDO", mm["ALPHA"]), ("AIVDM", mm["BRAVO"])}
    assert {(t, m.mmsi) for t, m in on_b} == {("AIVDO", mm["BRAVO"]), ("AIVDM", mm["ALPHA"])}
    assert {(t, m.mmsi) for t, m in on_ais} == {("AIVDM", mm["ALPHA"]), ("AIVDM", mm["BRAVO"])}
    assert len(on_ais) == len(on_a) == len(on_b) == s["ais"]["position"] + s["ais"]["static"]
    assert s["ais"]["static"] == 2  # at the start (the next after 6 min)
    # 14.2 kn (ALPHA): every 6 s; 12 kn at 60 rpm (BRAVO): every 10 s, staggered by half of it
    pos = {n: [m for t, m in on_ais if m.msg_type == 1 and m.mmsi == mm[n]] for n in mm}
    assert [m.second for m in pos["ALPHA"]] == [0, 6, 12, 18, 24, 30, 36]
    assert [m.second for m in pos["BRAVO"]] == [0, 5, 15, 25, 35]
    for name, r in (("ALPHA", a), ("BRAVO", b)):
        t = np.round(r["time"], 6)
        for m in pos[name]:
            i = int(np.flatnonzero(t == m.second)[0])
            assert m.lat == pytest.approx(r["lat"][i], abs=0.5 / 600000 + 0.5e-6)  # 1/10000 min, then pyais' 1e-6 deg
            assert m.lon == pytest.approx(r["lon"][i], abs=0.5 / 600000 + 0.5e-6)
            assert m.speed == pytest.approx(r["sog"][i] / KNOT, abs=0.05 + 1e-9)
            assert abs((m.course - math.degrees(r["cog"][i]) + 180.0) % 360.0 - 180.0) <= 0.05 + 1e-6
            assert abs((m.heading - math.degrees(r["psi"][i]) + 180.0) % 360.0 - 180.0) <= 0.5
            assert m.status == 0 and m.turn == 0.0
        static = [m for t, m in on_ais if m.msg_type == 5 and m.mmsi == mm[name]]
        assert len(static) == 1 and static[0].shipname == name and static[0].ship_type == 70
        assert (static[0].to_bow, static[0].to_stern, static[0].to_port, static[0].to_starboard) == (88, 87, 13, 13)
        assert static[0].draught == 8.5 and static[0].imo == 0
    assert [m.destination for t, m in on_ais if m.msg_type == 5] in (["GOTEBORG", ""], ["", "GOTEBORG"])


def test_each_ship_obeys_orders_on_its_own_port_only(fmu, native_fmu, tmp_path):
    """Orders to ALPHA's port move ALPHA's rudder only, orders to BRAVO's move BRAVO's rpm only (and
    BRAVO's autopilot takes a course there). The run waits for the orders to be counted, then for
    simulated time to pass, and stops: the record says the rest."""
    rec = tmp_path / "rec"
    ships = [ShipConfig(fmu=fmu, name="ALPHA", mmsi=265000001, call_sign="SALPH", psi0_deg=90.0, y0=-3000.0,
                        nmea_out=[], cmd_in=(LOCAL, 0), where="ship 'ALPHA'"),
             ShipConfig(fmu=native_fmu, name="BRAVO", mmsi=265000002, call_sign="SBRAV", x0=-3000.0,
                        nmea_out=[], cmd_in=(LOCAL, 0), autopilot=Autopilot(), course_deg=0.0,
                        where="ship 'BRAVO'")]
    cfg = BenchConfig(fmu=fmu, ships=ships, rtf=20.0, sentences={"RMC": 1.0}, start_utc=START_UTC,
                      cmd_timeout=0.0, record_dir=rec, announce=False)
    bench = Bench(cfg)
    th = threading.Thread(target=bench.run)
    th.start()
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        assert bench.ready.wait(GIVE_UP)
        alpha, bravo = bench.ships
        tx.sendto(b"rudder=10 rpm=80", alpha.cmd_address)
        tx.sendto(b"rpm=90 course=20", bravo.cmd_address)
        tx.sendto(b"rudder=5", bravo.cmd_address)  # refused: BRAVO's autopilot has the rudder
        end = time.monotonic() + GIVE_UP
        while (alpha.counts["accepted"] < 1 or bravo.counts["accepted"] < 1 or bravo.counts["refused"] < 1) \
                and time.monotonic() < end:
            time.sleep(0.02)
        t_orders = bench.t
        while bench.t < t_orders + 5.0 and time.monotonic() < end:  # 5 s simulated with the orders
            time.sleep(0.02)
    finally:
        bench.stop()
        th.join(GIVE_UP)
        tx.close()
    assert alpha.counts["accepted"] == 1 and alpha.counts["datagrams"] == 1
    assert bravo.counts["accepted"] == 1 and bravo.counts["refused"] == 1 and bravo.counts["datagrams"] == 2
    a, b = load_csv(rec / "ALPHA.csv"), load_csv(rec / "BRAVO.csv")
    # (the orders may come before step 0 or later: the loop reads them whenever they are there)
    assert set(np.round(np.degrees(a["rudder_cmd"]), 6)) <= {0.0, 10.0} and np.degrees(a["rudder_cmd"][-1]) == pytest.approx(10.0)
    assert set(a["rpm_cmd"]) <= {70.0, 80.0} and a["rpm_cmd"][-1] == 80.0
    assert set(b["rpm_cmd"]) <= {70.0, 90.0} and b["rpm_cmd"][-1] == 90.0
    assert np.degrees(b["course_cmd"][-1]) == pytest.approx(20.0) and np.all(np.isnan(a["course_cmd"]))
    assert b["rudder_cmd"][-1] > 0.0  # BRAVO's autopilot turns it to starboard, towards 020
    assert len(a["time"]) == len(b["time"]) and np.array_equal(a["time"], b["time"])  # one loop


def test_heading_orders_and_htd_per_ship(fmu, native_fmu, tmp_path):
    """An HTC heading order on BRAVO's port steers BRAVO's autopilot (its record's course_cmd is HTC's
    heading, its rudder within HTC's 15 deg limit); only BRAVO, which has an autopilot, reports HTD;
    ALPHA (no autopilot) refuses the same HTC and holds its rudder order."""
    rec, rx_a, rx_b = tmp_path / "rec", receiver(), receiver()
    ships = [ShipConfig(fmu=native_fmu, name="ALPHA", mmsi=265000001, call_sign="SALPH", psi0_deg=90.0,
                        y0=-3000.0, nmea_out=[rx_a.getsockname()], cmd_in=(LOCAL, 0), where="ship 'ALPHA'"),
             ShipConfig(fmu=fmu, name="BRAVO", mmsi=265000002, call_sign="SBRAV", x0=-3000.0,
                        nmea_out=[rx_b.getsockname()], cmd_in=(LOCAL, 0), autopilot=Autopilot(), course_deg=0.0,
                        where="ship 'BRAVO'")]
    cfg = BenchConfig(fmu=fmu, ships=ships, rtf=20.0, sentences={"RMC": 1.0, "HTD": 1.0}, start_utc=START_UTC,
                      cmd_timeout=0.0, record_dir=rec, announce=False)
    bench = Bench(cfg)
    th = threading.Thread(target=bench.run)
    th.start()
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    htc = b"$ECHTC,V,,,S,N,15.0,,,,90.0,,,T*67\r\n"
    try:
        assert bench.ready.wait(GIVE_UP)
        alpha, bravo = bench.ships
        tx.sendto(htc, alpha.cmd_address)
        tx.sendto(htc, bravo.cmd_address)
        end = time.monotonic() + GIVE_UP
        while (bravo.counts["accepted"] < 1 or alpha.counts["refused"] < 1) and time.monotonic() < end:
            time.sleep(0.02)
        t_orders = bench.t
        while bench.t < t_orders + 20.0 and time.monotonic() < end:
            time.sleep(0.02)
    finally:
        bench.stop()
        th.join(GIVE_UP)
        tx.close()
    got_a, got_b = drain(rx_a), drain(rx_b)
    rx_a.close(), rx_b.close()
    assert alpha.counts["refused"] == 1 and alpha.counts["accepted"] == 0
    assert bravo.counts["accepted"] == 1 and bravo.orders.mode == "heading"
    b = load_csv(rec / "BRAVO.csv")
    assert np.degrees(b["course_cmd"][-1]) == pytest.approx(90.0)
    assert np.max(np.abs(np.degrees(b["rudder_cmd"]))) <= 15.0 + 1e-6 and np.degrees(b["rudder_cmd"][-1]) > 5.0
    nm_a, _ = split(got_a)
    nm_b, _ = split(got_b)
    assert not [m for m in nm_a if m.sentence_type == "HTD"]
    htd = [d for d in got_b if d[3:6] == "HTD"]
    assert htd and htd[-1].split(",")[4] == "S" and float(htd[-1].split(",")[10]) == pytest.approx(90.0)


def bad(tmp_path, body: str, capsys, *extra):
    p = tmp_path / "bad.toml"
    p.write_text(body)
    assert bench_main.main(["--scenario", str(p), "--afap", "--duration", "1", *map(str, extra)]) == 2
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and err.startswith(f"shipfmu bench: error: scenario {p}: ") and out == "", err
    return err


SHIP = """
[[ship]]
name = "ALPHA"
mmsi = 265000001
call_sign = "SALPH"
nmea_out = "127.0.0.1:10210"
"""
SHIP_B = SHIP.replace("ALPHA", "BRAVO").replace("265000001", "265000002").replace("10210", "10220")


@pytest.mark.parametrize("body, message", [
    ("stepp = 0.1\n" + SHIP, "unknown key 'stepp' (known: step, "),
    (SHIP + "rmp = 80\n", "ship 'ALPHA': unknown key 'rmp' (known: name, "),
    (SHIP + "rpm = 200\n", "ship 'ALPHA': rpm = 200.0 must be in [0, 160] rpm"),
    (SHIP + "rpm = \"fast\"\n", "ship 'ALPHA': rpm = 'fast' is not a number"),
    (SHIP + "GM = nan\n", "ship 'ALPHA': GM = nan is not a finite number"),
    (SHIP + "rudder = 40\n", "ship 'ALPHA': rudder = 40 deg outside +-35 deg (rudder_max)"),
    (SHIP + "roll_model = \"wobbly\"\n", "ship 'ALPHA': roll_model = 'wobbly': one of sohn_kim, son_nomoto"),
    (SHIP + "cmd_in = \"10.0.0.1:10111\"\n", "ship 'ALPHA': cmd_in 10.0.0.1:10111: not a loopback address"),
    (SHIP + "course = 10\n", "ship 'ALPHA': course without autopilot = true"),
    (SHIP + "position = [91, 0]\n", "ship 'ALPHA': position latitude = 91.0 must be in (-90, 90) deg"),
    (SHIP.replace("265000001", "12345"), "ship 'ALPHA': mmsi = 12345 is not a ship station's MMSI"),
    (SHIP.replace('"ALPHA"', '"Alpha"'), "ship 'Alpha': name = 'Alpha' has 'l', not in the AIS 6-bit alphabet"),
    (SHIP.replace('"SALPH"', '"SALPHAXY"'), "ship 'ALPHA': call_sign = 'SALPHAXY' is 8 characters (at most 7)"),
    (SHIP.replace('call_sign = "SALPH"\n', ""), "ship 'ALPHA': no call_sign (required)"),
    ("step = 0\n" + SHIP, "step = 0.0 must be in [0.001, 10] s"),
    ("origin = [57.5]\n" + SHIP, "origin = [57.5] is not [LAT, LON] in degrees"),
    ("ais_out = [\"example.com:1\"]\n" + SHIP, "ais_out: address 'example.com:1': HOST must be a numeric IPv4"),
    ("[sentences]\nFOO = 1\n" + SHIP, "sentences: 'FOO' unknown; known: GGA"),
    ("step = 0.1\n", "no ships ([[ship]] tables)"),
    ("step = = 0.1\n" + SHIP, "not valid TOML: "),
    (SHIP + SHIP_B.replace('"BRAVO"', '"ALPHA"'), "two ships named 'ALPHA'"),
    (SHIP + SHIP_B.replace("265000002", "265000001"), "ship 'BRAVO': mmsi 265000001 is also ship 'ALPHA''s"),
    (SHIP + SHIP_B.replace("10220", "10210"),
     "ship 'BRAVO': nmea_out 127.0.0.1:10210 is also ship 'ALPHA''s nmea_out (each ship needs its own ports)"),
    (SHIP + "cmd_in = \"127.0.0.1:10230\"\n" + SHIP_B + "cmd_in = \"127.0.0.1:10230\"\n",
     "ship 'BRAVO': cmd_in 127.0.0.1:10230 is also ship 'ALPHA''s cmd_in"),
    (SHIP + "fmu = \"absent.fmu\"\n", "ship 'ALPHA': fmu = 'absent.fmu': a path, and fmu names the FMU kind, "
                                     "\"python\" or \"native\" (the files come from --fmu and --native-fmu; "
                                     "--allow-scenario-fmu runs an FMU from the scenario's own folder)"),
    ("current = 1.0\n" + SHIP, "current = 1.0 is not a string"),
    (SHIP + "dimensions = [88, 87, 13]\n", "ship 'ALPHA': dimensions = [88, 87, 13] is not [A, B, C, D]"),
    (SHIP + "dimensions = [88, 87, 13, 12.5]\n", "ship 'ALPHA': dimensions = [88, 87, 13, 12.5] is not [A, B, C, D]"),
    (SHIP + "dimensions = [600, 87, 13, 13]\n", "ship 'ALPHA': dimensions = 600,87,13,13 has A = 600 m, outside "
                                                "[0, 511] m (what AIS type 5 can say)"),
    (SHIP + "dimensions = [88, 87, 13, 64]\n", "ship 'ALPHA': dimensions = 88,87,13,64 has D = 64 m, outside [0, 63]"),
    (SHIP + "draught = 26\n", "ship 'ALPHA': draught = 26.0 is outside [0, 25.5] m"),
    (SHIP + "draught = \"deep\"\n", "ship 'ALPHA': draught = 'deep' is not a number"),
    (SHIP + "ship_type = 100\n", "ship 'ALPHA': ship_type = 100 is outside [0, 99]"),
    (SHIP + "ship_type = 7.5\n", "ship 'ALPHA': ship_type = 7.5 is not an integer"),
    (SHIP + "position = [-57.5, 11.5]\n", "ship 'ALPHA': position = [-57.5, 11.5] is -12807412 m North, 0 m East of "
                                          "the origin 57.5, 11.5: the FMU's start position must be in [-1e+07, 1e+07] m"),
    ("start_utc = 9999-12-31T23:59:59Z\nduration = 10\n" + SHIP,
     "start_utc (or --start-utc) + duration: UTC time 253402300800.0 s outside the years 1 to 9999"),
    (SHIP + "rudder_max = 10\nautopilot = true\nap_rudder_limit = 12\n",
     "ship 'ALPHA': ap_rudder_limit = 12.0 must be in (0, rudder_max = 10]"),
    # a ship's output to a command port: its sentences come back as refused orders
    (SHIP + "cmd_in = \"127.0.0.1:10210\"\n", "ship 'ALPHA': nmea_out 127.0.0.1:10210 is its own cmd_in "
                                              "127.0.0.1:10210: its own sentences would come back as refused orders"),
    (SHIP + SHIP_B + "cmd_in = \"127.0.0.1:10210\"\n", "ship 'BRAVO': cmd_in 127.0.0.1:10210 is also ship "
                                                      "'ALPHA''s nmea_out (one's sentences would come to the other"),
    (SHIP + "waves = \"4,99,90\"\n", "ship 'ALPHA': waves = '4,99,90': Tp 99.0 must be in [3, 30] s"),
    (SHIP + "waves = \"4,10\"\n", "ship 'ALPHA': waves = '4,10' is not Hs,Tp,DIR[,gamma,spreading,seed]"),
    (SHIP + "waves = 4\n", "ship 'ALPHA': waves = 4 is not a string"),
    (SHIP + "regular = \"12,5,0\"\n", "ship 'ALPHA': regular = '12,5,0': H = 12.0 m with T = 5.0 s is steeper than "
                                       "waves can be: H/lambda = 0.307 above 0.143"),
    (SHIP + "waves = \"4,10,0\"\nregular = \"2,8,0\"\n", "ship 'ALPHA': waves and regular: one or the other"),
    (SHIP + "ais_own = \"no\"\n", "ship 'ALPHA': ais_own = 'no' is not true or false"),
    ("ais_out = \"127.0.0.1:10230\"\n" + SHIP + SHIP_B + "cmd_in = \"127.0.0.1:10230\"\n",
     "ais_out (or --ais-out) 127.0.0.1:10230 is ship 'BRAVO''s cmd_in 127.0.0.1:10230: its own AIS reports would"),
])
def test_a_bad_scenario_is_one_line_naming_it(tmp_path, capsys, body, message):
    err = bad(tmp_path, body, capsys)
    assert message in err and err.count("scenario ") == 1, err  # once: not the file twice


def test_a_scenario_fmu_that_is_no_fmu_names_the_file_the_ship_and_the_key(tmp_path, capsys):
    (tmp_path / "junk.fmu").write_bytes(b"not a zip")
    err = bad(tmp_path, SHIP + "fmu = \"junk.fmu\"\ncmd_in = \"off\"\n", capsys, "--allow-scenario-fmu")
    assert f"scenario {tmp_path / 'bad.toml'}: ship 'ALPHA': fmu {tmp_path / 'junk.fmu'}: cannot load it: " in err, err
    assert "--fmu" not in err


def test_a_scenario_command_port_in_use_names_the_ships_cmd_in(fmu, tmp_path, capsys):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind((LOCAL, 0))
        port = busy.getsockname()[1]
        err = bad(tmp_path, SHIP + f"cmd_in = \"127.0.0.1:{port}\"\n", capsys, "--fmu", fmu)
    assert (f"ship 'ALPHA': cmd_in: cannot listen on 127.0.0.1:{port}: address already in use (another bench? its "
            "cmd_in sets the address, off for none)") in err and "--cmd-in" not in err, err


def test_rudder_max_alone_limits_the_autopilot_to_it(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SHIP + "rudder_max = 10\nautopilot = true\n")
    ship = scenario.load(p).ships[0]
    assert ship.autopilot.rudder_limit == pytest.approx(math.radians(10.0))
    p.write_text(SHIP + "autopilot = true\n")
    assert scenario.load(p).ships[0].autopilot.rudder_limit == pytest.approx(math.radians(20.0))


def test_a_scenario_path_is_relative_to_its_file(tmp_path, capsys):
    (tmp_path / "sub").mkdir()
    err = bad(tmp_path, SHIP + "fmu = \"sub/none.fmu\"\n", capsys, "--allow-scenario-fmu")
    assert f"fmu {tmp_path / 'sub' / 'none.fmu'}: no such file" in err


def test_a_scenario_does_not_choose_the_code_that_runs(fmu, tmp_path, capsys):
    """fmu names a kind; the files come from the command line. A path (an FMU copied anywhere, whose slave runs
    as the bench's user) is refused without --allow-scenario-fmu, and outside the scenario's folder with it."""
    import shutil
    copy = tmp_path / "copy.fmu"
    shutil.copy(fmu, copy)
    err = bad(tmp_path, SHIP + f"fmu = \"{copy}\"\n", capsys, "--fmu", fmu)
    assert f"ship 'ALPHA': fmu = '{copy}': a path, and fmu names the FMU kind" in err, err
    (tmp_path / "sc").mkdir()
    for value in (str(copy), "../copy.fmu"):
        p = tmp_path / "sc" / "s.toml"
        p.write_text(SHIP + f"fmu = \"{value}\"\n")
        assert bench_main.main(["--scenario", str(p), "--afap", "--duration", "1", "--allow-scenario-fmu"]) == 2
        err = capsys.readouterr().err
        assert err == (f"shipfmu bench: error: scenario {p}: ship 'ALPHA': fmu = '{value}' is {copy}, outside the "
                       f"scenario's folder {tmp_path / 'sc'} (--allow-scenario-fmu allows an FMU from that folder "
                       "only)\n"), err
    p = tmp_path / "ok.toml"
    p.write_text(SHIP + "fmu = \"copy.fmu\"\n")
    assert scenario.load(p, allow_fmu_paths=True).ships[0].fmu == copy  # its own folder, allowed
    p.write_text(SHIP + "fmu = \"native\"\n" + SHIP_B)
    s = scenario.load(p, fmus={"python": fmu, "native": copy})
    assert [sh.fmu for sh in s.ships] == [copy, fmu] and scenario.load(p).ships[1].fmu == scenario.BUILT["python"]
    for args, says in ((["--native-fmu", str(copy)], "--native-fmu goes with --scenario"),
                       (["--allow-scenario-fmu"], "--allow-scenario-fmu goes with --scenario")):
        assert bench_main.main(["--fmu", str(fmu), "--afap", "--duration", "1", "--cmd-in", "off", *args]) == 2
        assert says in capsys.readouterr().err
    assert bench_main.main(["--scenario", str(p), "--native-fmu", str(tmp_path / "none.fmu")]) == 2
    assert capsys.readouterr().err == f"shipfmu bench: error: --native-fmu {tmp_path / 'none.fmu'}: no such file\n"


def test_per_ship_options_with_a_scenario_are_refused(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text(SHIP)
    assert bench_main.main(["--scenario", str(p), "--rpm", "80"]) == 2
    err = capsys.readouterr().err
    assert err == (f"shipfmu bench: error: --rpm sets one ship: with --scenario {p} each ship's comes from the "
                   "scenario file\n")
    for option, value in (("--ais-dimensions", "88,87,13,13"), ("--draught", "8.5"), ("--ship-type", "70")):
        assert bench_main.main(["--scenario", str(p), option, value]) == 2
        assert f"error: {option} sets one ship" in capsys.readouterr().err


def test_the_autopilot_rudder_limit_defaults_to_the_rudder_limit_when_that_is_less():
    import argparse
    from shipfmu.bench.cli import config_from_args, register
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    cfg = config_from_args(parser.parse_args(["bench", "--rudder-max", "10", "--autopilot"]))
    assert cfg.autopilot.rudder_limit == pytest.approx(math.radians(10.0))
    cfg = config_from_args(parser.parse_args(["bench", "--autopilot"]))
    assert cfg.autopilot.rudder_limit == pytest.approx(math.radians(20.0))
    from shipfmu.bench.errors import ConfigError
    with pytest.raises(ConfigError, match="--ap-rudder-limit 20 must be in"):  # given: checked as given
        config_from_args(parser.parse_args(["bench", "--rudder-max", "10", "--autopilot", "--ap-rudder-limit", "20"]))


def test_the_command_line_overrides_the_scenario_loop_settings(tmp_path):
    import argparse
    from shipfmu.bench.cli import config_from_args, register
    p = tmp_path / "s.toml"
    p.write_text("step = 0.2\nduration = 100\norigin = [10, 20]\n" + SHIP + "position = [10.01, 20]\n")
    ap = argparse.ArgumentParser()
    register(ap.add_subparsers(dest="cmd"))
    cfg = config_from_args(ap.parse_args(["bench", "--scenario", str(p)]))
    assert (cfg.step, cfg.duration, cfg.origin, cfg.rtf) == (0.2, 100.0, (10.0, 20.0), 1.0)
    assert cfg.ships[0].x0 == pytest.approx(1105.8, abs=1.0) and cfg.ais_on()
    cfg = config_from_args(ap.parse_args(["bench", "--scenario", str(p), "--step", "0.05", "--afap",
                                          "--origin", "10.01,20"]))
    assert (cfg.step, cfg.duration, cfg.origin, cfg.rtf) == (0.05, 100.0, (10.01, 20.0), None)
    assert cfg.ships[0].x0 == pytest.approx(0.0, abs=1e-6)  # position is kept, about the new origin


def test_a_given_loop_option_overrides_the_scenario_even_at_the_parser_default(tmp_path):
    """--rtf 1 --step 0.1 are the parser's defaults: given, they still win over the file's rtf / step."""
    import argparse
    from shipfmu.bench.cli import config_from_args, register
    p = tmp_path / "s.toml"
    p.write_text("step = 0.2\nrtf = 50\nduration = 100\ncmd_timeout = 5\nmax_age = 3\n" + SHIP)
    ap = argparse.ArgumentParser()
    register(ap.add_subparsers(dest="cmd"))
    cfg = config_from_args(ap.parse_args(["bench", "--scenario", str(p)]))
    assert (cfg.step, cfg.rtf, cfg.cmd_timeout, cfg.max_age) == (0.2, 50.0, 5.0, 3.0)
    cfg = config_from_args(ap.parse_args(["bench", "--scenario", str(p), "--rtf", "1", "--step", "0.1",
                                          "--cmd-timeout", "2", "--max-age", "1"]))
    assert (cfg.step, cfg.rtf, cfg.duration, cfg.cmd_timeout, cfg.max_age) == (0.1, 1.0, 100.0, 2.0, 1.0)


@pytest.mark.parametrize("option", [["--rpm", "70"], ["--rudder", "0"], ["--gm", "0.3"], ["--psi0", "0"],
                                    ["--roll-model", "sohn_kim"], ["--cmd-in", "127.0.0.1:10111"],
                                    ["--mmsi", "265000000"], ["--kp", "1"], ["--ship-name", "SR108"]])
def test_a_per_ship_option_with_a_scenario_is_refused_even_at_its_default(tmp_path, capsys, option):
    from shipfmu.bench.config import DEFAULT_MMSI, DEFAULT_NAME
    option = [{"265000000": str(DEFAULT_MMSI), "SR108": DEFAULT_NAME}.get(v, v) for v in option]
    p = tmp_path / "s.toml"
    p.write_text(SHIP)
    # (--duration 0 --afap: were it not refused, the run would end at once instead of running forever)
    assert bench_main.main(["--scenario", str(p), "--duration", "0", "--afap", *option]) == 2
    assert capsys.readouterr().err == (f"shipfmu bench: error: {option[0]} sets one ship: with --scenario {p} each "
                                       "ship's comes from the scenario file\n")


def test_help_still_shows_the_parser_defaults(capsys):
    assert bench_main.main(["--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "communication step [s], 0.001 to 10 (default 0.1)" in out and "(default 1: real time)" in out
    assert "0-160 (default 70)" in out


def test_the_examples_load():
    for name in ("crossing", "head_on"):
        s = scenario.load(Path(__file__).parents[1] / "examples" / "bench" / f"{name}.toml")
        assert [sh.name for sh in s.ships] == ["ALPHA", "BRAVO"] and s.loop["ais_out"] == [(LOCAL, 10112)]
        cfg = BenchConfig(fmu=s.ships[0].fmu, ships=s.ships, scenario=s.path, **s.loop)
        cfg.validate()


def test_scenario_ais_dimensions_draught_and_type_reach_type_5(tmp_path):
    """dimensions, draught, ship_type of a scenario ship: its station's type 5, as pyais decodes it; the other
    ship keeps the defaults."""
    p = tmp_path / "s.toml"
    p.write_text(SHIP + "dimensions = [200, 50, 20, 12]\ndraught = 14.3\nship_type = 89\n" + SHIP_B)
    s = scenario.load(p)
    bench = Bench(BenchConfig(fmu=s.ships[0].fmu, ships=s.ships, scenario=s.path, **s.loop))
    from shipfmu.bench import ais
    got = []
    for ship in bench.ships:
        lines = ais.sentences(ais.static_payload(ship.station.static), False)
        m = pyais.decode(*[line.strip() for line in lines])
        got.append((m.to_bow, m.to_stern, m.to_port, m.to_starboard, m.draught, m.ship_type))
    assert got == [(200, 50, 20, 12, pytest.approx(14.3), 89), (88, 87, 13, 13, 8.5, 70)]


def plot_tracks():
    import importlib.util
    path = Path(__file__).parents[1] / "examples" / "bench" / "plot_tracks.py"
    spec = importlib.util.spec_from_file_location("plot_tracks", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def write_track(path, t, x, y, psi, wall=None):
    """A --record-dir file: the record columns (zeros but time, wall, x, y, psi) and lat, lon."""
    from shipfmu.bench.outputs import RECORD_COLUMNS
    cols = RECORD_COLUMNS + ["lat", "lon"]
    data = np.zeros((len(t), len(cols)))
    for name, v in (("time", t), ("wall", t * 0.01 if wall is None else wall), ("x", x), ("y", y), ("psi", psi)):
        data[:, cols.index(name)] = v
    np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.9g")


def test_plot_tracks_cpa_is_between_samples_and_says_when_the_run_ended_first():
    pt = plot_tracks()
    t = np.array([0.0, 100.0])
    east = {"time": t, "x": np.zeros(2), "y": np.array([-500.0, 500.0]), "psi": np.full(2, math.pi / 2)}
    north = {"time": t, "x": np.array([-500.0, 500.0]), "y": np.full(2, 30.0), "psi": np.zeros(2)}
    d, tc, pa, pb, closing = pt.cpa(east, north)  # relative motion (-10, 10) m/s from (530, -500) m
    assert d == pytest.approx(30.0 / math.sqrt(2)) and tc == pytest.approx(51.5) and not closing
    assert pa == pytest.approx([15.0, 0.0]) and pb == pytest.approx([30.0, 15.0])
    met = dict(north, y=np.zeros(2))
    assert pt.cpa(east, met)[:2] == pytest.approx((0.0, 50.0))  # ships that meet: 0 m, at the meeting
    stopped = [{k: np.array([v[0], (v[0] + v[1]) / 2]) for k, v in r.items()} for r in (east, north)]
    d, tc, _, _, closing = pt.cpa(*stopped)
    assert closing and tc == 50.0 and d == pytest.approx(30.0)  # the minimum is where the run stopped
    stopped = [{k: np.array([v[0], (v[0] + v[1]) / 2]) for k, v in r.items()} for r in (east, met)]
    assert pt.cpa(*stopped)[0] == 0.0 and not pt.cpa(*stopped)[4]  # met as the run stopped: not "closing"


def test_plot_tracks_plots_the_latest_run_and_names_the_stale_files(tmp_path, capsys):
    import os
    pt = plot_tracks()
    t = np.arange(0.0, 130.0, 10.0)
    write_track(tmp_path / "OLD.csv", t[:7], t[:7] * 7, 0 * t[:7], 0 * t[:7])  # an earlier, shorter run
    os.utime(tmp_path / "OLD.csv", (1e9, 1e9))
    write_track(tmp_path / "ALPHA.csv", t, 0 * t, -900 + 7 * t, np.full(t.size, math.pi / 2))
    write_track(tmp_path / "BRAVO.csv", t, -900 + 7 * t, 0 * t, 0 * t)
    write_track(tmp_path / "CHARLIE.csv", t, 0 * t, 900 - 7 * t, np.full(t.size, -math.pi / 2))
    assert pt.main([str(tmp_path), "-o", str(tmp_path / "f.png")]) == 0
    err = capsys.readouterr().err
    assert err == ("plot_tracks: warning: not plotted: OLD.csv: of another run than ALPHA.csv, BRAVO.csv, "
                   "CHARLIE.csv (other time or wall columns); remove them, or record each run to its own "
                   "directory\n") and (tmp_path / "f.png").stat().st_size > 0
    (tmp_path / "README.csv").write_text("not,a,record\n1,2,3\n")
    empty = tmp_path / "none"
    empty.mkdir()
    assert pt.main([str(empty)]) == 2
    assert "no bench record" in capsys.readouterr().err


def test_plot_tracks_legend_has_every_pair(tmp_path, monkeypatch):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.figure
    pt = plot_tracks()
    t = np.arange(0.0, 210.0, 10.0)
    write_track(tmp_path / "ALPHA.csv", t, 0 * t, -600 + 5 * t, np.full(t.size, math.pi / 2))
    write_track(tmp_path / "BRAVO.csv", t, -600 + 5 * t, 0 * t, 0 * t)
    write_track(tmp_path / "CHARLIE.csv", t, 0 * t + 200, 900 - 5 * t, np.full(t.size, -math.pi / 2))
    saved = []
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda fig, *a, **k: saved.append(fig))
    assert pt.main([str(tmp_path), "-o", str(tmp_path / "f.png")]) == 0
    labels = [x.get_text() for x in saved[0].axes[0].get_legend().get_texts()]
    assert labels == ["ALPHA", "BRAVO", "CHARLIE", "CPA ALPHA–BRAVO: 0 m at t = 120 s",
                      "CPA ALPHA–CHARLIE: 200 m at t = 150 s", "CPA BRAVO–CHARLIE: 71 m at t = 170 s"]
    ax = saved[0].axes[0]  # a ship drawn at every time mark and at the end, and the marks' labels in s
    assert len(ax.patches) == 3 * 5 and "60 s" in [x.get_text() for x in ax.texts]


def test_bench_fleet_caught_up_criterion_is_the_loops_work_and_duration_not_its_lateness():
    """benchmarks/bench_fleet.py: 'caught-up' (formerly 'pace') counts the work of the loop against the step and the
    duration error against one step; 'deadlines' (the default) and 'ship' the lateness (numbers given, no run)."""
    import argparse
    import importlib.util
    path = Path(__file__).parents[1] / "benchmarks" / "bench_fleet.py"
    spec = importlib.util.spec_from_file_location("bench_fleet", path)
    bf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bf)
    args = argparse.Namespace(work_share=0.5, p99_ms=1.0)

    def summary(work_p99, duration_error, late_p99, ship_p99):
        return {"work": {"p99": work_p99}, "duration_error": duration_error, "late": {"p99": late_p99},
                "ships": [{"late": {"p99": 0.0}}, {"late": {"p99": ship_p99}}]}
    # a shared machine: releases 5 ms late at p99, the loop's work 0.64 ms of 100 ms: the bench caught up
    assert bf.criteria(summary(0.64e-3, 0.004, 5e-3, 6e-3), args) == {"deadlines": False, "caught-up": True,
                                                                      "ship": False}
    assert bf.criteria(summary(0.06, 0.004, 0.1e-3, 0.2e-3), args)["caught-up"] is False  # 60 % of the step
    assert bf.criteria(summary(0.01, 0.15, 0.1e-3, 0.2e-3), args)["caught-up"] is False  # fell 1.5 steps behind
    assert bf.criteria(summary(0.01, 0.0, 0.1e-3, 0.2e-3), args) == {"deadlines": True, "caught-up": True,
                                                                     "ship": True}


def test_a_scenario_file_that_is_not_a_small_regular_file_is_one_line(tmp_path, capsys):
    """Deeply nested arrays (tomllib recurses), a file over the size cap, a FIFO (a read would hang) and
    /dev/zero (it would never end): one line, exit 2."""
    import os
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 3000 + "]" * 3000 + "\n")
    big = tmp_path / "big.toml"
    big.write_bytes(b"# " + b"x" * (scenario.MAX_BYTES + 10) + b"\n")
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    for path, needle in ((deep, "nested too deeply"), (big, "larger than 4 MB"), (fifo, "not a regular file"),
                         (Path("/dev/zero"), "not a regular file")):
        assert bench_main.main(["--scenario", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"scenario {path}: " in err and needle in err, err


def test_waves_and_no_own_ais_per_ship(fmu, native_fmu, tmp_path):
    """ALPHA in a JONSWAP sea with ais_own = false, BRAVO in regular waves: each ship's FMU gets its own sea
    (the records' wave_elevation, heave, pitch), ALPHA's port gets BRAVO's !AIVDM and no !AIVDO of its own,
    BRAVO's port both as before; the ready lines say so."""
    rx = {k: receiver() for k in ("a", "b", "ais")}
    ports = {k: sock.getsockname()[1] for k, sock in rx.items()}
    toml = write_scenario(tmp_path / "sea.toml", ports, extra_a='waves = "4,9,45,2.0,0,7"\nais_own = false',
                          extra_b='regular = "2,8,180"')
    rec = tmp_path / "rec"
    try:
        assert bench_main.main(["--scenario", str(toml), "--fmu", str(fmu), "--native-fmu", str(native_fmu), "--afap",
                                "--start-utc", START, "--duration", "30", "--sentences", "RMC:1,PASHR:1",
                                "--record-dir", str(rec)]) == 0
        got = {k: drain(sock) for k, sock in rx.items()}
    finally:
        for sock in rx.values():
            sock.close()
    a, b = load_csv(rec / "ALPHA.csv"), load_csv(rec / "BRAVO.csv")
    for r in (a, b):
        for name in ("wave_elevation", "heave", "pitch"):
            assert np.ptp(r[name]) > 0.0, name  # in its sea
    # regular waves of H 2 m: the elevation at the ship stays within +-H/2 (the encounter changes only the period)
    assert np.abs(b["wave_elevation"]).max() <= 1.0 + 1e-6 and np.ptp(b["wave_elevation"]) > 1.0
    assert not np.allclose(a["wave_elevation"][:50], b["wave_elevation"][:50])
    _, on_a = split(got["a"])
    _, on_b = split(got["b"])
    assert {(t, m.mmsi) for t, m in on_a} == {("AIVDM", 265000002)}  # no own !AIVDO: ais_own = false
    assert {(t, m.mmsi) for t, m in on_b} == {("AIVDO", 265000002), ("AIVDM", 265000001)}
    nm, _ = split(got["a"])
    pashr = [m for m in nm if type(m).__name__ == "ASHRATT"]
    t = np.round(a["time"], 6)
    assert len(pashr) == 31
    for n, m in enumerate(pashr):
        i = int(np.flatnonzero(t == n)[0])
        assert abs(m.heave - a["heave"][i]) <= 0.005 + 1e-9 and abs(m.pitch - math.degrees(a["pitch"][i])) <= 0.005 + 1e-9


def test_scenario_waves_reach_the_fmu_start_values(tmp_path):
    """A scenario's waves / regular text is the command line's: the same Sea, the same FMU parameters."""
    from shipfmu.tools.sea_option import parse
    p = tmp_path / "w.toml"
    p.write_text(SHIP + 'waves = "4,10,-90,2.5,10,42"\n' + SHIP_B + 'regular = "2,8,45"\nais_own = false\n')
    sc = scenario.load(p)
    a, b = sc.ships
    assert a.waves == parse("4,10,-90,2.5,10,42") and a.ais_own is True
    assert a.start_values(BenchConfig(fmu="x").environment())["wave_direction"] == pytest.approx(math.radians(270.0))
    sv = b.start_values(BenchConfig(fmu="x").environment())
    assert (sv["wave_spectrum"], sv["wave_Hs"], sv["wave_Tp"]) == (0, 2.0, 8.0) and b.ais_own is False
    assert sv["wave_direction"] == pytest.approx(math.radians(45.0))


def test_the_first_steps_of_five_ships_with_ais_are_not_late(fmu):
    """Five ships with AIS at RTF 1: pyais is imported and its first encoding done before the clock starts, and
    each step's datagrams are made after the step before, so no ship's sentences of the first 5 steps go out
    more than 50 ms after their deadline (before: 100-360 ms at t = 0, the import inside the timed loop)."""
    ships = [ShipConfig(fmu=fmu, name=f"S{i}", mmsi=265000001 + i, call_sign=f"C{i}", where=f"ship 'S{i}'",
                        x0=1000.0 * i, nmea_out=[(LOCAL, 20009 + i)], cmd_in=None) for i in range(5)]
    b = Bench(BenchConfig(fmu=fmu, ships=ships, rtf=1.0, duration=1.0, announce=False, start_utc=START_UTC))
    s = b.run()
    assert s["ais"]["position"] == 5 and s["ais"]["static"] == 5  # every ship reported at t = 0
    late = [max(sh.stats.late[k] for sh in b.ships) for k in range(5)]
    assert max(late) < 0.05, [f"{x * 1e3:.1f} ms" for x in late]


def test_a_release_only_sends_what_the_step_before_made(fmu):
    """At a release the loop calls no FMU function and formats no sentence (but HTD, the autopilot's state
    then): the outputs and datagrams of step k + 1 are made right after step k (Ship.prepare)."""
    from shipfmu.bench import nmea as bench_nmea
    calls = {"outputs": 0, "sentences": 0}
    ships = [ShipConfig(fmu=fmu, name=f"S{i}", mmsi=265000001 + i, call_sign=f"C{i}", where=f"ship 'S{i}'",
                        x0=1000.0 * i, nmea_out=[(LOCAL, 20019 + i)], cmd_in=None) for i in range(3)]

    class Probe(Bench):
        def _publish(self, k, out, sock):
            st, fmt = self._ship.calls.outputs, bench_nmea.ship_sentence

            def outputs():
                calls["outputs"] += 1
                return st()

            def sentence(*a, **kw):
                calls["sentences"] += 1
                return fmt(*a, **kw)
            self._ship.calls.outputs, bench_nmea.ship_sentence = outputs, sentence
            try:
                super()._publish(k, out, sock)
            finally:
                self._ship.calls.outputs, bench_nmea.ship_sentence = st, fmt
    b = Probe(BenchConfig(fmu=fmu, ships=ships, rtf=None, duration=5.0, announce=False,
                          start_utc=START_UTC, sentences={"GGA": 1.0, "RMC": 10.0, "PASHR": 10.0}))
    s = b.run()
    assert s["sentences"] == {"GGA": 18, "RMC": 153, "PASHR": 153} and s["ais"]["position"] >= 3
    assert calls == {"outputs": 0, "sentences": 0}
