"""Rudder, rpm and course orders received over UDP: parsing, validation, hold and timeout.

One UDP datagram (at most MAX_DATAGRAM bytes of ASCII) holds up to MAX_LINES lines. Lines end
with LF or CR LF (a lone CR at the very end of a line is taken as its end too); every other control
character (a CR inside a line, VT, FF, FS/GS/RS, NUL, ...) refuses its line: it must not split one
order into two, each skipping a check the other carried (``rudder=5 seq=3<VT>ts=...``). Each line is either

* a plain-text order: whitespace-separated ``key=value`` tokens, keys case-insensitive::

      rudder=-5.5 rpm=80 seq=17 ts=1765674000.25

  ``rudder`` ordered rudder angle [deg], + = starboard (turns the ship to starboard), |.| <= rudder_max
  ``rpm``    ordered propeller speed [rpm], 0 to 160
  ``course`` autopilot set course [deg true], 0 <= . < 360 (only with the internal autopilot)
  ``seq``    optional sequence number (integer >= 0); a line whose seq is not greater than the
             last accepted seq from the same sender (address and port) is stale
  ``ts``     optional send time [s since 1970 UTC, the sender's clock]; older than max_age is
             stale, more than max_age in the future is refused (clocks disagree)

  or ``#`` comment / empty line (ignored);

* an NMEA 0183 sentence with a valid checksum, any talker ID:

  ``$--ROR,x.x,A,x.x,A,a*hh`` rudder order status (IEC 61162-1): field 1 the starboard (or single)
  rudder order [deg], "-" = bow to port, field 2 its status (A valid; V is refused); the port
  rudder fields and the command source location (B, P, S, C, E, W) are accepted and ignored.

  ``$--PRC,x.x,A,x.x,a,x.x,a,a,x*hh`` propulsion remote control status: field 3 the RPM demand,
  field 4 its mode, which must be R (revolutions/min; P, per cent, is refused).

A line is taken whole or not at all: one bad token refuses the line (logged), and the last
good order is held. An order not renewed within the timeout falls back to its safe default.
"""
from __future__ import annotations

import math
import re
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Optional

from . import nmea

MAX_DATAGRAM = 512  # bytes; larger datagrams are refused whole
MAX_LINES = 8  # lines per datagram; more refuse the datagram whole (a bounded cost per datagram)
RPM_RANGE = (0.0, 160.0)  # the FMU saturates at 160 rpm; reverse is outside the model's data
# ASCII digits only (re.ASCII: "\d" would take any Unicode digit, and float() reads them); fullmatch
# (a "$" would also match before a trailing newline); no nan/inf/underscores
_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?", re.ASCII)
_NMEA_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)", re.ASCII)
_INT = re.compile(r"\d{1,18}", re.ASCII)
_NOT_PRINTABLE = re.compile(r"[^\t\x20-\x7e]")  # anything but tab and printable ASCII


