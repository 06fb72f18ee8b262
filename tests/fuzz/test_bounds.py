"""Security bounds: 10 MB of adversarial input, whole and in small chunks.

Every input buffer is bounded: an endless JSON string, an Xsens preamble then
junk, a SeaTrac line with no CRLF, a raw log whose header never ends. Memory is
measured with ``tracemalloc`` (what the decoder still holds once drained, and the
peak while streaming). Time is checked by counting work, not by the clock: bytes
moved into each parse window (each byte must enter once) and profiler call
events, which must grow linearly with the input.
"""

from __future__ import annotations

import sys
import tracemalloc
import types
import zlib
from collections.abc import Callable, Iterator
from typing import Any

import pytest

import drivers._core.buffer as core_buffer
import navd.rawlog as rawlog
from tests.fuzz.corpus import CODECS, queued, retained, window_capacity

TEN_MB = 10 * 1024 * 1024
CHUNK = 4096
#: Peak allowance over the window bound: interpreter noise, one chunk in flight, and the
#: events parsed from one window (the DVL JSON tail parser holds a window's objects).
SLACK = 2 * 1024 * 1024
ONE_MB = 1024 * 1024

#: case -> (codec, head, filler, size): ``head`` once, then ``filler`` up to ``size`` bytes.
#: The two cases that yield an event every 7 bytes use 1 MB to keep CI fast.
ADVERSARIAL: dict[str, tuple[str, bytes, bytes, int]] = {
    "json-endless-string": ("waterlinked-json", b'{"time": "', b"x", TEN_MB),
    "json-endless-braces": ("waterlinked-json", b"", b'{"a":[{"b":', TEN_MB),
    "json-objects-no-newline": ("waterlinked-json", b"", b'{"a":1}', ONE_MB),
    "serial-endless-line": ("waterlinked-serial", b"wrz,", b"1.0,", TEN_MB),
    "xsens-preamble-then-junk": ("xsens", b"\xfa\xff\x36\xff\x08\x00", b"\x55", TEN_MB),
    "xsens-false-max-frames": ("xsens", b"", b"\xfa\xff\x36\xff\x08\x00\x01", ONE_MB),
    "seatrac-dollar-no-crlf": ("seatrac-host", b"$", b"0123456789ABCDEF", TEN_MB),
    "seatrac-hash-no-crlf": ("seatrac-beacon", b"#", b"0123456789ABCDEF", TEN_MB),
    "seatrac-banner-no-newline": ("seatrac-monitor", b"", b"SEATRAC BOOT ", TEN_MB),
}


