"""AIS out: the bench's ships as class A transponders, encoded with pyais (ITU-R M.1371-5).

* **Type 1** position report: MMSI, navigation status 0 (under way using engine), rate of turn in
  AIS's encoding (ROT_AIS = 4.733 sqrt(ROT deg/min), signed, + = to starboard, |.| <= 126), SOG
  0.1 kn, position 1/10000 min, COG 0.1 deg, true heading 1 deg, time stamp = the UTC second of the
  report, manoeuvre indicator 0 (not available), position accuracy 0 (> 10 m: an ordinary GNSS fix).
* **Type 5** static and voyage data: MMSI, AIS version 2 (M.1371-5), IMO 0, call sign, name, ship
  type (default 70, cargo), dimensions A/B/C/D to the reference point (default the SR-108's about G:
  88, 87, 13, 13 m), EPFD 1 (GPS), ETA not available, draught 0.1 m (default 8.5 m), destination,
  DTE 0 (ready). 424 bits: two sentences (fragments). The type, dimensions and draught are the
  bench's --ship-type, --ais-dimensions, --draught (scenario keys ship_type, dimensions,
  draught), within what the fields can say: A, B 0-511 m, C, D 0-63 m, draught 0-25.5 m, type 0-99.

Reporting interval (M.1371-5 Annex 1, Table 1, class A; the bench's ships are never at anchor):
0-14 kn 10 s (3 1/3 s when changing course), 14-23 kn 6 s (2 s changing course), > 23 kn 2 s;
"changing course" here is a heading rate above 5 deg / 30 s (the same 10 deg/min that AIS's ROT
field marks with +-127 when no rate-of-turn indicator is fitted). Type 5 every 6 min. Both at the
start; the interval is taken in simulated time, each report at the first step no earlier than half
a step before it is due (3 1/3 s at a 0.1 s step: 3.3 s). A ship's later reports are staggered by
its place in the fleet (a fraction of the interval, as real stations pick different slots), so
that N ships do not all report, and load the loop, in the same step.

Sentences: ``!AIVDO`` (own ship) or ``!AIVDM`` (other ships), one fragment per datagram (type 5 is
two, sent back to back with one sequential message identifier 0-9): what every listener takes,
gpsd, Signal K and OpenCPN reassemble fragments across datagrams. The radio channel alternates A, B.

pyais truncates (``int()``) what its converters scale (speed x 10, course x 10), so values are
rounded here to the field's resolution and handed over a quarter of a unit above it.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Optional

#: ITU-R M.1371 6-bit text: upper-case letters, digits, space and this punctuation ("@" pads a field)
SIXBIT_TEXT = re.compile(r"[A-Z0-9 !\"#$%&'()*+,\-./:;<=>?\[\\\]^_]*")
NAME_LEN, CALL_SIGN_LEN, DESTINATION_LEN = 20, 7, 20
MMSI_RANGE = (201000000, 775999999)  # a ship station: MID (201-775) and six digits
#: the SR-108 (L 175 m, B 25.4 m) about its reference point, the position the bench reports: the
#: centre of gravity G, amidships on the centre line (x_G = 0): A + B = 175 m, C + D ~ B, whole metres
TO_BOW, TO_STERN, TO_PORT, TO_STARBOARD = 88, 87, 13, 13
DRAUGHT = 8.5  # m
SHIP_TYPE = 70  # cargo, all ships of this type
#: what type 5's fields can say: A, B 9 bits, C, D 6 bits [m]; draught 0.1 m in 8 bits (0 = not
#: available); ship type 0-99 (0 = not available; 100-255 are reserved)
DIMENSION_MAX = (511, 511, 63, 63)
DRAUGHT_MAX = 25.5
SHIP_TYPE_MAX = 99
STATIC_INTERVAL = 360.0  # s, type 5
TURNING = 10.0  # deg/min: "changing course" above 5 deg / 30 s
KNOT = 1852.0 / 3600.0


def text_why_not(value, limit: int) -> Optional[str]:
    """None if `value` can be an AIS text field of at most `limit` characters, else why not."""
    if not isinstance(value, str):
        return "is not a string"
    if not value.strip():
        return "is empty"
    if len(value) > limit:
        return f"is {len(value)} characters (at most {limit})"
    if not SIXBIT_TEXT.fullmatch(value):
        bad = next(ch for ch in value if not SIXBIT_TEXT.fullmatch(ch))
        return (f"has {bad!r}, not in the AIS 6-bit alphabet (upper-case letters, digits, space and "
                "!\"#$%&'()*+,-./:;<=>?[\\]^_)")
    return None


def mmsi_why_not(value) -> Optional[str]:
    if isinstance(value, bool) or not isinstance(value, int):
        return "is not an integer"
    if not MMSI_RANGE[0] <= value <= MMSI_RANGE[1]:
        return f"is not a ship station's MMSI (9 digits, MID 201-775: {MMSI_RANGE[0]} to {MMSI_RANGE[1]})"
    return None


def dimensions_why_not(value) -> Optional[str]:
    """None if `value` is (A, B, C, D): whole metres from the reference point to bow, stern, port, starboard."""
    if not isinstance(value, (tuple, list)) or len(value) != 4:
        return "is not four distances A,B,C,D [m] (to bow, stern, port, starboard)"
    for name, v, hi in zip("ABCD", value, DIMENSION_MAX):
        if isinstance(v, bool) or not isinstance(v, int):
            return f"has {name} = {v!r}, not a whole number of metres"
        if not 0 <= v <= hi:
            return f"has {name} = {v} m, outside [0, {hi}] m (what AIS type 5 can say)"
    return None


def draught_why_not(value) -> Optional[str]:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return "is not a finite number"
    if not 0.0 <= value <= DRAUGHT_MAX:
        return f"is outside [0, {DRAUGHT_MAX:g}] m (what AIS type 5 can say; 0: not available)"
    return None


def ship_type_why_not(value) -> Optional[str]:
    if isinstance(value, bool) or not isinstance(value, int):
        return "is not an integer"
    if not 0 <= value <= SHIP_TYPE_MAX:
        return f"is outside [0, {SHIP_TYPE_MAX}] (the AIS ship and cargo types; 0: not available, 70: cargo)"
    return None


def _cli(parse, why_not, what: str):
    """An argparse type: `parse` the text (`what` it must be), then `why_not`; the error names the value."""
    import argparse

    def convert(text: str):
        try:
            v = parse(text)
        except ValueError:
            v = None
        why = why_not(v) if v is not None else None
        if v is None or why:
            raise argparse.ArgumentTypeError(f"{text!r} {why or 'is not ' + what}")
        return v
    return convert


def _ints(text: str) -> tuple:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 4 or not all(re.fullmatch(r"[0-9]{1,6}", p) for p in parts):
        raise ValueError(text)
    return tuple(int(p) for p in parts)


#: argparse types of --ais-dimensions A,B,C,D, --draught M, --ship-type N
cli_dimensions = _cli(_ints, dimensions_why_not, "A,B,C,D: four whole metres (to bow, stern, port, starboard)")
cli_draught = _cli(float, draught_why_not, "a number [m]")
cli_ship_type = _cli(lambda t: int(t) if re.fullmatch(r"[0-9]{1,3}", t.strip()) else None, ship_type_why_not,
                     "an integer")


@dataclass(frozen=True)
class Static:
    """What a ship's type 5 message says about it."""

    mmsi: int
    name: str
    call_sign: str
    destination: str = ""
    ship_type: int = SHIP_TYPE
    dimensions: tuple = (TO_BOW, TO_STERN, TO_PORT, TO_STARBOARD)
    draught: float = DRAUGHT


