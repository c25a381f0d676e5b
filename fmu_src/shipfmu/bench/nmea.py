"""NMEA 0183 sentences: pure formatting and parsing functions (no I/O, no clock).

Sentence layout (NMEA 0183 / IEC 61162-1): ``$`` + talker ID (2 letters) + formatter (3 letters),
comma-separated fields, ``*`` + checksum (two upper-case hex digits of the XOR of every character
between ``$`` and ``*``), ``<CR><LF>``; at most 82 characters including ``$`` and ``<CR><LF>``.

Outputs, with their resolution (the least significant digit written):

======  ======================================================================  ===================
GGA     ``$GPGGA,hhmmss.ss,ddmm.mmmmm,N,dddmm.mmmmm,E,q,08,1.0,0.0,M,0.0,M,,``  position 1e-5 min
RMC     ``$GPRMC,hhmmss.ss,A,lat,N,lon,E,sog_kn,cog,ddmmyy,,,mode``              SOG 0.01 kn, 0.1°
VTG     ``$GPVTG,cog,T,,M,sog_kn,N,sog_kmh,K,mode``                              0.1°, 0.01 kn/km/h
VHW     ``$VWVHW,hdg,T,,M,stw_kn,N,stw_kmh,K`` (heading true, speed through water) 0.1°, 0.01 kn/km/h
VBW     ``$VDVBW,u_kn,v_kn,A,ug_kn,vg_kn,A`` (water / ground, body axes)           0.01 kn
MWV     ``$WIMWV,angle,R,speed_kn,N,A`` (relative = apparent wind)               0.1°, 0.1 kn
MWVT    ``$WIMWV,angle,T,speed_kn,N,A`` (true wind, relative to the water)       0.1°, 0.1 kn
HDT     ``$HEHDT,hdg,T``                                                         0.1°
THS     ``$HETHS,hdg,mode``                                                      0.01°
ROT     ``$HEROT,rot,A`` (deg/min, "-" = bow to port)                             0.1 °/min
RSA     ``$IIRSA,rudder,A,,V`` (starboard/single rudder, "-" = turn to port)     0.1°
XDR     ``$YXXDR,A,roll,D,ROLL`` (angular displacement, degrees, + = stbd down)  0.1°
ZDA     ``$GPZDA,hhmmss.ss,dd,mm,yyyy,00,00`` (UTC time and date, local zone 00)  0.01 s
RPM     ``$ERRPM,S,1,rpm,,A`` (shaft 1, the FMU's `shaft_rpm`; pitch empty)       0.1 rpm
PASHR   ``$PASHR,hhmmss.ss,hdg,T,±roll,±pitch,±heave,0.010,0.010,0.010,1,1``     0.01°, 0.01 m
TNT     ``$PTNTHTM,hdg,N,pitch,N,roll,N,,`` (True North compass: what gpsd's ATT reads) 0.1°
HTD     ``$AGHTD,V,rud,L/R,mode,N,lim,ohl,,,hts,otl,trk,T,A/V,A/V,A/V,hdg``        0.1°, 0.001 nmi
======  ======================================================================  ===================

PASHR is the motion sensors' attitude sentence (the layout of OxTS, NovAtel SPAN, Trimble, Applanix:
time, true heading, T, roll, pitch, heave [m], the roll/pitch/heading accuracies [deg] (the bench's:
0.010, its resolution), GNSS quality 1 and IMU status 1): roll + = starboard side down, pitch + = bow up,
heave + = up, the FMU's `phi`, `pitch`, `heave` as they are (the manuals read give no sign for heave).
TNT is True North Technologies' heading/pitch/roll sentence (status N, normal; dip and magnetometer
fields empty), the one attitude sentence gpsd 3.22 reports (its ATT: heading, pitch, roll); sent with
the true heading and the FMU's signs.

HTD (heading/track control data, IEC 61162-1) is the autopilot's state (`autopilot.Steering.state`):
override V (not in use), commanded rudder angle and direction (manual modes), selected steering
mode (M, R, S, H, T), turn mode N, rudder limit in force, the HTC's off-heading limit, radius and
rate of turn empty, heading to steer (the PID's set heading), the HTC's off-track limit [nmi],
the track (track mode), heading reference T, rudder status (V = at its limit), off-heading status
(V = the heading error beyond the off-heading limit; empty without one), off-track status (V =
|XTE| beyond the off-track limit; empty without one), the vessel's heading.

Position comes from the FMU's x (North) and y (East) about an origin latitude/longitude, mapped
as a local flat earth: latitude = lat0 + x / M, longitude = lon0 + y / (N cos lat0), with the
WGS-84 meridian and prime-vertical radii of curvature M, N at the origin latitude. Distances are
true at the origin; East distances away from the origin's parallel carry a scale error of about
tan(lat0) x / M (1e-3 at 5 km North of 57.5 deg N), which grows without bound towards the poles.
A position past a pole (|latitude| > 90 deg), a non-finite value or a sentence longer than 82
characters raises NMEAError: no invalid sentence is ever formatted.

Over the ground and through the water, as NMEA 0183 means them: RMC and VTG carry speed and
course over the ground (the FMU outputs `sog`, `cog`: with a current they differ from the
water-referenced u, v, U, psi); VHW the heading (true) and the speed of the vessel relative to
the water, the magnitude U = sqrt(u^2 + v^2) (a log's longitudinal speed u and the transverse v
are VBW's water fields, the body-axis components of SOG its ground fields). MWV carries the wind
angle clockwise from the bow, 0 to 359.9 deg, and speed: reference R the relative (apparent)
wind the ship feels (FMU outputs `wind_speed_rel`, `wind_angle_rel`), reference T the true wind
as NMEA computes it, "as though the vessel were stationary" in the water: the apparent wind
plus the ship's velocity through the water (in a current this is not the wind over the ground
that the FMU's `wind_speed`, `wind_direction` inputs give).
"""
from __future__ import annotations