class CommandError(ValueError):
    """A refused order; `kind` is malformed | checksum | range | stale | refused."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind


@dataclass(frozen=True)
class Limits:
    """What an order may ask for: rudder [deg] within +-rudder_max, rpm in rpm_range."""

    rudder_max: float = 35.0
    rpm_range: tuple = RPM_RANGE


@dataclass(frozen=True)
class Order:
    """One received order (degrees, rpm); None = not part of this order."""

    rudder: Optional[float] = None
    rpm: Optional[float] = None
    course: Optional[float] = None
    seq: Optional[int] = None
    ts: Optional[float] = None
    source: str = "text"


def _number(text: str, what: str, pattern=_NUMBER) -> float:
    if not pattern.fullmatch(text):
        raise CommandError("malformed", f"{what} {text!r} is not a number")
    v = float(text)
    if not math.isfinite(v):  # "1e999"
        raise CommandError("range", f"{what} {text!r} is not finite")
    return v


def _check(order: Order, lim: Limits) -> Order:
    if order.rudder is not None and abs(order.rudder) > lim.rudder_max:
        raise CommandError("range", f"rudder {order.rudder:g} deg outside +-{lim.rudder_max:g} deg")
    if order.rpm is not None and not lim.rpm_range[0] <= order.rpm <= lim.rpm_range[1]:
        raise CommandError("range", f"rpm {order.rpm:g} outside [{lim.rpm_range[0]:g}, {lim.rpm_range[1]:g}]")
    if order.course is not None and not 0.0 <= order.course < 360.0:
        raise CommandError("range", f"course {order.course:g} deg outside [0, 360)")
    return order


def _control(line: str) -> Optional[CommandError]:
    m = _NOT_PRINTABLE.search(line)
    if m is None:
        return None
    return CommandError("malformed", f"character U+{ord(m.group()):04X} in the line (only printable ASCII and "
                                     "tab; lines end with LF or CR LF)")


def parse_text(line: str, lim: Limits = Limits()) -> Order:
    """A plain-text order line (see the module docstring); raises CommandError."""
    bad = _control(line)  # str.split() would also split on VT, FF, FS..RS, U+0085, U+2028, ...
    if bad:
        raise bad
    vals: dict = {}
    for tok in line.split():
        key, eq, val = tok.partition("=")
        key = key.lower()
        if not eq or not val:
            raise CommandError("malformed", f"token {tok[:40]!r} is not key=value")
        if key not in ("rudder", "rpm", "course", "seq", "ts"):
            raise CommandError("malformed", f"unknown key {key[:20]!r}")
        if key in vals:
            raise CommandError("malformed", f"key {key} given twice")
        if key == "seq":
            if not _INT.fullmatch(val):
                raise CommandError("malformed", f"seq {val[:40]!r} is not an integer >= 0")
            vals[key] = int(val)
        else:
            vals[key] = _number(val, key)
    if not any(k in vals for k in ("rudder", "rpm", "course")):
        raise CommandError("malformed", "no rudder, rpm or course in the line")
    return _check(Order(**vals, source="text"), lim)


def parse_nmea(line: str, lim: Limits = Limits()) -> Order:
    """A ROR (rudder) or PRC (rpm) sentence; raises CommandError."""
    try:
        _talker, fmt, f = nmea.parse(line)
    except nmea.NMEAError as e:
        raise CommandError("checksum" if "checksum" in str(e) else "malformed", f"NMEA: {e}") from None
    if fmt == "ROR":
        if len(f) < 2 or len(f) > 5:
            raise CommandError("malformed", f"ROR has {len(f)} fields (2 to 5)")
        if f[1] != "A":
            raise CommandError("refused", f"ROR starboard order status {f[1]!r} is not A (valid)")
        if len(f) == 5 and f[4] not in ("", "B", "P", "S", "C", "E", "W"):
            raise CommandError("malformed", f"ROR command source {f[4][:5]!r}")
        return _check(Order(rudder=_number(f[0], "ROR rudder order", _NMEA_NUMBER), source="ROR"), lim)
    if fmt == "PRC":
        if len(f) < 4 or len(f) > 8:
            raise CommandError("malformed", f"PRC has {len(f)} fields (4 to 8)")
        if f[3] != "R":
            raise CommandError("refused", f"PRC RPM mode {f[3]!r} is not R (revolutions/min)")
        return _check(Order(rpm=_number(f[2], "PRC RPM demand", _NMEA_NUMBER), source="PRC"), lim)
    raise CommandError("refused", f"NMEA sentence {fmt} is not an order (ROR, PRC)")


def parse_datagram(data: bytes, lim: Limits = Limits()) -> list:
    """Orders and CommandErrors, one per non-empty, non-comment line of a datagram.

    Lines are split on LF only (str.splitlines() would also split on VT, FF, FS, GS, RS, ...);
    the cost is bounded by MAX_DATAGRAM bytes and MAX_LINES lines, whatever the datagram holds.
    """
    if len(data) > MAX_DATAGRAM:
        return [CommandError("malformed", f"datagram longer than {MAX_DATAGRAM} bytes")]
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        return [CommandError("malformed", "datagram is not ASCII text")]
    lines = text.split("\n")
    if lines[-1] == "":
        lines.pop()
    if len(lines) > MAX_LINES:
        return [CommandError("malformed", f"datagram of more than {MAX_LINES} lines")]
    out = []
    for line in lines:
        if line.endswith("\r"):
            line = line[:-1]
        bad = _control(line)
        if bad:
            out.append(bad)
            continue
        line = line.strip(" \t")
        if not line or line.startswith("#"):
            continue
        try:
            out.append(parse_nmea(line, lim) if line.startswith("$") else parse_text(line, lim))
        except CommandError as e:
            out.append(e)
    return out


@dataclass
class Channel:
    """One held order (rudder or rpm): its value, when it was last renewed, its safe default."""

    safe: float
    value: float
    renewed: Optional[float] = None  # wall time [s] of the last good order; None = none yet
    timed_out: bool = False


@dataclass
class CommandState:
    """The orders in force: last good rudder/rpm order held until `timeout` s (wall) without renewal.

    `timeout` <= 0 holds forever. `max_age` [s] bounds the age of a time-stamped order.
    Angles in degrees. `autopilot` True refuses rudder orders (the autopilot owns the rudder).
    """

    rudder: Channel
    rpm: Channel
    course: Optional[float] = None
    timeout: float = 2.0
    max_age: float = 1.0
    autopilot: bool = False
    _seq: OrderedDict = field(default_factory=OrderedDict)
    max_senders: int = 64  # seq memory is bounded: a flood from many ports cannot grow it

    def offer(self, order: Order, sender, wall: float, unix: float) -> None:
        """Apply a parsed order from `sender` received at monotonic `wall` / UTC `unix` [s].

        Raises CommandError (stale, refused) and then changes nothing.
        """
        if order.ts is not None:
            age = unix - order.ts
            if age > self.max_age:
                raise CommandError("stale", f"order time stamp {age:.3f} s old (> {self.max_age:g} s)")
            if age < -self.max_age:
                raise CommandError("range", f"order time stamp {-age:.3f} s in the future (clocks disagree)")
        if order.seq is not None:
            last = self._seq.get(sender)
            if last is not None and order.seq <= last:
                raise CommandError("stale", f"seq {order.seq} not after {last} from {_fmt(sender)}")
        if order.rudder is not None and self.autopilot:
            raise CommandError("refused", "rudder order refused: the internal autopilot is engaged")
        if order.course is not None and not self.autopilot:
            raise CommandError("refused", "course order refused: no internal autopilot (--autopilot)")
        if order.seq is not None:
            self._seq[sender] = order.seq
            self._seq.move_to_end(sender)
            while len(self._seq) > self.max_senders:
                self._seq.popitem(last=False)
        for name in ("rudder", "rpm"):
            v = getattr(order, name)
            if v is not None:
                ch = getattr(self, name)
                ch.value, ch.renewed, ch.timed_out = v, wall, False
        if order.course is not None:
            self.course = order.course

    def expire(self, wall: float) -> list:
        """Fall back to the safe default of each order not renewed for `timeout` s; messages of new timeouts."""
        msgs = []
        if self.timeout <= 0:
            return msgs
        for name in ("rudder", "rpm"):
            ch = getattr(self, name)
            if ch.renewed is not None and not ch.timed_out and wall - ch.renewed > self.timeout:
                ch.timed_out, ch.value = True, ch.safe
                msgs.append(f"{name} order not renewed for {self.timeout:g} s: safe default {ch.safe:g}")
        return msgs


def _fmt(sender) -> str:
    return f"{sender[0]}:{sender[1]}" if isinstance(sender, tuple) and len(sender) >= 2 else str(sender)
