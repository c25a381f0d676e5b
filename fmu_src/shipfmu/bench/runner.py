"""The bench run loop: N ships, each its FMU (fmpy FMU2Slave), paced in real time in one loop, NMEA and
AIS out, orders in, CSV. Without a scenario the fleet is one ship, the single-ship bench.

Each step k, released at its absolute deadline t0 + k H / rtf (1. for every ship, then 2-4 for each in turn):

1. publish the sentences due at simulated time t_k = k H (the FMU outputs at t_k),
2. record the CSV row (outputs at t_k, orders applied over [t_k, t_k + H)); the run's last
   instant (the duration, or the stop) is recorded too, with the orders of the step before it,
3. take the orders received so far (or the autopilot's rudder), expire stale ones,
4. doStep(t_k, H); after the last ship wait for step k + 1's deadline while reading the command sockets.

So what goes out at wall time t0 + t/rtf describes the ship at simulated time t, and an order
received before a release acts from that step on (one communication step of transport delay at
most, as for any sampled controller). Orders are read while the loop waits (`inbox.Inbox`: every
queue until empty or the deadline); a release that had no time to wait (late, or --afap) reads at
most MAX_DATAGRAMS_PER_STEP first, so a late runner still takes its orders. A flood may take
READ_SHARE of each wait, no more: the loop then sleeps to its deadline. Each ship has its own command
socket and NMEA outputs; its AIS reports (shipfmu.bench.ais) go as !AIVDO to its own outputs and as !AIVDM
to every other ship's and to --ais-out.

This module is the loop (Bench, format_summary); its parts live beside it: `config` (BenchConfig,
ShipConfig and the ranges they are checked against), `addresses` (address rules), `outputs` (the record
and summary files, shipfmu.tools.files' rule), `ship` (Ship: one FMU instance and its I/O), `pacing`
(deadlines and step statistics), `errors` (ConfigError, BenchError).
"""
from __future__ import annotations

import json
import logging
import math
import os
import select
import signal
import socket
import sys
import threading
import time
from pathlib import Path
from typing import Optional

from . import nmea
from .commands import CommandState
from .config import BenchConfig, ShipConfig
from .errors import BenchError, ConfigError
from .outputs import check_outputs
from .pacing import Pacer, StepStats
from .ship import Ship

log = logging.getLogger("shipfmu.bench")

#: datagrams read at a release that had no time to wait (late, or --afap): the rest waits for the
#: next step in the kernel buffer instead of eating the step's time
MAX_DATAGRAMS_PER_STEP = 64
#: share of each step's wait that reading may take: a flood gets this much, then the loop sleeps
#: to its deadline. A process busy up to its deadline is preempted like any CPU hog and released
#: late (p50 4 ms late under a flood at RTF 1); one that sleeps before it wakes on time (0.2 ms).
#: Ordinary orders take microseconds of it, so they are still read as they come.
READ_SHARE = 0.5
#: wall time [s] at least between setting up the run's clock and step 0 (the first outputs and datagrams of
#: every ship are made in it: about 1 ms a ship)
START_MARGIN = 0.1