import datetime as _dt
import math
import re
from functools import reduce as _reduce
from operator import xor as _xor
from typing import Sequence

#: WGS-84 semi-major axis [m] and first eccentricity squared [-]
WGS84_A = 6378137.0
WGS84_E2 = (1.0 / 298.257223563) * (2.0 - 1.0 / 298.257223563)
KNOT = 1852.0 / 3600.0  # m/s per knot
MAX_LEN = 82  # characters of a sentence, "$" to "<LF>" inclusive

_ADDRESS = re.compile(r"[A-Z]{2}[A-Z]{3}")
_PRINTABLE = re.compile(r"[\x20-\x7e]*")


class NMEAError(ValueError):
    """A sentence that is not well-formed NMEA 0183 (the message says why)."""


_HEX = [f"{c:02X}" for c in range(256)]
#: whole UTC second -> (hhmmss, ddmmyy), a few dozen of the latest
_UTC_SECOND: dict = {}


def checksum(body: str) -> str:
    """Checksum of `body` (the characters between ``$`` and ``*``): two upper-case hex digits."""
    try:
        return _HEX[_reduce(_xor, body.encode("latin-1"), 0)]
    except UnicodeEncodeError:  # not NMEA text (parse refuses it first); the XOR of its code points
        c = 0
        for ch in body:
            c ^= ord(ch)
        return f"{c:02X}"


def sentence(talker: str, formatter: str, fields: Sequence[str]) -> str:
    """A complete sentence ``$TTFFF,f1,...*hh<CR><LF>``; raises NMEAError if it would exceed 82 chars."""
    body = f"{talker}{formatter}," + ",".join(fields)
    s = f"${body}*{checksum(body)}\r\n"
    if len(s) > MAX_LEN:
        raise NMEAError(f"{talker}{formatter} sentence is {len(s)} characters (> {MAX_LEN})")
    return s


def parse(line: str) -> tuple[str, str, list[str]]:
    """Split a received sentence into (talker, formatter, fields), checking its checksum.

    The checksum is required (an order without one is refused: a corrupted rudder order must
    not move the rudder). Raises NMEAError with the reason.
    """
    line = line.rstrip("\r\n")
    if not line.startswith("$"):
        raise NMEAError("does not start with '$'")
    if len(line) + 2 > MAX_LEN:
        raise NMEAError(f"longer than {MAX_LEN} characters")
    if not _PRINTABLE.fullmatch(line):
        raise NMEAError("non-printable or non-ASCII character")
    star = line.rfind("*")
    if star < 0:
        raise NMEAError("no checksum")
    body, given = line[1:star], line[star + 1:]
    if not re.fullmatch(r"[0-9A-Fa-f]{2}", given):
        raise NMEAError(f"malformed checksum {given!r}")
    want = checksum(body)
    if given.upper() != want:
        raise NMEAError(f"checksum {given.upper()} does not match {want}")
    if "$" in body or "*" in body or "!" in body:
        raise NMEAError("reserved character inside the sentence")
    parts = body.split(",")
    if not _ADDRESS.fullmatch(parts[0]):
        raise NMEAError(f"bad address field {parts[0]!r}")
    return parts[0][:2], parts[0][2:], parts[1:]


