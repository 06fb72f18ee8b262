"""The shared codec core: bounded buffer, CRCs, JSON view."""

from __future__ import annotations

import enum
import math
import struct
from dataclasses import dataclass

import pytest
from hypothesis import given
from hypothesis import strategies as st

from drivers._core import ReceiveBuffer, json_as_int, to_jsonable
from drivers._core.crc import crc8_07, crc16_arc
from drivers._core.jsonable import shortest_f32


def test_crc_check_values() -> None:
    # The catalogue check values of both CRCs over "123456789".
    assert crc16_arc(b"123456789") == 0xBB3D
    assert crc8_07(b"123456789") == 0xF4


def test_crc_is_incremental() -> None:
    data = b"#4002\r\n$SYS_INFO"
    assert crc16_arc(data[7:], crc16_arc(data[:7])) == crc16_arc(data)


def test_buffer_stays_bounded_and_reports_dropped_bytes() -> None:
    buf = ReceiveBuffer(8)
    assert buf.feed(b"12345") == 0
    assert buf.feed(b"6789AB") == 3
    assert bytes(buf) == b"456789AB"
    assert buf.consume(2) == b"45"
    assert buf.find(b"9") == 3
    buf.discard(1)
    assert bytes(buf) == b"789AB"
    assert not buf.eof
    buf.feed(b"")
    assert buf.eof


class _Id(enum.IntEnum):
    A = 3


class _Name(enum.IntEnum):
    B = 4


json_as_int(_Id)


@dataclass(frozen=True)
class _Msg:
    ident: _Id
    kind: _Name
    data: bytes
    x: float
    _private: int = 0


def test_jsonable_renders_enums_bytes_and_non_finite() -> None:
    doc = to_jsonable(_Msg(_Id.A, _Name.B, b"\x01\xff", math.nan))
    assert doc == {"type": "_Msg", "ident": 3, "kind": "B", "data": "01ff", "x": "NaN"}
    assert to_jsonable([math.inf, -math.inf]) == ["Infinity", "-Infinity"]


@pytest.mark.parametrize(("x", "want"), [(0.01, 0.01), (9.79, 9.79), (1.0, 1.0), (-0.45, -0.45)])
def test_shortest_f32_gives_the_value_the_device_sent(x: float, want: float) -> None:
    widened = struct.unpack(">f", struct.pack(">f", x))[0]
    assert widened != want or x == widened
    assert shortest_f32(widened) == want


@given(st.floats(width=32, allow_nan=False, allow_infinity=False))
def test_shortest_f32_is_the_same_float32(x: float) -> None:
    y = shortest_f32(x)
    assert struct.pack(">f", y) == struct.pack(">f", x)
    assert len(repr(y)) <= len(repr(x))
