"""One ship of a bench run (Ship): its FMU instance (shipfmu.tools.drivers.Stepper), orders and inbox,
steering (orders or the autopilot), NMEA and AIS outputs, CSV record and statistics; the loop
(runner.Bench) calls it once per step."""
from __future__ import annotations

import csv
import logging
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Optional

from ..fmu.variables import OUTPUTS
from . import nmea
from .addresses import listen_error
from .autopilot import Steering
from .commands import Channel, CommandError, CommandState, Limits, parse_datagram
from .config import ShipConfig
from .fanout import Group
from .errors import BenchError, ConfigError
from .inbox import Inbox
from .outputs import _record_header
from .pacing import StepStats

if TYPE_CHECKING:
    from .runner import Bench

log = logging.getLogger("shipfmu.bench")


class Ship:
    """One ship of a run: its configuration, FMU (Stepper), orders, inbox, destinations, steering,
    AIS station, record and statistics. The loop (Bench.run) calls it once per step."""

    def __init__(self, cfg: ShipConfig, bench: "Bench", index: int, of: int):
        loop = bench.cfg
        self.cfg, self.bench, self.index = cfg, bench, index
        self.name = cfg.name
        self.prefix = f"{cfg.name}: " if bench.fleet_mode else ""  # log lines of a fleet name their ship
        self.counts = {"accepted": 0, "malformed": 0, "checksum": 0, "range": 0, "stale": 0,
                       "refused": 0, "timeouts": 0, "datagrams": 0, "deferred_steps": 0}
        self.sent = {k: 0 for k in loop.sentences}
        self.ais_sent = {"position": 0, "static": 0}
        self.send_errors = 0
        self.stats = StepStats(loop.miss_tolerance)
        self.limits = Limits(rudder_max=cfg.rudder_max_deg)
        safe_rpm = cfg.rpm if cfg.safe_rpm is None else cfg.safe_rpm
        course = None
        if cfg.autopilot:
            course = (cfg.psi0_deg if cfg.course_deg is None else cfg.course_deg) % 360.0
        self.orders = CommandState(rudder=Channel(cfg.safe_rudder_deg, cfg.rudder_deg), rpm=Channel(safe_rpm, cfg.rpm),
                                   course=course, timeout=loop.cmd_timeout, max_age=loop.max_age,
                                   autopilot=cfg.autopilot is not None)
        self.steering = Steering(cfg.autopilot, lookahead=cfg.track_lookahead, label=self.prefix)
        self.course_steps = sorted(cfg.course_steps)
        self.every = {k: loop.every(k) for k in loop.sentences}
        # stagger_sentences: its slower sentences in its own step of their period (0: every ship's in the same one)
        self.offset = {k: (index % e if loop.stagger_sentences else 0) for k, e in self.every.items()}
        self.stepper = self.inbox = None
        self.calls = None  # fastcall.Calls: the step's FMI calls on prebuilt arrays (once open)
        self.cmd_address: Optional[tuple] = None
        self.writers: list = []  # (csv writer, with lat/lon)
        self.files: list = []
        self.station = None
        if loop.ais_on():
            from . import ais
            self.station = ais.Station(ais.Static(cfg.mmsi, cfg.name, cfg.call_sign, cfg.destination,
                                                  ship_type=cfg.ship_type, dimensions=tuple(cfg.dimensions),
                                                  draught=float(cfg.draught)), phase=index / of,
                                       stagger_start=loop.ais_stagger_start)
        # the orders of the last step (at k = 0 the initial ones): the final row's, no step follows it
        self.rudder, self.rpm = math.radians(self.orders.rudder.value), self.orders.rpm.value
        self.t = self.late = self.work1 = 0.0
        self.out = self.pos = None  # the outputs at the step (and their lat, lon when recorded)
        # what prepare() made for the next release: [(bytes or None (HTD, made when sent), destinations, kind)],
        # the AIS reports among them, and the error that stops the run when that release comes
        self.outbox: list = []
        self.outbox_ais = (0, 0)
        self.outbox_error: Optional[BenchError] = None
        self.outbox_batch: list = []
        from ..fmu.variables import value_reference
        self.input_vrs = [value_reference("rudder"), value_reference("rpm")]  # set together, once a step

    # -- set-up and tear-down --------------------------------------------------------------------
    def open(self) -> None:
        from ..tools.drivers import Stepper
        c, loop = self.cfg, self.bench.cfg
        if c.cmd_in:
            try:
                self.inbox = Inbox(c.cmd_in, self.take, on_error=self.bench._reject, peers=loop.sender_queues)
            except OSError as e:  # a configuration error (exit 2), found only when binding
                raise ConfigError(listen_error(c.cmd_in, e) if c.where is None else
                                  f"scenario {loop.scenario}: {c.where}: cmd_in: "
                                  + listen_error(c.cmd_in, e, "its cmd_in")) from None
            self.cmd_address = self.inbox.address
        self.bench._check_fmu(c)
        try:
            self.stepper = Stepper(c.fmu, c.start_values(loop.environment()), instance_name=f"bench{self.index}")
        except Exception as e:  # a file that is no FMU (zip, XML, binary) or that refuses its start values
            what = f"--fmu {c.fmu}" if c.where is None else f"scenario {loop.scenario}: {c.where}: fmu {c.fmu}"
            raise ConfigError(f"{what}: cannot load it: {type(e).__name__}: {e}") from None
        paths = [(c.record, False, "--record")]
        if loop.record_dir is not None:
            paths.append((Path(loop.record_dir) / f"{c.name}.csv", True, "--record-dir"))
        for path, latlon, option in paths:
            if path is None:
                continue
            try:
                Path(path).parent.mkdir(parents=True, exist_ok=True)
                f = open(path, "w", newline="", encoding="ascii")
            except OSError as e:
                raise ConfigError(f"{option} {path}: {e.strerror or e}") from None
            self.files.append(f)
            w = csv.writer(f)
            w.writerow(_record_header(latlon).split(","))  # what check_outputs recognises as a record
            f.flush()  # at once: a run killed before its first row leaves a record, not an empty file
            self.writers.append((w, latlon))
        from .fastcall import Calls, needed
        self.calls = Calls(self.stepper, needed(loop.sentences, bool(self.writers)))

    def close(self) -> None:
        for f in self.files:
            f.close()
        self.files.clear()
        if self.stepper is not None:
            self.stepper.close()
        if self.inbox is not None:
            self.inbox.close()

    # -- orders ----------------------------------------------------------------------------------
    def take(self, data: bytes, sender, overtaken: bool) -> bool:
        """Apply one datagram's orders (Inbox handler); True if it carried an accepted order."""
        self.counts["datagrams"] += 1
        if overtaken:
            self.refuse(CommandError("stale", "sent before an order from the same sender that was "
                                              "already taken"), sender)
            return False
        now, unix = time.monotonic(), time.time()
        taken = False
        for item in parse_datagram(data, self.limits):
            if isinstance(item, CommandError):
                self.refuse(item, sender)
                continue
            try:
                self.orders.offer(item, sender, now, unix, pos=None if item.dest is None else self.here())
            except CommandError as e:
                self.refuse(e, sender)
            else:
                self.counts["accepted"] += 1
                taken = True
        return taken

    def here(self) -> Optional[tuple]:
        """The ship's (lat, lon) [deg] at its last step (its start before the first), for an RMB's destination."""
        x, y = (self.cfg.x0, self.cfg.y0) if self.out is None else (self.out["x"], self.out["y"])
        return nmea.position(dict(x=x, y=y), *self.bench.cfg.origin)

    def read(self, until: Optional[float] = None, budget: Optional[int] = None) -> bool:
        """Read the command sockets (Inbox.read); False when datagrams were left queued (a flood)."""
        n, complete = self.inbox.read(until=until, budget=budget)
        if not complete:
            self.counts["deferred_steps"] += 1
            self.bench._reject(lambda: f"{self.prefix}t={self.t:.2f} s: input flood: datagrams left queued after "
                                       f"{n} this step; they wait for the next one (the kernel drops what overflows)")
        return complete

    def refuse(self, e: CommandError, sender) -> None:
        self.counts[e.kind] += 1
        self.bench._reject(lambda: f"{self.prefix}t={self.t:.2f} s: order from {sender[0]}:{sender[1]} refused "
                                   f"({e.kind}): {e}; {self.holding()}")

    def holding(self) -> str:
        """What the ship goes on with (refusal log lines): the rudder held, or the autopilot's mode and course."""
        o = self.orders
        rpm = f"rpm {o.rpm.value:g}"
        if o.mode == "manual":
            return f"holding rudder {o.rudder.value:g} deg, {rpm}"
        course = "the present heading" if o.course is None else f"course {o.course:.1f} deg"
        if o.mode == "track":
            track = self.steering.track
            on = "no track yet" if track is None else f"track {math.degrees(track) % 360.0:.1f} deg"
            return f"autopilot in track mode ({on}), steering {course}, {rpm}"
        return f"autopilot in heading mode, steering {course}, {rpm}"

    def expire(self) -> None:
        for msg in self.orders.expire(time.monotonic()):
            self.counts["timeouts"] += 1
            log.warning("%st=%.2f s: %s", self.prefix, self.t, msg)
        while self.course_steps and self.course_steps[0][0] <= self.t + 1e-9:
            self.orders.course = self.course_steps.pop(0)[1] % 360.0
            log.info("%st=%.2f s: autopilot set course %.1f deg", self.prefix, self.t, self.orders.course)

    def steer(self, out: dict, dt: float) -> float:
        """The rudder order [rad] for the step from outputs `out`, whatever the mode (autopilot.Steering:
        the rudder order, the PID on the set course or HTC's heading, or the track controller)."""
        pos = None
        if self.orders.mode == "track":  # the cross-track error is dead-reckoned from the ship's position
            pos = self.pos or nmea.position(out, *self.bench.cfg.origin)
        return self.steering.rudder(self.orders, out, pos, dt)

    # -- out -------------------------------------------------------------------------------------
    def send(self, data: bytes, dests, sock, what: str) -> None:
        if isinstance(dests, Group):  # the others' AIS: one sendmmsg for all of them (fanout)
            for dest, e in dests.send(sock, data):
                self._send_failed(what, dest, e)
            return
        for dest in dests:
            try:
                sock.sendto(data, dest)
            except OSError as e:  # a full buffer or an unreachable network must not stop the ship
                self._send_failed(what, dest, e)

    def _send_failed(self, what: str, dest, e: OSError) -> None:
        self.send_errors += 1
        if self.send_errors <= 5:
            log.warning("%ssending %s to %s:%d failed: %s", self.prefix, what, *dest, e)

    def prepare(self, k: int, utc: float, others: list) -> None:
        """Take the FMU's outputs at step k and make every datagram due then (the NMEA sentences, the AIS
        reports: own to its NMEA outputs, the others' form to `others`), so that the release only sends them
        (publish). HTD, which reports the autopilot's state at the release, is made then."""
        loop = self.bench.cfg
        t = k * loop.step
        self.out = out = self.calls.outputs()
        self.outbox, self.outbox_ais, self.outbox_error = [], (0, 0), None
        self.outbox_batch = []  # ais_batch: its reports in the others' form (each report's fragments joined)
        try:
            self.pos = self.latlon(out, t) if loop.record_dir is not None else None
            for kind in loop.sentences:
                if (k - self.offset[kind]) % self.every[kind]:
                    continue
                if kind == "HTD":
                    if self.cfg.autopilot is None and self.bench.fleet_mode:
                        continue  # in a fleet the ships with an autopilot report its state; the others have none
                    self.outbox.append((None, self.cfg.nmea_out, kind))
                    continue
                self.outbox.append((self._sentence(kind, out, utc, t), self.cfg.nmea_out, kind))
            if self.station is not None:
                reports, counts = self.ais_reports(out, utc, loop.step, self.pos, t)
                self.outbox_ais = counts
                for own, other in reports:
                    if self.cfg.ais_own:  # ais_own = false: its listeners get no own-ship report
                        self.outbox.extend((data, self.cfg.nmea_out, "AIS") for data in own)
                    if loop.ais_batch:  # the loop sends the step's reports of all ships together
                        self.outbox_batch.append(b"".join(other))
                    else:
                        self.outbox.extend((data, others, "AIS") for data in other)
        except BenchError as e:  # raised when the release comes, as the sentence would have been sent then
            self.outbox_error = e

    def _sentence(self, kind: str, out: dict, utc: float, t: float) -> bytes:
        loop = self.bench.cfg
        try:
            return nmea.ship_sentence(kind, out, utc, *loop.origin, simulator=loop.simulator_flags,
                                      steering=self._steering_state).encode("ascii")
        except nmea.NMEAError as e:  # past a pole, or the FMU's outputs are not finite
            raise BenchError(f"{self.prefix}t={t:.2f} s: no valid {kind} sentence: {e}; run stopped") from None

    def publish(self, k: int, out: dict, sock, utc: float) -> int:
        """Send what prepare() made for step k: its NMEA sentences and AIS reports; returns the datagrams
        sent to --ais-out."""
        if self.outbox_error is not None:
            raise self.outbox_error
        ais_out = self.bench.cfg.ais_out
        to_ais_out = 0
        for data, dests, kind in self.outbox:
            if data is None:  # HTD: the autopilot's state now
                data = self._sentence(kind, out, utc, self.t)
            self.send(data, dests, sock, kind)
            if kind == "AIS":
                if dests is not self.cfg.nmea_out:
                    to_ais_out += len(ais_out)
            else:
                self.sent[kind] += 1
        self.ais_sent["position"] += self.outbox_ais[0]
        self.ais_sent["static"] += self.outbox_ais[1]
        self.outbox = []
        return to_ais_out

    def _steering_state(self):
        """What HTD reports (asked for only when an HTD is due)."""
        return self.steering.state(self.orders)

    def latlon(self, out: dict, t: Optional[float] = None) -> tuple:
        try:
            return nmea.xy_to_latlon(out["x"], out["y"], *self.bench.cfg.origin)
        except nmea.NMEAError as e:
            raise BenchError(f"{self.prefix}t={self.t if t is None else t:.2f} s: no position: {e}; "
                             "run stopped") from None

    def ais_reports(self, out: dict, utc: float, H: float, pos=None, t: Optional[float] = None) -> tuple:
        """The AIS reports due at simulated time `t` (default the ship's): ([(own-ship sentences, other-ship
        sentences)], each a list of bytes; (position reports, static reports) among them)."""
        st = self.station
        t = self.t if t is None else t
        sog, cog = nmea.over_ground(out)
        rot = math.degrees(nmea.heading_rate(out)) * 60.0
        sog_kn = sog / nmea.KNOT
        position, static = st.due(t, H, sog_kn, rot)
        if not (position or static):
            return [], (0, 0)
        lat, lon = pos or self.latlon(out, t)
        reports = []
        if position:
            reports.append(st.position(t, lat, lon, sog_kn, math.degrees(cog), math.degrees(out["psi"]), rot, utc))
        if static:
            reports.append(st.static_report(t))
        return ([([s.encode("ascii") for s in own], [s.encode("ascii") for s in other]) for own, other in reports],
                (int(position), int(static)))

    def write(self, k: int, wall: float, late: float, out: dict, last: bool = False, pos=None) -> None:
        if not self.writers or not (last or k % self.bench.cfg.record_every == 0):
            return
        row = [f"{self.t:.6g}", f"{wall:.6f}", f"{late:.6f}", f"{self.rudder:.9g}", f"{self.rpm:.9g}",
               "" if self.orders.course is None else f"{math.radians(self.orders.course):.9g}",
               *(f"{out[n]:.9g}" for n in OUTPUTS)]
        for w, latlon in self.writers:
            if latlon:
                lat, lon = pos or self.latlon(out)
                w.writerow(row + [f"{lat:.9f}", f"{lon:.9f}"])
            else:
                w.writerow(row)

    def summary(self, rtf, sim_time: float, wall_time: float) -> dict:
        s = self.stats.summary(rtf, sim_time, wall_time)
        s.update(name=self.name, mmsi=self.cfg.mmsi, orders=dict(self.counts), sentences=dict(self.sent),
                 ais=dict(self.ais_sent), send_errors=self.send_errors,
                 cmd_in=None if self.cmd_address is None else f"{self.cmd_address[0]}:{self.cmd_address[1]}",
                 nmea_out=[f"{h}:{p}" for h, p in self.cfg.nmea_out])
        return s
