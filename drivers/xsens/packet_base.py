"""Base classes of MTData2 data packets: precision and coordinate enums, status bits."""

from __future__ import annotations

import dataclasses
import enum
import functools
from typing import ClassVar


class Precision(enum.IntEnum):
    """XDI bits 1..0 for real-valued types (LLCP p.31)."""

    Float32 = 0x0
    FP1220 = 0x1
    FP1632 = 0x2
    Float64 = 0x3


class Coord(enum.IntEnum):
    """XDI bits 3..2; meaningful for the Orientation and Velocity groups only (LLCP fn. 11)."""

    ENU = 0x0
    NED = 0x4
    NWU = 0x8


#: Groups whose coordinate bits mean something: Orientation 0x20xx, Velocity 0xD0xx.
COORD_GROUPS = frozenset({0x2000, 0xD000})


class Packet:
    """Base of every data packet (field ``xdi`` is declared by each subclass)."""

    __slots__ = ()
    BASE: ClassVar[int] = -1
    REAL: ClassVar[int] = 0
    FMT: ClassVar[str] = ""
    xdi: int

    @property
    def precision(self) -> Precision | None:
        """Precision of a real-valued packet, else None."""
        return Precision(self.xdi & 0x3) if self.REAL else None

    @property
    def coord(self) -> Coord | None:
        """ENU/NED/NWU for Orientation and Velocity packets, else None (LLCP fn. 11)."""
        if self.REAL and (self.xdi & 0xF800) in COORD_GROUPS and (self.xdi & 0xC) != 0xC:
            return Coord(self.xdi & 0xC)
        return None


@functools.cache
def value_names(cls: type) -> tuple[str, ...]:
    """Names of a packet class's value fields, in wire order (``xdi`` excluded)."""
    return tuple(f.name for f in dataclasses.fields(cls) if f.name != "xdi")


class StatusBits:
    """Named accessors for StatusWord bits (notes §4, LLCP Table 27 p.53-54)."""

    __slots__ = ()
    status: int

    #: name -> (shift, width); StatusByte carries bits 0..7 only (LLCP p.53).
    BITS: ClassVar[dict[str, tuple[int, int]]] = {
        "selftest": (0, 1), "filter_valid": (1, 1), "gnss_fix": (2, 1),
        "no_rotation_update": (3, 2), "representative_motion": (5, 1),
        "clock_sync": (6, 1), "clip_acc_x": (8, 1), "clip_acc_y": (9, 1),
        "clip_acc_z": (10, 1), "clip_gyr_x": (11, 1), "clip_gyr_y": (12, 1),
        "clip_gyr_z": (13, 1), "clip_mag_x": (14, 1), "clip_mag_y": (15, 1),
        "clip_mag_z": (16, 1), "clipping": (19, 1), "sync_in": (21, 1),
        "sync_out": (22, 1), "filter_mode": (23, 3), "gnss_time_pulse": (26, 1),
        "rtk_status": (27, 2),
    }

    def bit(self, name: str) -> int:
        """Value of the named bit field (0/1, or a small int for multi-bit fields)."""
        shift, width = self.BITS[name]
        return (self.status >> shift) & ((1 << width) - 1)

    def flags(self) -> dict[str, int]:
        """Every named field that is non-zero."""
        return {n: v for n in self.BITS if (v := self.bit(n))}


def _bits_property(name: str, shift: int, width: int) -> property:
    mask = (1 << width) - 1
    if width == 1:
        return property(lambda s: bool((s.status >> shift) & 1), doc=f"bit {shift}: {name}")
    return property(lambda s: (s.status >> shift) & mask, doc=f"bits {shift}:{shift + width - 1}")


for _name, (_shift, _width) in StatusBits.BITS.items():
    setattr(StatusBits, _name, _bits_property(_name, _shift, _width))
