"""GNSS data packets with custom layouts: 0x7010 GnssPvtData and 0x7020 GnssSatInfo.

Layouts from LLCP Table 25 p.50-51 and Table 26 p.51-52 (notes §3.4). Scaled integers
(1e-7 deg, mm, mm/s, 1e-5 deg, 0.01 DOP) are converted to floats in SI/degree units;
time fields, counters and flags stay ints. ``to_bytes`` re-scales with rounding, so an
encode -> decode round trip is exact for values that came off the wire.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import ClassVar

from drivers.xsens.packet_base import Packet, value_names
from drivers.xsens.packets import RawPacket

#: LLCP Table 25 p.50-51 (94 bytes; lon before lat; velocities NED).
_PVT = struct.Struct(">IHBBBBBBIiBBBxiiiiIIiiiiiIIiHHHHHHH")
#: Divisor per unpacked value (1 = keep the int).
_PVT_SCALE = (1,) * 13 + (1e7, 1e7, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e5, 1e3,
                          1e5, 1e5) + (100,) * 7
_SAT_HEAD = struct.Struct(">IB3x")


@dataclass(frozen=True, slots=True)
class GnssPvtData(Packet):
    """0x7010 GNSS position/velocity/time (u-blox NAV-PVT style, LLCP Table 25)."""

    itow_ms: int
    year: int
    month: int
    day: int
    hour: int
    minute: int
    second: int
    valid: int
    t_acc_ns: int
    nano_ns: int
    fix_type: int
    flags: int
    num_sv: int
    lon_deg: float
    lat_deg: float
    height_m: float
    hmsl_m: float
    h_acc_m: float
    v_acc_m: float
    vel_n_mps: float
    vel_e_mps: float
    vel_d_mps: float
    ground_speed_mps: float
    head_mot_deg: float
    s_acc_mps: float
    head_acc_deg: float
    head_veh_deg: float
    gdop: float
    pdop: float
    tdop: float
    vdop: float
    hdop: float
    ndop: float
    edop: float
    xdi: int = 0x7010
    BASE: ClassVar[int] = 0x7010

    @classmethod
    def from_bytes(cls, xdi: int, data: bytes) -> Packet:
        """Decode the 94-byte struct; any other size is kept raw."""
        if len(data) != _PVT.size:
            return RawPacket(xdi, data)
        raw = _PVT.unpack(data)
        vals = [v if s == 1 else v / s for v, s in zip(raw, _PVT_SCALE, strict=True)]
        return cls(*vals, xdi)

    def to_bytes(self) -> bytes:
        """The 94 data bytes."""
        vals = [getattr(self, n) for n in value_names(type(self))]
        return _PVT.pack(*(v if s == 1 else round(v * s)
                           for v, s in zip(vals, _PVT_SCALE, strict=True)))


@dataclass(frozen=True, slots=True)
class GnssSat:
    """One satellite of GnssSatInfo; flags b0..2 quality, b3 used, b4..5 health (LLCP Table 26)."""

    gnss_id: int
    sv_id: int
    cno_dbhz: int
    flags: int


@dataclass(frozen=True, slots=True)
class GnssSatInfo(Packet):
    """0x7020 satellite info: itow, then 4 bytes per satellite (LLCP Table 26 p.51-52)."""

    itow_ms: int
    sats: tuple[GnssSat, ...]
    xdi: int = 0x7020
    BASE: ClassVar[int] = 0x7020

    @classmethod
    def from_bytes(cls, xdi: int, data: bytes) -> Packet:
        """Decode 8 + 4·numSvs bytes; an inconsistent size is kept raw."""
        if len(data) < 8:
            return RawPacket(xdi, data)
        itow, num = _SAT_HEAD.unpack_from(data)
        if len(data) != 8 + 4 * num:
            return RawPacket(xdi, data)
        sats = tuple(GnssSat(*data[i : i + 4]) for i in range(8, len(data), 4))
        return cls(itow, sats, xdi)

    def to_bytes(self) -> bytes:
        """The data bytes."""
        body = b"".join(bytes((s.gnss_id, s.sv_id, s.cno_dbhz, s.flags)) for s in self.sats)
        return _SAT_HEAD.pack(self.itow_ms, len(self.sats)) + body
