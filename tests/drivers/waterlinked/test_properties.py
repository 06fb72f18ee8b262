"""Hypothesis: random, truncated and bit-flipped streams never raise, resync, stay bounded."""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from drivers._core import FrameError
from drivers.waterlinked import (
    MAX_LINE,
    MAX_SERIAL_LINE,
    Decoder,
    SerialDecoder,
    encode,
    encode_serial,
)
from tests.drivers.harness import chunked, messages
from tests.drivers.waterlinked import samples as s

SETTINGS = settings(max_examples=200, deadline=None)
TRANSPORTS: list[tuple[Callable[[], Any], Callable[[Any], bytes], tuple[Any, ...], int]] = [
    (Decoder, encode, s.JSON_MESSAGES, MAX_LINE + 64 * 1024 + 1),
    (SerialDecoder, encode_serial, s.SERIAL_MESSAGES, 2 * MAX_SERIAL_LINE + 2),
]


def run(factory: Callable[[], Any], chunks: list[bytes], bound: int) -> list[Any]:
    """Decode, checking after every chunk that the decoder stays bounded."""
    dec = factory()
    out: list[Any] = []
    for chunk in [*chunks, b""]:
        dec.receive_data(chunk)
        while (ev := dec.next_event()) is not None:
            assert isinstance(ev, FrameError) or type(ev).__module__.startswith("drivers.")
            out.append(ev)
        assert len(dec._buf) <= bound
        assert not dec._out
        assert not dec._pending
    errors = [e for e in out if isinstance(e, FrameError)]
    assert dec.stats.messages == len(out) - len(errors)
    assert dec.stats.bytes_skipped == sum(e.skipped for e in errors)
    return out


def is_subsequence(want: list[Any], got: list[Any]) -> bool:
    it = iter(got)
    return all(any(w == g for g in it) for w in want)


def stream(transport: int, picks: list[int]) -> tuple[list[Any], bytes, list[int]]:
    """Messages, their bytes, and each line's start offset."""
    _, enc, pool, _ = TRANSPORTS[transport]
    msgs = [pool[i % len(pool)] for i in picks]
    lines = [enc(m) for m in msgs]
    starts, pos = [], 0
    for line in lines:
        starts.append(pos)
        pos += len(line)
    return msgs, b"".join(lines), starts


transport_st = st.integers(0, 1)
picks_st = st.lists(st.integers(0, 1000), min_size=1, max_size=12)
chunk_st = st.integers(1, 97)


@SETTINGS
@given(transport=transport_st, data=st.binary(max_size=3000), size=chunk_st)
def test_random_bytes_never_raise(transport: int, data: bytes, size: int) -> None:
    factory, _, _, bound = TRANSPORTS[transport]
    run(factory, chunked(data, size), bound)


@SETTINGS
@given(transport=transport_st, picks=picks_st, flips=st.lists(st.tuples(
    st.integers(0, 10**6), st.integers(0, 7)), min_size=1, max_size=3), size=chunk_st)
def test_bit_flips_lose_only_the_damaged_lines(transport: int, picks: list[int],
                                               flips: list[tuple[int, int]], size: int) -> None:
    factory, _, _, bound = TRANSPORTS[transport]
    msgs, data, starts = stream(transport, picks)
    buf = bytearray(data)
    damaged: set[int] = set()
    for where, bit in flips:
        pos = where % len(buf)
        buf[pos] ^= 1 << bit
        line = bisect_right(starts, pos) - 1
        damaged |= {line, line + 1}  # a flipped terminator merges the next line
    got = messages(run(factory, chunked(bytes(buf), size), bound))
    want = [m for i, m in enumerate(msgs) if i not in damaged]
    assert is_subsequence(want, got)


@SETTINGS
@given(transport=transport_st, picks=picks_st, cut=st.tuples(st.integers(0, 10**6),
                                                              st.integers(0, 400)),
       size=chunk_st)
def test_cut_out_bytes_resync(transport: int, picks: list[int], cut: tuple[int, int],
                              size: int) -> None:
    factory, _, _, bound = TRANSPORTS[transport]
    msgs, data, starts = stream(transport, picks)
    a = cut[0] % len(data)
    b = min(len(data), a + cut[1])
    got = messages(run(factory, chunked(data[:a] + data[b:], size), bound))
    first, last = bisect_right(starts, a) - 1, bisect_right(starts, b) - 1
    want = msgs[:first] + msgs[last + 2:] if b > a else msgs
    assert is_subsequence(want, got)


@SETTINGS
@given(transport=transport_st, picks=picks_st, where=st.integers(0, 10**6),
       junk=st.binary(min_size=1, max_size=200), size=chunk_st)
def test_inserted_garbage_resync(transport: int, picks: list[int], where: int, junk: bytes,
                                 size: int) -> None:
    factory, _, _, bound = TRANSPORTS[transport]
    msgs, data, starts = stream(transport, picks)
    pos = where % (len(data) + 1)
    got = messages(run(factory, chunked(data[:pos] + junk + data[pos:], size), bound))
    line = bisect_right(starts, pos) - 1
    want = [m for i, m in enumerate(msgs) if i not in (line - 1, line, line + 1)]
    assert is_subsequence(want, got)


@SETTINGS
@given(transport=transport_st, picks=picks_st, cut=st.integers(0, 10**6))
def test_truncated_stream_keeps_complete_lines(transport: int, picks: list[int],
                                               cut: int) -> None:
    factory, _, _, bound = TRANSPORTS[transport]
    msgs, data, starts = stream(transport, picks)
    end = cut % (len(data) + 1)
    events = run(factory, [data[:end]], bound)
    ends = [*starts[1:], len(data)]
    whole = [m for m, line_end in zip(msgs, ends, strict=True) if line_end <= end]
    assert is_subsequence(whole, messages(events))
    for e in events:
        if isinstance(e, FrameError):
            assert e.kind in ("truncated", "malformed", "garbage", "checksum")


def test_long_garbage_without_newline_is_bounded() -> None:
    for factory, enc, pool, bound in TRANSPORTS:
        data = b"x" * 300_000 + b"\n" + enc(pool[0])
        got = run(factory, chunked(data, 4096), bound)
        assert messages(got) == [pool[0]]
        assert sum(e.skipped for e in got if isinstance(e, FrameError)) == 300_001
