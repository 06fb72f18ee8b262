"""ACOFIX_T: the acoustic fix that every PING/NAV/DAT response carries.

Layout (DG-p.46-49; BYU ``SeatracTypes.h``; DUNE ``updateEcoFix``; notes §3), all
little-endian and packed: a 16-byte header, then the optional blocks in the order
range, USBL, position, each present only if its FLAGS bit is set. Only bits 0-4
of FLAGS mean anything; live data has bit 7 set (notes §3, §7.2), so reserved
bits are kept but never tested or rejected.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import ClassVar, Self

from drivers.seatrac._wire import Reader, Record, Short
from drivers.seatrac.enums import AcoFixFlags, AmsgType, Bid, as_bid, as_msg_type

#: DG-p.47: "USBL_CHANNELS ... 3 or 4" — BYU rejects more than 4 (notes §3).
MAX_USBL_CHANNELS = 4


@dataclass(frozen=True, slots=True)
class AcoRange(Record):
    """Range block (FLAGS b0): 10 bytes (DG-p.47)."""

    FMT: ClassVar[str] = "<IiH"
    #: RANGE_TIME is i32 in 100 ns units (BYU/AH/BM; DUNE says u32) — notes §3.
    CONV: ClassVar[tuple[int | float, ...]] = (1, 10_000_000, 10)

    range_count: int  # 16 kHz ticks
    range_time_s: float
    range_dist_m: float


@dataclass(frozen=True, slots=True)
class AcoUsbl(Record):
    """USBL block (FLAGS b1): 7 + 2*USBL_CHANNELS bytes (DG-p.47-48)."""

    _TAIL: ClassVar[struct.Struct] = struct.Struct("<hhh")

    rssi_db: tuple[float, ...]  # one per channel, 0.1 dB
    azimuth_deg: float  # 0-360, signal angle at the array
    elevation_deg: float  # -90..+90
    fit_error: float  # /100, ~0 good, >2-3 poor

    @classmethod
    def read(cls, r: Reader) -> Self:
        """USBL_CHANNELS, that many RSSI entries, then the angles (notes §7.3)."""
        n = r.u8()
        if n > MAX_USBL_CHANNELS:
            raise Short(f"USBL_CHANNELS {n} > {MAX_USBL_CHANNELS}")
        rssi = struct.unpack(f"<{n}h", r.raw(2 * n))
        az, el, fit = r.take(cls._TAIL)
        return cls(tuple(v / 10 for v in rssi), az / 10, el / 10, fit / 100)

    def pack(self) -> bytes:
        """Wire bytes; USBL_CHANNELS is ``len(rssi_db)``."""
        n = len(self.rssi_db)
        if n > MAX_USBL_CHANNELS:
            raise ValueError(f"{n} USBL channels > {MAX_USBL_CHANNELS}")
        return (
            bytes((n,))
            + struct.pack(f"<{n}h", *(round(v * 10) for v in self.rssi_db))
            + self._TAIL.pack(
                round(self.azimuth_deg * 10),
                round(self.elevation_deg * 10),
                round(self.fit_error * 100),
            )
        )


@dataclass(frozen=True, slots=True)
class AcoPosition(Record):
    """Position block (FLAGS b2): remote offset from the local beacon (DG-p.48-49).

    Easting/northing are in the local beacon's magnetic-north axes. ``depth_m`` is
    the remote's depth from the surface per DG-p.49 (DUNE: relative to the local
    beacon) — notes §3; check in the field.
    """

    FMT: ClassVar[str] = "<hhh"
    CONV: ClassVar[tuple[int | float, ...]] = (10, 10, 10)

    easting_m: float
    northing_m: float
    depth_m: float


#: A plain int: ``~`` on an IntFlag would complement only its named bits.
_RANGE, _USBL, _POS = (int(f) for f in (AcoFixFlags.RANGE_VALID, AcoFixFlags.USBL_VALID,
                                        AcoFixFlags.POSITION_VALID))  # ints: hot path
_BLOCK_BITS = int(AcoFixFlags.RANGE_VALID | AcoFixFlags.USBL_VALID | AcoFixFlags.POSITION_VALID)


@dataclass(frozen=True, slots=True)
class AcoFix(Record):
    """ACOFIX_T with its optional blocks.

    ``flags`` is the raw FLAGS byte as received. When encoding, bits 0-2 are
    recomputed from which blocks are present; the other bits are sent as given.
    """

    _HEAD: ClassVar[struct.Struct] = struct.Struct("<BBBBhhhHHh")

    dest_id: Bid | int
    src_id: Bid | int
    flags: int
    msg_type: AmsgType | int
    yaw_deg: float  # local beacon yaw vs magnetic north
    pitch_deg: float
    roll_deg: float
    depth_local_m: float  # u16 per DG/BYU (DUNE: i16)
    vos_mps: float
    rssi_db: float  # centibels on the wire
    range: AcoRange | None = None
    usbl: AcoUsbl | None = None
    position: AcoPosition | None = None

    @property
    def position_enhanced(self) -> bool:
        """FLAGS b3: the depth came from the remote's sensor (DG-p.46)."""
        return bool(self.flags & AcoFixFlags.POSITION_ENHANCED)

    @property
    def position_flt_error(self) -> bool:
        """FLAGS b4: the position filter flagged this fix (data still present)."""
        return bool(self.flags & AcoFixFlags.POSITION_FLT_ERROR)

    @classmethod
    def read(cls, r: Reader) -> Self:
        """Header, then the blocks FLAGS claims; too short -> ``Short``."""
        d, s, fl, mt, yaw, pit, rol, dep, vos, rssi = r.take(cls._HEAD)
        return cls(
            as_bid(d),
            as_bid(s),
            fl,
            as_msg_type(mt),
            yaw / 10,
            pit / 10,
            rol / 10,
            dep / 10,
            vos / 10,
            rssi / 10,
            AcoRange.read(r) if fl & _RANGE else None,
            AcoUsbl.read(r) if fl & _USBL else None,
            AcoPosition.read(r) if fl & _POS else None,
        )

    def pack(self) -> bytes:
        """Wire bytes (FLAGS bits 0-2 follow the blocks present)."""
        fl = self.flags & ~_BLOCK_BITS & 0xFF
        tail = b""
        for bit, block in (
            (AcoFixFlags.RANGE_VALID, self.range),
            (AcoFixFlags.USBL_VALID, self.usbl),
            (AcoFixFlags.POSITION_VALID, self.position),
        ):
            if block is not None:
                fl |= bit
                tail += block.pack()
        head = self._HEAD.pack(
            int(self.dest_id),
            int(self.src_id),
            fl,
            int(self.msg_type),
            round(self.yaw_deg * 10),
            round(self.pitch_deg * 10),
            round(self.roll_deg * 10),
            round(self.depth_local_m * 10),
            round(self.vos_mps * 10),
            round(self.rssi_db * 10),
        )
        return head + tail