def _json_safe(value):
    """NaN (no duration error as fast as possible, no samples) as null: JSON has no NaN, strict readers refuse it."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


class _RateLimitedLog:
    """At most `per_s` warnings a wall second; the rest are counted and summarised once.

    A message may be given as a callable: it is only formatted when it is logged, so that a
    flood of refusals costs a counter increment each, not a formatted line.
    """

    def __init__(self, per_s: int, clock=time.monotonic):
        self.per_s, self.clock = per_s, clock
        self.window, self.count, self.suppressed = clock(), 0, 0

    def __call__(self, msg) -> None:
        now = self.clock()
        if now - self.window >= 1.0:
            self.flush()
            self.window, self.count = now, 0
        self.count += 1
        if self.count <= self.per_s:
            log.warning(msg() if callable(msg) else msg)
        else:
            self.suppressed += 1

    def flush(self) -> None:
        if self.suppressed:
            log.warning("%d further refused orders not logged (more than %d a second)",
                        self.suppressed, self.per_s)
            self.suppressed = 0


class _Waiter:
    """Which ships have datagrams waiting on their command sockets, waiting up to a timeout for one.

    select(), whose timeout has microsecond resolution (poll() and epoll round theirs up to whole
    milliseconds: a release up to 1 ms late); poll() only past select's FD_SETSIZE sockets (a fleet of
    hundreds of ships), for the whole milliseconds of the wait, the rest slept."""

    FD_SETSIZE = 1024

    def __init__(self, ships: list):
        self.ships = [s for s in ships if s.inbox is not None]
        self.key: tuple = ()
        self.owner: dict = {}
        self.socks: list = []
        self.poll = None

    def _refresh(self) -> None:
        socks = [(sock, ship) for ship in self.ships for sock in ship.inbox.sockets()]
        key = tuple(id(sock) for sock, _ in socks)
        if key == self.key:
            return
        self.key, self.socks = key, [sock for sock, _ in socks]
        self.owner = {sock.fileno(): ship for sock, ship in socks}
        self.poll = None
        if max(self.owner, default=0) >= self.FD_SETSIZE and hasattr(select, "poll"):
            self.poll = select.poll()
            for fd in self.owner:
                self.poll.register(fd, select.POLLIN)

    def ready(self, timeout: float) -> list:
        """Ships with a readable command socket, waiting up to `timeout` s for one."""
        begin = time.monotonic()
        self._refresh()
        now = time.monotonic()
        timeout -= now - begin  # less what _refresh took (O(N): hundreds of ships)
        if self.poll is not None:
            # poll() takes whole milliseconds and rounds up: wait the whole ones, then sleep the rest to the
            # microsecond (time.sleep: clock_nanosleep), so that a release is not up to 1 ms late
            ms = math.floor(max(0.0, timeout) * 1e3)
            fds = [fd for fd, _ in self.poll.poll(ms)]
            if not fds and ms == 0:
                rest = timeout - (time.monotonic() - now)
                if rest > 0:
                    time.sleep(rest)
                # what came during that sleep is read in this step, as select() would have seen it
                fds = [fd for fd, _ in self.poll.poll(0)]
                if not fds:
                    return []
        else:
            fds = [sock.fileno() for sock in select.select(self.socks, [], [], max(0.0, timeout))[0]]
        seen, out = set(), []
        for fd in fds:
            ship = self.owner.get(fd)
            if ship is not None and id(ship) not in seen:
                seen.add(id(ship))
                out.append(ship)
        return out


class Bench:
    """One bench run of `cfg`; `run()` blocks until the duration is reached or stop() is called.

    To embed it, run() may go in a thread: `ready` is set once the FMUs are loaded and the sockets
    are bound (`cmd_address` then holds the bound command address of the first ship, `ships[i].cmd_address`
    each ship's), and stop() ends the run.
    """

    def __init__(self, cfg: BenchConfig):
        cfg.validate()
        self.cfg = cfg
        self._stop = threading.Event()
        self._report = threading.Event()
        self.fleet_mode = bool(cfg.ships)
        self.stats = StepStats(cfg.miss_tolerance)  # the whole loop's
        self._reject = _RateLimitedLog(cfg.reject_log_per_s)
        self.ready = threading.Event()
        self.started = False  # True once step 0's deadline is set
        self.ais_out_sent = 0
        configs = cfg.fleet()
        self.ships = [Ship(s, self, i, len(configs)) for i, s in enumerate(configs)]
        self._ship = self.ships[0]  # the ship _publish works for (the loop sets it)
        self._others: dict = {}  # id(ship) -> where its AIS reports go in the others' form (a fanout.Group)
        self._md: dict = {}  # FMU path -> its model description (or why not), for _check_fmu
        self._receivers = None  # fanout.Receivers: every ship's receivers in one sendmmsg array
        self.t, self.sim_last, self.wall_last = 0.0, 0.0, 0.0

    # the first ship's, as a single-ship bench had them
    @property
    def orders(self) -> CommandState:
        return self.ships[0].orders

    @property
    def counts(self) -> dict:
        return self.ships[0].counts

    @property
    def sent(self) -> dict:
        return self.ships[0].sent

    @property
    def send_errors(self) -> int:
        return self.ships[0].send_errors

    @property
    def cmd_address(self) -> Optional[tuple]:
        return self.ships[0].cmd_address

    # -- control from other threads / signal handlers -------------------------------------------
    def stop(self) -> None:
        """Ask the loop to stop at the next step boundary (thread- and signal-safe)."""
        self._stop.set()

    def request_report(self) -> None:
        """Ask for a progress report on stderr after the current step (what SIGUSR1 does)."""
        self._report.set()

    # -- helpers ---------------------------------------------------------------------------------
    def _check_fmu(self, ship: Optional[ShipConfig] = None) -> None:
        """ConfigError unless the FMU has the inputs the environment sets and the outputs the sentences need
        (an FMU built before the environment inputs would otherwise run calm, or fail at the first MWV)."""
        from fmpy import read_model_description
        from ..trials.environment import MissingInputs, check_inputs
        c = self.cfg
        fmu = (ship or self.ships[0].cfg).fmu
        prefix, fmu_key, sentences_key = "", "--fmu", "--sentences"
        if ship is not None and self.fleet_mode:
            prefix = f"{ship.name}: "
            if ship.where is not None:  # a scenario's ship: its file, the ship and the keys
                prefix, fmu_key, sentences_key = f"scenario {c.scenario}: {ship.where}: ", "fmu", "sentences"
        key = str(fmu)
        if key not in self._md:  # read once per FMU file, not once per ship (a fleet of 1 000 shares one)
            try:
                check_inputs(fmu, c.environment())
                self._md[key] = read_model_description(key, validate=False)
            except MissingInputs as e:
                self._md[key] = e
            except Exception:  # a file that is no FMU: Stepper says so below
                self._md[key] = None
        md = self._md[key]
        if isinstance(md, MissingInputs):
            raise ConfigError(f"{prefix}{fmu_key} {md}") from None
        if md is None:
            return
        have = {v.name for v in md.modelVariables if v.causality == "output"}
        ship_cfg = ship or self.ships[0].cfg
        if ship_cfg.waves is not None:
            params = {v.name for v in md.modelVariables if v.causality == "parameter"}
            need = sorted(set(ship_cfg.waves.start_values()) - params)
            if need:
                option = "waves/regular" if ship is not None and ship.where is not None else "--waves/--regular"
                raise ConfigError(f"{prefix}{option}: the FMU {fmu} has no parameter {', '.join(need)} (an FMU built "
                                  "before the waves: rebuild it with shipfmu build)")
        for kind in c.sentences:
            need = [n for n in nmea._USES[kind]
                    if n not in have and not (n in nmea._INSTEAD and set(nmea._INSTEAD[n]) <= have)]
            if need:
                raise ConfigError(f"{prefix}{sentences_key} {kind}: the FMU {fmu} has no output {', '.join(need)} "
                                  "(an FMU built before the environment inputs: rebuild it with shipfmu build)")

    def _publish(self, k: int, out: dict, sock) -> None:
        """Send what was prepared for step k of the ship the loop is at (`_ship`): its sentences and AIS."""
        self.ais_out_sent += self._ship.publish(k, out, sock, self.utc0 + k * self.cfg.step)

    def _prepare(self, ship: Ship, k: int) -> None:
        """`ship`'s outputs at step k and the datagrams due then: its AIS reports go as !AIVDO to its own NMEA
        outputs, as !AIVDM to every other ship's and to --ais-out (one fragment per datagram)."""
        others = self._others.get(id(ship))
        if others is None:  # every ship's NMEA outputs but its own, and --ais-out (fanout.Receivers)
            if self._receivers is None:
                self._prepare_receivers()
            others = self._others[id(ship)] = self._receivers.others(ship.index)
        ship.prepare(k, self.utc0 + k * self.cfg.step, others)

    def _send_batch(self, sock) -> None:
        """ais_batch: the step's other-ship reports of every ship, one datagram per receiver (fanout)."""
        reports = [(ship.index, ship.outbox_batch) for ship in self.ships if ship.outbox_batch]
        for ship in self.ships:
            ship.outbox_batch = []
        if not reports:
            return
        if self._receivers is None:
            self._prepare_receivers()
        chunks, failed = self._receivers.send_batch(sock, reports)
        self.ais_out_sent += chunks * len(self.cfg.ais_out)
        for dest, e in failed:  # charged to the first ship: the fleet's send errors are their sum
            self.ships[0]._send_failed("AIS", dest, e)

    def _prepare_receivers(self) -> None:
        from .fanout import Receivers
        self._receivers = Receivers([s.cfg.nmea_out for s in self.ships], list(self.cfg.ais_out))

    def _align_start(self, now_utc: float, now_mono: float) -> tuple:
        """(UTC of t = 0, the monotonic time of step 0's release or None: now): without --start-utc t = 0 is a
        whole UTC second, so a 1 Hz sentence's time stamp is one (hhmmss.00); at RTF 1 it is the next one at
        least START_MARGIN away and step 0 is released then, so a sentence leaves at the UTC it carries
        (at another RTF the stamps run at another rate than the clock: t = 0 is the second begun, no wait)."""
        c = self.cfg
        if c.start_utc is not None:
            return c.start_utc, None
        if c.rtf != 1.0:
            return float(math.floor(now_utc)), None
        utc0 = float(math.ceil(now_utc + START_MARGIN))
        return utc0, now_mono + (utc0 - now_utc)

    def summary(self) -> dict:
        """Pacing statistics and counters of the run so far: the whole loop's (for one ship as it always
        was), and each ship's under "ships" (its lateness: when its sentences went out; its work: its
        outputs, sentences and AIS, plus its orders and doStep)."""
        c = self.cfg
        s = self.stats.summary(c.rtf, self.sim_last, self.wall_last)
        ships = [sh.summary(c.rtf, self.sim_last, self.wall_last) for sh in self.ships]
        if len(self.ships) == 1:
            orders, sent, errors = dict(self.counts), dict(self.sent), self.send_errors
        else:
            orders = {k: sum(sh.counts[k] for sh in self.ships) for k in self.ships[0].counts}
            sent = {k: sum(sh.sent[k] for sh in self.ships) for k in self.ships[0].sent}
            errors = sum(sh.send_errors for sh in self.ships)
        s.update(step=c.step, orders=orders, sentences=sent, send_errors=errors)
        if c.ais_on():
            s["ais"] = {"position": sum(sh.ais_sent["position"] for sh in self.ships),
                        "static": sum(sh.ais_sent["static"] for sh in self.ships),
                        "ais_out_datagrams": self.ais_out_sent}
        s["ships"] = ships
        return s

    # -- the loop --------------------------------------------------------------------------------
    def run(self) -> dict:
        """Run; returns summary(). Installs SIGINT/SIGTERM (stop) and SIGUSR1 (report) handlers
        when called from the main thread, and restores the previous ones afterwards."""
        c = self.cfg
        H = c.step
        ships = self.ships
        n_steps = None if c.duration is None else int(round(c.duration / H))
        ais_on = c.ais_on()

        check_outputs(c)  # before anything runs or is written
        handlers = self._install_signals()
        out_sock = sched = None
        try:
            sched = self._raise_priority()
            out_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            if c.allow_remote:
                out_sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
            out_sock.setblocking(False)
            for ship in ships:
                ship.open()
            waiter = _Waiter(ships)
            if ais_on:
                from . import ais
                ais.warm_up()  # pyais imported and its first encoding done before the clock starts
            if c.announce:
                self._announce()
            self.utc0, start_at = self._align_start(time.time(), time.monotonic())
            for ship in ships:  # step 0's outputs and datagrams, before its release
                self._prepare(ship, 0)
            self.ready.set()

            pacer = Pacer(None if c.rtf is None else H / c.rtf)
            read_budget = 0.0 if c.rtf is None else READ_SHARE * H / c.rtf
            idled, reading_left = False, read_budget

            def idle(left: float) -> bool:
                nonlocal idled, reading_left
                if not waiter.ships:
                    return False
                idled = True
                # a slice of at most 0.1 s so that a stop request is seen soon whatever the step
                ready = waiter.ready(min(left, 0.1))
                if ready:
                    a = time.monotonic()
                    complete = True
                    for ship in ready:
                        complete &= ship.read(until=a + min(left, reading_left))
                    reading_left -= time.monotonic() - a
                    if not complete and reading_left <= 0:
                        return False  # a flood: it has had its share of this wait; sleep the rest
                return True

            t0 = pacer.start(start_at)
            self.started = True
            next_report = t0 + c.report_every if c.report_every else None
            k = 0
            while True:
                idled, reading_left = False, read_budget
                wake = pacer.wait(k, idle, cancelled=self._stop.is_set)
                if wake is None:  # stopped while waiting: step k was never released
                    break
                due = pacer.deadline(k)
                late = 0.0 if c.rtf is None else wake - due
                self.t = k * H
                self.sim_last, self.wall_last = self.t, wake - t0
                last = n_steps is not None and k >= n_steps or self._stop.is_set()
                dostep = 0.0
                # every ship's sentences and AIS for t_k first, made after the step before (prepare), so that
                # here they are only sent: what listeners see is due now; then each one's orders and step
                for ship in ships:
                    begin = time.monotonic() if len(ships) > 1 else wake
                    ship.late = 0.0 if c.rtf is None else begin - due
                    ship.t = self.t
                    out = ship.out
                    self._ship = ship
                    self._publish(k, out, out_sock)
                    ship.work1 = time.monotonic() - begin
                    if last:
                        ship.stats.add(ship.late)
                        ship.write(k, wake - t0, late, out, last=True, pos=ship.pos)  # the final state, whatever --record-every
                if c.ais_batch and ais_on:
                    self._send_batch(out_sock)
                for ship in ships if not last else ():
                    begin = time.monotonic()
                    out = ship.out
                    if ship.inbox is not None and not idled:  # no time to wait (late, or --afap): read here, bounded
                        ship.read(budget=MAX_DATAGRAMS_PER_STEP)
                    ship.expire()
                    ship.rudder = ship.steer(out, H)
                    ship.rpm = ship.orders.rpm.value
                    ship.write(k, wake - t0, late, out, pos=ship.pos)
                    calls = ship.calls
                    calls.set_inputs(float(ship.rudder), float(ship.rpm))
                    a = time.monotonic()
                    calls.step(self.t, H)  # the communication point is k*H, not a sum of floats
                    done = time.monotonic()
                    dostep += done - a
                    self._prepare(ship, k + 1)  # step k + 1's outputs and datagrams, sent at its release
                    ship.stats.add(ship.late, done - a, ship.work1 + time.monotonic() - begin)
                    done = time.monotonic()
                if last:
                    self.stats.add(late)
                    break
                self.stats.add(late, dostep, done - wake)
                if self._report.is_set() or next_report is not None and done >= next_report:
                    self._report.clear()
                    if next_report is not None:
                        next_report += c.report_every
                    self.print_report(file=sys.stderr, final=False)
                k += 1
        finally:
            self._reject.flush()
            # the statistics first: closing a big fleet's instances takes seconds (17 ms a ship), and a
            # supervisor's grace period after SIGTERM may end before
            stats_error = self._write_stats() if self.started else None
            errors = []
            for ship in ships:
                try:
                    ship.close()
                except Exception as e:  # close every ship whatever one of them does
                    errors.append(e)
            if out_sock is not None:
                out_sock.close()
            self._restore_signals(handlers)
            if sched is not None:
                os.sched_setscheduler(0, *sched)
        if errors:
            raise errors[0]
        if stats_error:
            raise BenchError(stats_error)
        return self.summary()

    def _write_stats(self) -> Optional[str]:
        """Write --stats-json (also after a failed run: its numbers say how far it got); the error or None."""
        if not self.cfg.stats_json:
            return None
        try:
            text = json.dumps(_json_safe(self.summary()), indent=2, allow_nan=False)
            Path(self.cfg.stats_json).parent.mkdir(parents=True, exist_ok=True)
            Path(self.cfg.stats_json).write_text(text + "\n", encoding="utf-8")
        except OSError as e:
            msg = f"--stats-json {self.cfg.stats_json}: {e.strerror or e}"
            log.error(msg)
            return msg
        return None

    def _announce(self) -> None:
        c = self.cfg
        rate = "as fast as possible" if c.rtf is None else f"real-time factor {c.rtf:g}"
        sent = ", ".join(f"{k} {v:g} Hz" for k, v in c.sentences.items())
        env = c.environment()
        ais = ""
        if c.ais_on():
            ais = "; AIS on" + (f" (all ships !AIVDM to udp {', '.join(f'{h}:{p}' for h, p in c.ais_out)})"
                                if c.ais_out else "")
        if not self.fleet_mode:
            cmd = f"udp {self.cmd_address[0]}:{self.cmd_address[1]}" if self.cmd_address else "off"
            out = ", ".join(f"{h}:{p}" for h, p in c.nmea_out)
            sea = "" if c.waves is None else f"; {c.waves.describe()}"
            print(f"bench: ready; step {c.step:g} s, {rate}; NMEA to udp {out} ({sent}); commands {cmd}"
                  + ("; autopilot on" if c.autopilot else "") + ("" if env.calm else f"; {env.describe()}") + sea
                  + ais + ("" if c.ais_own or not c.ais_on() else " (no own !AIVDO)"), flush=True)
            return
        print(f"bench: ready; {len(self.ships)} ships from {c.scenario or 'the configuration'}; step {c.step:g} s, "
              f"{rate}; NMEA {sent}" + ("" if env.calm else f"; {env.describe()}") + ais, flush=True)
        for ship in self.ships:
            cmd = f"udp {ship.cmd_address[0]}:{ship.cmd_address[1]}" if ship.cmd_address else "off"
            out = ", ".join(f"{h}:{p}" for h, p in ship.cfg.nmea_out)
            print(f"bench: ship {ship.name} (MMSI {ship.cfg.mmsi}): NMEA to udp {out}; commands {cmd}"
                  + ("; autopilot on" if ship.cfg.autopilot else "")
                  + ("" if ship.cfg.waves is None else f"; {ship.cfg.waves.describe()}")
                  + ("" if ship.cfg.ais_own or not c.ais_on() else "; no own !AIVDO"), flush=True)

    def _raise_priority(self):
        """Run the loop thread under SCHED_FIFO if asked; returns the policy to restore (or None).

        On a loaded machine normal scheduling lets other processes delay a release by
        milliseconds; a real-time priority keeps the wake-ups on time. Not permitted: warn, go on.
        """
        if self.cfg.rt_priority is None:
            return None
        old = (os.sched_getscheduler(0), os.sched_getparam(0))
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.cfg.rt_priority))
        except OSError as e:
            log.warning("--rt-priority %d: %s; running with normal scheduling", self.cfg.rt_priority, e)
            return None
        return old

    def _install_signals(self):
        if threading.current_thread() is not threading.main_thread():
            return None
        old = {}

        def on_stop(signum, frame):
            if self._stop.is_set():  # a second Ctrl-C: the user means it
                raise KeyboardInterrupt
            self._stop.set()

        for sig in (signal.SIGINT, signal.SIGTERM):
            old[sig] = signal.signal(sig, on_stop)
        if hasattr(signal, "SIGUSR1"):
            old[signal.SIGUSR1] = signal.signal(signal.SIGUSR1, lambda s, f: self._report.set())
        return old

    @staticmethod
    def _restore_signals(old) -> None:
        for sig, h in (old or {}).items():
            signal.signal(sig, h)

    def print_report(self, file=None, final: bool = True) -> None:
        """Print the pacing statistics and counters (at the end and on request)."""
        print(format_summary(self.summary(), final=final), file=file or sys.stdout, flush=True)