# ---------------------------------------------------------------------------------------------
# field formats


def _finite(value: float, what: str) -> float:
    if not math.isfinite(value):
        raise NMEAError(f"{what} {value!r} is not finite")
    return value


def fixed(value: float, decimals: int) -> str:
    """`value` with `decimals` decimals, never "-0.0" (a rounded zero carries no sign)."""
    s = f"{_finite(value, 'value'):.{decimals}f}"
    if s.startswith("-") and float(s) == 0.0:
        s = s[1:]
    return s


def angle360(deg: float, decimals: int) -> str:
    """An angle in [0, 360) with `decimals` decimals: wrapped after rounding, so never "360.0"."""
    scale = 10 ** decimals
    units = round(_finite(deg, "angle") * scale) % (360 * scale)
    return f"{units / scale:.{decimals}f}"


def latlon_field(deg: float, is_lat: bool, decimals: int = 5) -> tuple[str, str]:
    """(``ddmm.mmmmm`` or ``dddmm.mmmmm``, hemisphere) of a signed latitude/longitude [deg].

    Rounded in integer units of the last minute digit so that 59.999996' carries into the
    degrees instead of printing "60.00000". Raises NMEAError beyond +-90 (latitude) or +-180 deg.
    """
    limit = 90.0 if is_lat else 180.0
    if not abs(_finite(deg, "latitude" if is_lat else "longitude")) <= limit:
        raise NMEAError(f"{'latitude' if is_lat else 'longitude'} {deg!r} deg outside +-{limit:g}")
    scale = 10 ** decimals
    units = round(abs(deg) * 60.0 * scale)
    d, rem = divmod(units, 60 * scale)
    mins, frac = divmod(rem, scale)
    width = 2 if is_lat else 3
    hemi = ("N" if deg >= 0 else "S") if is_lat else ("E" if deg >= 0 else "W")
    if units == 0:
        hemi = "N" if is_lat else "E"
    return f"{d:0{width}d}{mins:02d}.{frac:0{decimals}d}", hemi


def utc_fields(utc: float) -> tuple[str, str]:
    """(``hhmmss.ss``, ``ddmmyy``) of a UTC time [s since 1970-01-01], to the centisecond.

    Raises NMEAError for a time outside the years 1 to 9999."""
    cs = round(_finite(utc, "UTC time") * 100.0)
    second = cs // 100
    fields = _UTC_SECOND.get(second)
    if fields is None:  # a fleet's ships share their seconds: the calendar is worked out once for each
        try:
            t = _dt.datetime(1970, 1, 1, tzinfo=_dt.timezone.utc) + _dt.timedelta(seconds=second)
        except OverflowError:
            raise NMEAError(f"UTC time {utc!r} s outside the years 1 to 9999") from None
        if len(_UTC_SECOND) >= 64:
            _UTC_SECOND.clear()
        fields = _UTC_SECOND[second] = (f"{t:%H%M%S}", f"{t:%d%m%y}")
    return f"{fields[0]}.{cs % 100:02d}", fields[1]


# ---------------------------------------------------------------------------------------------
# geometry and derived quantities


def radii(lat0_deg: float) -> tuple[float, float]:
    """WGS-84 meridian radius M and prime-vertical radius N [m] at latitude `lat0_deg`."""
    s2 = math.sin(math.radians(lat0_deg)) ** 2
    w = math.sqrt(1.0 - WGS84_E2 * s2)
    return WGS84_A * (1.0 - WGS84_E2) / w ** 3, WGS84_A / w


