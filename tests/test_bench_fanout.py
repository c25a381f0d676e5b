"""The fleet bench's per-ship cost (issue 26): the AIS fan-out is one encode a report and a number of send calls
that does not grow with the fleet, every receiver gets the same bytes and they decode to the sender's values, the
output subset a ship reads is the full read's values, bench_fleet's verdict (deadlines met versus caught up), and
200 native ships run end to end with every sentence decodable."""
from __future__ import annotations

import datetime as dt
import importlib.util
import math
import socket
from pathlib import Path

import pyais
import pytest

from bench_helpers import receiver
from shipfmu.bench import ais, fanout, nmea
from shipfmu.bench.config import BenchConfig, ShipConfig
from shipfmu.bench.fastcall import Calls, needed
from shipfmu.bench.runner import Bench

START_UTC = dt.datetime(2026, 3, 1, 12, 0, 0, tzinfo=dt.timezone.utc).timestamp()
ORIGIN = (57.5, 11.5)


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    from native_helpers import REASON, build_once
    if REASON is not None:
        pytest.skip(f"native FMU not buildable here: {REASON}")
    return build_once(tmp_path_factory)


def drain(rx) -> list:
    out = []
    rx.settimeout(0.05)
    while True:
        try:
            out.append(rx.recv(65536).decode("ascii"))
        except socket.timeout:
            return out


def lines(datagrams: list) -> list:
    """The sentences of the datagrams (several in one when batched), each ending CR LF."""
    out = []
    for d in datagrams:
        assert d.endswith("\r\n"), d
        out.extend(x + "\r\n" for x in d[:-2].split("\r\n"))
    return out


def fleet(fmu, rxs, **kw) -> list:
    return [ShipConfig(fmu=fmu, name=f"S{i:03d}", mmsi=265100000 + i, call_sign=f"SB{i:03d}", x0=500.0 * i,
                       y0=0.0, psi0_deg=(37.0 * i) % 360.0, rudder_deg=10.0 if i % 2 else 0.0,
                       nmea_out=[rx.getsockname()], cmd_in=None, where=f"ship S{i:03d}", **kw)
            for i, rx in enumerate(rxs)]


def bench(fmu, n, duration, rtf=None, **loop):
    rxs = [receiver() for _ in range(n)]
    ais_rx = receiver()
    cfg = BenchConfig(fmu=fmu, ships=fleet(fmu, rxs), step=0.1, rtf=rtf, duration=duration, start_utc=START_UTC,
                      ais_out=[ais_rx.getsockname()], announce=False, origin=ORIGIN, **loop)
    return Bench(cfg), rxs, ais_rx


def counted_run(fmu, n, monkeypatch, **loop) -> dict:
    """A short run of n ships: pyais encodes, sendmmsg calls and datagrams per AIS report (fragment)."""
    enc = {"n": 0}
    for name in ("position_payload", "static_payload"):
        f = getattr(ais, name)

        def counting(*a, _f=f, **kw):
            enc["n"] += 1
            return _f(*a, **kw)
        monkeypatch.setattr(ais, name, counting)
    b, rxs, ais_rx = bench(fmu, n, 4.0, **loop)
    try:
        s = b.run()
    finally:
        for rx in rxs + [ais_rx]:
            rx.close()
    monkeypatch.undo()
    reports = s["ais"]["position"] + s["ais"]["static"]
    r = b._receivers
    # ais.warm_up() encodes one report of each type before the clock starts
    return {"reports": reports, "encodes": enc["n"] - 2, "fragments": s["ais"]["position"] + 2 * s["ais"]["static"],
            "calls": r.calls, "datagrams": r.datagrams, "steps": s["steps"]}


