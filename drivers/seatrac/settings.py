"""SETTINGS_T (fw 2.x: 110 bytes) and AHRSCAL_T (51 bytes) — notes §2b.

Field order and types per BYU ``SeatracTypes.h``, DG-p.62-63 and AH
``structs.rs``; ENV_PRESSURE_OFS is int32 (the TW GET/SET vectors only decode
that way; BYU guesses int16). Firmware 1.x (DUNE) ends at XCVR_ROLL (107 bytes):
the three POSFLT fields are then ``None`` and are not encoded. Modify a settings
block you read (GET -> modify -> SET -> SAVE, DG-p.20) rather than building one
from scratch, or the calibration is lost.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any, ClassVar, Self

from drivers.seatrac._wire import Conv, Reader, Record, decoders, encoders
from drivers.seatrac.enums import Baudrate, Bid


@dataclass(frozen=True, slots=True)
class AhrsCal(Record):
    """AHRSCAL_T: accelerometer limits, magnetometer fit, gyro offsets (51 B)."""

    FMT: ClassVar[str] = "<6hB8f3h"
    CONV: ClassVar[tuple[Conv, ...]] = (1,) * 18

    acc_min_x: int
    acc_min_y: int
    acc_min_z: int
    acc_max_x: int
    acc_max_y: int
    acc_max_z: int
    mag_valid: int
    mag_hard_x: float
    mag_hard_y: float
    mag_hard_z: float
    mag_soft_x: float
    mag_soft_y: float
    mag_soft_z: float
    mag_field: float
    mag_error: float
    gyro_offset_x: int
    gyro_offset_y: int
    gyro_offset_z: int


_HEAD = struct.Struct("<BBBB6sIIIIHBiHHB")  # 38 B, up to AHRS_FLAGS
_HEAD_CONV: tuple[Conv, ...] = (1, 1, Baudrate, Baudrate, 1, 1, 1, 1, 1, 1, 1, 1, 10, 10, 1)
_TAIL = struct.Struct("<HHHBBHHHHH")  # 18 B, AHRS_YAW_OFS .. XCVR_ROLL
_TAIL_CONV: tuple[Conv, ...] = (10, 10, 10, 1, Bid, 1, 1, 10, 10, 10)
_POSFLT = struct.Struct("<BBB")  # fw 2.x only
_PARTS = (
    (_HEAD, decoders(_HEAD_CONV), encoders(_HEAD_CONV)),
    (_TAIL, decoders(_TAIL_CONV), encoders(_TAIL_CONV)),
)


@dataclass(frozen=True, slots=True)
class Settings(Record):
    """SETTINGS_T as the beacon stores it (units per DG-p.62-63)."""

    SIZE: ClassVar[int] = 110
    SIZE_FW1: ClassVar[int] = 107

    status_flags: int  # low 3 bits: STATUS_MODE_E
    status_output: int
    uart_main_baud: Baudrate | int
    uart_aux_baud: Baudrate | int
    net_mac_addr: bytes
    net_ip_addr: int
    net_ip_subnet: int
    net_ip_gateway: int
    net_dns_ip: int
    net_tcp_port: int
    env_flags: int  # b0 AUTO_VOS, b1 AUTO_PRESSURE_OFS
    env_pressure_ofs_mbar: int
    env_salinity_ppt: float
    env_vos_mps: float
    ahrs_flags: int  # b0 AUTO_CAL_MAG
    ahrs_cal: AhrsCal
    ahrs_yaw_ofs_deg: float
    ahrs_pitch_ofs_deg: float
    ahrs_roll_ofs_deg: float
    xcvr_flags: int  # XcvrFlags; b4:3 TX_MSGCTRL
    xcvr_beacon_id: Bid | int
    xcvr_range_tmo_m: int  # 100-3000
    xcvr_resp_time_ms: int  # 10-1000, must match network-wide (DG-p.62)
    xcvr_yaw_deg: float  # fixed attitude when USBL_USE_AHRS = 0
    xcvr_pitch_deg: float
    xcvr_roll_deg: float
    xcvr_posflt_vel_mps: int | None = None
    xcvr_posflt_ang_deg: int | None = None
    xcvr_posflt_tmo_s: int | None = None

    @classmethod
    def read(cls, r: Reader) -> Self:
        """Decode 107 (fw 1.x) or 110 (fw 2.x) bytes; the length decides."""
        (st, dec, _), (st2, dec2, _) = _PARTS
        head = [f(v) for f, v in zip(dec, r.take(st), strict=True)]
        cal = AhrsCal.read(r)
        tail = [f(v) for f, v in zip(dec2, r.take(st2), strict=True)]
        posflt = r.take(_POSFLT) if r.remaining() >= _POSFLT.size else (None, None, None)
        args: list[Any] = [*head, cal, *tail, *posflt]
        return cls(*args)

    def pack(self) -> bytes:
        """Wire bytes (107 if the POSFLT fields are None, else 110)."""
        names = self.field_names()
        (st, _, enc), (st2, _, enc2) = _PARTS
        nh = len(enc)
        head = st.pack(*[f(getattr(self, n)) for f, n in zip(enc, names[:nh], strict=True)])
        tail_names = names[nh + 1 : nh + 1 + len(enc2)]
        tail = st2.pack(*[f(getattr(self, n)) for f, n in zip(enc2, tail_names, strict=True)])
        out = head + self.ahrs_cal.pack() + tail
        posflt = (self.xcvr_posflt_vel_mps, self.xcvr_posflt_ang_deg, self.xcvr_posflt_tmo_s)
        if any(v is not None for v in posflt):
            out += _POSFLT.pack(*(v or 0 for v in posflt))
        return out
