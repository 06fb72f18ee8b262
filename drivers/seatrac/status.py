"""CID_STATUS (0x10) payload and its output groups (DG-p.76/77; BYU Status.h).

``STATUS_OUTPUT u8`` and ``TIMESTAMP u64`` (ms since power-up), then each group
whose bit is set, appended **in bit order** (notes §2a). Bits 7:6 are reserved.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any, ClassVar, Self

from drivers.seatrac._wire import Conv, Message, Reader, Record
from drivers.seatrac.cids import Cid
from drivers.seatrac.enums import StatusOutput


@dataclass(frozen=True, slots=True)
class Environment(Record):
    """Bit 0, 14 bytes: supply, temperature, pressure, depth, speed of sound."""

    FMT: ClassVar[str] = "<HhiiH"
    CONV: ClassVar[tuple[Conv, ...]] = (1, 10, 1, 10, 10)

    supply_mv: int
    temp_c: float
    pressure_mbar: int
    depth_m: float
    vos_mps: float


@dataclass(frozen=True, slots=True)
class Attitude(Record):
    """Bit 1, 6 bytes; yaw is relative to magnetic north (DG-p.77)."""

    FMT: ClassVar[str] = "<hhh"
    CONV: ClassVar[tuple[Conv, ...]] = (10, 10, 10)

    yaw_deg: float
    pitch_deg: float
    roll_deg: float


@dataclass(frozen=True, slots=True)
class MagCal(Record):
    """Bit 2, 7 bytes: magnetometer calibration state."""

    FMT: ClassVar[str] = "<BBIB"
    CONV: ClassVar[tuple[Conv, ...]] = (1, 1, 1, 1)

    buf_pct: int
    valid: int
    age_s: int
    fit_pct: int


@dataclass(frozen=True, slots=True)
class AccCal(Record):
    """Bit 3, 12 bytes: accelerometer limits, min x/y/z then max x/y/z (raw)."""

    FMT: ClassVar[str] = "<6h"
    CONV: ClassVar[tuple[Conv, ...]] = (1,) * 6

    min_x: int
    min_y: int
    min_z: int
    max_x: int
    max_y: int
    max_z: int


@dataclass(frozen=True, slots=True)
class AhrsRaw(Record):
    """Bit 4, 18 bytes: raw sensor counts."""

    FMT: ClassVar[str] = "<9h"
    CONV: ClassVar[tuple[Conv, ...]] = (1,) * 9

    acc_x: int
    acc_y: int
    acc_z: int
    mag_x: int
    mag_y: int
    mag_z: int
    gyro_x: int
    gyro_y: int
    gyro_z: int


@dataclass(frozen=True, slots=True)
class AhrsComp(Record):
    """Bit 5, 36 bytes: compensated sensor values, float32 (units not in the notes)."""

    FMT: ClassVar[str] = "<9f"
    CONV: ClassVar[tuple[Conv, ...]] = (1,) * 9

    acc_x: float
    acc_y: float
    acc_z: float
    mag_x: float
    mag_y: float
    mag_z: float
    gyro_x: float
    gyro_y: float
    gyro_z: float


#: (bit, field, record) in wire order — "appended in bit order" (DG-p.76).
STATUS_GROUPS: tuple[tuple[StatusOutput, str, type[Record]], ...] = (
    (StatusOutput.ENVIRONMENT, "environment", Environment),
    (StatusOutput.ATTITUDE, "attitude", Attitude),
    (StatusOutput.MAG_CAL, "mag_cal", MagCal),
    (StatusOutput.ACC_CAL, "acc_cal", AccCal),
    (StatusOutput.AHRS_RAW_DATA, "ahrs_raw", AhrsRaw),
    (StatusOutput.AHRS_COMP_DATA, "ahrs_comp", AhrsComp),
)
_GROUP_BITS = 0x3F
#: the same as plain ints for the decode path (an IntFlag ``&`` is a Python call)
_READ_GROUPS: tuple[tuple[int, type[Record]], ...] = tuple(
    (int(bit), rec) for bit, _, rec in STATUS_GROUPS)


@dataclass(frozen=True, slots=True)
class Status(Message):
    """CID_STATUS response or automatic status output.

    ``output`` is the raw STATUS_OUTPUT byte; on encode, bits 0-5 follow the
    groups present and the reserved bits 7:6 are sent as given.
    """

    CID: ClassVar[int] = Cid.STATUS
    _HEAD: ClassVar[struct.Struct] = struct.Struct("<BQ")

    output: int
    timestamp_ms: int
    environment: Environment | None = None
    attitude: Attitude | None = None
    mag_cal: MagCal | None = None
    acc_cal: AccCal | None = None
    ahrs_raw: AhrsRaw | None = None
    ahrs_comp: AhrsComp | None = None

    @classmethod
    def read(cls, r: Reader) -> Self:
        """Header then the groups the output byte selects."""
        out, ts = r.take(cls._HEAD)
        groups: list[Any] = [rec.read(r) if out & bit else None for bit, rec in _READ_GROUPS]
        return cls(out, ts, *groups)

    def pack(self) -> bytes:
        """Wire payload."""
        out = self.output & ~_GROUP_BITS & 0xFF
        tail = b""
        for bit, name, _ in STATUS_GROUPS:
            group = getattr(self, name)
            if group is not None:
                out |= bit
                tail += group.pack()
        return self._HEAD.pack(out, self.timestamp_ms) + tail
