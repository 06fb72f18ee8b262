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
    flags = sol.flags
    lat, lon = fin(sol.lat_deg), fin(sol.lon_deg)
    if sol.sensors.state("usbl") == "waiting":  # type: ignore[attr-defined]
        lat = lon = None
    down = fin(sol.down_m)
    return Fix(lat, lon, None if down is None else origin_height_m - down,
               fin(sol.vn_m_s), fin(sol.ve_m_s),
               None if flags & NavFlags.IMU_TIMEOUT else fin(sol.yaw_deg),
               fin(sol.var_n_m2), fin(sol.var_e_m2), fin(sol.cov_ne_m2), None,
               bool(flags & NavFlags.DEAD_RECKONING))


def _never_fixed(sol: Any) -> bool:
    """True while a configured USBL has given no fix yet: the position is only the
    origin guess, and must not be sent as a fix (its sensor state is ``waiting``)."""
    sensors = get(sol, "sensors")
    status = sensors.get("usbl") if hasattr(sensors, "get") else None
    state = get(status, "state", default=status)
    return str(getattr(state, "value", state)).lower() == "waiting"


# --------------------------------------------------------------------------- framing

def checksum(body: str) -> str:
    """XOR of every character of ``body`` (between ``$`` and ``*``), 2 upper-case hex."""
    x = 0
    for ch in body.encode("ascii"):
        x ^= ch
    return f"{x:02X}"


def frame(body: str) -> str:
    """``$body*hh\\r\\n``; raises ``ValueError`` past 82 bytes (a bug in a formatter)."""
    sentence = f"${body}*{checksum(body)}\r\n"
    if len(sentence) > MAX_SENTENCE_BYTES:
        raise ValueError(f"NMEA sentence longer than {MAX_SENTENCE_BYTES} bytes: {sentence!r}")
    return sentence


def _time(utc: datetime) -> str:
    """``hhmmss.ss`` (integer formatting: a third of strftime's cost)."""
    return f"{utc.hour:02d}{utc.minute:02d}{utc.second:02d}.{utc.microsecond // 10_000:02d}"


def _lat(lat: float | None) -> str:
    if lat is None:
        return ","
    return _angle(lat, 2) + (",N" if lat >= 0 else ",S")


def _lon(lon: float | None) -> str:
    if lon is None:
        return ","
    lon = (lon + 180.0) % 360.0 - 180.0
    return _angle(lon, 3) + (",E" if lon >= 0 else ",W")


def _angle(value: float, deg_digits: int) -> str:
    micro_min = round(abs(value) * 60e6)  # minutes, 6 decimals, rounded once
    deg, rem = divmod(micro_min, 60_000_000)
    return f"{deg:0{deg_digits}d}{rem // 1_000_000:02d}.{rem % 1_000_000:06d}"


def _f(value: float | None, decimals: int, cap: float = 9999.0) -> str:
    if value is None:
        return ""
    return f"{max(-cap, min(cap, value)):.{decimals}f}"


# --------------------------------------------------------------------------- sentences

def _quality(fix: Fix, profile: Profile) -> int:
    if not fix.valid:
        return 0
    return 6 if fix.dead_reckoning and profile == "strict" else 1


def _mode(fix: Fix, profile: Profile) -> str:
    if not fix.valid:
        return "N"
    return "E" if fix.dead_reckoning and profile == "strict" else "A"


def hdop(fix: Fix, ref_m: float = HDOP_REF_M) -> float | None:
    """A pseudo-HDOP from the covariance: horizontal RMS / ``ref_m``, in [0.5, 99.9]."""
    rms = fix.h_rms_m
    return None if rms is None else max(0.5, min(99.9, rms / ref_m))


def gga(fix: Fix, utc: datetime, profile: Profile = "ardupilot", talker: str = "IN",
        sats: int = SATS, hdop_ref_m: float = HDOP_REF_M) -> str:
    """GGA: time, position, quality, satellites, HDOP, altitude MSL."""
    q = _quality(fix, profile)
    h = hdop(fix, hdop_ref_m) if q else None
    if q and h is None:
        h = 1.0
    alt = _f(fix.alt_m, 2, 99999.0) if q else ""
    body = (f"{talker}GGA,{_time(utc)},{_lat(fix.lat_deg if q else None)},"
            f"{_lon(fix.lon_deg if q else None)},{q},{sats if q else 0:02d},{_f(h, 1)},"
            f"{alt},M,,M,,")
    return frame(body)