@pytest.mark.skipif(not fanout.available(), reason="sendmmsg is Linux's; elsewhere a sendto per receiver")
def test_ais_fan_out_is_one_encode_a_report_and_send_calls_that_do_not_grow_with_the_fleet(native_fmu, monkeypatch):
    """5 and 50 ships: every report is encoded once (pyais), each fragment goes to all N - 1 others and --ais-out
    (N datagrams) in at most 2 sendmmsg calls whatever N; batched, the calls are per step, not per receiver."""
    small, big = (counted_run(native_fmu, n, monkeypatch) for n in (5, 50))
    for n, c in ((5, small), (50, big)):
        assert c["encodes"] == c["reports"] > 0, c  # one pyais encode per report, not per receiver
        assert c["datagrams"] == c["fragments"] * n, c  # N - 1 ships + --ais-out
        assert c["calls"] <= 2 * c["fragments"], c  # the others: two slices of one array
    # batched, first reports in their slots: each step's reports in one datagram per receiver: the calls are bounded
    # by the reporters of the step (their own receivers get the others'), the datagrams by the steps, not the reports
    per_report = counted_run(native_fmu, 50, monkeypatch, ais_stagger_start=True)
    batched = counted_run(native_fmu, 50, monkeypatch, ais_batch=True, ais_stagger_start=True)
    assert batched["encodes"] == batched["reports"] == per_report["reports"] > 5, (batched, per_report)
    assert batched["calls"] <= 2 * batched["reports"] + batched["steps"], batched
    assert batched["datagrams"] <= batched["steps"] * 50 < per_report["datagrams"], (batched, per_report)


@pytest.mark.parametrize("batch", [False, True], ids=["per-report", "batched"])
def test_every_receiver_gets_the_same_ais_bytes_and_they_decode_to_the_senders_values(native_fmu, batch):
    """5 ships, 1 s: ship j's !AIVDM lines are byte-identical at every other ship's output and at --ais-out, its own
    !AIVDO carries the same payload, and pyais decodes them to its MMSI, name, call sign and start position."""
    b, rxs, ais_rx = bench(native_fmu, 5, 1.0, ais_batch=batch)
    try:
        b.run()
        got = [lines(drain(rx)) for rx in rxs]
        shared = lines(drain(ais_rx))
    finally:
        for rx in rxs + [ais_rx]:
            rx.close()
    if not batch:
        assert all(d.count("\r\n") == 1 for d in got[0]), "one sentence per datagram unless batched"

    def messages(ls):
        """[(the message's lines, pyais's decoding)], type 5's two fragments reassembled."""
        out, pending = [], []
        for line in ls:
            pending.append(line.strip())
            if line.split(",")[1] == line.split(",")[2]:
                out.append((list(pending), pyais.decode(*pending).asdict()))
                pending = []
        assert not pending
        return out
    assert shared and all(x.startswith("!AIVDM") for x in shared)
    heard = [messages([x for x in g if x.startswith("!AIVDM")]) for g in got]
    own = [messages([x for x in g if x.startswith("!AIVDO")]) for g in got]
    msgs = messages(shared)
    for j, ship in enumerate(b.ships):
        mine = [(ls, m) for ls, m in msgs if m["mmsi"] == ship.cfg.mmsi]
        assert {m["msg_type"] for _, m in mine} == {1, 5}, mine
        for i in range(5):  # every other ship's output: the same lines, byte for byte; its own go as !AIVDO
            theirs = [ls for ls, m in heard[i] if m["mmsi"] == ship.cfg.mmsi]
            assert theirs == ([] if i == j else [ls for ls, _ in mine])
        assert [m["mmsi"] for _, m in own[j]] == [ship.cfg.mmsi] * len(mine)
        assert [[x.split(",")[5] for x in ls] for ls, _ in own[j]] == [[x.split(",")[5] for x in ls] for ls, _ in mine]
        lat, lon = nmea.xy_to_latlon(ship.cfg.x0, ship.cfg.y0, *ORIGIN)
        for _, m in mine:
            if m["msg_type"] == 1:  # 1 s at about 7 m/s: within 10 m of the start
                assert abs(m["lat"] - lat) * 1852 * 60 < 10 and abs(m["lon"] - lon) * 1852 * 60 * math.cos(
                    math.radians(lat)) < 10, (m, lat, lon)
            else:
                assert (m["shipname"], m["callsign"]) == (ship.cfg.name, ship.cfg.call_sign)