def xy_to_latlon(x: float, y: float, lat0: float, lon0: float) -> tuple[float, float]:
    """Latitude, longitude [deg] of the point x North, y East [m] of the origin (lat0, lon0) [deg].

    Longitude is wrapped to [-180, 180). A point past a pole has no latitude: NMEAError.
    """
    m, n = radii(lat0)
    lat = lat0 + math.degrees(_finite(x, "x") / m)
    if not -90.0 <= lat <= 90.0:
        raise NMEAError(f"x = {x:.1f} m North of the origin latitude {lat0:g} deg is past the "
                        f"{'North' if lat > 0 else 'South'} pole (latitude {lat:.6f} deg)")
    _finite(y, "y")
    lon = lon0 + math.degrees(y / (n * math.cos(math.radians(lat0))))
    lon = (lon + 180.0) % 360.0 - 180.0
    return lat, lon


def position(o: dict, lat0: float, lon0: float):
    """(latitude, longitude) [deg] of FMU outputs `o` about the origin, None past a pole (the next
    position sentence stops the run there) or where x, y are not finite."""
    try:
        return xy_to_latlon(o["x"], o["y"], lat0, lon0)
    except NMEAError:
        return None


def latlon_to_xy(lat: float, lon: float, lat0: float, lon0: float) -> tuple[float, float]:
    """Inverse of xy_to_latlon: x North, y East [m] of (lat, lon) about (lat0, lon0) [deg]."""
    m, n = radii(lat0)
    dlon = (lon - lon0 + 180.0) % 360.0 - 180.0
    return math.radians(lat - lat0) * m, math.radians(dlon) * n * math.cos(math.radians(lat0))


def ground_velocity(o: dict) -> tuple[float, float]:
    """Speed [m/s] and course [rad, from North, clockwise] over ground from FMU outputs.

    The FMU's own kinematics: x' = u cos psi - v cos phi sin psi, y' = u sin psi + v cos phi cos psi.
    """
    cpsi, spsi, cphi = math.cos(o["psi"]), math.sin(o["psi"]), math.cos(o["phi"])
    xd = o["u"] * cpsi - o["v"] * cphi * spsi
    yd = o["u"] * spsi + o["v"] * cphi * cpsi
    return math.hypot(xd, yd), math.atan2(yd, xd)


def over_ground(o: dict) -> tuple[float, float]:
    """Speed [m/s] and course [rad] over ground: the FMU's `sog`, `cog` outputs, or from u, v, psi, phi
    for outputs without them (an FMU without the environment inputs, where both are the same)."""
    if "sog" in o and "cog" in o:
        return o["sog"], o["cog"]
    return ground_velocity(o)


def water_speed(o: dict) -> float:
    """Speed through the water U [m/s] (the FMU's `U`, or sqrt(u^2 + v^2))."""
    return o["U"] if "U" in o else math.hypot(o["u"], o["v"])


def true_wind_water(o: dict) -> tuple[float, float]:
    """True wind as NMEA MWV 'T' means it: speed [m/s] and the angle it comes from [rad, clockwise
    from the bow] of the apparent wind plus the ship's velocity through the water (heading axes,
    horizontal: the sway v lies along the heeled y axis)."""
    vr, g = o["wind_speed_rel"], o["wind_angle_rel"]
    # the air's velocity relative to the ship (it comes from g), plus the ship's through the water
    wx, wy = -vr * math.cos(g) + o["u"], -vr * math.sin(g) + o["v"] * math.cos(o.get("phi", 0.0))
    speed = math.hypot(wx, wy)
    return speed, (math.atan2(-wy, -wx) if speed > 0.0 else 0.0)


def heading_rate(o: dict) -> float:
    """Rate of change of heading psi' = r cos phi [rad/s] (what a ROT sentence reports)."""
    return o["r"] * math.cos(o["phi"])


# ---------------------------------------------------------------------------------------------
# sentences (angles in degrees, speeds in knots, times in UTC seconds)


def gga(utc: float, lat: float, lon: float, quality: int = 1, talker: str = "GP") -> str:
    """GGA fix data. quality 1 = GPS fix (8 = simulator mode, which many listeners treat as no fix)."""
    hms, _ = utc_fields(utc)
    la, ns = latlon_field(lat, True)
    lo, ew = latlon_field(lon, False)
    return sentence(talker, "GGA", [hms, la, ns, lo, ew, str(quality), "08", "1.0",
                                    "0.0", "M", "0.0", "M", "", ""])


