"""Framing table (after gpsd's test_packet.c): garbage, false preambles, bad checksums."""

from __future__ import annotations

import pytest

from drivers._core import FrameError
from drivers.xsens import (
    Decoder,
    GoToConfigAck,
    MTData2,
    PacketCounter,
    RawPacket,
    Unknown,
    WakeUp,
    build_frame,
    encode,
)
from drivers.xsens.codec import MAX_BUFFER
from tests.drivers.harness import assert_split_invariant, decode_all, messages

ACK = encode(GoToConfigAck())  # FA FF 31 00 D0
WAKE = encode(WakeUp())
BIG = encode(Unknown(0xA0, 0xFF, bytes(range(256)) * 4))  # 1024 data bytes, extended length
MAXF = encode(Unknown(0xA0, 0xFF, b"\xfa" * 2048))  # longest legal frame, full of 0xFA
DATA = encode(MTData2((PacketCounter(0xFAFA),)))


def bad_cs(frame: bytes) -> bytes:
    return frame[:-1] + bytes(((frame[-1] + 1) & 0xFF,))


def kinds(events: list[object]) -> list[str]:
    return [e.kind if isinstance(e, FrameError) else type(e).__name__ for e in events]


# (legend, stream, expected event kinds, bytes skipped)
TABLE = [
    ("clean ack", ACK, ["GoToConfigAck"], 0),
    ("leading garbage", b"hello" + ACK, ["garbage", "GoToConfigAck"], 5),
    ("garbage between", ACK + b"\x00\x11" + ACK, ["GoToConfigAck", "garbage", "GoToConfigAck"], 2),
    ("trailing garbage", ACK + b"xyz", ["GoToConfigAck", "garbage"], 3),
    ("lone preamble at end", ACK + b"\xfa", ["GoToConfigAck", "truncated"], 1),
    ("FA FA FF resync", b"\xfa" + ACK, ["garbage", "GoToConfigAck"], 1),
    ("bad checksum then good", bad_cs(ACK) + ACK, ["checksum", "GoToConfigAck"], 5),
    ("bad checksum long claim", b"\xfa\xff\x31\x03" + ACK, ["checksum", "GoToConfigAck"], 4),
    ("false preamble claims length", b"\xfa\xff\x99\x40" + ACK + WAKE + bytes(60),
     ["checksum", "GoToConfigAck", "WakeUp", "garbage"], 64),
    ("truncated at EOF", ACK + WAKE[:3], ["GoToConfigAck", "truncated"], 3),
    ("truncated extended", BIG[:600], ["truncated", "garbage", "garbage"], 600),
    ("extended length frame", BIG, ["Unknown"], 0),
    ("max extended frame of 0xFA", MAXF + ACK, ["Unknown", "GoToConfigAck"], 0),
    ("extended length 2049 oversize", b"\xfa\xff\xa0\xff\x08\x01" + ACK,
     ["oversize", "GoToConfigAck"], 6),
    ("extended length 254 false", b"\xfa\xff\xa0\xff\x00\xfe" + ACK,
     ["garbage", "GoToConfigAck"], 6),
    ("unaccepted BID", b"\xfa\x05\x31\x00\xca" + ACK, ["garbage", "GoToConfigAck"], 5),
    ("BID 0x01 accepted", build_frame(0x31, bid=0x01), ["GoToConfigAck"], 0),
    ("0xFA in MTData2 payload", DATA + DATA, ["MTData2", "MTData2"], 0),
    ("malformed MTData2", build_frame(0x36, b"\x10\x20\x05\x00"), ["malformed"], 9),
    ("malformed DeviceID", build_frame(0x01, b"\x01\x02\x03"), ["malformed"], 8),
]


@pytest.mark.parametrize(("legend", "stream", "expected", "skipped"), TABLE,
                         ids=[row[0] for row in TABLE])
def test_framing_table(legend: str, stream: bytes, expected: list[str], skipped: int) -> None:
    dec = Decoder()
    events = decode_all(lambda: dec, [stream])
    assert kinds(events) == expected, legend
    assert dec.stats.bytes_skipped == skipped
    assert sum(e.skipped for e in events if isinstance(e, FrameError)) == skipped
    assert dec.stats.messages == len(messages(events))
    assert dec.stats.bytes_in == len(stream)
    assert_split_invariant(Decoder, stream)


def test_wrong_packet_size_is_kept_raw() -> None:
    frame = build_frame(0x36, b"\x10\x20\x03\x01\x02\x03")  # PacketCounter with 3 bytes
    (msg,) = decode_all(Decoder, [frame])
    assert isinstance(msg, MTData2)
    assert msg.packets == (RawPacket(0x1020, b"\x01\x02\x03"),)
    assert encode(msg) == frame


def test_unknown_xdi_kept_raw_and_others_decoded() -> None:
    frame = build_frame(0x36, b"\x77\x70\x02\xab\xcd\x10\x20\x02\x00\x07")
    (msg,) = decode_all(Decoder, [frame])
    assert isinstance(msg, MTData2)
    assert msg.packets == (RawPacket(0x7770, b"\xab\xcd"), PacketCounter(7))


def test_dataless_command_with_data_is_unknown() -> None:
    frame = build_frame(0x30, bytes(30))  # SDK's GoToConfig burst trick (notes §2.2)
    assert decode_all(Decoder, [frame]) == [Unknown(0x30, 0xFF, bytes(30))]


def test_no_event_until_complete() -> None:
    dec = Decoder()
    for b in ACK[:-1]:
        dec.receive_data(bytes([b]))
        assert dec.next_event() is None
    dec.receive_data(ACK[-1:])
    assert dec.next_event() == GoToConfigAck()
    assert dec.next_event() is None


def test_buffer_bounded_with_overflow_event() -> None:
    dec = Decoder(max_buffer=4096)
    dec.receive_data(b"\xfa\xff\xa0\xff\x08\x00")  # waits for 2055 bytes
    for _ in range(3):
        dec.receive_data(bytes(2000))
        assert len(dec._buf) <= 4096
    events = list(dec.events())
    assert "overflow" in kinds(events)
    assert dec.stats.bytes_skipped >= 6
    assert MAX_BUFFER > 64 * 1024 + 2055  # navd decode feeds 64 KiB chunks


def test_any_bid_mode() -> None:
    frame = build_frame(0x31, bid=0x07)
    assert kinds(decode_all(Decoder, [frame])) == ["garbage"]
    assert decode_all(lambda: Decoder(bids=None), [frame]) == [GoToConfigAck(bid=7)]
    assert encode(GoToConfigAck(bid=7)) == frame


def test_build_frame_rejects_oversize() -> None:
    with pytest.raises(ValueError, match="2048"):
        build_frame(0xA0, bytes(2049))