def stream(head: bytes, filler: bytes, total: int, chunk: int) -> Iterator[bytes]:
    """``head + filler*...`` cut into ``chunk``-byte pieces, generated lazily."""
    block = head + filler * (chunk // len(filler) + 2)
    yield block[:chunk]
    sent = chunk
    offset = len(head) % len(filler)
    body = filler * (chunk // len(filler) + 2)
    while sent < total:
        start = (offset + sent - len(head)) % len(filler)
        piece = body[start : start + min(chunk, total - sent)]
        yield piece
        sent += len(piece)


def drain(dec: Any) -> int:
    n = 0
    while dec.next_event() is not None:
        n += 1
    return n


@pytest.mark.parametrize("case", sorted(ADVERSARIAL))
def test_ten_megabytes_in_small_chunks_stay_bounded(case: str) -> None:
    """Streaming 10 MB in 4 KiB chunks: the peak never exceeds the decoder's bound."""
    name, head, filler, size = ADVERSARIAL[case]
    codec = CODECS[name]
    dec = codec.factory()
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        for piece in stream(head, filler, size, CHUNK):
            dec.receive_data(piece)
            drain(dec)
            assert retained(dec) <= codec.bound
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    assert dec.stats.bytes_in == size
    assert peak <= codec.bound + SLACK, f"peak {peak} bytes"
    dec.receive_data(b"")
    drain(dec)
    assert retained(dec) == 0


@pytest.mark.parametrize("case", sorted(ADVERSARIAL))
def test_ten_megabytes_in_one_go_leave_nothing_behind(case: str) -> None:
    """One 10 MB ``receive_data``: once drained, the decoder's buffers (capacity, not
    length: ``sys.getsizeof``) are back within its bound and nothing stays queued.

    The Xsens decoder drops all but its last ``MAX_BUFFER`` bytes at once, as it
    documents (an ``overflow`` FrameError); the others queue the caller's chunk
    and move it through the window piece by piece.
    """
    name, head, filler, _ = ADVERSARIAL[case]
    codec = CODECS[name]
    data = b"".join(stream(head, filler, TEN_MB, ONE_MB))
    dec = codec.factory()
    dec.receive_data(data)
    drain(dec)
    assert dec.stats.bytes_in == TEN_MB
    assert queued(dec) == 0
    assert retained(dec) <= codec.bound
    assert window_capacity(dec) <= 2 * codec.bound + 4096


def count_window_bytes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Count every byte that enters any ReceiveBuffer (a parse window)."""
    moved = [0]
    original = core_buffer.ReceiveBuffer.feed

    def feed(self: Any, data: bytes) -> int:
        moved[0] += len(data)
        return original(self, data)

    monkeypatch.setattr(core_buffer.ReceiveBuffer, "feed", feed)
    return moved


@pytest.mark.parametrize("case", sorted(ADVERSARIAL))
def test_each_byte_enters_the_window_once(case: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """No re-buffering: bytes moved into the parse window == bytes fed."""
    moved = count_window_bytes(monkeypatch)
    name, head, filler, _ = ADVERSARIAL[case]
    dec = CODECS[name].factory()
    for piece in stream(head, filler, 2 * ONE_MB, CHUNK):
        dec.receive_data(piece)
        drain(dec)
    assert moved[0] == 2 * ONE_MB


def calls(run: Callable[[], None]) -> int:
    """Profiler events (Python and C calls) made by ``run``: a clock-free work count."""
    n = [0]

    def prof(frame: Any, event: str, arg: Any) -> None:
        n[0] += 1

    sys.setprofile(prof)
    try:
        run()
    finally:
        sys.setprofile(None)
    return n[0]


@pytest.mark.parametrize("case", sorted(ADVERSARIAL))
def test_work_grows_linearly(case: str) -> None:
    """Twice the adversarial input costs at most ~twice the calls."""
    name, head, filler, _ = ADVERSARIAL[case]

    def run(total: int) -> Callable[[], None]:
        def go() -> None:
            dec = CODECS[name].factory()
            for piece in stream(head, filler, total, CHUNK):
                dec.receive_data(piece)
                drain(dec)
            dec.receive_data(b"")
            drain(dec)
        return go

    small, big = calls(run(256 * 1024)), calls(run(512 * 1024))
    assert big <= 2.2 * small + 200, (small, big)


# --------------------------------------------------------------------------- raw log

def read_stream(pieces: Iterator[bytes]) -> rawlog.RawLogReader:
    r = rawlog.RawLogReader()
    for piece in pieces:
        for _ in r.feed(piece):
            pass
        assert len(r._buf) <= rawlog.MAX_PAYLOAD + 22 + CHUNK
    r.close()
    return r


def test_rawlog_header_that_never_ends_is_bounded() -> None:
    """A header line with no newline: the reader gives up on it and stays bounded."""
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        r = read_stream(stream(b"#navd-rawlog v1 {", b"x", TEN_MB, CHUNK))
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    assert r.stats.records == 0
    assert peak <= rawlog.MAX_PAYLOAD + SLACK


def test_rawlog_junk_in_one_go_leaves_nothing_behind() -> None:
    """10 MB of junk after a header in one ``feed``: the buffer is emptied as it goes."""
    r = rawlog.RawLogReader()
    for _ in r.feed(rawlog.header_line() + b"\xab" * TEN_MB):
        pass
    assert len(r._buf) <= 1
    assert r.stats.bytes_skipped >= TEN_MB - 1


def count_crc_bytes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Count the bytes the reader runs CRC-32 over."""
    n = [0]

    def crc32(data: Any, value: int = 0) -> int:
        n[0] += len(data)
        return zlib.crc32(data, value)

    monkeypatch.setattr(rawlog, "zlib", types.SimpleNamespace(crc32=crc32))
    return n


def test_rawlog_checks_each_valid_record_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """An intact log is checksummed once: CRC bytes ~ log bytes."""
    body = b"".join(rawlog.encode_record(rawlog.RecordKind.DATA, 0, i, b"x" * 1000)
                    for i in range(2000))
    crc = count_crc_bytes(monkeypatch)  # after encoding: the writer uses zlib too
    read_stream(iter([rawlog.header_line(), *(body[i : i + CHUNK]
                                            for i in range(0, len(body), CHUNK))]))
    assert crc[0] <= len(body) + 2000 * 20  # each record once, plus its 18-byte header CRC


def test_rawlog_false_max_length_headers_cost_linear_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """A false MAGIC claiming ~1 MiB is rejected by its header CRC, not waited for.

    A 20-byte false header every 20 bytes makes the reader checksum ~1 MiB per
    candidate and advance one byte: 2 MiB of such input costs ~1e11 CRC bytes
    (minutes). Bytes checksummed must stay a small multiple of bytes read.
    """
    crc = count_crc_bytes(monkeypatch)
    fake = rawlog.MAGIC + bytes(4) + bytes(8) + (rawlog.MAX_PAYLOAD - 1).to_bytes(4, "little")
    total = 2 * 1024 * 1024 + 64 * 1024
    data = rawlog.header_line() + fake * (total // len(fake))
    r = rawlog.RawLogReader()
    for i in range(0, len(data), 1 << 16):
        for _ in r.feed(data[i : i + (1 << 16)]):
            pass
        assert crc[0] <= 8 * len(data), f"{crc[0]} CRC bytes for {i} bytes read"