def report_interval(sog_kn: float, rot_deg_min: float) -> float:
    """Class A position report interval [s] for the speed and turning (M.1371-5 Table 1, under way)."""
    turning = abs(rot_deg_min) > TURNING
    if sog_kn > 23.0:
        return 2.0
    if sog_kn > 14.0:
        return 2.0 if turning else 6.0
    return 10.0 / 3.0 if turning else 10.0


def rot_field(rot_deg_min: float) -> float:
    """The rate of turn as pyais's `turn` takes it [deg/min], limited to what ROT_AIS +-126 can say
    (708 deg/min) and kept off +-127, +-128, which pyais passes through as the special raw values."""
    r = max(-708.0, min(708.0, rot_deg_min))
    if abs(r) in (127.0, 128.0):
        r = math.copysign(abs(r) + 1e-6, r)
    return r


def _above(value: float, scale: float) -> float:
    """`value` rounded to 1/scale, a quarter unit above it: pyais's int(value * scale) then gives the rounding."""
    return (round(value * scale) + 0.25) / scale


def position_payload(mmsi: int, lat: float, lon: float, sog_kn: float, cog_deg: float, heading_deg: float,
                     rot_deg_min: float, second: int):
    """The armoured payload and fill bits of a type 1 report (degrees, knots, deg/min)."""
    from pyais.messages import MessageType1
    units = round(cog_deg * 10.0) % 3600
    msg = MessageType1.create(
        mmsi=mmsi, status=0, turn=rot_field(rot_deg_min), speed=_above(min(max(sog_kn, 0.0), 102.2), 10.0),
        accuracy=0, lon=lon, lat=lat, course=(units + 0.25) / 10.0, heading=round(heading_deg) % 360,
        second=second % 60, maneuver=0, raim=0, radio=0)
    return msg.encode()


