"""Benchmark: how many ships one `shipfmu bench` loop keeps in real time (step 0.1 s, RTF 1), per FMU type.

Each ship is a full bench ship: its own FMU instance, its own command socket (port 0: any free
port, polled while the loop waits), its own NMEA output (the default sentences: GGA, RMC, VHW, ROT,
RSA, XDR, ZDA, RPM at 1 Hz, HDT at 2 Hz, to a local socket of its own nobody reads), AIS to all
(every ship's reports as !AIVDO to itself and !AIVDM to every other ship and to one AIS port: each
report encoded once; the others' reports of a step in one datagram per receiver, ais_batch; the
first reports in each station's slot, ais_stagger_start; --ais-per-report: one fragment a datagram).
The ships start 500 m apart on a grid, half of them turning (10 deg rudder, so their AIS rate
is the turning one).

Real time at N ships means, in a short paced run (--duration, 20 s simulated = 200 steps):

- --criterion deadlines (the default): deadlines met, the loop's release lateness p99 <= --p99-ms
  (5 ms, the issue's on two idle cores): every step is released on its deadline;
- --criterion caught-up (formerly pace): the loop keeps pace on average: its work per step (all N ships:
  outputs, NMEA, AIS, orders, doStep) has its p99 below --work-share (50 %) of the step and the run's
  duration error is below one step. Deadlines may have been missed and made up by the next steps
  (absolute deadlines): caught up, not met;
- --criterion ship: every ship's lateness p99 <= --p99-ms (a ship's lateness is when its sentences
  for the step went out after the deadline, so the last ship's includes the sending of all before it).

Every run prints all of these numbers, which criteria held and the verdict ("deadlines met", "caught up
(deadlines missed)" or "fell behind"). On a machine shared with other work one preemption can fail a
short run whatever N, so an N fails only when --tries runs (2) in a row fail. N is doubled from --start
(1) up to --max (1000) until a run fails, then bisected. Then, as fast as possible (--afap-duration) at
--afap-ships (200) ships: the cost per ship-step, its breakdown by part (a second run with each part
timed), and the baseline of the same run: the bare loop of the same N instances (doStep alone, and
getReal + setReal + doStep), with the ratios bench / bare.

    python benchmarks/bench_fleet.py [--fmu dist/ship.fmu] [--native-fmu dist/ship-native.fmu]
                                     [--criterion deadlines|caught-up|ship] [--p99-ms 5] [--work-share 0.5]
                                     [--duration 20] [--start 1] [--max 1000] [--only N] [--no-python]
                                     [--no-native] [--no-afap] [--ais-per-report]
                                     [--rt-priority N]   # the paced runs under SCHED_FIFO (Linux)
"""
from __future__ import annotations

import argparse
import datetime as dt
import logging
import math
import os
import platform
import socket
import sys
import time

from shipfmu.bench import fanout
from shipfmu.bench.config import BenchConfig, ShipConfig
from shipfmu.bench.runner import Bench

START_UTC = dt.datetime(2026, 3, 1, 12, 0, 0, tzinfo=dt.timezone.utc).timestamp()
STEP = 0.1  # the communication step [s]
STAGGER = [False]  # --stagger-sentences (a list: main() sets it for every run)


