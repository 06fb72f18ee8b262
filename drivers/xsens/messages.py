"""Xbus messages: one frozen, slotted dataclass per message (notes §2, LLCP §5.3);
``MTData2`` behaves the same but is written by hand, to build its packets lazily.

Every modelled message carries ``bid`` (keyword, default 0xFF "master device",
LLCP p.13) and a class attribute ``MID``; ``payload()`` gives its DATA bytes.
``DECODERS`` maps MID -> ``(bid, data) -> Message | None`` (None = malformed). Req
and Set share a MID and are told apart by LEN (LEN 0 = request, LLCP p.15).
A MID not in the table decodes to :class:`Unknown`, as does a data-less message that
arrived with data.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterable
from dataclasses import FrozenInstanceError, dataclass, field
from typing import Any, ClassVar, TypeVar

from drivers.xsens import mids
from drivers.xsens.build import ahrs_packets
from drivers.xsens.mtdata2 import CONVERT, XDI_NAMES, encode_payload, packet_json
from drivers.xsens.packet_base import Packet, value_names

P = TypeVar("P", bound=Packet)


class Message:
    """Base of every Xbus message."""

    __slots__ = ()
    MID: ClassVar[int] = -1
    bid: int

    def payload(self) -> bytes:
        """DATA bytes of the message (empty for commands and plain acks)."""
        return b""


@dataclass(frozen=True, slots=True)
class _Msg(Message):
    bid: int = field(default=mids.BID_MASTER, kw_only=True)


@dataclass(frozen=True, slots=True)
class Unknown(Message):
    """A valid frame whose MID is not modelled here (still emitted, never dropped)."""

    mid: int
    bid: int
    data: bytes

    def payload(self) -> bytes:
        """The raw DATA bytes."""
        return bytes(self.data)


@dataclass(frozen=True, slots=True)
class WakeUp(_Msg):
    """WakeUp (0x3E): sent by the MT at power-up and after Reset (LLCP p.10)."""

    MID: ClassVar[int] = mids.WAKE_UP


@dataclass(frozen=True, slots=True)
class WakeUpAck(_Msg):
    """WakeUpAck (0x3F): reply within 500 ms to stay in Config (LLCP p.10)."""

    MID: ClassVar[int] = mids.WAKE_UP_ACK


@dataclass(frozen=True, slots=True)
class GoToConfig(_Msg):
    """GoToConfig (0x30): valid in both states (LLCP p.16)."""

    MID: ClassVar[int] = mids.GO_TO_CONFIG


@dataclass(frozen=True, slots=True)
class GoToConfigAck(_Msg):
    """GoToConfigAck (0x31)."""

    MID: ClassVar[int] = mids.GO_TO_CONFIG_ACK


@dataclass(frozen=True, slots=True)
class GoToMeasurement(_Msg):
    """GoToMeasurement (0x10): valid in Config (LLCP p.16)."""

    MID: ClassVar[int] = mids.GO_TO_MEASUREMENT


@dataclass(frozen=True, slots=True)
class GoToMeasurementAck(_Msg):
    """GoToMeasurementAck (0x11)."""

    MID: ClassVar[int] = mids.GO_TO_MEASUREMENT_ACK


@dataclass(frozen=True, slots=True)
class Reset(_Msg):
    """Reset (0x40): acked, then the MT reboots and sends WakeUp (LLCP p.16-17)."""

    MID: ClassVar[int] = mids.RESET


@dataclass(frozen=True, slots=True)
class ResetAck(_Msg):
    """ResetAck (0x41)."""

    MID: ClassVar[int] = mids.RESET_ACK


@dataclass(frozen=True, slots=True)
class ReqDID(_Msg):
    """ReqDID (0x00): request the device id (LLCP p.17)."""

    MID: ClassVar[int] = mids.REQ_DID


@dataclass(frozen=True, slots=True)
class ReqProductCode(_Msg):
    """ReqProductCode (0x1C) (LLCP p.18)."""

    MID: ClassVar[int] = mids.REQ_PRODUCT_CODE


@dataclass(frozen=True, slots=True)
class ReqFWRev(_Msg):
    """ReqFWRev (0x12): request the firmware revision (LLCP p.19)."""

    MID: ClassVar[int] = mids.REQ_FW_REV


@dataclass(frozen=True, slots=True)
class ReqBaudrate(_Msg):
    """ReqBaudrate (0x18 with LEN 0) (LLCP p.21)."""

    MID: ClassVar[int] = mids.BAUDRATE


@dataclass(frozen=True, slots=True)
class SetBaudrateAck(_Msg):
    """SetBaudrateAck (0x19 with LEN 0) (LLCP p.21)."""

    MID: ClassVar[int] = mids.BAUDRATE_ACK


@dataclass(frozen=True, slots=True)
class ReqOutputConfiguration(_Msg):
    """ReqOutputConfiguration (0xC0 with LEN 0) (LLCP p.30)."""

    MID: ClassVar[int] = mids.OUTPUT_CONFIGURATION


@dataclass(frozen=True, slots=True)
class DeviceID(_Msg):
    """DeviceID (0x01): U4 (1/10/100 series) or U8 (600 series) (LLCP p.17)."""

    device_id: int
    wide: bool = False
    MID: ClassVar[int] = mids.DEVICE_ID

    def payload(self) -> bytes:
        """4 or 8 bytes, big-endian."""
        return self.device_id.to_bytes(8 if self.wide else 4, "big")


@dataclass(frozen=True, slots=True)
class ProductCode(_Msg):
    """ProductCode (0x1D): ASCII, up to 20 bytes, padding stripped (LLCP p.18, notes §2)."""

    code: str
    MID: ClassVar[int] = mids.PRODUCT_CODE

    def payload(self) -> bytes:
        """The ASCII code."""
        return self.code.encode("ascii")


_FW = struct.Struct(">BBBII")


@dataclass(frozen=True, slots=True)
class FirmwareRev(_Msg):
    """FirmwareRev (0x13): major, minor, revision [, build U4, SCM ref U4] (LLCP Table 4 p.19)."""

    major: int
    minor: int
    revision: int
    build: int | None = None
    scm: int | None = None
    MID: ClassVar[int] = mids.FIRMWARE_REV

    def payload(self) -> bytes:
        """11 bytes, or 3 for old firmware (``build`` None)."""
        if self.build is None:
            return bytes((self.major, self.minor, self.revision))
        return _FW.pack(self.major, self.minor, self.revision, self.build, self.scm or 0)


@dataclass(frozen=True, slots=True)
class SetBaudrate(_Msg):
    """SetBaudrate (0x18, LEN 1): applies only after Reset (LLCP p.11, p.21)."""

    code: int
    MID: ClassVar[int] = mids.BAUDRATE

    @classmethod
    def from_bps(cls, bps: int, *, bid: int = mids.BID_MASTER) -> SetBaudrate:
        """The message for ``bps`` bits/s (LLCP Table 7 p.22); KeyError if unsupported."""
        return cls(mids.BAUD_FOR_BPS[bps], bid=bid)

    @property
    def bps(self) -> int | None:
        """Bits per second, None for an unknown code."""
        return mids.BAUD_CODES.get(self.code)

    def payload(self) -> bytes:
        """One code byte."""
        return bytes((self.code,))


@dataclass(frozen=True, slots=True)
class Baudrate(_Msg):
    """Reply to ReqBaudrate (0x19, LEN 1): the current baud code."""

    code: int
    MID: ClassVar[int] = mids.BAUDRATE_ACK

    @property
    def bps(self) -> int | None:
        """Bits per second, None for an unknown code."""
        return mids.BAUD_CODES.get(self.code)

    def payload(self) -> bytes:
        """One code byte."""
        return bytes((self.code,))


def _entries(entries: Iterable[tuple[int, int]]) -> tuple[tuple[int, int], ...]:
    return tuple((int(x), int(r)) for x, r in entries)


@dataclass(frozen=True, slots=True)
class _OutputList(_Msg):
    """N x (XDI U2, output rate U2 Hz), at most 32 entries (LLCP p.30, Table 15)."""

    entries: tuple[tuple[int, int], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "entries", _entries(self.entries))

    def to_json(self) -> dict[str, Any]:
        """Entries as ``{"xdi": "0x2010", "name": "Quaternion", "rate_hz": 100}``."""
        return {"type": type(self).__name__, "bid": self.bid, "entries": [
            {"xdi": f"0x{x:04X}", "name": XDI_NAMES.get(x & 0xFFF0, "Unknown"), "rate_hz": r}
            for x, r in self.entries]}

    def payload(self) -> bytes:
        """4 bytes per entry."""
        return b"".join(struct.pack(">HH", x, r) for x, r in self.entries)


@dataclass(frozen=True, slots=True)
class SetOutputConfiguration(_OutputList):
    """SetOutputConfiguration (0xC0): rate 0 or 0xFFFF = max; ignored for time/status (p.30).

    An empty list is ReqOutputConfiguration on the wire (LEN 0 = request, LLCP p.15).
    """

    MID: ClassVar[int] = mids.OUTPUT_CONFIGURATION


@dataclass(frozen=True, slots=True)
class OutputConfiguration(_OutputList):
    """Ack of SetOutputConfiguration (0xC1): the list *actually applied* (LLCP p.30)."""

    MID: ClassVar[int] = mids.OUTPUT_CONFIGURATION_ACK


@dataclass(frozen=True, slots=True)
class Error(_Msg):
    """Error (0x42): code, possibly followed by more bytes (0x28 has 5) (LLCP p.20)."""

    code: int
    extra: bytes = b""
    MID: ClassVar[int] = mids.ERROR

    @property
    def name(self) -> str:
        """Name from LLCP Table 5 p.20, or ``Error<code>``."""
        return mids.ERROR_CODES.get(self.code, f"Error{self.code}")

    def payload(self) -> bytes:
        """Code byte, then the extra bytes."""
        return bytes((self.code,)) + bytes(self.extra)

    def to_json(self) -> dict[str, Any]:
        """JSON view with the error's name."""
        return {"type": "Error", "bid": self.bid, "code": self.code, "name": self.name,
                "extra": bytes(self.extra).hex()}


