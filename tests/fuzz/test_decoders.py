"""Every decoder, one table: never raises, counts every byte, stays bounded, resyncs.

The drivers' own ``test_properties.py`` check each codec's particular damage
cases; these properties are the shared contract, checked the same way on all six
decoder configurations (Xsens, DVL JSON, DVL serial, SeaTrac host/beacon/monitor)
with noise built from each protocol's own alphabet and fragments of real frames.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

import drivers.seatrac as sea
from drivers._core import FrameError
from drivers.seatrac.navfix import NAVFIX_LEN, NavFix, decode_navfix, encode_navfix
from tests.drivers.harness import decode_all, messages
from tests.drivers.seatrac import examples as sea_ex
from tests.fuzz.corpus import (
    CODEC_NAMES,
    CODECS,
    FUZZ,
    Codec,
    copies_past_reach,
    queued,
    retained,
)

_DAT_RECEIVE = next(m for m in sea_ex.responses() if type(m).__name__ == "DatReceive")

#: Bytes each protocol gives meaning to; noise made of them reaches deep into the parsers.
ALPHABET = {
    "xsens": b"\xfa\xff\x01\x36\x30\x3e\x00\x04\xff\x08\x10\x20\x40\xe0",
    "waterlinked-json": b'{}[]":,\n\r 0123456789.eE-+truefalsnNaIfiy\\"\xff',
    "waterlinked-serial": b"wrcxzsupt,*0123456789abcdef.-\r\n ?!",
    "seatrac-host": b"$#0123456789ABCDEFabcdef\r\n ",
    "seatrac-beacon": b"$#0123456789ABCDEFabcdef\r\n ",
    "seatrac-monitor": b"$#0123456789ABCDEFabcdef\r\n ",
}


@st.composite
def noise(draw: st.DrawFn, codec: Codec, max_pieces: int = 12) -> bytes:
    """Garbage: random bytes, protocol characters, cut and bit-flipped real frames."""
    frames = [codec.encode(m) for m in codec.samples()]
    alphabet = ALPHABET[codec.name]
    pieces = []
    for _ in range(draw(st.integers(0, max_pieces))):
        kind = draw(st.integers(0, 3))
        if kind == 0:
            pieces.append(draw(st.binary(max_size=64)))
        elif kind == 1:
            pieces.append(bytes(draw(st.lists(st.sampled_from(alphabet), max_size=80))))
        else:
            frame = bytearray(draw(st.sampled_from(frames)))
            if kind == 2:
                frame = frame[: draw(st.integers(0, len(frame)))]
            elif frame:
                frame[draw(st.integers(0, len(frame) - 1))] ^= 1 << draw(st.integers(0, 7))
            pieces.append(bytes(frame))
    return b"".join(pieces)


def cut(data: bytes, sizes: list[int]) -> list[bytes]:
    """``data`` split at the running sums of ``sizes`` (the rest is the last chunk)."""
    chunks, i = [], 0
    for n in sizes:
        chunks.append(data[i : i + n])
        i += n
    chunks.append(data[i:])
    return [c for c in chunks if c]


def feed_checked(codec: Codec, chunks: list[bytes]) -> tuple[Any, list[Any]]:
    """Feed and drain chunk by chunk, checking the contract after every drain."""
    dec = codec.factory()
    events: list[Any] = []
    fed = 0
    for chunk in [*chunks, b""]:
        dec.receive_data(chunk)
        fed += len(chunk)
        while (ev := dec.next_event()) is not None:
            assert isinstance(ev, FrameError) or type(ev).__module__.startswith("drivers."), ev
            events.append(ev)
            assert retained(dec) <= codec.bound
        assert queued(dec) == 0, "drained decoder still holds fed bytes"
        assert dec.stats.bytes_in == fed
    assert retained(dec) == 0, "bytes stuck after EOF"
    assert dec.next_event() is None
    errors = [e for e in events if isinstance(e, FrameError)]
    assert dec.stats.messages == len(events) - len(errors)
    assert dec.stats.bytes_skipped == sum(e.skipped for e in errors)
    assert all(e.skipped > 0 for e in errors), "an error that skipped nothing"
    return dec, events


codec_names = pytest.mark.parametrize("name", CODEC_NAMES)


@codec_names
@FUZZ
@given(data=st.data())
def test_noise_never_raises_and_is_accounted(name: str, data: st.DataObject) -> None:
    """Any noise, in any chunking: only events, every byte counted, window bounded."""
    codec = CODECS[name]
    raw = data.draw(noise(codec))
    sizes = data.draw(st.lists(st.integers(1, 300), max_size=20))
    feed_checked(codec, cut(raw, sizes))


@codec_names
@FUZZ
@given(data=st.data())
def test_intact_frame_after_garbage_is_decoded(name: str, data: st.DataObject) -> None:
    """Resync: whatever precedes it, a frame beyond the damage's reach comes back."""
    codec = CODECS[name]
    prefix = data.draw(noise(codec))
    msg = data.draw(st.sampled_from(codec.samples()))
    frame = codec.encode(msg)
    stream = prefix + frame * copies_past_reach(codec, frame)
    sizes = data.draw(st.lists(st.integers(1, 200), max_size=10))
    _, events = feed_checked(codec, cut(stream, sizes))
    assert messages(events)[-1:] == [msg]