def fleet(fmu, n: int, sinks: list) -> list:
    side = max(1, math.ceil(math.sqrt(n)))
    return [ShipConfig(fmu=fmu, name=f"S{i:03d}", mmsi=265100000 + i, call_sign=f"SB{i:03d}",
                       x0=500.0 * (i // side), y0=500.0 * (i % side), psi0_deg=(37.0 * i) % 360.0,
                       rudder_deg=10.0 if i % 2 else 0.0, nmea_out=[sinks[i].getsockname()],
                       cmd_in=("127.0.0.1", 0), where=f"ship S{i:03d}") for i in range(n)]


def run(fmu, n: int, duration: float, rtf, sinks: list, ais_sink, rt_priority=None, batch: bool = True,
        stagger=None) -> dict:
    stagger = STAGGER[0] if stagger is None else stagger
    cfg = BenchConfig(fmu=fmu, ships=fleet(fmu, n, sinks), step=STEP, rtf=rtf, duration=duration,
                      start_utc=START_UTC, ais_out=[ais_sink.getsockname()], cmd_timeout=0.0, announce=False,
                      ais_stagger_start=True, ais_batch=batch,
                      stagger_sentences=stagger,
                      rt_priority=rt_priority if rtf else None)
    b = Bench(cfg)
    t = time.monotonic()
    s = b.run()
    s["setup_and_run_wall"] = time.monotonic() - t
    return s


def sinks_for(n: int) -> list:
    out = []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # nobody reads: the kernel drops the rest
        s.bind(("127.0.0.1", 0))
        out.append(s)
    return out


def paced(fmu, n: int, args, sinks, ais_sink) -> bool:
    return any(paced_once(fmu, n, args, sinks, ais_sink) for _ in range(args.tries))


#: the criteria: --criterion takes these names (and the older "pace" for caught-up, "loop" for deadlines)
ALIASES = {"pace": "caught-up", "loop": "deadlines"}


def criteria(s: dict, args) -> dict:
    """Which criteria a paced run met:

    - deadlines: the loop's release lateness p99 <= --p99-ms (each step released on its deadline, the
      issue's 5 ms on two idle cores);
    - caught-up: the loop keeps pace on average (its work p99 < --work-share of the step and
      |duration error| < one step) whatever its lateness: deadlines may have been missed and made up;
    - ship: every ship's lateness p99 <= --p99-ms (when its sentences went out: the last ship's includes the
      sending of all before it)."""
    worst = max(sh["late"]["p99"] for sh in s["ships"])
    limit = args.p99_ms * 1e-3
    return {"deadlines": s["late"]["p99"] <= limit,
            "caught-up": s["work"]["p99"] < args.work_share * STEP and abs(s["duration_error"]) < STEP,
            "ship": worst <= limit}


def verdict(met: dict, criterion: str) -> str:
    """What held, in words: deadlines met, or only caught up (deadlines missed), or fell behind."""
    criterion = ALIASES.get(criterion, criterion)
    held = "real time" if met[criterion] else "NOT real time"
    if met["deadlines"]:
        how = "deadlines met"
    elif met["caught-up"]:
        how = "caught up (deadlines missed)"
    else:
        how = "fell behind"
    return f"{how}; {held} by {criterion}"


def paced_once(fmu, n: int, args, sinks, ais_sink) -> bool:
    s = run(fmu, n, args.duration, 1.0, sinks, ais_sink, args.rt_priority, not args.ais_per_report)
    late, work = s["late"], s["work"]
    worst = max(sh["late"]["p99"] for sh in s["ships"])
    missed = max(sh["misses"] for sh in s["ships"])
    met = criteria(s, args)
    ok = met[ALIASES.get(args.criterion, args.criterion)]
    print(f"  N = {n:4d}: loop work p50 {work['p50'] * 1e3:7.2f} p99 {work['p99'] * 1e3:7.2f} ms of "
          f"{STEP * 1e3:.0f} ms ({work['p99'] / STEP:4.0%}), duration error {s['duration_error'] * 1e3:+8.2f} ms; "
          f"loop release p50 {late['p50'] * 1e3:6.3f} p99 {late['p99'] * 1e3:7.3f} max {late['max'] * 1e3:7.3f} ms, "
          f"missed {s['misses']:3d} / {s['steps']}; ships' lateness p99 (worst ship) {worst * 1e3:8.3f} ms, missed "
          f"{missed:4d}; load {os.getloadavg()[0]:.2f}; met: {' '.join(k for k, v in met.items() if v) or 'none'}"
          f" -> {verdict(met, args.criterion)}", flush=True)
    return ok


def largest(fmu, args, sinks, ais_sink) -> int:
    """Largest N that holds real time: doubling, then bisection."""
    good, n = 0, max(1, args.start)
    bad = None
    while True:
        if not paced(fmu, n, args, sinks, ais_sink):
            bad = n
            break
        good = n
        if n >= args.max:
            break
        n = min(2 * n, args.max)  # the last doubling tries --max itself
    if bad is None:
        print(f"  (every N up to --max {args.max} held)")
        return good
    while bad - good > max(1, good // 16):  # to about 6 %
        mid = (good + bad) // 2
        if paced(fmu, mid, args, sinks, ais_sink):
            good = mid
        else:
            bad = mid
    return good


class Breakdown:
    """Wall time [s] spent in the bench's parts (its methods wrapped at class level while in use)."""

    def __init__(self):
        from shipfmu.bench import fanout, fastcall, ship
        self.total: dict = {}
        self.targets = [(fastcall.Calls, "outputs", "getReal"), (fastcall.Calls, "set_inputs", "setReal"),
                        (fastcall.Calls, "step", "doStep"), (ship.Ship, "_sentence", "NMEA format"),
                        (ship.Ship, "ais_reports", "AIS report (encode)"), (ship.Ship, "send", "send"),
                        (fanout.Receivers, "send", "AIS fan-out (sendmmsg)")]
        self.saved = []

    def __enter__(self):
        for cls, name, label in self.targets:
            f = getattr(cls, name)
            self.saved.append((cls, name, f))
            self.total[label] = 0.0

            def timed(*a, _f=f, _label=label, **kw):
                t = time.perf_counter()
                try:
                    return _f(*a, **kw)
                finally:
                    self.total[_label] += time.perf_counter() - t
            setattr(cls, name, timed)
        return self

    def __exit__(self, *exc):
        for cls, name, f in self.saved:
            setattr(cls, name, f)

    def parts(self, loop_total: float, batch: bool) -> dict:
        """Exclusive times: the NMEA sends are the sends but the fan-out (in the ships' sends unless batched,
        then in the loop's); the rest of the loop's time is orders, steering, CSV and the loop itself."""
        t = dict(self.total)
        t["NMEA send (sendto)"] = t.pop("send") - (0.0 if batch else t["AIS fan-out (sendmmsg)"])
        t["setReal + doStep"] = t.pop("setReal") + t.pop("doStep")
        t["orders, steering, loop"] = loop_total - sum(t.values())
        return t


def bare(fmu, cfgs: list, env, sentences, steps: int) -> dict:
    """The baseline, in the same process and run: the same N instances (their start values) stepped back to
    back with no sockets, NMEA or AIS: doStep alone, then getReal + setReal + doStep (the FMU calls a bench
    ship makes each step, on the same prebuilt arrays). Seconds per ship-step."""
    from shipfmu.bench.fastcall import Calls, needed
    from shipfmu.tools.drivers import Stepper
    steppers = []
    try:
        for i, c in enumerate(cfgs):
            steppers.append(Stepper(fmu, c.start_values(env), instance_name=f"bare{i}"))
        calls = [Calls(st, needed(sentences, False)) for st in steppers]
        rudder = [math.radians(c.rudder_deg) for c in cfgs]
        for c, d in zip(calls, rudder):
            c.set_inputs(d, cfgs[0].rpm)
        a = time.perf_counter()
        for k in range(steps):
            t = k * STEP
            for c in calls:
                c.step(t, STEP)
        b = time.perf_counter()
        for k in range(steps, 2 * steps):
            t = k * STEP
            for c, d in zip(calls, rudder):
                c.outputs()
                c.set_inputs(d, cfgs[0].rpm)
                c.step(t, STEP)
        e = time.perf_counter()
    finally:
        for st in steppers:
            st.close()
    n = len(cfgs) * steps
    return {"dostep": (b - a) / n, "fmi": (e - b) / n}


def per_ship_cost(fmu, n: int, args, sinks, ais_sink) -> None:
    """As fast as possible at n ships: the bench's cost per ship-step, its breakdown (a second run, timed by
    parts) and the bare loop of the same n instances; the ratio bench / bare."""
    s = run(fmu, n, args.afap_duration, None, sinks, ais_sink, batch=not args.ais_per_report)
    steps = s["steps"] - 1
    per = s["wall_time"] / steps / n
    with Breakdown() as bd:
        s2 = run(fmu, n, args.afap_duration, None, sinks, ais_sink, batch=not args.ais_per_report)
    steps2 = s2["steps"] - 1
    parts = bd.parts(s2["wall_time"], not args.ais_per_report)
    cfg = BenchConfig(fmu=fmu, ships=fleet(fmu, n, sinks), step=STEP)
    base = bare(fmu, cfg.fleet(), cfg.environment(), cfg.sentences, steps)
    print(f"  as fast as possible, {n} ships, {args.afap_duration:g} s simulated: {s['wall_time']:.2f} s wall = "
          f"{per * 1e6:.1f} us per ship-step ({s['sim_time'] * n / s['wall_time']:.0f} ship-seconds simulated per "
          f"wall second); load {os.getloadavg()[0]:.2f}", flush=True)
    print("    by part (a second run, each part timed: " + f"{s2['wall_time'] / steps2 / n * 1e6:.1f} us per ship-step"
          "): " + ", ".join(f"{k} {v / steps2 / n * 1e6:.1f}" for k, v in parts.items()) + " us", flush=True)
    print(f"    bare loop of the same {n} instances, same run: doStep alone {base['dostep'] * 1e6:.2f} us, "
          f"getReal + setReal + doStep {base['fmi'] * 1e6:.2f} us per ship-step; bench / bare doStep "
          f"{per / base['dostep']:.1f}, bench / bare FMI calls {per / base['fmi']:.1f}", flush=True)


def _positive(kind):
    """An argparse type: a number of `kind` > 0 (--only 0 or --duration 0 are mistakes, not "no limit")."""
    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {'an integer' if kind is int else 'a number'}, got {text!r}") from None
        if not (v > 0 and math.isfinite(v)):
            raise argparse.ArgumentTypeError(f"expected a number > 0, got {text}")
        return v
    return parse


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu", default="dist/ship.fmu", help="the pythonfmu FMU (built when it is the default and missing)")
    ap.add_argument("--native-fmu", default="dist/ship-native.fmu",
                    help="the native FMU (built when it is the default and missing)")
    ap.add_argument("--duration", type=_positive(float), default=20.0,
                    help="simulated (= wall) seconds per paced run (its p99 wants 100 releases or more: 10 s)")
    ap.add_argument("--afap-duration", type=_positive(float), default=60.0,
                    help="simulated seconds of each as-fast-as-possible cost run")
    ap.add_argument("--p99-ms", type=float, default=5.0,
                    help="--criterion deadlines / ship: lateness p99 at most this (default 5 ms)")
    ap.add_argument("--work-share", type=float, default=0.5,
                    help="--criterion caught-up: the loop's work p99 below this share of the step (default 0.5)")
    ap.add_argument("--afap-ships", type=_positive(int), default=200,
                    help="ships of the as-fast-as-possible runs that measure the cost per ship (default 200)")
    ap.add_argument("--max", type=_positive(int), default=1000, help="largest N tried (default 1000, the issue's)")
    ap.add_argument("--start", type=_positive(int), default=1, help="first N of the doubling (default 1)")
    ap.add_argument("--no-python", action="store_true", help="skip the pythonfmu FMU")
    ap.add_argument("--no-native", action="store_true", help="skip the native FMU")
    ap.add_argument("--no-afap", action="store_true", help="skip the as-fast-as-possible cost runs")
    ap.add_argument("--only", type=_positive(int), help="one paced run at this N per FMU type (no search)")
    ap.add_argument("--tries", type=_positive(int), default=2, help="runs an N may take to hold real time once (default 2)")
    ap.add_argument("--criterion", choices=["deadlines", "caught-up", "ship", "pace", "loop"], default="deadlines",
                    help="real time: every release on its deadline (default: the loop's lateness p99 <= --p99-ms), "
                         "or caught up on average (work p99 < --work-share of the step, |duration error| < one "
                         "step), or every ship's lateness p99 <= --p99-ms (ship); pace = caught-up, loop = deadlines")
    ap.add_argument("--ais-per-report", action="store_true",
                    help="the others' AIS one fragment per datagram per receiver (the bench's default, N^2 datagrams "
                         "a report interval) instead of one datagram per receiver per step (ais_batch)")
    ap.add_argument("--stagger-sentences", action="store_true",
                    help="each ship's 1 Hz and 5 Hz sentences in its own step of their period (stagger_sentences), "
                         "not every ship's in the same step")
    ap.add_argument("--rt-priority", type=int, help="run the paced loops under SCHED_FIFO with this priority")
    args = ap.parse_args()
    STAGGER[0] = args.stagger_sentences
    logging.basicConfig(level=logging.ERROR)
    from shipfmu.fmu.ensure import ensure_fmu
    kinds = [("pythonfmu", args.fmu)] * (not args.no_python) + [("native", args.native_fmu)] * (not args.no_native)
    for _, f in kinds:
        if f not in ("dist/ship.fmu", "dist/ship-native.fmu") and not os.path.isfile(f):
            ap.error(f"no FMU at {f}")  # the default ones are built when missing
    crit = ALIASES.get(args.criterion, args.criterion)
    rule = {"caught-up": f"the loop's work p99 < {args.work_share:.0%} of the step and |duration error| < one step "
                         "(deadlines may be missed and made up)",
            "deadlines": f"the loop's release lateness p99 <= {args.p99_ms:g} ms (deadlines met)",
            "ship": f"every ship's lateness p99 <= {args.p99_ms:g} ms"}[crit]
    now = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M")
    print(f"bench_fleet: CPython {platform.python_version()}, {platform.machine()}, {os.cpu_count()} cores, "
          f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; {now} UTC; step {STEP:g} s, RTF 1, {args.duration:g} s per N, AIS to all (sendmmsg: "
          f"{fanout.available()}, " + ("one fragment a datagram" if args.ais_per_report else "batched per step")
          + (", sentences staggered" if args.stagger_sentences else "")
          + f"); real time ({crit}) = {rule}" + (f"; SCHED_FIFO {args.rt_priority}" if args.rt_priority
                                                                   else "; normal scheduling"), flush=True)
    sinks, ais_sink = sinks_for(max(args.max, args.afap_ships, args.only or 0)), sinks_for(1)[0]
    found = {}
    for kind, path in kinds:
        fmu = ensure_fmu(path)
        print(f"{kind} ({fmu}):", flush=True)
        if args.only:
            found[kind] = args.only if paced(fmu, args.only, args, sinks, ais_sink) else 0
        else:
            found[kind] = largest(fmu, args, sinks, ais_sink)
            print(f"  -> largest N in real time ({crit}): {found[kind]}", flush=True)
        if not args.no_afap:
            per_ship_cost(fmu, args.afap_ships, args, sinks, ais_sink)  # a fixed N: comparable between runs
    print(f"result ({crit}): " + ", ".join(f"{k} {v} ships" for k, v in found.items()), flush=True)
    for s in sinks + [ais_sink]:
        s.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