def static_payload(s: Static):
    from pyais.messages import MessageType5
    a, b, c, d = s.dimensions
    msg = MessageType5.create(
        mmsi=s.mmsi, ais_version=2, imo=0, callsign=s.call_sign, shipname=s.name, ship_type=s.ship_type,
        to_bow=a, to_stern=b, to_port=c, to_starboard=d, epfd=1, month=0, day=0, hour=24, minute=60,
        draught=_above(s.draught, 10.0), destination=s.destination, dte=0)
    return msg.encode()


def sentences(payload, own: bool, channel: str = "A", seq_id: Optional[int] = None) -> list:
    """The ``!AIVDO`` (own ship) or ``!AIVDM`` sentences of an encoded payload, each ending CR LF."""
    from pyais.encode import ais_to_nmea_0183
    armoured, fill = payload
    return [line + "\r\n" for line in
            ais_to_nmea_0183(armoured, "AI", "VDO" if own else "VDM", channel, fill, seq_id=seq_id)]


class Station:
    """One ship's transponder: when its reports are due, and their sentences (own and other form).

    `phase` in [0, 1) staggers its reports after the first (its place in the fleet)."""

    def __init__(self, static: Static, phase: float = 0.0, stagger_start: bool = False):
        self.static = static
        self.phase = phase
        #: the first reports at `phase` of the first interval (its slot), not all at t = 0; then every interval
        self.stagger_start = stagger_start
        self.last_position: Optional[float] = None
        self.next_static: Optional[float] = None
        self.reports = 0
        self._seq = 0

    def _channel(self) -> str:
        self.reports += 1
        return "AB"[self.reports % 2]

    def due(self, t: float, step: float, sog_kn: float, rot_deg_min: float) -> tuple[bool, bool]:
        """(position report due, static report due) at simulated time `t` [s]."""
        interval = report_interval(sog_kn, rot_deg_min)
        if self.stagger_start:
            first = self.phase * interval - step / 2.0  # the static report with the first position report
            pos = t >= first if self.last_position is None else t - self.last_position >= interval - step / 2.0
            return pos, t >= first if self.next_static is None else t >= self.next_static - step / 2.0
        if self.last_position is None:
            return True, True
        pos = t - self.last_position >= interval - step / 2.0
        return pos, t >= self.next_static - step / 2.0

    def position(self, t: float, lat: float, lon: float, sog_kn: float, cog_deg: float, heading_deg: float,
                 rot_deg_min: float, utc: float) -> tuple[list, list]:
        """Type 1 at `t`: (the own-ship sentences, the other-ship sentences)."""
        first = self.last_position is None
        # after the first report (t = 0 for all), each ship's schedule is shifted by its phase
        shift = first and not self.stagger_start  # staggered: the first report was already in its slot
        self.last_position = t - (self.phase * report_interval(sog_kn, rot_deg_min) if shift else 0.0)
        payload = position_payload(self.static.mmsi, lat, lon, sog_kn, cog_deg, heading_deg, rot_deg_min,
                                   int(math.floor(utc)))
        ch = self._channel()
        return sentences(payload, True, ch), sentences(payload, False, ch)

    def static_report(self, t: float) -> tuple[list, list]:
        """Type 5 at `t` (two fragments): (own, other) sentences."""
        first = self.next_static is None
        shift = first and self.phase and not self.stagger_start
        self.next_static = t + STATIC_INTERVAL * ((1.0 - self.phase) if shift else 1.0)
        payload = static_payload(self.static)
        seq, self._seq = self._seq, (self._seq + 1) % 10
        ch = self._channel()
        return sentences(payload, True, ch, seq), sentences(payload, False, ch, seq)


def warm_up() -> None:
    """Import pyais and encode one report of each type, before a run's clock starts: the first encoding
    imports pyais's modules (0.1-0.4 s), which inside the paced loop made the first steps late."""
    static = Static(265999001, "WARM UP", "WARMUP")
    sentences(position_payload(static.mmsi, 57.5, 11.5, 10.0, 45.0, 45.0, 0.0, 0), True)
    sentences(static_payload(static), False, seq_id=0)
