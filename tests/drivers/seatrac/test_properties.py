"""Hypothesis: random, truncated and bit-flipped streams never raise, resync, stay bounded."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

import drivers.seatrac as s
from drivers._core import FrameError
from tests.drivers.harness import decode_all, messages
from tests.drivers.seatrac import examples as ex

FRAMES = [s.encode(m) for m in ex.responses()]
MSGS = ex.responses()
SMALL = 3 * s.MAX_LINE
PROPS = settings(max_examples=200, deadline=None)


def drain(dec: s.Decoder) -> list[object]:
    """Every event the decoder can give now, checking the buffer bound after each."""
    out = []
    while (ev := dec.next_event()) is not None:
        assert dec.buffered() <= SMALL
        out.append(ev)
    return out


@PROPS
@given(st.binary(max_size=3000), st.sampled_from(["host", "beacon", "monitor"]))
def test_random_bytes_never_raise(data: bytes, role: s.Role) -> None:
    """Any byte string gives only messages and FrameErrors."""
    evs = decode_all(lambda: s.Decoder(role, max_buffer=SMALL), [data])
    assert all(isinstance(e, (s.Message, FrameError)) for e in evs)


@PROPS
@given(st.lists(st.sampled_from(list(b"$#0123456789ABCDEFabcdef\r\nxyz")), max_size=2000),
       st.integers(1, 50))
def test_frame_alphabet_noise(chars: list[int], size: int) -> None:
    """Noise made of frame characters, fed in chunks, never raises or grows."""
    data = bytes(chars)
    dec = s.Decoder(max_buffer=SMALL)
    for i in range(0, len(data), size):
        dec.receive_data(data[i : i + size])
        drain(dec)
    dec.receive_data(b"")
    drain(dec)
    assert dec.buffered() == 0


@PROPS
@given(st.integers(0, len(FRAMES) - 1), st.binary(max_size=200), st.integers(0, 10**6))
def test_recovers_after_damage(idx: int, junk: bytes, cut: int) -> None:
    """After a truncated frame plus arbitrary junk, the next intact frame decodes.

    Whatever the junk holds, the next frame's ``$`` ends the damaged part, since
    a sync char only ever starts a message (DG-p.26): that is what resync uses.
    """
    victim = FRAMES[idx]
    damaged = victim[: cut % len(victim)] + junk
    got = messages(decode_all(lambda: s.Decoder(), [damaged + FRAMES[idx - 1]]))
    assert got[-1:] == [MSGS[idx - 1]]


@PROPS
@given(st.lists(st.integers(0, len(FRAMES) - 1), min_size=1, max_size=8),
       st.data())
def test_bit_flips_lose_only_the_hit_frame(order: list[int], data: st.DataObject) -> None:
    """Flipping one bit loses at most the frame it lands in (and maybe its neighbour).

    A flip can turn a char into LF, ``$`` or ``#`` and so split a frame, or turn
    the LF into something else and join two lines: every other frame survives.
    """
    frames = [FRAMES[i] for i in order]
    stream = bytearray(b"".join(frames))
    pos = data.draw(st.integers(0, len(stream) - 1))
    stream[pos] ^= 1 << data.draw(st.integers(0, 7))
    got = messages(decode_all(lambda: s.Decoder(), [bytes(stream)]))
    # Which frame was hit?
    starts = [sum(len(f) for f in frames[:k]) for k in range(len(frames) + 1)]
    hit = max(k for k in range(len(frames)) if starts[k] <= pos)
    expected_min = [MSGS[i] for k, i in enumerate(order) if k not in (hit, hit + 1)]
    it = iter(got)
    assert all(m in it for m in expected_min)  # a subsequence of what was decoded
    assert len(got) <= len(frames)


@PROPS
@given(st.lists(st.sampled_from(FRAMES), max_size=6), st.integers(1, 40))
def test_chunking_never_changes_events(frames: list[bytes], size: int) -> None:
    """Events, errors included, do not depend on chunk boundaries."""
    data = b"garbage\r\n".join(frames) + b"tail"
    whole = decode_all(lambda: s.Decoder(), [data])
    chunks = [data[i : i + size] for i in range(0, len(data), size)]
    assert decode_all(lambda: s.Decoder(), chunks) == whole
