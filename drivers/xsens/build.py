"""Build MTData2 packets from plain values (for simulators and tests).

``ahrs_packets(packet_counter=7, sample_time_fine=1000, quaternion=(1, 0, 0, 0),
acc=(0, 0, 9.81), gyr=(0, 0, 0), mag=(1, 0, 0), status_word=0x3)`` returns the packets
in the order an MTi sends them (ascending group, LLCP Table 16 p.32-33). Omitted
values are left out. ``precision`` applies to every real-valued packet and ``coord``
to the orientation packets (the only ones here whose coordinate bits count, LLCP fn. 11).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from drivers.xsens.mtdata2 import make_xdi
from drivers.xsens.packet_base import Coord, Packet, Precision
from drivers.xsens.packets import (
    Acceleration,
    EulerAngles,
    FreeAcceleration,
    MagneticField,
    PacketCounter,
    Quaternion,
    RateOfTurn,
    SampleTimeFine,
    StatusWord,
)

Vec = Sequence[float]


def ahrs_packets(*, packet_counter: int | None = None, sample_time_fine: int | None = None,
                 quaternion: Vec | None = None, euler_deg: Vec | None = None,
                 acc: Vec | None = None, free_acc: Vec | None = None, gyr: Vec | None = None,
                 mag: Vec | None = None, status_word: int | None = None,
                 precision: Precision = Precision.Float32, coord: Coord = Coord.ENU,
                 extra: Iterable[Packet] = ()) -> tuple[Packet, ...]:
    """Packets for the given values; see the module docstring.

    Args:
        packet_counter: U2, wrapped to 16 bits.
        sample_time_fine: 10 kHz ticks (U4, wrapped to 32 bits).
        quaternion: (q0, q1, q2, q3), scalar first.
        euler_deg: (roll, pitch, yaw) in degrees.
        acc / free_acc: m/s². gyr: rad/s. mag: arbitrary units.
        status_word: StatusWord bits (notes §4).
        precision, coord: output format of the real-valued packets.
        extra: further packets, appended last.
    """
    out: list[Packet] = []
    if packet_counter is not None:
        out.append(PacketCounter(packet_counter & 0xFFFF))
    if sample_time_fine is not None:
        out.append(SampleTimeFine(sample_time_fine & 0xFFFFFFFF))
    for cls, vals, c in ((Quaternion, quaternion, coord), (EulerAngles, euler_deg, coord),
                         (Acceleration, acc, Coord.ENU), (FreeAcceleration, free_acc, Coord.ENU),
                         (RateOfTurn, gyr, Coord.ENU), (MagneticField, mag, Coord.ENU)):
        if vals is not None:
            if len(vals) != cls.REAL:
                raise ValueError(f"{cls.__name__} needs {cls.REAL} values")
            out.append(cls(*map(float, vals), make_xdi(cls, precision, c)))  # type: ignore[call-arg]
    if status_word is not None:
        out.append(StatusWord(status_word & 0xFFFFFFFF))
    out.extend(extra)
    return tuple(out)