@pytest.mark.parametrize("kind", ["native", "pythonfmu"])
def test_the_outputs_a_ship_reads_are_the_full_reads_values(kind, native_fmu, fmu):
    """fastcall.Calls reads only the outputs the sentences use (one fmi2GetReal on prebuilt arrays): after steps
    with rudder, the values equal those of the Stepper's full read, bit for bit; recording reads them all."""
    from shipfmu.fmu.variables import OUTPUTS
    from shipfmu.tools.drivers import Stepper
    path = native_fmu if kind == "native" else fmu
    names = needed(["GGA", "RMC", "HDT", "ROT", "XDR"], record=False)
    assert set(names) < set(OUTPUTS) and {"x", "y", "psi", "r", "phi", "sog", "cog"} <= set(names)
    assert needed(["GGA"], record=True) == tuple(OUTPUTS)
    with Stepper(path, {"rpm": 80.0}) as st:
        calls = Calls(st, names)
        for k in range(20):
            calls.set_inputs(math.radians(20.0), 80.0)
            calls.step(k * 0.1, 0.1)
            full = st.outputs()
            assert calls.outputs() == {n: full[n] for n in names}
        assert st.t == pytest.approx(2.0) and abs(full["r"]) > 1e-4  # it turned


def _bench_fleet():
    path = Path(__file__).parents[1] / "benchmarks" / "bench_fleet.py"
    spec = importlib.util.spec_from_file_location("bench_fleet", path)
    bf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bf)
    return bf


def test_bench_fleet_verdict_says_deadlines_met_or_only_caught_up():
    """Synthetic lateness: p99 <= 5 ms is 'deadlines met'; a run whose releases were late but whose work and duration
    kept pace 'caught up (deadlines missed)'; neither 'fell behind'. The default criterion is deadlines."""
    import argparse
    bf = _bench_fleet()
    args = argparse.Namespace(work_share=0.5, p99_ms=5.0)

    def summary(late_p99, work_p99=0.02, duration_error=0.003, ship_p99=None):
        return {"work": {"p99": work_p99}, "duration_error": duration_error, "late": {"p99": late_p99},
                "ships": [{"late": {"p99": 0.0}}, {"late": {"p99": late_p99 if ship_p99 is None else ship_p99}}]}
    met = bf.criteria(summary(4.9e-3), args)
    assert met == {"deadlines": True, "caught-up": True, "ship": True}
    assert bf.verdict(met, "deadlines") == "deadlines met; real time by deadlines"
    met = bf.criteria(summary(94e-3), args)  # the 94 ms p99: kept pace, missed its deadlines
    assert met == {"deadlines": False, "caught-up": True, "ship": False}
    assert bf.verdict(met, "deadlines") == "caught up (deadlines missed); NOT real time by deadlines"
    assert bf.verdict(met, "pace") == "caught up (deadlines missed); real time by caught-up"
    met = bf.criteria(summary(0.3, work_p99=0.12, duration_error=0.4), args)
    assert bf.verdict(met, "caught-up") == "fell behind; NOT real time by caught-up"
    assert bf.criteria(summary(2e-3, ship_p99=6e-3), args)["ship"] is False  # the last ship's sentences late
    assert 'choices=["deadlines", "caught-up", "ship", "pace", "loop"], default="deadlines"' in Path(bf.__file__).read_text()


