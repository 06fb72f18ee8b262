"""Binary payload helpers: a bounds-checked reader and table-driven records.

A *record* is a frozen, slotted dataclass whose wire form is one little-endian
``struct`` layout (DG-p.26: "multi-byte integers are little-endian"). Its class
attributes say how each raw field maps to a physical value:

* ``1`` — kept as the raw integer (counters, flags, ids, ms, mV ...);
* a number ``d`` — physical = raw / d (``10`` turns deci-units into units);
* an ``IntEnum`` subclass — the member, or the raw int if no member has it.

Short payloads raise the private :class:`Short`, which the codec turns into a
``FrameError("malformed")``; it never leaves the package.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import fields
from enum import IntEnum
from functools import partial
from typing import Any, ClassVar, Self

from drivers.seatrac.enums import enum_or_int

Conv = int | float | type[IntEnum]


class Short(Exception):
    """The payload ended before its layout did (internal to the codec)."""


class Reader:
    """A cursor over one frame's payload."""

    __slots__ = ("buf", "pos")

    def __init__(self, buf: bytes) -> None:
        self.buf = buf
        self.pos = 0

    def remaining(self) -> int:
        """Bytes left after the cursor."""
        return len(self.buf) - self.pos

    def take(self, st: struct.Struct) -> tuple[Any, ...]:
        """Unpack ``st`` at the cursor and advance."""
        end = self.pos + st.size
        if end > len(self.buf):
            raise Short(f"need {st.size} bytes at offset {self.pos}, have {self.remaining()}")
        vals = st.unpack_from(self.buf, self.pos)
        self.pos = end
        return vals

    def raw(self, n: int) -> bytes:
        """The next ``n`` bytes."""
        end = self.pos + n
        if end > len(self.buf):
            raise Short(f"need {n} bytes at offset {self.pos}, have {self.remaining()}")
        out = self.buf[self.pos : end]
        self.pos = end
        return out

    def u8(self) -> int:
        """One unsigned byte."""
        if self.pos >= len(self.buf):
            raise Short(f"need 1 byte at offset {self.pos}")
        self.pos += 1
        return self.buf[self.pos - 1]

    def optional_u8(self) -> int | None:
        """A trailing byte newer firmware appends (LOCAL_FLAG, BOARD_REV), or None."""
        return self.u8() if self.pos < len(self.buf) else None

    def packet(self) -> bytes:
        """``PACKET_LEN u8`` then that many bytes (DG-p.116)."""
        return self.raw(self.u8())


def pack_packet(data: bytes, limit: int = 255) -> bytes:
    """``PACKET_LEN`` + ``data``; raises ``ValueError`` (misuse) over ``limit``."""
    if len(data) > limit:
        raise ValueError(f"packet of {len(data)} bytes exceeds {limit}")
    return bytes((len(data),)) + bytes(data)


def _ident(v: Any) -> Any:
    return v


def _dec(conv: Conv) -> Callable[[Any], Any]:
    if isinstance(conv, type):
        return partial(enum_or_int, conv)
    if conv == 1:
        return _ident
    return lambda v: v / conv


def _enc(conv: Conv) -> Callable[[Any], Any]:
    if isinstance(conv, type):
        return int
    if conv == 1:
        return _ident
    return lambda v: round(v * conv)


class Record:
    """Base of the fixed-layout dataclasses (see the module docstring)."""

    __slots__ = ()
    FMT: ClassVar[str] = "<"
    CONV: ClassVar[tuple[Conv, ...]] = ()
    _ST: ClassVar[struct.Struct]
    _DEC: ClassVar[tuple[Callable[[Any], Any], ...]]
    _ENC: ClassVar[tuple[Callable[[Any], Any], ...]]
    _names: ClassVar[tuple[str, ...]]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls._ST = struct.Struct(cls.FMT)
        cls._DEC = tuple(_dec(c) for c in cls.CONV)
        cls._ENC = tuple(_enc(c) for c in cls.CONV)

    @classmethod
    def read(cls, r: Reader) -> Self:
        """Decode one record at the reader's cursor."""
        vals = r.take(cls._ST)
        return cls(*[f(v) for f, v in zip(cls._DEC, vals, strict=True)])

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Dataclass field names in wire order (cached per class)."""
        names: tuple[str, ...] | None = cls.__dict__.get("_names")
        if names is None:
            names = tuple(f.name for f in fields(cls))  # type: ignore[arg-type]
            cls._names = names
        return names

    def pack(self) -> bytes:
        """The record's wire bytes."""
        names = self.field_names()
        vals = [f(getattr(self, n)) for f, n in zip(self._ENC, names, strict=True)]
        return self._ST.pack(*vals)


class Message(Record):
    """Base of every SeaTrac message: ``CID`` and the ``SYNC`` it travels under.

    ``SYNC`` is ``b"#"`` for host commands and ``b"$"`` for what the beacon sends
    (DG-p.25/26). ``read`` decodes the payload after the CID; ``pack`` encodes it.
    """

    __slots__ = ()
    CID: ClassVar[int]
    SYNC: ClassVar[bytes] = b"$"


def decoders(convs: tuple[Conv, ...]) -> tuple[Callable[[Any], Any], ...]:
    """Raw -> physical converters for a layout's fields."""
    return tuple(_dec(c) for c in convs)


def encoders(convs: tuple[Conv, ...]) -> tuple[Callable[[Any], Any], ...]:
    """Physical -> raw converters for a layout's fields."""
    return tuple(_enc(c) for c in convs)