def rmc(utc: float, lat: float, lon: float, sog_kn: float, cog_deg: float, mode: str = "A",
        talker: str = "GP") -> str:
    """RMC recommended minimum data (NMEA 2.3 layout, with the mode indicator, no magnetic variation)."""
    hms, dmy = utc_fields(utc)
    la, ns = latlon_field(lat, True)
    lo, ew = latlon_field(lon, False)
    return sentence(talker, "RMC", [hms, "A", la, ns, lo, ew, fixed(sog_kn, 2), angle360(cog_deg, 1),
                                    dmy, "", "", mode])


def vtg(cog_deg: float, sog_kn: float, mode: str = "A", talker: str = "GP") -> str:
    """VTG course (true; magnetic left empty) and speed over ground in knots and km/h."""
    return sentence(talker, "VTG", [angle360(cog_deg, 1), "T", "", "M", fixed(sog_kn, 2), "N",
                                    fixed(sog_kn * KNOT * 3.6, 2), "K", mode])


def vhw(heading_deg: float, stw_kn: float, talker: str = "VW") -> str:
    """VHW water speed and heading: heading true (magnetic left empty), speed through the water in knots and km/h."""
    return sentence(talker, "VHW", [angle360(heading_deg, 1), "T", "", "M", fixed(stw_kn, 2), "N",
                                    fixed(stw_kn * KNOT * 3.6, 2), "K"])


def vbw(u_kn: float, v_kn: float, ug_kn: float, vg_kn: float, talker: str = "VD") -> str:
    """VBW dual ground/water speed [kn]: longitudinal (- = astern) and transverse (- = port) speed
    through the water, then over the ground, each pair with status A."""
    return sentence(talker, "VBW", [fixed(u_kn, 2), fixed(v_kn, 2), "A", fixed(ug_kn, 2), fixed(vg_kn, 2), "A"])


def mwv(angle_deg: float, speed_kn: float, reference: str = "R", talker: str = "WI") -> str:
    """MWV wind speed and angle: angle clockwise from the bow [0, 360), reference R (relative,
    apparent) or T (true, theoretical), speed in knots, status A."""
    if reference not in ("R", "T"):
        raise ValueError(f"MWV reference must be 'R' or 'T', not {reference!r}")
    return sentence(talker, "MWV", [angle360(angle_deg, 1), reference, fixed(speed_kn, 1), "N", "A"])


def hdt(heading_deg: float, talker: str = "HE") -> str:
    """HDT true heading (deprecated by IEC 61162-1 in favour of THS, still the one most listeners read)."""
    return sentence(talker, "HDT", [angle360(heading_deg, 1), "T"])


def ths(heading_deg: float, mode: str = "A", talker: str = "HE") -> str:
    """THS true heading and status (mode A autonomous, S simulator)."""
    return sentence(talker, "THS", [angle360(heading_deg, 2), mode])


def rot(rate_deg_min: float, talker: str = "HE") -> str:
    """ROT rate of turn [deg/min], negative = bow turns to port."""
    return sentence(talker, "ROT", [fixed(rate_deg_min, 1), "A"])


def rsa(rudder_deg: float, talker: str = "II") -> str:
    """RSA rudder sensor angle: starboard (single) rudder, negative = turn to port; port rudder absent."""
    return sentence(talker, "RSA", [fixed(rudder_deg, 1), "A", "", "V"])


def xdr_roll(roll_deg: float, talker: str = "YX") -> str:
    """XDR transducer measurement: angular displacement ROLL in degrees, positive = starboard side down."""
    return sentence(talker, "XDR", ["A", fixed(roll_deg, 1), "D", "ROLL"])


