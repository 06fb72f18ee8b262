"""NMEA 0183 sentences from a navigation solution: pure functions, no sockets.

Consumers and what they need (shared/protocols/nmea-and-daemon-design.md, section 1):

* **Talker ``IN``** (integrated navigation): the honest NMEA talker for an INS; gpsd
  ignores the talker when dispatching and ArduPilot accepts any two upper-case letters.
* **Profiles** -- how a dead-reckoning (DR, no USBL aiding) solution is flagged:

  ========== ====================== ====================== ==========
  profile    GGA quality            RMC status / mode      VTG mode
  ========== ====================== ====================== ==========
  ardupilot  1 (aided and DR)       A / A                  A
  strict     1 aided, **6 DR**      A / A aided, **A / E** A
  ========== ====================== ====================== ==========

  ArduPilot maps GGA quality 6 to NO_FIX (and ignores RMC A/V), so the ``ardupilot``
  profile never sends 6; DR there shows only as a growing HDOP and GST. gpsd maps q=6
  or mode ``E`` to status DR but treats RMC ``V`` as no fix and discards VTG with mode
  ``E``, so ``strict`` sends ``A`` with ``E`` (against the IEC 61162-1 advice that E
  goes with V) and keeps VTG at ``A``. With no solution at all every profile sends
  q=0, ``V``/``N`` and empty fields.
* **Satellites/HDOP**: GGA carries a fixed satellite count (``SATS``, >= 6 for the
  EKF3 check, >= 4 for a gpsd 3D fix) and an HDOP made from the covariance
  (horizontal RMS / ``HDOP_REF_M``, so ArduPilot's 2.5 gate passes up to 5 m RMS).
* **Frames**: ``$`` + body + ``*hh`` + CR LF, checksum the XOR of the body, at most 82
  bytes; times ``hhmmss.ss`` so the GGA time advances at 10 Hz (gpsd "latch" rule);
  latitude ``ddmm.mmmmmm`` (2 mm), so a fix round-trips to ~1e-8 degree.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import datetime
from typing import Any, Final, Literal

from navd.fusion.solution import NavFlags, NavSolution, SensorTable
from navd.sinks.base import finite, finite_field, get, has_flag

__all__ = [
    "DEFAULT_SENTENCES", "HDOP_REF_M", "MAX_SENTENCE_BYTES", "SATS", "Fix", "NmeaEncoder",
    "checksum", "error_ellipse", "frame", "gga", "gst", "hdt", "rmc", "vtg", "zda",
]

MAX_SENTENCE_BYTES: Final = 82
SATS: Final = 12
HDOP_REF_M: Final = 2.0
KNOTS_PER_M_S: Final = 3600.0 / 1852.0
DEFAULT_SENTENCES: Final = ("GGA", "RMC", "VTG", "HDT", "GST", "ZDA")
Profile = Literal["ardupilot", "strict"]
INVALID_FLAG_NAMES: Final = ("INVALID", "NO_SOLUTION", "NOT_INITIALIZED", "NOT_INITIALISED",
                             "UNINITIALIZED")
_IMU_TIMEOUT: Final = int(NavFlags.IMU_TIMEOUT)
_DEAD_RECKONING: Final = int(NavFlags.DEAD_RECKONING)


@dataclass(frozen=True, slots=True)
class Fix:
    """The part of a solution NMEA can carry (``None`` = not available).

    ``var_n``/``var_e``/``cov_ne`` are the horizontal position covariance (m²),
    ``var_d`` the vertical variance, ``alt_m`` the altitude above MSL (negative
    underwater). ``from_solution`` reads ``NavSolution`` names (``var_n_m2``...).
    """

    lat_deg: float | None
    lon_deg: float | None
    alt_m: float | None = None
    vn_m_s: float | None = None
    ve_m_s: float | None = None
    heading_deg: float | None = None
    var_n: float | None = None
    var_e: float | None = None
    cov_ne: float | None = None
    var_d: float | None = None
    dead_reckoning: bool = False

    @property
    def valid(self) -> bool:
        """True if there is a position to send."""
        return self.lat_deg is not None and self.lon_deg is not None

    @classmethod
    def from_solution(cls, sol: Any, origin_height_m: float = 0.0) -> Fix:
        """Read a ``NavSolution`` (or anything with its attribute names)."""
        if type(sol) is NavSolution and type(sol.sensors) is SensorTable:
            return _fix_of_nav(sol, origin_height_m)
        flags = get(sol, "flags")
        lat, lon = finite(get(sol, "lat_deg")), finite(get(sol, "lon_deg"))
        if any(has_flag(flags, n) for n in INVALID_FLAG_NAMES) or _never_fixed(sol):
            lat = lon = None
        heading = None if has_flag(flags, "IMU_TIMEOUT") else finite(get(sol, "yaw_deg"))
        height = finite(get(sol, "height_m", "alt_m"))
        down = finite(get(sol, "down_m"))
        if height is None and down is not None:
            height = origin_height_m - down
        return cls(lat_deg=lat, lon_deg=lon, alt_m=height,
                   vn_m_s=finite(get(sol, "vn_m_s")), ve_m_s=finite(get(sol, "ve_m_s")),
                   heading_deg=heading,
                   var_n=finite(get(sol, "var_n_m2", "var_n")),
                   var_e=finite(get(sol, "var_e_m2", "var_e")),
                   cov_ne=finite(get(sol, "cov_ne_m2", "cov_ne")),
                   var_d=finite(get(sol, "var_d_m2", "var_d")),
                   dead_reckoning=has_flag(flags, "DEAD_RECKONING"))

    @property
    def speed_m_s(self) -> float | None:
        """Speed over ground."""
        if self.vn_m_s is None or self.ve_m_s is None:
            return None
        return math.hypot(self.vn_m_s, self.ve_m_s)

    @property
    def course_deg(self) -> float | None:
        """Course over ground, degrees true [0, 360)."""
        if self.vn_m_s is None or self.ve_m_s is None:
            return None
        return math.degrees(math.atan2(self.ve_m_s, self.vn_m_s)) % 360.0

    @property
    def h_rms_m(self) -> float | None:
        """Horizontal RMS position error, sqrt(var_n + var_e)."""
        if self.var_n is None or self.var_e is None:
            return None
        return math.sqrt(max(self.var_n, 0.0) + max(self.var_e, 0.0))


def _fix_of_nav(sol: NavSolution, origin_height_m: float) -> Fix:
    """``Fix.from_solution`` of the navigator's own solution, read straight from its
    fields (the daemon's 10 Hz path; tested equal to the generic reading). None of
    ``INVALID_FLAG_NAMES`` is a ``NavFlags`` member, and it has no height field."""
    fin = finite_field
    bits = int(sol.flags)  # plain int: an IntFlag ``&`` costs a few Python-level calls
    lat, lon = fin(sol.lat_deg), fin(sol.lon_deg)
    if sol.sensors.state("usbl") == "waiting":  # type: ignore[attr-defined]
        lat = lon = None
    down = fin(sol.down_m)
    return Fix(lat, lon, None if down is None else origin_height_m - down,
               fin(sol.vn_m_s), fin(sol.ve_m_s),
               None if bits & _IMU_TIMEOUT else fin(sol.yaw_deg),
               fin(sol.var_n_m2), fin(sol.var_e_m2), fin(sol.cov_ne_m2), None,
               bits & _DEAD_RECKONING != 0)


def _never_fixed(sol: Any) -> bool:
    """True while a configured USBL has given no fix yet: the position is only the
    origin guess, and must not be sent as a fix (its sensor state is ``waiting``)."""
    sensors = get(sol, "sensors")
    status = sensors.get("usbl") if hasattr(sensors, "get") else None
    state = get(status, "state", default=status)
    return str(getattr(state, "value", state)).lower() == "waiting"


# --------------------------------------------------------------------------- framing

def _xor(data: bytes) -> int:
    """XOR of the bytes: ``data`` read as one integer and folded in halves onto its low
    byte (seven big-integer steps for a sentence, not a Python step per byte)."""
    x = int.from_bytes(data, "little")
    while x >> 1024:  # over 128 bytes (an over-long body's error message): fold blocks
        x = (x & _BITS_1024) ^ (x >> 1024)
    x ^= x >> 512
    x ^= x >> 256
    x ^= x >> 128
    x ^= x >> 64
    x ^= x >> 32
    x ^= x >> 16
    x ^= x >> 8
    return x & 0xFF


_BITS_1024: Final = (1 << 1024) - 1


def checksum(body: str) -> str:
    """XOR of every character of ``body`` (between ``$`` and ``*``), 2 upper-case hex."""
    return f"{_xor(body.encode('ascii')):02X}"


def _framed(body: bytes) -> bytes:
    """``$body*hh\\r\\n``; raises ``ValueError`` past 82 bytes (a bug in a formatter)."""
    sentence = b"$%b*%02X\r\n" % (body, _xor(body))
    if len(sentence) > MAX_SENTENCE_BYTES:
        raise ValueError(f"NMEA sentence longer than {MAX_SENTENCE_BYTES} bytes: "
                         f"{sentence.decode('ascii')!r}")
    return sentence


def frame(body: str) -> str:
    """``$body*hh\\r\\n``; raises ``ValueError`` past 82 bytes (a bug in a formatter)."""
    return _framed(body.encode("ascii")).decode("ascii")


def _position(lat: float, lon: float) -> str:
    """``ddmm.mmmmmm,N,dddmm.mmmmmm,E``, the longitude wrapped to [-180, 180).

    Each angle is rounded once, to an integer of 1e-6 minute, so 59.9999999' carries
    into the degrees (never ``60.000000``); a NaN or infinite angle raises here.
    """
    if lat >= 0:
        la, ns = round(lat * 60e6), "N"
    else:
        la, ns = round(-lat * 60e6), "S"
    lon = (lon + 180.0) % 360.0 - 180.0
    if lon >= 0:
        lo, ew = round(lon * 60e6), "E"
    else:
        lo, ew = round(-lon * 60e6), "W"
    la_min, lo_min = la % 60_000_000, lo % 60_000_000
    return (f"{la // 60_000_000:02d}{la_min // 1_000_000:02d}.{la_min % 1_000_000:06d},{ns},"
            f"{lo // 60_000_000:03d}{lo_min // 1_000_000:02d}.{lo_min % 1_000_000:06d},{ew}")


# --------------------------------------------------------------------------- sentences

def hdop(fix: Fix, ref_m: float = HDOP_REF_M) -> float | None:
    """A pseudo-HDOP from the covariance: horizontal RMS / ``ref_m``, in [0.5, 99.9]."""
    rms = fix.h_rms_m
    return None if rms is None else _hdop(rms, ref_m)


def _hdop(rms: float, ref_m: float) -> float:
    """``hdop`` of a horizontal RMS error (a NaN gives 99.9)."""
    return max(0.5, min(99.9, rms / ref_m))


def _sentence(name: str, fix: Fix, utc: datetime, profile: Profile = "ardupilot",
              talker: str = "IN", sats: int = SATS, hdop_ref_m: float = HDOP_REF_M) -> str:
    """The one sentence ``name``, as ``NmeaEncoder`` makes it."""
    return NmeaEncoder(profile, talker, (name,), sats, hdop_ref_m).encode(fix, utc)[0]


_NO_FIX: Final = Fix(None, None)
_NO_TIME: Final = datetime(2000, 1, 1)  # for the sentences without a time field


def gga(fix: Fix, utc: datetime, profile: Profile = "ardupilot", talker: str = "IN",
        sats: int = SATS, hdop_ref_m: float = HDOP_REF_M) -> str:
    """GGA: time, position, quality, satellites, HDOP, altitude MSL."""
    return _sentence("GGA", fix, utc, profile, talker, sats, hdop_ref_m)


def rmc(fix: Fix, utc: datetime, profile: Profile = "ardupilot", talker: str = "IN") -> str:
    """RMC (NMEA 2.3 form, with the mode indicator): time, status, position, SOG, COG."""
    return _sentence("RMC", fix, utc, profile, talker)


def vtg(fix: Fix, profile: Profile = "ardupilot", talker: str = "IN") -> str:
    """VTG (NMEA 3.01 form). Mode is ``A`` even in DR: gpsd drops VTG with ``E``."""
    return _sentence("VTG", fix, _NO_TIME, profile, talker)


def hdt(fix: Fix, talker: str = "IN") -> str:
    """HDT: true heading (ArduPilot ``gps_yaw``, gpsd ``attitude.heading``); an empty
    field without one (``NmeaEncoder`` leaves HDT out then)."""
    if fix.heading_deg is None:
        return frame(f"{talker}HDT,,T")
    return _sentence("HDT", fix, _NO_TIME, talker=talker)


def error_ellipse(var_n: float, var_e: float, cov_ne: float) -> tuple[float, float, float]:
    """1-sigma error ellipse of a horizontal covariance [[var_n, cov_ne], [cov_ne, var_e]].

    Returns:
        (semi-major m, semi-minor m, orientation of the semi-major axis in degrees
        true, clockwise from north, in [0, 180)).
    """
    mean = 0.5 * (var_n + var_e)
    radius = math.hypot(0.5 * (var_n - var_e), cov_ne)
    major, minor = mean + radius, mean - radius
    smaj = math.sqrt(0.0 if major < 0.0 else major)  # max(major, 0.0), a NaN kept
    smin = math.sqrt(0.0 if minor < 0.0 else minor)
    orient = math.degrees(0.5 * math.atan2(2.0 * cov_ne, var_n - var_e)) % 180.0
    return smaj, smin, orient


def gst(fix: Fix, utc: datetime, talker: str = "IN") -> str:
    """GST: the EKF covariance as error ellipse and lat/lon/alt standard deviations (m).

    The RMS field (meant for pseudorange residuals) carries the horizontal RMS error.
    """
    return _sentence("GST", fix, utc, talker=talker)


def zda(utc: datetime, talker: str = "IN") -> str:
    """ZDA: full UTC date (gpsd needs RMC or ZDA to trust GGA time); zone 00:00."""
    return _sentence("ZDA", _NO_FIX, utc, talker=talker)


class NmeaEncoder:
    """One burst of sentences per epoch, in the configured order and profile."""

    def __init__(self, profile: Profile = "ardupilot", talker: str = "IN",
                 sentences: Sequence[str] = DEFAULT_SENTENCES, sats: int = SATS,
                 hdop_ref_m: float = HDOP_REF_M) -> None:
        unknown = set(sentences) - set(DEFAULT_SENTENCES)
        if unknown:
            raise ValueError(f"unknown NMEA sentence(s): {sorted(unknown)}")
        self.profile: Profile = profile
        self.talker = talker
        self.sentences = tuple(sentences)
        self.sats = sats
        self.hdop_ref_m = hdop_ref_m

    def encode(self, fix: Fix, utc: datetime) -> list[str]:
        """The sentences for ``fix`` at ``utc`` (timezone-aware UTC), one string each."""
        return [s.decode("ascii") for s in self.encode_bytes(fix, utc)]

    def encode_bytes(self, fix: Fix, utc: datetime) -> Iterable[bytes]:
        """``encode`` as ASCII datagrams: the daemon's 10 Hz path, so every field is
        formatted once per epoch, inline, and the position only by the first GGA or RMC.

        A field of a value >= 0 is clamped as ``x if x < cap else cap`` (a NaN gives
        ``cap``, as ``max(-cap, min(cap, x))`` does; ``-cap`` cannot bind).
        """
        talker, lat, lon = self.talker, fix.lat_deg, fix.lon_deg
        valid = lat is not None and lon is not None
        dr = valid and fix.dead_reckoning and self.profile == "strict"  # shown as DR
        status, mode = ("A", "E" if dr else "A") if valid else ("V", "N")
        # hhmmss.ss by integer formatting (a third of strftime's cost)
        hhmmss = (f"{utc.hour:02d}{utc.minute:02d}{utc.second:02d}."
                  f"{utc.microsecond // 10_000:02d}")
        pos = None if valid else ",,,"  # lat,N,lon,E
        kn = kmh = cog = ""  # RMC and VTG: speed over ground (knots, km/h), course
        vtg_mode = "N"
        rms = None  # horizontal RMS error: GGA's HDOP and GST
        if valid:
            sog = fix.speed_m_s
            if sog is not None:
                x = sog * KNOTS_PER_M_S
                kn = f"{x if x < 999.0 else 999.0:.3f}"
                x = sog * 3.6
                kmh = f"{x if x < 1999.0 else 1999.0:.3f}"
                x = fix.course_deg
                cog = f"{x if x < 9999.0 else 9999.0:.2f}"
                vtg_mode = "A"
            rms = fix.h_rms_m
        out: list[bytes] = []
        for name in self.sentences:
            if name == "GGA":
                if valid:
                    h = 1.0 if rms is None else _hdop(rms, self.hdop_ref_m)
                    if pos is None:
                        pos = _position(lat, lon)  # type: ignore[arg-type]
                    a = fix.alt_m
                    if a is None:
                        alt = ""
                    else:  # the one field that can be < 0: clamped on both sides
                        a = (a if a > -99999.0 else -99999.0) if a < 99999.0 else 99999.0
                        alt = f"{a:.2f}"
                    body = (f"{talker}GGA,{hhmmss},{pos},{6 if dr else 1},{self.sats:02d},"
                            f"{h:.1f},{alt},M,,M,,")
                else:
                    body = f"{talker}GGA,{hhmmss},,,,,0,00,,,M,,M,,"
            elif name == "RMC":
                if pos is None:
                    pos = _position(lat, lon)  # type: ignore[arg-type]
                body = (f"{talker}RMC,{hhmmss},{status},{pos},{kn},{cog},"
                        f"{utc.day:02d}{utc.month:02d}{utc.year % 100:02d},,,{mode}")
            elif name == "VTG":
                body = f"{talker}VTG,{cog},T,,M,{kn},N,{kmh},K,{vtg_mode}"
            elif name == "HDT":
                if fix.heading_deg is None:
                    continue
                x = fix.heading_deg % 360.0
                body = f"{talker}HDT,{x if x < 9999.0 else 9999.0:.2f},T"
            elif name == "GST":
                if rms is None:
                    body = f"{talker}GST,{hhmmss},,,,,,,"
                else:
                    var_n, var_e = max(fix.var_n, 0.0), max(fix.var_e, 0.0)  # type: ignore[type-var]
                    smaj, smin, orient = error_ellipse(var_n, var_e, fix.cov_ne or 0.0)
                    rms_, smaj, smin, orient, sd_n, sd_e = [x if x < 9999.0 else 9999.0 for x in (
                        rms, smaj, smin, orient, math.sqrt(var_n), math.sqrt(var_e))]
                    var_d = fix.var_d
                    if var_d is None:
                        sd_alt = ""
                    else:
                        x = math.sqrt(0.0 if var_d < 0.0 else var_d)
                        sd_alt = f"{x if x < 9999.0 else 9999.0:.2f}"
                    body = (f"{talker}GST,{hhmmss},{rms_:.2f},{smaj:.2f},{smin:.2f},"
                            f"{orient:.1f},{sd_n:.2f},{sd_e:.2f},{sd_alt}")
            elif name == "ZDA":
                body = (f"{talker}ZDA,{hhmmss},{utc.day:02d},{utc.month:02d},{utc.year:04d},"
                        "00,00")
            else:
                continue
            out.append(_framed(body.encode("ascii")))
        return out