def format_summary(s: dict, final: bool = True) -> str:
    """Human-readable report of Bench.summary()."""
    def ms(v):
        return f"{v * 1e3:.3f} ms"

    def us(v):
        return f"{v * 1e6:.0f} us"
    rtf = s["rtf"]
    head = "bench summary" if final else "bench progress"
    lines = [f"{head}: {s['steps']} releases at {s['step']:g} s, "
             + ("as fast as possible" if rtf is None else f"real-time factor {rtf:g}")
             + f"; simulated {s['sim_time']:.1f} s in {s['wall_time']:.3f} s wall"]
    if rtf:
        lines.append(f"  duration error {ms(s['duration_error'])} (expected {s['sim_time'] / rtf:.3f} s), "
                     f"drift {ms(s['drift'])}")
        lines.append(f"  deadlines missed {s['misses']} (> {ms(s['miss_tolerance'])} late); lateness p50 "
                     f"{ms(s['late']['p50'])} p99 {ms(s['late']['p99'])} max {ms(s['late']['max'])}, "
                     f"jitter (std) {ms(s['late_std'])}")
    lines.append(f"  step time (doStep) p50 {us(s['dostep']['p50'])} p99 {us(s['dostep']['p99'])} "
                 f"max {us(s['dostep']['max'])}; loop work p50 {us(s['work']['p50'])} "
                 f"p99 {us(s['work']['p99'])} max {us(s['work']['max'])}")
    o = s["orders"]
    lines.append(f"  orders: {o['accepted']} accepted, refused {o['malformed']} malformed, "
                 f"{o['checksum']} checksum, {o['range']} out of range, {o['stale']} stale, "
                 f"{o['refused']} other; {o['timeouts']} timeouts; {o['datagrams']} datagrams")
    lines.append("  sent: " + ", ".join(f"{k} {v}" for k, v in s["sentences"].items())
                 + f"; send errors {s['send_errors']}")
    if "ais" in s:
        a = s["ais"]
        lines.append(f"  AIS: {a['position']} position reports (type 1), {a['static']} static (type 5); "
                     f"{a['ais_out_datagrams']} datagrams to --ais-out")
    ships = s.get("ships") or []
    if len(ships) > 1:
        lines.append(f"  per ship ({len(ships)}; lateness when its turn in the step came):")
        for sh in ships:
            o = sh["orders"]
            late = (f"late p50 {ms(sh['late']['p50'])} p99 {ms(sh['late']['p99'])}, missed {sh['misses']}; "
                    if rtf else "")
            lines.append(f"    {sh['name']}: {late}doStep p50 {us(sh['dostep']['p50'])} p99 {us(sh['dostep']['p99'])}, "
                         f"work p50 {us(sh['work']['p50'])}; orders {o['accepted']} accepted, "
                         f"{sum(o[k] for k in ('malformed', 'checksum', 'range', 'stale', 'refused'))} refused, "
                         f"{o['timeouts']} timeouts; AIS {sh['ais']['position']}+{sh['ais']['static']}")
    return "\n".join(lines)
