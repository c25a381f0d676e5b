"""The bench's configuration and its checks: BenchConfig (the loop) and ShipConfig (each ship), the
ranges of their numbers (Range, RANGES, SHIP_RANGES) that the command line and a scenario check
too, and the defaults. A configuration that cannot run raises errors.ConfigError (its message says
what to change). Nothing here opens a socket or an FMU: validate() only reads the settings."""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from . import nmea
from . import ais as _ais
from .addresses import LOOPS_BACK, is_loopback, reaches
from .autopilot import SHIP_LENGTH, Autopilot
from .commands import RPM_RANGE, Limits
from .errors import ConfigError
from ..tools.sea_option import Sea

DEFAULT_NMEA_PORT = 10110  # the registered NMEA-0183-over-IP port (OpenCPN's default)
DEFAULT_CMD_PORT = 10111
#: the default set fits a 4800-baud IEC 61162-1 link with margin: 351 characters a second at most (nmea.longest),
#: 73 % of its 480 (VTG left out: RMC carries the same course and speed). Faster heading (HDT:10, ROT:10) is for
#: a 38400-baud IEC 61162-2 link: ask for it with --sentences (and --baud 38400 to have the set checked).
DEFAULT_SENTENCES = {"GGA": 1.0, "RMC": 1.0, "VHW": 1.0, "HDT": 2.0, "ROT": 1.0, "RSA": 1.0, "XDR": 1.0, "ZDA": 1.0,
                     "RPM": 1.0}
#: the share of a serial link's characters a second (baud / 10: 8 data bits, start and stop) the set may take
LINK_SHARE = 1.0
#: added to the default sentences when the wind is on: the wind instrument's relative and true wind
WIND_SENTENCES = {"MWV": 1.0, "MWVT": 1.0}
#: added to the default sentences with the internal autopilot: its heading/track control data
AUTOPILOT_SENTENCES = {"HTD": 1.0}