def test_two_hundred_native_ships_run_two_seconds_and_every_sentence_decodes(native_fmu):
    """200 native ships, AIS to all, batched, 2 s simulated at RTF 1 (no timing asserted): every ship's output has its
    own NMEA (checksums valid), its own !AIVDO and the other ships' !AIVDM, all decodable by pyais."""
    b, rxs, ais_rx = bench(native_fmu, 200, 2.0, rtf=1.0, ais_batch=True, ais_stagger_start=True)
    try:
        s = b.run()
        got = [lines(drain(rx)) for rx in rxs]
        shared = lines(drain(ais_rx))
    finally:
        for rx in rxs + [ais_rx]:
            rx.close()
    assert s["steps"] == 21 and s["send_errors"] == 0
    def decoded(g):
        out, pending = [], []
        for x in g:
            if x.startswith("!"):
                f = x.split(",")
                pending.append(x.strip())
                if f[1] == f[2]:
                    out.append((x[1:6], pyais.decode(*pending).asdict()))
                    pending = []
        assert not pending
        return out
    senders = {m["mmsi"] for _, m in decoded(shared)}
    # staggered first reports: the ships in the first 2 s of their 3.3-10 s slots reported ...
    assert 20 < len(senders) <= s["ais"]["position"], (len(senders), s["ais"])
    for i, g in enumerate(got):
        kinds = {x[3:6] for x in g if x.startswith("$")}
        assert kinds >= {"HDT", "ROT", "RSA", "XDR", "GGA", "RMC"}, (i, kinds)
        for x in g:
            if x.startswith("$"):
                nmea.parse(x)  # raises on a bad checksum or form
        mmsi = 265100000 + i
        msgs = decoded(g)
        assert all((m["mmsi"] == mmsi) == (talker == "AIVDO") for talker, m in msgs)
        # ... and every other ship heard each of them (AIS to all)
        assert {m["mmsi"] for talker, m in msgs if talker == "AIVDM"} == senders - {mmsi}, i


def test_staggered_sentences_go_in_each_ships_own_step_of_their_period(native_fmu):
    """stagger_sentences: ship i's 1 Hz GGA at step i of each second (hhmmss.i0), its 10 Hz HDT every step; without
    it every ship's GGA at the whole second. The counts are the same."""
    for stagger in (False, True):
        b, rxs, ais_rx = bench(native_fmu, 3, 2.5, sentences={"GGA": 1.0, "HDT": 10.0}, stagger_sentences=stagger)
        try:
            s = b.run()
            got = [lines(drain(rx)) for rx in rxs]
        finally:
            for rx in rxs + [ais_rx]:
                rx.close()
        for i, g in enumerate(got):
            gga = [x.split(",")[1] for x in g if x.startswith("$GPGGA")]
            assert len(gga) == 3 and len([x for x in g if x[3:6] == "HDT"]) == 26, (i, g)
            assert {t[-2:] for t in gga} == {f"{i * 10 if stagger else 0:02d}"}, (i, gga)
        assert s["sentences"] == {"GGA": 9, "HDT": 78}


def test_fast_calls_without_fmpys_function_table(native_fmu, fmu):
    """fmpy before 0.3.26 (the newest on Python 3.9 is 0.3.21) has no FMU2Slave._functions: the calls are then
    the binary's own symbols, typed by fastcall, with the same values."""
    import types
    from shipfmu.bench.fastcall import Calls
    from shipfmu.tools.drivers import Stepper
    for f in (native_fmu, fmu):
        with Stepper(f) as s:
            table = Calls(s, ("x", "psi", "u", "rudder_angle"))
            shim = types.SimpleNamespace(slave=types.SimpleNamespace(dll=s.slave.dll, component=s.slave.component),
                                         log=s.log)
            own = Calls(shim, ("x", "psi", "u", "rudder_angle"))
            assert not hasattr(shim.slave, "_functions")
            own.set_inputs(0.2, 70.0)
            own.step(0.0, 0.1)
            assert own.outputs() == table.outputs() and own.outputs()["x"] > 0.5