@codec_names
@FUZZ
@given(data=st.data())
def test_frames_before_the_damage_all_come_back(name: str, data: st.DataObject) -> None:
    """Damage never reaches backwards: every frame before it decodes, in order."""
    codec = CODECS[name]
    msgs = data.draw(st.lists(st.sampled_from(codec.samples()), min_size=1, max_size=8))
    tail = data.draw(noise(codec))
    stream = b"".join(codec.encode(m) for m in msgs) + tail
    _, events = feed_checked(codec, [stream])
    assert messages(events)[: len(msgs)] == msgs


@codec_names
@FUZZ
@given(data=st.data())
def test_decoding_is_independent_of_chunking(name: str, data: st.DataObject) -> None:
    """Same bytes, any chunk boundaries: the same messages (and errors, where promised)."""
    codec = CODECS[name]
    parts = data.draw(st.lists(st.one_of(
        st.sampled_from(codec.samples()).map(codec.encode), noise(codec, max_pieces=3)),
        max_size=8))
    stream = b"".join(parts)
    whole = decode_all(codec.factory, [stream])
    split = decode_all(codec.factory, cut(stream, data.draw(
        st.lists(st.integers(1, 97), min_size=1, max_size=30))))
    bytewise = decode_all(codec.factory, [stream[i : i + 1] for i in range(len(stream))])
    assert messages(split) == messages(whole) == messages(bytewise)
    if codec.chunk_exact:
        assert split == whole == bytewise


@codec_names
def test_feeding_after_eof_is_misuse_or_ignored(name: str) -> None:
    """``receive_data`` after ``b""`` is misuse: a documented error, never a bad state."""
    dec = CODECS[name].factory()
    dec.receive_data(b"")
    try:
        dec.receive_data(b"\xfa$#wr{\n")
    except (RuntimeError, ValueError):
        return  # Water Linked: RuntimeError, SeaTrac: ValueError (documented misuse)
    while dec.next_event() is not None:  # Xsens accepts it: still only events
        pass


# --------------------------------------------------------------------------- navfix

@FUZZ
@given(st.binary(max_size=40))
def test_navfix_decode_never_raises(payload: bytes) -> None:
    """Any DAT payload is a fix or ``None`` (a foreign packet), never an exception."""
    fix = decode_navfix(payload)
    assert fix is None or isinstance(fix, NavFix)


@FUZZ
@given(st.binary(min_size=NAVFIX_LEN - 2, max_size=NAVFIX_LEN - 2), st.integers(0, 1))
def test_navfix_accepted_payloads_reencode_identically(rest: bytes, local: int) -> None:
    """Whatever ``decode_navfix`` accepts, ``encode_navfix`` writes back byte for byte."""
    payload = bytes((0xA1, local)) + rest
    fix = decode_navfix(payload)
    if fix is not None:
        assert encode_navfix(fix) == payload


@FUZZ
@given(st.binary(max_size=sea.MAX_DAT_PACKET))
def test_navfix_inside_dat_receive_survives_the_codec(payload: bytes) -> None:
    """A DAT_RECEIVE carrying any payload decodes, and reading it as a navfix never raises."""
    framed = sea.encode(replace(_DAT_RECEIVE, packet_data=payload))
    got = messages(decode_all(sea.Decoder, [framed]))
    assert [m.packet_data for m in got] == [payload]
    fix = decode_navfix(got[0].packet_data)
    assert fix is None or isinstance(fix, NavFix)
