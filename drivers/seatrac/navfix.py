"""navd's compact fix payload: a surface station tells the vehicle where it is.

Positioning mode (b) (notes §6b): a surface X150 tracks the vehicle with its own
USBL, adds GPS and lever arm, and sends the vehicle's fix down as the
PACKET_DATA of a CID_DAT_SEND. The vehicle's beacon delivers it in a
CID_DAT_RECEIVE. This format is navd's own (no Blueprint source defines one).

Wire format, version 1: **18 bytes**, little-endian like the rest of SeaTrac
(DG-p.26), well under the 31-byte DAT limit (DG-p.116) and inside the 16-20
bytes the guide recommends, since air time is about 80 ms per byte (DG-p.116)::

    off size type  field
    0   1    u8    MAGIC_VERSION  0xA1: high nibble 0xA = navd fix, low nibble = version 1
    1   1    u8    FLAGS          b0 FRAME_LOCAL (0: geodetic, 1: local north/east);
                                  b7:1 reserved, must be 0 in version 1
    2   1    u8    SEQ            sequence number, +1 per fix sent, wraps 255 -> 0
    3   1    u8    IDS            high nibble: beacon id (1-15) of the station that made
                                  the fix; low nibble: beacon id of the vehicle it locates
    4   2    u16   AGE_MS         time from the fix's time of validity to the start of
                                  transmission (the DAT_SEND), ms; 0xFFFF = 65.535 s or older
    6   4    i32   LAT | NORTH    geodetic: latitude, 1e-7 deg (-90..90);
                                  local: north of the agreed local origin, cm
    10  4    i32   LON | EAST     geodetic: longitude, 1e-7 deg (-180..180);
                                  local: east of the agreed local origin, cm
    14  2    u16   DEPTH_CM       vehicle depth below the surface, cm (0..655.34 m);
                                  0xFFFF = unknown
    16  2    u16   SIGMA_H_CM     horizontal 1-sigma, cm, saturating at 0xFFFE;
                                  0xFFFF = unknown

Time of validity at the receiver: ``t_rx - air_time - range/VOS - AGE_MS``, where
``t_rx`` is when the DAT_RECEIVE arrived, ``air_time`` is about 80 ms per packet
byte (DG-p.116) and range/VOS comes from the DAT_RECEIVE's ACOFIX when it has a
range, or from the vehicle's last estimate.

**No CRC of our own.** Each serial hop carries a CRC-16/ARC (notes §1), and the
acoustic link checks its own checksum: a corrupt acoustic packet is rejected
with ``CST_XCVR_CSUM_ERROR`` instead of being delivered (notes §4). Two more
bytes would cost about 160 ms of air time per fix for no new protection. What
this layer must catch is a *foreign* DAT packet (another application's format):
the decoder therefore requires the exact length, the magic nibble, a known
version, zero reserved bits and in-range coordinates, and returns ``None``
otherwise. A later version changes the low nibble and may change the length.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Final

MAGIC: Final = 0xA0
VERSION: Final = 1
MAGIC_VERSION: Final = MAGIC | VERSION
FRAME_LOCAL: Final = 0x01
NAVFIX_LEN: Final = 18
UNKNOWN_U16: Final = 0xFFFF
_S = struct.Struct("<BBBBHiiHH")
assert _S.size == NAVFIX_LEN


@dataclass(frozen=True, slots=True)
class NavFix:
    """One vehicle fix, in either geodetic or local north/east coordinates.

    Exactly one pair is set: ``lat_deg``/``lon_deg`` (geodetic) or
    ``north_m``/``east_m`` (local). ``None`` depth or sigma means unknown.
    """

    seq: int
    source_id: int
    vehicle_id: int
    age_ms: int
    lat_deg: float | None = None
    lon_deg: float | None = None
    north_m: float | None = None
    east_m: float | None = None
    depth_m: float | None = None
    sigma_h_m: float | None = None

    def __post_init__(self) -> None:
        geo = self.lat_deg is not None and self.lon_deg is not None
        local = self.north_m is not None and self.east_m is not None
        if geo == local or (geo and (self.north_m, self.east_m) != (None, None)) or (
            local and (self.lat_deg, self.lon_deg) != (None, None)
        ):
            raise ValueError("set exactly one of (lat_deg, lon_deg) or (north_m, east_m)")

    @property
    def is_local(self) -> bool:
        """True for local north/east coordinates."""
        return self.north_m is not None


def _u16_cm(value_m: float | None, saturate: bool) -> int:
    if value_m is None:
        return UNKNOWN_U16
    cm = round(value_m * 100)
    if saturate:
        return min(max(cm, 0), UNKNOWN_U16 - 1)
    if not 0 <= cm < UNKNOWN_U16:
        raise ValueError(f"{value_m} m is outside 0..655.34 m")
    return cm


def encode_navfix(fix: NavFix) -> bytes:
    """The 18-byte version-1 payload for ``fix`` (layout in the module docstring).

    Raises:
        ValueError: an id is outside 0-15, ``seq`` outside 0-255, a coordinate or
            the depth out of range. ``age_ms`` saturates at 0xFFFF.
    """
    if not (0 <= fix.source_id <= 15 and 0 <= fix.vehicle_id <= 15 and 0 <= fix.seq <= 255):
        raise ValueError("source_id and vehicle_id must be 0-15 and seq 0-255")
    if fix.age_ms < 0:
        raise ValueError("age_ms must not be negative")
    if fix.north_m is not None and fix.east_m is not None:
        flags, a, b = FRAME_LOCAL, round(fix.north_m * 100), round(fix.east_m * 100)
    else:
        lat, lon = fix.lat_deg or 0.0, fix.lon_deg or 0.0
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise ValueError("latitude/longitude out of range")
        flags, a, b = 0, round(lat * 1e7), round(lon * 1e7)
    return _S.pack(
        MAGIC_VERSION,
        flags,
        fix.seq,
        fix.source_id << 4 | fix.vehicle_id,
        min(fix.age_ms, UNKNOWN_U16),
        a,
        b,
        _u16_cm(fix.depth_m, saturate=False),
        _u16_cm(fix.sigma_h_m, saturate=True),
    )


def decode_navfix(payload: bytes) -> NavFix | None:
    """The fix in a DAT packet, or ``None`` if it is not a valid version-1 navfix."""
    if len(payload) != NAVFIX_LEN:
        return None
    mv, flags, seq, ids, age, a, b, depth, sigma = _S.unpack(payload)
    if mv != MAGIC_VERSION or flags & ~FRAME_LOCAL:
        return None
    d = None if depth == UNKNOWN_U16 else depth / 100
    s = None if sigma == UNKNOWN_U16 else sigma / 100
    src, veh = ids >> 4, ids & 0x0F
    if flags & FRAME_LOCAL:
        return NavFix(seq, src, veh, age, north_m=a / 100, east_m=b / 100, depth_m=d, sigma_h_m=s)
    if not (-900_000_000 <= a <= 900_000_000 and -1_800_000_000 <= b <= 1_800_000_000):
        return None
    return NavFix(seq, src, veh, age, lat_deg=a / 1e7, lon_deg=b / 1e7, depth_m=d, sigma_h_m=s)