class MTData2(_Msg):
    """MTData2 (0x36): measurement data packets in wire order (LLCP p.46).

    Build one from packets, ``MTData2((PacketCounter(1), Quaternion(1, 0, 0, 0)))``, or
    from values with :meth:`from_values` (see :func:`drivers.xsens.build.ahrs_packets`).

    Frozen and compared like the other (dataclass) messages, but written by hand so
    that a decoded one builds its packet objects only when ``packets`` is first read:
    a reader that wants a few fields takes them with :meth:`pick` from the unpacked
    values (the IMU path of every replay: 100 frames a second of the log).
    """

    __slots__ = ("_lazy", "_packets")
    MID: ClassVar[int] = mids.MTDATA2
    __match_args__ = ("packets",)

    def __init__(self, packets: tuple[Packet, ...], *, bid: int = mids.BID_MASTER) -> None:
        _set_bid(self, bid)
        _set_packets(self, packets)
        _set_lazy(self, None)

    @classmethod
    def parsed(cls, bid: int, layout: Any, values: tuple[Any, ...]) -> MTData2:
        """A decoded message: ``layout.build(values)`` makes its packets when asked."""
        msg = _new(cls)
        _set_bid(msg, bid)
        _set_packets(msg, None)
        _set_lazy(msg, (layout, values))
        return msg  # type: ignore[no-any-return]

    @property
    def packets(self) -> tuple[Packet, ...]:
        """The packets, in wire order."""
        p = self._packets
        if p is None:
            layout, values = self._lazy
            p = layout.build(values)
            _set_packets(self, p)
        return p  # type: ignore[no-any-return]

    def pick(self, classes: tuple[type[Packet], ...]) -> tuple[tuple[tuple[Any, ...], int] | None,
                                                               ...]:
        """``(values, xdi)`` of the first packet of each class in ``classes`` (None if
        absent), without building packet objects when the message was decoded. The
        values are in wire order (``value_names``); a packet in fixed-point precision
        comes from its packet object (converted to float)."""
        lazy = self._lazy
        if lazy is not None:
            out = lazy[0].pick(classes)(lazy[1])
            if CONVERT not in out:
                return out  # type: ignore[no-any-return]
        items: list[Any] = []
        for cls in classes:
            p = self.get(cls)
            items.append(None if p is None else
                         (tuple(getattr(p, n) for n in value_names(cls)), p.xdi))
        return tuple(items)

    @classmethod
    def from_values(cls, *, bid: int = mids.BID_MASTER, **values: Any) -> MTData2:
        """``MTData2(ahrs_packets(**values))``: quaternion, euler_deg, acc, gyr, mag, ..."""
        return cls(ahrs_packets(**values), bid=bid)

    def get(self, cls: type[P]) -> P | None:
        """The first packet of type ``cls``, or None."""
        for p in self.packets:
            if type(p) is cls:
                return p  # type: ignore[return-value]
        return None

    def payload(self) -> bytes:
        """Encoded packets."""
        return encode_payload(self.packets)

    def to_json(self) -> dict[str, Any]:
        """``{"type": "MTData2", "packets": [{"name": ..., "xdi": ..., ...}, ...]}``."""
        out: dict[str, Any] = {"type": "MTData2"}
        if self.bid != mids.BID_MASTER:
            out["bid"] = self.bid
        out["packets"] = [packet_json(p) for p in self.packets]
        return out

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        return (self.bid, self.packets) == (other.bid, other.packets)  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((self.bid, self.packets))

    def __repr__(self) -> str:
        return f"MTData2(bid={self.bid!r}, packets={self.packets!r})"

    def __setattr__(self, name: str, value: Any) -> None:
        raise FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name: str) -> None:
        raise FrozenInstanceError(f"cannot delete field {name!r}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (_mtdata2, (self.packets, self.bid))


def _mtdata2(packets: tuple[Packet, ...], bid: int) -> MTData2:
    """Unpickle an MTData2 (its packets, never a decoder's layout)."""
    return MTData2(packets, bid=bid)


_new = object.__new__
_set_bid = _Msg.__dict__["bid"].__set__
_set_packets = MTData2.__dict__["_packets"].__set__
_set_lazy = MTData2.__dict__["_lazy"].__set__


Decode = Callable[[int, bytes], Message | None]


def _empty(cls: type[_Msg]) -> Decode:
    return lambda bid, data: cls(bid=bid) if not data else Unknown(cls.MID, bid, data)


def _by_len(empty: type[_Msg], full: Decode) -> Decode:
    return lambda bid, data: full(bid, data) if data else empty(bid=bid)


def _device_id(bid: int, data: bytes) -> Message | None:
    if len(data) not in (4, 8):
        return None
    return DeviceID(int.from_bytes(data, "big"), len(data) == 8, bid=bid)


def _fw_rev(bid: int, data: bytes) -> Message | None:
    if len(data) == _FW.size:
        return FirmwareRev(*_FW.unpack(data), bid=bid)
    if len(data) == 3:  # older firmware (ETH handles both)
        return FirmwareRev(*data, bid=bid)
    return None


def _out_cfg(cls: type[_OutputList]) -> Decode:
    def dec(bid: int, data: bytes) -> Message | None:
        if len(data) % 4:
            return None
        return cls(tuple(struct.iter_unpack(">HH", data)), bid=bid)
    return dec


def _one_byte(cls: type[SetBaudrate] | type[Baudrate]) -> Decode:
    return lambda bid, data: cls(data[0], bid=bid) if len(data) == 1 else None


#: MID -> decoder (notes §2). MTData2 is decoded by the Decoder's fast path.
DECODERS: dict[int, Decode] = {
    c.MID: _empty(c) for c in (WakeUp, WakeUpAck, GoToConfig, GoToConfigAck, GoToMeasurement,
                               GoToMeasurementAck, Reset, ResetAck, ReqDID, ReqProductCode,
                               ReqFWRev)
}
DECODERS.update({
    mids.DEVICE_ID: _device_id,
    mids.PRODUCT_CODE: lambda bid, d: ProductCode(
        d.decode("ascii", "replace").rstrip(" \x00"), bid=bid),
    mids.FIRMWARE_REV: _fw_rev,
    mids.BAUDRATE: _by_len(ReqBaudrate, _one_byte(SetBaudrate)),
    mids.BAUDRATE_ACK: _by_len(SetBaudrateAck, _one_byte(Baudrate)),
    mids.OUTPUT_CONFIGURATION: _by_len(ReqOutputConfiguration, _out_cfg(SetOutputConfiguration)),
    mids.OUTPUT_CONFIGURATION_ACK: _out_cfg(OutputConfiguration),
    mids.ERROR: lambda bid, d: Error(d[0], d[1:], bid=bid) if d else None,
})