def rmc(fix: Fix, utc: datetime, profile: Profile = "ardupilot", talker: str = "IN") -> str:
    """RMC (NMEA 2.3 form, with the mode indicator): time, status, position, SOG, COG."""
    mode = _mode(fix, profile)
    ok = mode != "N"
    sog = fix.speed_m_s
    kn = _f(sog * KNOTS_PER_M_S, 3, 999.0) if ok and sog is not None else ""
    cog = _f(fix.course_deg, 2) if ok else ""
    body = (f"{talker}RMC,{_time(utc)},{'A' if ok else 'V'},"
            f"{_lat(fix.lat_deg if ok else None)},{_lon(fix.lon_deg if ok else None)},"
            f"{kn},{cog},{utc.day:02d}{utc.month:02d}{utc.year % 100:02d},,,{mode}")
    return frame(body)


def vtg(fix: Fix, profile: Profile = "ardupilot", talker: str = "IN") -> str:
    """VTG (NMEA 3.01 form). Mode is ``A`` even in DR: gpsd drops VTG with ``E``."""
    sog = fix.speed_m_s
    ok = fix.valid and sog is not None
    mode = "A" if ok else "N"
    kn = _f(sog * KNOTS_PER_M_S, 3, 999.0) if ok else ""  # type: ignore[operator]
    kmh = _f(sog * 3.6, 3, 1999.0) if ok else ""  # type: ignore[operator]
    cog = _f(fix.course_deg, 2) if ok else ""
    return frame(f"{talker}VTG,{cog},T,,M,{kn},N,{kmh},K,{mode}")


def hdt(fix: Fix, talker: str = "IN") -> str:
    """HDT: true heading (ArduPilot ``gps_yaw``, gpsd ``attitude.heading``)."""
    hdg = None if fix.heading_deg is None else fix.heading_deg % 360.0
    return frame(f"{talker}HDT,{_f(hdg, 2)},T")


def error_ellipse(var_n: float, var_e: float, cov_ne: float) -> tuple[float, float, float]:
    """1-sigma error ellipse of a horizontal covariance [[var_n, cov_ne], [cov_ne, var_e]].

    Returns:
        (semi-major m, semi-minor m, orientation of the semi-major axis in degrees
        true, clockwise from north, in [0, 180)).
    """
    mean = 0.5 * (var_n + var_e)
    radius = math.hypot(0.5 * (var_n - var_e), cov_ne)
    smaj = math.sqrt(max(mean + radius, 0.0))
    smin = math.sqrt(max(mean - radius, 0.0))
    orient = math.degrees(0.5 * math.atan2(2.0 * cov_ne, var_n - var_e)) % 180.0
    return smaj, smin, orient


def gst(fix: Fix, utc: datetime, talker: str = "IN") -> str:
    """GST: the EKF covariance as error ellipse and lat/lon/alt standard deviations (m).

    The RMS field (meant for pseudorange residuals) carries the horizontal RMS error.
    """
    if fix.valid and None not in (fix.var_n, fix.var_e):
        var_n, var_e = max(fix.var_n, 0.0), max(fix.var_e, 0.0)  # type: ignore[type-var]
        smaj, smin, orient = error_ellipse(var_n, var_e, fix.cov_ne or 0.0)
        sd_alt = None if fix.var_d is None else math.sqrt(max(fix.var_d, 0.0))
        fields = [_f(fix.h_rms_m, 2), _f(smaj, 2), _f(smin, 2), _f(orient, 1),
                  _f(math.sqrt(var_n), 2), _f(math.sqrt(var_e), 2), _f(sd_alt, 2)]
    else:
        fields = [""] * 7
    return frame(f"{talker}GST,{_time(utc)}," + ",".join(fields))


def zda(utc: datetime, talker: str = "IN") -> str:
    """ZDA: full UTC date (gpsd needs RMC or ZDA to trust GGA time); zone 00:00."""
    return frame(f"{talker}ZDA,{_time(utc)},{utc.day:02d},{utc.month:02d},{utc.year:04d},00,00")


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
        p, t = self.profile, self.talker
        out: list[str] = []
        for name in self.sentences:
            if name == "GGA":
                out.append(gga(fix, utc, p, t, self.sats, self.hdop_ref_m))
            elif name == "RMC":
                out.append(rmc(fix, utc, p, t))
            elif name == "VTG":
                out.append(vtg(fix, p, t))
            elif name == "HDT":
                if fix.heading_deg is not None:
                    out.append(hdt(fix, t))
            elif name == "GST":
                out.append(gst(fix, utc, t))
            elif name == "ZDA":
                out.append(zda(utc, t))
        return out

    def encode_bytes(self, fix: Fix, utc: datetime) -> Iterable[bytes]:
        """``encode`` as ASCII datagrams."""
        return [s.encode("ascii") for s in self.encode(fix, utc)]
