"""Raw-log reader under random bytes, corruption, truncation and chunking.

``tests/test_rawlog.py`` covers intact logs in chunks and garbage after a header;
these properties damage *valid* logs (bit flips, cut-outs, inserted junk, torn
tails) and check that nothing intact is lost on either side of the damage.
"""

from __future__ import annotations

import io

from hypothesis import given
from hypothesis import strategies as st

from navd.rawlog import (
    _CRC,
    _REC,
    MAX_PAYLOAD,
    RawLogReader,
    RawLogWriter,
    Record,
    RecordKind,
    StreamInfo,
)
from tests.fuzz.corpus import FUZZ, FUZZ_FEW, is_subsequence

RECORD_OVERHEAD = _REC.size + _CRC.size
#: The most a false record header can make the reader wait for before it resyncs.
REACH = MAX_PAYLOAD + RECORD_OVERHEAD


def read(raw: bytes, sizes: list[int]) -> tuple[list[Record], RawLogReader]:
    """Feed ``raw`` cut at ``sizes`` (then the rest), checking the buffer bound."""
    r = RawLogReader()
    out: list[Record] = []
    i = 0
    for n in [*sizes, len(raw)]:
        chunk = raw[i : i + n]
        i += n
        out.extend(r.feed(chunk))
        assert len(r._buf) <= REACH + len(chunk), "reader kept more than one record"
        if i >= len(raw):
            break
    r.close()
    assert r.stats.records == len(out)
    assert len(r._buf) == 0
    return out, r


def build(payloads: list[bytes]) -> tuple[bytes, list[tuple[int, int, Record]]]:
    """A log with one DATA record per payload; returns (bytes, [(start, end, record)])."""
    buf = io.BytesIO()
    w = RawLogWriter(buf, [StreamInfo(0, "imu", "xsens")], meta={"fuzz": True})
    spans = []
    for i, p in enumerate(payloads):
        start = buf.tell()
        w.data(0, i, p)
        spans.append((start, buf.tell(), Record(RecordKind.DATA, 0, i, p, 0)))
    return buf.getvalue(), spans


# RawLogWriter.data() writes nothing for an empty payload, so payloads are non-empty.
_pad, _pad_spans = build([b"\x00" * MAX_PAYLOAD, b"tail-1", b"tail-2"])
#: Records to append after damage: one maximal record, then two small ones.
PAD = _pad[_pad_spans[0][0] :]
PAD_RECORDS = [rec for _, _, rec in _pad_spans]
payloads_st = st.lists(st.binary(min_size=1, max_size=200), min_size=1, max_size=15)
sizes_st = st.lists(st.integers(1, 300), max_size=20)


@FUZZ
@given(st.binary(max_size=4000), st.booleans(), sizes_st)
def test_random_bytes_never_raise(junk: bytes, header: bool, sizes: list[int]) -> None:
    """Any bytes, with or without a header line, in any chunking: records or nothing."""
    raw = (b"#navd-rawlog v1 {}\n" if header else b"") + junk
    recs, _ = read(raw, sizes)
    assert all(isinstance(x.kind, RecordKind) for x in recs)


@st.composite
def damage(draw: st.DrawFn, size: int, first: int) -> list[tuple[int, int, int, bytes]]:
    """1-4 edits ``(kind, offset, bit, junk)`` inside ``[first, size)``: flip, cut, insert."""
    ops = draw(st.lists(st.tuples(st.integers(0, 2), st.integers(first, max(first, size - 1)),
                                  st.integers(0, 7), st.binary(min_size=1, max_size=40)),
                        min_size=1, max_size=4))
    return ops


def apply(raw: bytes,
          ops: list[tuple[int, int, int, bytes]]) -> tuple[bytes, list[tuple[int, int]]]:
    """Apply edits right to left so earlier offsets stay valid; return damaged spans."""
    buf = bytearray(raw)
    hit = []
    for kind, pos, bit, junk in sorted(ops, key=lambda o: -o[1]):
        if kind == 0:
            buf[pos] ^= 1 << bit
            hit.append((pos, pos + 1))
        elif kind == 1:
            n = 1 + len(junk)
            del buf[pos : pos + n]
            hit.append((pos, pos + n))
        else:
            buf[pos:pos] = junk
            hit.append((pos, pos + 1))  # the record the junk lands in (or next to)
    return bytes(buf), hit


def intact(spans: list[tuple[int, int, Record]], hit: list[tuple[int, int]]) -> list[Record]:
    """Records whose bytes no edit touched (offsets in the undamaged log)."""
    return [rec for s, e, rec in spans if not any(a < e and s < b for a, b in hit)]


@FUZZ_FEW
@given(payloads_st, payloads_st, st.data(), sizes_st)
def test_damage_loses_only_the_records_it_touches(before: list[bytes], after: list[bytes],
                                                  data: st.DataObject, sizes: list[int]) -> None:
    """Every intact record before and after the damage comes back, in order.

    A damaged length field can make the reader wait up to one maximal record before
    it gives the candidate up, so the log goes on past the damage for at least that
    long (a 1 MiB record, then small ones). The torn-tail case is
    ``test_regressions.test_rawlog_false_length_at_eof_drops_later_records``.
    """
    raw, spans = build([*before, *after])
    first = spans[0][0]  # damage the records, not the header line (see docs/fuzzing.md)
    ops = data.draw(damage(len(raw), first))
    damaged, hit = apply(raw, ops)
    recs, _ = read(damaged + PAD, sizes)
    data_recs = [x for x in recs if x.kind is RecordKind.DATA]
    want = [*intact(spans, hit), *PAD_RECORDS]
    assert is_subsequence(
        [(x.t_ns, x.payload) for x in want], [(x.t_ns, x.payload) for x in data_recs])


@FUZZ
@given(payloads_st, st.integers(0, 10**6), sizes_st)
def test_torn_tail_keeps_every_complete_record(payloads: list[bytes], cut: int,
                                               sizes: list[int]) -> None:
    """A log cut anywhere gives back exactly the records that ended before the cut."""
    raw, spans = build(payloads)
    end = cut % (len(raw) + 1)
    recs, r = read(raw[:end], sizes)
    got = [x for x in recs if x.kind is RecordKind.DATA]
    assert got == [rec for _, e, rec in spans if e <= end]
    assert r.stats.corrupt_records == 0


@FUZZ
@given(payloads_st, st.data(), sizes_st, sizes_st)
def test_damaged_log_reads_the_same_in_any_chunking(payloads: list[bytes], data: st.DataObject,
                                                    a: list[int], b: list[int]) -> None:
    """Records and counters do not depend on how the damaged file was read."""
    raw, spans = build(payloads)
    damaged, _ = apply(raw, data.draw(damage(len(raw), spans[0][0])))
    one, r1 = read(damaged, a)
    two, r2 = read(damaged, b)
    assert one == two
    assert r1.stats == r2.stats