@dataclass(frozen=True)
class Range:
    """An interval of finite numbers, and how to say it: Range(0, lo_open=True, unit="s") is > 0 s."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""

    def why_not(self, v) -> Optional[str]:
        """None if `v` is in the range, else why not ("is not a finite number", "must be > 0 s")."""
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return "is not a number"
        if not math.isfinite(v):
            return "is not a finite number"
        if v < self.lo or self.lo_open and v == self.lo or v > self.hi or self.hi_open and v == self.hi:
            return f"must be {self}"
        return None

    def __str__(self) -> str:
        u = f" {self.unit}" if self.unit else ""
        if self.hi == math.inf:
            return f"{'>' if self.lo_open else '>='} {self.lo:g}{u}"
        if self.lo == -math.inf:
            return f"{'<' if self.hi_open else '<='} {self.hi:g}{u}"
        return f"in {'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}{')' if self.hi_open else ']'}{u}"


#: the range of each number of a BenchConfig (field: option, range); the CLI checks the same ones
RANGES = {
    "step": ("--step", Range(1e-3, 10.0, unit="s")),
    "rtf": ("--rtf", Range(1e-3, 1e6)),
    "duration": ("--duration", Range(0.0, 1e9, unit="s")),
    "report_every": ("--report-every", Range(0.0, 1e9, lo_open=True, unit="s")),
    "cmd_timeout": ("--cmd-timeout", Range(0.0, 1e9, unit="s (0: hold forever)")),
    "max_age": ("--max-age", Range(0.0, 1e9, lo_open=True, unit="s")),
    "rpm": ("--rpm", Range(*RPM_RANGE, unit="rpm")),
    "safe_rpm": ("--safe-rpm", Range(*RPM_RANGE, unit="rpm")),
    "rudder_deg": ("--rudder", Range(-90.0, 90.0, unit="deg")),
    "safe_rudder_deg": ("--safe-rudder", Range(-90.0, 90.0, unit="deg")),
    "rudder_max_deg": ("--rudder-max", Range(0.0, 90.0, lo_open=True, unit="deg")),
    "GM": ("--gm", Range(-100.0, 100.0, unit="m")),
    "psi0_deg": ("--psi0", Range(-360.0, 360.0, unit="deg")),
    "course_deg": ("--course", Range(0.0, 360.0, hi_open=True, unit="deg")),
    "track_lookahead": ("--track-lookahead", Range(10.0, 1e5, unit="m")),
    "miss_tolerance": ("miss_tolerance", Range(0.0, 1.0, unit="s")),  # CLI: --miss-tolerance-ms
}
LATITUDE = Range(-90.0, 90.0, lo_open=True, hi_open=True, unit="deg (at a pole East is undefined)")
LONGITUDE = Range(-180.0, 180.0, unit="deg")
SENTENCE_RATE = Range(0.0, 1e6, lo_open=True, unit="Hz")
CURRENT_SPEED = Range(0.0, 10.0, unit="m/s")  # the FMU's input ranges
WIND_SPEED = Range(0.0, 70.0, unit="m/s")
DIRECTION = Range(-360.0, 360.0, unit="deg")
COURSE_STEP_TIME = Range(0.0, 1e9, unit="s")


#: the single-ship bench's AIS identity (a made-up Swedish MMSI: the default origin is in the Kattegat)
DEFAULT_MMSI = 265999001
DEFAULT_NAME = "SR-108"
DEFAULT_CALL_SIGN = "SR108"
POSITION = Range(-1e7, 1e7, unit="m")  # the FMU's x0, y0
#: per-ship numbers: (field, range), checked for every ship
SHIP_RANGES = ("rpm", "safe_rpm", "rudder_deg", "safe_rudder_deg", "rudder_max_deg", "GM", "psi0_deg", "course_deg",
               "track_lookahead")
#: how a message names a ship's setting: its command-line option (the single-ship bench) ...
SHIP_OPTIONS = {"rpm": "--rpm", "safe_rpm": "--safe-rpm", "rudder_deg": "--rudder", "safe_rudder_deg": "--safe-rudder",
                "rudder_max_deg": "--rudder-max", "GM": "--gm", "psi0_deg": "--psi0", "course_deg": "--course",
                "course_steps": "--course-step", "autopilot": "--autopilot", "roll_model": "--roll-model",
                "nmea_out": "--nmea-out", "cmd_in": "--cmd-in", "record": "--record", "mmsi": "--mmsi",
                "name": "--ship-name", "call_sign": "--call-sign", "destination": "--destination", "x0": "x0",
                "y0": "y0", "fmu": "--fmu", "track_lookahead": "--track-lookahead", "dimensions": "--ais-dimensions",
                "draught": "--draught", "ship_type": "--ship-type", "waves": "--waves", "ais_own": "--no-own-ais"}
#: ... or its key in a scenario file (shipfmu.bench.scenario)
SHIP_KEYS = {"rpm": "rpm", "safe_rpm": "safe_rpm", "rudder_deg": "rudder", "safe_rudder_deg": "safe_rudder",
             "rudder_max_deg": "rudder_max", "GM": "GM", "psi0_deg": "psi0", "course_deg": "course",
             "course_steps": "course_steps", "autopilot": "autopilot", "roll_model": "roll_model",
             "nmea_out": "nmea_out", "cmd_in": "cmd_in", "record": "record", "mmsi": "mmsi", "name": "name",
             "call_sign": "call_sign", "destination": "destination", "x0": "x0", "y0": "y0", "fmu": "fmu",
             "track_lookahead": "track_lookahead", "dimensions": "dimensions", "draught": "draught",
             "ship_type": "ship_type", "waves": "waves", "ais_own": "ais_own"}


@dataclass
class ShipConfig:
    """One ship of the loop: its FMU, start pose and values, orders, outputs, AIS identity (SI, except
    where a name says deg). `where` names it in messages ("ship 'ALPHA'" in a scenario: the messages then
    say the scenario keys); None = the single-ship bench, whose messages say the command-line options."""

    fmu: Path
    name: str = DEFAULT_NAME
    mmsi: int = DEFAULT_MMSI
    call_sign: str = DEFAULT_CALL_SIGN
    destination: str = ""
    x0: float = 0.0  # start position of G, North and East of the origin [m]
    y0: float = 0.0
    psi0_deg: float = 0.0
    rpm: float = 70.0
    rudder_deg: float = 0.0
    safe_rudder_deg: float = 0.0
    safe_rpm: Optional[float] = None  # None = the initial rpm
    GM: float = 0.3
    roll_model: str = "sohn_kim"
    rudder_max_deg: float = 35.0
    autopilot: Optional[Autopilot] = None
    course_deg: Optional[float] = None  # autopilot set course; None = psi0
    course_steps: list = field(default_factory=list)  # [(sim time s, course deg)]
    track_lookahead: float = 5.0 * SHIP_LENGTH  # m, the track controller's (autopilot.Steering)
    nmea_out: list = field(default_factory=lambda: [("127.0.0.1", DEFAULT_NMEA_PORT)])
    cmd_in: Optional[tuple] = ("127.0.0.1", DEFAULT_CMD_PORT)
    record: Optional[Path] = None  # the single-ship --record file (today's columns)
    where: Optional[str] = None
    position: Optional[tuple] = None  # a scenario's position = [LAT, LON] that x0, y0 were placed from (messages)
    # AIS type 5: A, B, C, D [m] to bow, stern, port, starboard from the reference point, draught [m], type
    dimensions: tuple = (_ais.TO_BOW, _ais.TO_STERN, _ais.TO_PORT, _ais.TO_STARBOARD)
    draught: float = _ais.DRAUGHT
    ship_type: int = _ais.SHIP_TYPE
    waves: Optional["Sea"] = None  # its sea (shipfmu.tools.sea_option); None: calm water
    ais_own: bool = True  # its own AIS report as !AIVDO to its nmea_out (False: the others' !AIVDM only)

    def label(self, name: str) -> str:
        """How a message names setting `name`: "--rpm", or "ship 'ALPHA': rpm =" in a scenario."""
        return SHIP_OPTIONS[name] if self.where is None else f"{self.where}: {SHIP_KEYS[name]} ="

    def ref(self, name: str) -> str:
        """The bare name of setting `name` (for "(--rudder-max)" / "(rudder_max)")."""
        return SHIP_OPTIONS[name] if self.where is None else SHIP_KEYS[name]

    def validate(self, loop: "BenchConfig") -> None:
        """Raise ConfigError for a ship setting that cannot run (`loop`: the loop-wide settings)."""
        from . import ais
        for name in SHIP_RANGES:
            v = getattr(self, name)
            if v is None and name in ("safe_rpm", "course_deg"):
                continue
            why = RANGES[name][1].why_not(v)
            if why:
                raise ConfigError(f"{self.label(name)} {v!r} {why}")
        if self.where is not None:  # the single-ship bench starts at the origin; a scenario's ships anywhere
            for name in ("x0", "y0"):
                why = POSITION.why_not(getattr(self, name))
                if why and self.position is not None:  # say the key the user wrote
                    raise ConfigError(f"{self.where}: position = [{self.position[0]!r}, {self.position[1]!r}] is "
                                      f"{self.x0:.0f} m North, {self.y0:.0f} m East of the origin "
                                      f"{loop.origin[0]:g}, {loop.origin[1]:g}: the FMU's start position must be "
                                      f"{POSITION} from it (a position nearer the origin, or another origin)")
                if why:
                    raise ConfigError(f"{self.label(name)} {getattr(self, name)!r} {why}")
        for name, limit in (("name", ais.NAME_LEN), ("call_sign", ais.CALL_SIGN_LEN)):
            why = ais.text_why_not(getattr(self, name), limit)
            if why:
                raise ConfigError(f"{self.label(name)} {getattr(self, name)!r} {why}")
        if self.destination:
            why = ais.text_why_not(self.destination, ais.DESTINATION_LEN)
            if why:
                raise ConfigError(f"{self.label('destination')} {self.destination!r} {why}")
        if self.name != self.name.strip() or self.name.startswith(".") or "/" in self.name or "\\" in self.name:
            raise ConfigError(f"{self.label('name')} {self.name!r} cannot name a record file (no leading or "
                              "trailing space, no leading '.', no '/' or '\\')")
        why = ais.mmsi_why_not(self.mmsi)
        if why:
            raise ConfigError(f"{self.label('mmsi')} {self.mmsi!r} {why}")
        for name, why_not in (("dimensions", ais.dimensions_why_not), ("draught", ais.draught_why_not),
                              ("ship_type", ais.ship_type_why_not)):
            v = getattr(self, name)
            why = why_not(v)
            if why:
                shown = ",".join(map(str, v)) if name == "dimensions" and isinstance(v, (tuple, list)) else repr(v)
                raise ConfigError(f"{self.label(name)} {shown} {why}")
        addrs = [(self.label("nmea_out")[:-2] if self.where else "--nmea-out", a) for a in self.nmea_out]
        if self.cmd_in:
            addrs.append((self.label("cmd_in")[:-2] if self.where else "--cmd-in", self.cmd_in))
        remote = [f"{option} {h}:{p}" for option, (h, p) in addrs if not is_loopback(h)]
        if remote and not loop.allow_remote:
            raise ConfigError(f"{', '.join(remote)}: not a loopback address (127.x.x.x); the bench talks to "
                              "other hosts only with --allow-remote")
        for h, p in self.nmea_out:
            if reaches((h, p), self.cmd_in):
                c = self.cmd_in
                raise ConfigError(f"--nmea-out {h}:{p} is --cmd-in {c[0]}:{c[1]}: the ship's own sentences would come "
                                  "back to it as refused orders and flood the log" if self.where is None else
                                  f"{self.where}: nmea_out {h}:{p} is its own cmd_in {c[0]}:{c[1]}: {LOOPS_BACK}")
            if p == 0:
                raise ConfigError(f"{self.ref('nmea_out')} {h}:{p}: port 0 is no destination"
                                  if self.where is None else f"{self.where}: nmea_out {h}:{p}: port 0 is no destination")
        lim = Limits(rudder_max=self.rudder_max_deg)
        for name in ("rudder_deg", "safe_rudder_deg"):
            v = getattr(self, name)
            if abs(v) > lim.rudder_max:
                raise ConfigError(f"{self.ref(name) if self.where is None else self.label(name)} {v:g} deg outside "
                                  f"+-{lim.rudder_max:g} deg ({self.ref('rudder_max_deg')})")
        if self.roll_model not in ROLL_MODELS:
            raise ConfigError(f"{self.label('roll_model')} {self.roll_model!r}: one of {', '.join(ROLL_MODELS)}")
        if self.roll_model != "frozen_roll" and not self.GM > 0:
            raise ConfigError(f"{self.label('GM')} {self.GM!r} m must be > 0 (no righting arm otherwise; "
                              f"{self.ref('roll_model')} frozen_roll ignores roll)")
        for t, deg in self.course_steps:
            for what, v, rng in (("time", t, COURSE_STEP_TIME), ("course", deg, RANGES["course_deg"][1])):
                why = rng.why_not(v)
                if why:
                    raise ConfigError(f"{self.ref('course_steps') if self.where is None else self.label('course_steps')}"
                                      f" {t!r}:{deg!r}: {what} {why}")
        if self.course_steps and self.autopilot is None:
            raise ConfigError(f"{self.ref('course_steps')} needs {self.ref('autopilot')}" if self.where is None
                              else f"{self.where}: course_steps needs autopilot = true")
        if self.record is not None and Path(self.record).is_dir():
            raise ConfigError(f"--record {self.record}: is a directory, not a file")

    def start_values(self, environment) -> dict:
        from ..tools.drivers import start_values
        # float(): Stepper.set picks the FMI type from the Python type, and these are all Reals
        sv = start_values(roll_model=self.roll_model, GM=float(self.GM), rudder_max_deg=float(self.rudder_max_deg),
                          rpm=float(self.rpm), rudder=math.radians(self.rudder_deg), psi0=math.radians(self.psi0_deg),
                          **environment.start_values())
        if self.x0 or self.y0:  # (the single-ship bench's start values stay what they were)
            sv.update(x0=float(self.x0), y0=float(self.y0))
        if self.waves is not None:
            sv.update(self.waves.start_values())
        return sv


ROLL_MODELS = ("sohn_kim", "son_nomoto", "frozen_roll")


@dataclass
class BenchConfig:
    """Everything a bench run needs (SI, except where a name says deg).

    The loop's settings, and those of its one ship (fmu to destination, record) unless `ships` lists
    the ships of a fleet (a scenario, shipfmu.bench.scenario), which then replace them."""

    fmu: Path
    step: float = 0.1  # communication step H [s]
    rtf: Optional[float] = 1.0  # real-time factor; None = as fast as possible
    duration: Optional[float] = None  # simulated time to run [s]; None = until stopped
    origin: tuple = (57.5, 11.5)  # latitude, longitude of x = y = 0 [deg] (Kattegat)
    start_utc: Optional[float] = None  # UTC of t = 0 [s since 1970]; None = now
    nmea_out: list = field(default_factory=lambda: [("127.0.0.1", DEFAULT_NMEA_PORT)])
    sentences: dict = field(default_factory=lambda: dict(DEFAULT_SENTENCES))  # kind -> rate [Hz, sim]
    simulator_flags: bool = False
    cmd_in: Optional[tuple] = ("127.0.0.1", DEFAULT_CMD_PORT)
    allow_remote: bool = False
    cmd_timeout: float = 2.0  # wall seconds without renewal before the safe default; <= 0 never
    max_age: float = 1.0  # s, for time-stamped orders
    rpm: float = 70.0
    rudder_deg: float = 0.0
    safe_rudder_deg: float = 0.0
    safe_rpm: Optional[float] = None  # None = the initial rpm
    GM: float = 0.3
    roll_model: str = "sohn_kim"
    rudder_max_deg: float = 35.0
    psi0_deg: float = 0.0
    # the environment, held over the run (shipfmu.trials.environment): a uniform current [m/s]
    # flowing towards [deg true], a true wind at 10 m [m/s] coming from [deg true]
    current_speed: float = 0.0
    current_dir_deg: float = 0.0
    wind_speed: float = 0.0
    wind_dir_deg: float = 0.0
    autopilot: Optional[Autopilot] = None
    course_deg: Optional[float] = None  # autopilot set course; None = psi0
    course_steps: list = field(default_factory=list)  # [(sim time s, course deg)]
    track_lookahead: float = 5.0 * SHIP_LENGTH  # m, the track controller's (autopilot.Steering)
    record: Optional[Path] = None
    record_every: int = 1
    report_every: Optional[float] = None  # wall seconds between progress reports
    miss_tolerance: float = 1e-3  # s a release may be late before it counts as a missed deadline
    #: AIS first reports in each station's slot (its phase of the first interval) rather than all at t = 0:
    #: N stations cannot all transmit in one instant of a real VHF data link (SOTDMA: 2 250 slots a minute),
    #: and N ships all reporting at t = 0 are N^2 datagrams in the first step (bench_fleet sets it)
    ais_stagger_start: bool = False
    #: the others' AIS as one datagram per receiver per step, every report due then in it (its sentences
    #: CR LF-terminated, at most fanout.BATCH_BYTES a datagram): N datagrams a step for N ships instead of N
    #: a report; False: one fragment per datagram, as a single transponder's output (bench_fleet sets it)
    ais_batch: bool = False
    #: ship i's sentences at a rate below the step's in step i mod (steps per sentence) of each period, not all
    #: ships' in the same step: a 1 Hz GGA of ship 3 at a 0.1 s step then carries hhmmss.30 (bench_fleet sets it)
    stagger_sentences: bool = False
    stats_json: Optional[Path] = None
    reject_log_per_s: int = 20  # refusal log lines per wall second before they are summarised
    announce: bool = True  # print the "bench: ready ..." line (with the bound command port) on stdout
    rt_priority: Optional[int] = None  # SCHED_FIFO priority of the loop (Linux), None = normal scheduling
    sender_queues: Optional[bool] = None  # a queue of its own per good sender (inbox); None = where supported
    # AIS (shipfmu.bench.ais) and the fleet
    mmsi: int = DEFAULT_MMSI
    ship_name: str = DEFAULT_NAME
    call_sign: str = DEFAULT_CALL_SIGN
    destination: str = ""
    dimensions: tuple = (_ais.TO_BOW, _ais.TO_STERN, _ais.TO_PORT, _ais.TO_STARBOARD)  # AIS A, B, C, D [m]
    draught: float = _ais.DRAUGHT  # m, AIS
    ship_type: int = _ais.SHIP_TYPE  # AIS ship and cargo type
    waves: Optional["Sea"] = None  # the single ship's sea (--waves, --regular); a fleet's: each ShipConfig's
    ais_own: bool = True  # the single ship's own !AIVDO to its --nmea-out (--no-own-ais: False)
    baud: Optional[int] = None  # the serial link the NMEA set must fit (--baud): chars/s <= baud / 10
    ais: Optional[bool] = None  # AIS out; None = on for a fleet (`ships`), off for the single ship unless ais_out
    ais_out: list = field(default_factory=list)  # every ship as !AIVDM to these addresses
    record_dir: Optional[Path] = None  # DIR/<name>.csv per ship, with lat, lon
    ships: list = field(default_factory=list)  # ShipConfig of each ship; empty = the one ship above
    scenario: Optional[Path] = None  # the file `ships` came from (named in the ready line)

    def fleet(self) -> list:
        """The ships of the run: `ships`, or the one ship this configuration describes."""
        if self.ships:
            return list(self.ships)
        return [ShipConfig(fmu=self.fmu, name=self.ship_name, mmsi=self.mmsi, call_sign=self.call_sign,
                           destination=self.destination, psi0_deg=self.psi0_deg, rpm=self.rpm,
                           rudder_deg=self.rudder_deg, safe_rudder_deg=self.safe_rudder_deg, safe_rpm=self.safe_rpm,
                           GM=self.GM, roll_model=self.roll_model, rudder_max_deg=self.rudder_max_deg,
                           autopilot=self.autopilot, course_deg=self.course_deg, course_steps=self.course_steps,
                           track_lookahead=self.track_lookahead, nmea_out=self.nmea_out, cmd_in=self.cmd_in, record=self.record,
                           dimensions=self.dimensions, draught=self.draught, ship_type=self.ship_type,
                           waves=self.waves, ais_own=self.ais_own)]

    def ais_on(self) -> bool:
        return bool(self.ships) if self.ais is None and not self.ais_out else bool(self.ais or self.ais_out)

    def validate(self) -> None:
        """Raise ConfigError for anything that cannot run, before the FMU is loaded."""
        for name, (option, rng) in RANGES.items():
            if name in SHIP_RANGES:
                continue
            v = getattr(self, name)
            if v is None and name in ("rtf", "duration", "report_every"):
                continue
            why = rng.why_not(v)
            if why:
                raise ConfigError(f"{option} {v!r} {why}")
        for option, speed, direction in (("--current", self.current_speed, self.current_dir_deg),
                                         ("--wind", self.wind_speed, self.wind_dir_deg)):
            for what, v, rng in (("speed", speed, CURRENT_SPEED if option == "--current" else WIND_SPEED),
                                 ("direction", direction, DIRECTION)):
                why = rng.why_not(v)
                if why:
                    raise ConfigError(f"{option} {speed!r},{direction!r}: {what} {why}")
        lat, lon = self.origin
        for what, v, rng in (("latitude", lat, LATITUDE), ("longitude", lon, LONGITUDE)):
            why = rng.why_not(v)
            if why:
                raise ConfigError(f"--origin {lat!r},{lon!r}: {what} {why}")
        for kind, hz in self.sentences.items():
            if kind not in nmea.KINDS:
                raise ConfigError(f"--sentences: {kind!r} unknown; known: {', '.join(nmea.KINDS)}")
            why = SENTENCE_RATE.why_not(hz)
            if why:
                raise ConfigError(f"--sentences: {kind} rate {hz!r} {why}")
        if self.start_utc is not None:
            end = self.start_utc + (self.duration or 0.0)
            for t in (self.start_utc, end):
                try:
                    nmea.utc_fields(t)
                except nmea.NMEAError as e:
                    what = ("--start-utc" if self.scenario is None
                            else f"scenario {self.scenario}: start_utc (or --start-utc)")
                    raise ConfigError(f"{what}{' + duration' if t != self.start_utc else ''}: {e}") from None
        ships = self.fleet()
        try:
            for ship in ships:
                ship.validate(self)
            self._check_fleet(ships)
        except ConfigError as e:
            if self.scenario is None:
                raise
            raise ConfigError(f"scenario {self.scenario}: {e}") from None
        remote = [f"--ais-out {h}:{p}" for h, p in self.ais_out if not is_loopback(h)]
        if remote and not self.allow_remote:
            raise ConfigError(f"{', '.join(remote)}: not a loopback address (127.x.x.x); the bench talks to "
                              "other hosts only with --allow-remote")
        for h, p in self.ais_out:
            if p == 0:
                raise ConfigError(f"--ais-out {h}:{p}: port 0 is no destination")
            for ship in ships:
                if reaches((h, p), ship.cmd_in):
                    c = ship.cmd_in
                    if self.scenario is None:
                        raise ConfigError(f"--ais-out {h}:{p} is the ship's command port (--cmd-in {c[0]}:{c[1]}): "
                                          "its own AIS reports would come back to it as refused orders")
                    raise ConfigError(f"scenario {self.scenario}: ais_out (or --ais-out) {h}:{p} is {ship.where}'s "
                                      f"cmd_in {c[0]}:{c[1]}: its own AIS reports would come back as refused orders")
        self._check_baud()
        if isinstance(self.record_every, bool) or not isinstance(self.record_every, int) or self.record_every < 1:
            raise ConfigError(f"--record-every {self.record_every!r} must be an integer >= 1")
        if self.stats_json is not None and Path(self.stats_json).is_dir():
            raise ConfigError(f"--stats-json {self.stats_json}: is a directory, not a file")
        if self.record_dir is not None and Path(self.record_dir).exists() and not Path(self.record_dir).is_dir():
            raise ConfigError(f"--record-dir {self.record_dir}: is a file, not a directory")
        if self.rt_priority is not None:
            if self.rtf is None:
                raise ConfigError("--rt-priority with --afap would only take a core away from everything else")
            if not hasattr(os, "SCHED_FIFO"):
                raise ConfigError("--rt-priority needs Linux SCHED_FIFO scheduling")
            lo, hi = os.sched_get_priority_min(os.SCHED_FIFO), os.sched_get_priority_max(os.SCHED_FIFO)
            if not lo <= self.rt_priority <= hi:
                raise ConfigError(f"--rt-priority {self.rt_priority} outside [{lo}, {hi}]")

    @staticmethod
    def _check_fleet(ships: list) -> None:
        """Two ships may not share a name (the record file), an MMSI, or a port (command or NMEA)."""
        names, mmsis, ports = {}, {}, {}
        for ship in ships:
            w = ship.where or "the ship"
            if ship.name in names:
                raise ConfigError(f"two ships named {ship.name!r} (each needs its own name: it names its record file)")
            names[ship.name] = ship
            if ship.mmsi in mmsis:
                raise ConfigError(f"{w}: mmsi {ship.mmsi} is also ship {mmsis[ship.mmsi].name!r}'s")
            mmsis[ship.mmsi] = ship
            own = [("nmea_out", a) for a in ship.nmea_out]
            if ship.cmd_in is not None and ship.cmd_in[1] != 0:
                own.append(("cmd_in", ship.cmd_in))
            for what, (h, p) in own:
                other = ports.get((h, p))
                if other is not None and other[0] is not ship:
                    raise ConfigError(f"{w}: {what} {h}:{p} is also ship {other[0].name!r}'s {other[1]} "
                                      + ("(one's sentences would come to the other as refused orders and flood "
                                         "the log)" if "cmd_in" in (what, other[1]) and what != other[1]
                                         else "(each ship needs its own ports)"))
                ports[(h, p)] = (ship, what)
        for ship in ships:  # a wildcard command address (0.0.0.0) takes another ship's output to 127.0.0.1 too
            for other in ships:
                for h, p in ship.nmea_out:
                    if other is not ship and reaches((h, p), other.cmd_in):
                        c = other.cmd_in
                        raise ConfigError(f"{ship.where or 'the ship'}: nmea_out {h}:{p} reaches ship {other.name!r}'s "
                                          f"cmd_in {c[0]}:{c[1]} (its sentences would come to it as refused orders "
                                          "and flood the log)")

    def environment(self):
        """The run's `shipfmu.trials.environment.Environment`."""
        from ..trials.environment import Environment
        return Environment(self.current_speed, self.current_dir_deg, self.wind_speed, self.wind_dir_deg)

    def _check_baud(self) -> None:
        """ConfigError when the NMEA set does not fit `baud` (8N1: baud / 10 characters a second)."""
        if self.baud is None:
            return
        if isinstance(self.baud, bool) or not isinstance(self.baud, int) or not 300 <= self.baud <= 1_000_000:
            raise ConfigError(f"--baud {self.baud!r} is not a baud rate (an integer, 300 to 1000000)")
        need, have = self.link_chars(), self.baud / 10.0
        if need > LINK_SHARE * have:
            each = ", ".join(f"{k} {nmea.longest(k) / (self.every(k) * self.step):.0f}" for k in self.sentences)
            raise ConfigError(f"--sentences: {need:.0f} characters a second do not fit --baud {self.baud} "
                              f"({have:.0f} characters a second): fewer sentences or lower rates ({each})")

    def link_chars(self) -> float:
        """Characters a second of simulated time of the NMEA set at its rates (as rounded to whole steps), each
        sentence at its longest (nmea.longest): what a serial link must carry at RTF 1 (AIS not counted)."""
        return sum(nmea.longest(k) / (self.every(k) * self.step) for k in self.sentences)

    def every(self, kind: str) -> int:
        """Steps between two sentences of `kind`: its period rounded to whole steps (>= 1)."""
        return max(1, round(1.0 / (self.sentences[kind] * self.step)))