def zda(utc: float, talker: str = "GP") -> str:
    """ZDA time and date: UTC hhmmss.ss, day, month, four-digit year, local zone 00 h 00 min."""
    hms, dmy = utc_fields(utc)
    year = _dt.datetime.fromtimestamp(round(utc * 100.0) // 100, _dt.timezone.utc).year
    return sentence(talker, "ZDA", [hms, dmy[0:2], dmy[2:4], f"{year:04d}", "00", "00"])


def rpm(shaft_rpm: float, number: int = 1, talker: str = "ER") -> str:
    """RPM revolutions: source S (shaft), shaft `number`, rpm (- = astern), pitch empty, status A."""
    return sentence(talker, "RPM", ["S", str(number), fixed(shaft_rpm, 1), "", "A"])


def signed(value: float, decimals: int) -> str:
    """`value` with its sign always written (+0.00 for a rounded zero), as PASHR writes roll, pitch, heave."""
    s = fixed(value, decimals)
    return s if s.startswith("-") else "+" + s


def pashr(utc: float, heading_deg: float, roll_deg: float, pitch_deg: float, heave_m: float) -> str:
    """PASHR attitude: UTC, true heading, T, roll (+ = starboard down), pitch (+ = bow up), heave [m] (+ = up),
    accuracies 0.010 deg (the resolution), GNSS quality 1, IMU status 1."""
    hms, _ = utc_fields(utc)
    return sentence("PA", "SHR", [hms, angle360(heading_deg, 2), "T", signed(roll_deg, 2), signed(pitch_deg, 2),
                                  signed(heave_m, 2), "0.010", "0.010", "0.010", "1", "1"])


def tnt(heading_deg: float, pitch_deg: float, roll_deg: float) -> str:
    """PTNTHTM (True North Technologies): heading, N, pitch, N, roll, N, dip and magnetometer field empty."""
    return sentence("PT", "NTHTM", [angle360(heading_deg, 1), "N", fixed(pitch_deg, 1), "N", fixed(roll_deg, 1), "N",
                                    "", ""])


def _opt(value, decimals: int, wrap: bool = False) -> str:
    if value is None:
        return ""
    return angle360(value, decimals) if wrap else fixed(value, decimals)


def htd(state: dict, heading_deg: float, talker: str = "AG") -> str:
    """HTD heading/track control data from `autopilot.Steering.state()` (degrees, metres)."""
    rud = state.get("rudder")
    ohl, otl, xte, hts = (state.get(k) for k in ("off_heading_limit", "off_track_limit", "xte", "heading"))
    off_heading = "" if ohl is None or hts is None else \
        ("V" if abs((heading_deg - hts + 180.0) % 360.0 - 180.0) >= ohl else "A")
    off_track = "" if otl is None or xte is None else ("V" if abs(xte) >= otl else "A")
    status = "V" if state.get("at_limit") else "A"
    return sentence(talker, "HTD", [
        "V", _opt(None if rud is None else abs(rud), 1), "" if not rud else ("R" if rud > 0 else "L"),
        state.get("letter") or "M", "N", _opt(state.get("rudder_limit"), 1), _opt(ohl, 1), "", "",
        _opt(hts, 1, wrap=True), _opt(None if otl is None else otl / 1852.0, 3), _opt(state.get("track"), 1, wrap=True),
        "T", status, off_heading, off_track, angle360(heading_deg, 1)])


#: sentences the bench can send (MWVT: MWV with reference T)
KINDS = ("GGA", "RMC", "VTG", "VHW", "VBW", "MWV", "MWVT", "HDT", "THS", "ROT", "RSA", "XDR", "ZDA", "RPM", "HTD",
         "PASHR", "TNT")
#: the FMU outputs each sentence is made of
_USES = {"GGA": ("x", "y"), "RMC": ("x", "y", "sog", "cog"), "VTG": ("sog", "cog"), "VHW": ("psi", "U"),
         "VBW": ("u", "v", "psi", "sog", "cog"), "MWV": ("wind_speed_rel", "wind_angle_rel"),
         "MWVT": ("wind_speed_rel", "wind_angle_rel", "u", "v", "phi"), "HDT": ("psi",), "THS": ("psi",),
         "ROT": ("r", "phi"), "RSA": ("rudder_angle",), "XDR": ("phi",), "ZDA": (), "RPM": ("shaft_rpm",),
         "HTD": ("psi",), "PASHR": ("psi", "phi", "pitch", "heave"), "TNT": ("psi", "phi", "pitch")}
#: where outputs have no sog, cog (U): what over_ground (water_speed) computes them from
_INSTEAD = {"sog": ("u", "v", "psi", "phi"), "cog": ("u", "v", "psi", "phi"), "U": ("u", "v")}


def uses(kind: str, o=None) -> tuple:
    """The FMU outputs sentence `kind` is made of (for outputs `o`: with the fallbacks it needs)."""
    names: list = []
    for n in _USES[kind]:
        alt = _INSTEAD.get(n) if o is not None and n not in o else None
        names.extend(x for x in (alt or (n,)) if x not in names)
    return tuple(names)


def ship_sentence(kind: str, o: dict, utc: float, lat0: float, lon0: float, simulator: bool = False,
                  steering=None) -> str:
    """Sentence `kind` (one of KINDS) for FMU outputs `o` (SI) at UTC time `utc` [s].

    HTD needs `steering`: the autopilot's state, a dict (autopilot.Steering.state()) or a callable
    returning one (so that a runner hands over the state only when an HTD is due).

    `simulator` flags the data as simulated (GGA quality 8, mode indicator S), which strict
    listeners (and pynmea2's is_valid) treat as no fix; the default reports an autonomous fix.
    Raises NMEAError when the outputs cannot make a valid sentence (non-finite, past a pole).
    """
    if kind not in _USES:
        raise ValueError(f"unknown sentence {kind!r}; known: {', '.join(KINDS)}")
    for name in uses(kind, o):
        _finite(o[name], f"FMU output {name} =")
    mode = "S" if simulator else "A"
    if kind == "GGA":
        return gga(utc, *xy_to_latlon(o["x"], o["y"], lat0, lon0), 8 if simulator else 1)
    if kind in ("RMC", "VTG", "VBW"):
        sog, cog = over_ground(o)
        if kind == "VBW":
            rel = cog - o["psi"]  # the ground velocity in body axes
            return vbw(o["u"] / KNOT, o["v"] / KNOT, sog * math.cos(rel) / KNOT, sog * math.sin(rel) / KNOT)
        sog_kn, cog_deg = sog / KNOT, math.degrees(cog)
        if kind == "VTG":
            return vtg(cog_deg, sog_kn, mode)
        lat, lon = xy_to_latlon(o["x"], o["y"], lat0, lon0)
        return rmc(utc, lat, lon, sog_kn, cog_deg, mode)
    if kind == "VHW":
        return vhw(math.degrees(o["psi"]), water_speed(o) / KNOT)
    if kind == "MWV":
        return mwv(math.degrees(o["wind_angle_rel"]), o["wind_speed_rel"] / KNOT, "R")
    if kind == "MWVT":
        speed, angle = true_wind_water(o)
        return mwv(math.degrees(angle), speed / KNOT, "T")
    if kind == "HDT":
        return hdt(math.degrees(o["psi"]))
    if kind == "THS":
        return ths(math.degrees(o["psi"]), mode)
    if kind == "ROT":
        return rot(math.degrees(heading_rate(o)) * 60.0)
    if kind == "RSA":
        return rsa(math.degrees(o["rudder_angle"]))
    if kind == "XDR":
        return xdr_roll(math.degrees(o["phi"]))
    if kind == "ZDA":
        return zda(utc)
    if kind == "RPM":
        return rpm(o["shaft_rpm"])
    if kind == "PASHR":
        return pashr(utc, math.degrees(o["psi"]), math.degrees(o["phi"]), math.degrees(o["pitch"]), o["heave"])
    if kind == "TNT":
        return tnt(math.degrees(o["psi"]), math.degrees(o["pitch"]), math.degrees(o["phi"]))
    if kind == "HTD":
        if steering is None:
            raise ValueError("HTD needs the autopilot's state (steering=)")
        return htd(steering() if callable(steering) else steering, math.degrees(o["psi"]))
    raise ValueError(f"unknown sentence {kind!r}; known: {', '.join(KINDS)}")


#: outputs that make every sentence as long as it gets (signs, three-digit angles and rates, UTC .ss, the
#: autopilot in track mode with every HTD field): `longest` formats each kind from them
_WIDEST = dict(x=-12345.6, y=-12345.6, psi=math.radians(359.94), phi=math.radians(-29.99), u=-12.34, v=-3.21,
               r=-0.0499, p=-0.1, rudder_angle=math.radians(-34.99), shaft_rpm=-159.9, U=12.5, sog=12.84,
               cog=math.radians(359.94), wind_speed_rel=69.9, wind_angle_rel=math.radians(-179.9),
               pitch=math.radians(-9.99), heave=-12.34)
_WIDEST_STEERING = dict(rudder=-34.9, letter="T", rudder_limit=35.0, off_heading_limit=10.0, heading=359.9,
                        off_track_limit=1852.0 * 9.999, track=359.9, xte=-1852.0, at_limit=True)


def longest(kind: str) -> int:
    """Characters of the longest sentence `kind` the bench sends ($ to LF): what a serial link must carry."""
    return len(ship_sentence(kind, _WIDEST, 4102444799.99, -57.5, -179.9, steering=_WIDEST_STEERING))  # (lat, lon fields are fixed-width)
