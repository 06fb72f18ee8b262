"""The raw log format: round trip, torn tails, corruption, rotation-friendly streams."""

from __future__ import annotations

import io

from hypothesis import given, settings
from hypothesis import strategies as st

from navd.rawlog import RawLogReader, RawLogWriter, RecordKind, StreamInfo, encode_record


def _log(records: list[tuple[int, int, bytes, bool]]) -> bytes:
    buf = io.BytesIO()
    w = RawLogWriter(buf, [StreamInfo(0, "imu", "xsens", "serial:/dev/x"),
                           StreamInfo(1, "dvl", "waterlinked")], meta={"test": True})
    for stream, t_ns, data, tx in records:
        w.data(stream, t_ns, data, tx)
    w.note(99, {"event": "end"})
    return buf.getvalue()


def _read(raw: bytes, chunk: int = 1 << 20) -> tuple[list, RawLogReader]:
    r = RawLogReader()
    out = []
    for i in range(0, len(raw), chunk):
        out.extend(r.feed(raw[i : i + chunk]))
    r.close()
    return out, r


def test_round_trip_with_header_streams_and_notes() -> None:
    raw = _log([(0, 10, b"\xfa\xff\x36", False), (1, 20, b'{"a":1}\n', False),
                (0, 30, b"\xfa\xff\x30\x00\xd1", True)])
    assert raw.startswith(b"#navd-rawlog v1 {")
    recs, r = _read(raw)
    data = [x for x in recs if x.kind is RecordKind.DATA]
    assert [(x.stream, x.t_ns, x.payload, x.tx) for x in data] == [
        (0, 10, b"\xfa\xff\x36", False), (1, 20, b'{"a":1}\n', False),
        (0, 30, b"\xfa\xff\x30\x00\xd1", True)]
    assert r.header["test"] is True
    assert r.streams[0].protocol == "xsens"
    assert r.streams[1].name == "dvl"
    assert recs[-1].kind is RecordKind.NOTE
    assert r.stats.corrupt_records == 0
    assert r.stats.truncated_tail_bytes == 0


def test_torn_tail_keeps_every_complete_record() -> None:
    raw = _log([(0, i, bytes([i]) * 50, False) for i in range(10)])
    # Cut in the middle of the NOTE record: all ten data records survive.
    recs, r = _read(raw[:-5])
    assert len([x for x in recs if x.kind is RecordKind.DATA]) == 10
    assert r.stats.truncated_tail_bytes > 0


def test_corrupt_record_is_skipped_and_counted() -> None:
    raw = bytearray(_log([(0, i, b"abcdefgh", False) for i in range(5)]))
    second = raw.find(encode_record(RecordKind.DATA, 0, 1, b"abcdefgh"))
    raw[second + 20] ^= 0xFF  # damage the payload of record t_ns=1
    recs, r = _read(bytes(raw))
    assert [x.t_ns for x in recs if x.kind is RecordKind.DATA] == [0, 2, 3, 4]
    assert r.stats.corrupt_records >= 1


@settings(max_examples=100, deadline=None)
@given(st.lists(st.binary(min_size=1, max_size=300), min_size=1, max_size=20),
       st.integers(1, 97))
def test_chunked_reading_equals_whole(payloads: list[bytes], chunk: int) -> None:
    raw = _log([(0, i, p, False) for i, p in enumerate(payloads)])
    whole, _ = _read(raw)
    split, _ = _read(raw, chunk)
    assert whole == split
    assert [x.payload for x in whole if x.kind is RecordKind.DATA] == payloads


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=2000))
def test_garbage_never_raises(junk: bytes) -> None:
    recs, r = _read(b"#navd-rawlog v1 {}\n" + junk)
    assert r.stats.records == len(recs)
