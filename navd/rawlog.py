"""The raw log: every byte each device sent (and what we sent it), timestamped.

One format serves the simulator's output, the daemon's recorder and ``navd replay``.

Layout (all integers little-endian)::

    line 1   b"#navd-rawlog v1 " + JSON object + b"\\n"     (self-description)
    records  MAGIC(2) KIND(u8) STREAM(u8) FLAGS(u16) T_NS(i64) LEN(u32)
             HCRC(u16: low half of CRC-32 over KIND..LEN)
             PAYLOAD[LEN] CRC32(u32 over KIND..PAYLOAD)

* ``MAGIC`` is ``b"\\xabR"``. ``T_NS`` is the receive time in nanoseconds on the
  host's monotonic clock (simulation time for simulated logs).
* ``KIND`` 0 = ``DATA`` (device bytes; ``FLAGS`` bit 0 set = host-to-device),
  1 = ``STREAM`` (JSON declaring a stream id: name, protocol, transport), 2 =
  ``NOTE`` (JSON: an event such as a reconnect or a rotation).
* Streams are declared in-band, again at the start of every file after a rotation,
  so each file stands alone.
* The file is only ever appended to, one ``write`` per record, so a crash (even
  SIGKILL) leaves every complete record readable; the reader stops cleanly at a
  torn tail and resynchronises on ``MAGIC`` past a corrupt record.
* ``HCRC`` lets the reader reject a false ``MAGIC`` (in a payload, or in
  garbage) at once, without waiting for the payload its bogus ``LEN`` claims:
  reading stays linear in the input whatever it holds.
"""

from __future__ import annotations

import json
import struct
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any, BinaryIO, Final, NamedTuple

MAGIC: Final = b"\xabR"
HEADER_PREFIX: Final = b"#navd-rawlog v1 "
_REC = struct.Struct("<2sBBHqIH")
_HEAD = struct.Struct("<BBHqI")  # the part HCRC covers
_CRC = struct.Struct("<I")
_HCRC = struct.Struct("<H")
MAX_PAYLOAD: Final = 1 << 20
MAX_HEADER_LINE: Final = 64 * 1024
FLAG_TX: Final = 0x0001


class RecordKind(IntEnum):
    """What a record holds."""

    DATA = 0
    STREAM = 1
    NOTE = 2


@dataclass(frozen=True, slots=True)
class StreamInfo:
    """A stream declaration: which device a stream id carries."""

    id: int
    name: str
    protocol: str
    transport: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """JSON form stored in a STREAM record."""
        return {"id": self.id, "name": self.name, "protocol": self.protocol,
                "transport": self.transport, **({"extra": self.extra} if self.extra else {})}


class Record(NamedTuple):
    """One decoded log record (a named tuple: replays build millions of them)."""

    kind: RecordKind
    stream: int
    t_ns: int
    payload: bytes
    flags: int = 0

    @property
    def t(self) -> float:
        """Time in seconds."""
        return self.t_ns * 1e-9

    @property
    def tx(self) -> bool:
        """True for bytes the host sent to the device."""
        return bool(self.flags & FLAG_TX)


_KINDS: Final = {int(k): k for k in RecordKind}


def header_line(meta: dict[str, Any] | None = None) -> bytes:
    """The first line of a log file."""
    doc = {"format": "navd-rawlog", "version": 1,
           "record": "MAGIC(2)=ab52 KIND(u8) STREAM(u8) FLAGS(u16) T_NS(i64) LEN(u32) "
                     "HCRC(u16, crc32(KIND..LEN) & 0xffff) PAYLOAD CRC32(u32 over KIND..PAYLOAD), "
                     "little-endian",
           **(meta or {})}
    return HEADER_PREFIX + json.dumps(doc, sort_keys=True).encode() + b"\n"


def encode_record(
    kind: RecordKind, stream: int, t_ns: int, payload: bytes, flags: int = 0
) -> bytes:
    """Bytes of one record."""
    n = len(payload)
    if n > MAX_PAYLOAD:
        raise ValueError(f"record payload {n} > {MAX_PAYLOAD}")
    if not 0 <= stream <= 255:
        raise ValueError(f"stream id {stream} out of range 0..255")
    fields = _HEAD.pack(kind, stream, flags, t_ns, n)
    crc = zlib.crc32(fields)
    hcrc = _HCRC.pack(crc & 0xFFFF)
    # CRC32 over KIND..PAYLOAD, continued from the fields' own CRC (zlib's running form)
    return b"".join((MAGIC, fields, hcrc, payload,
                     _CRC.pack(zlib.crc32(payload, zlib.crc32(hcrc, crc)))))


def data_records(stream: int, t_ns: int, payload: bytes, tx: bool = False) -> bytes:
    """The DATA record(s) of device bytes received (or sent, ``tx=True``) at ``t_ns``:
    one record, one per ``MAX_PAYLOAD`` bytes of a larger payload, none for no bytes."""
    flags = FLAG_TX if tx else 0
    if 0 < len(payload) <= MAX_PAYLOAD:
        return encode_record(RecordKind.DATA, stream, t_ns, payload, flags)
    return b"".join(encode_record(RecordKind.DATA, stream, t_ns, payload[i : i + MAX_PAYLOAD],
                                  flags) for i in range(0, len(payload), MAX_PAYLOAD))


def note_record(t_ns: int, event: dict[str, Any], stream: int = 0) -> bytes:
    """A NOTE record: ``event`` as JSON."""
    return encode_record(RecordKind.NOTE, stream, t_ns, json.dumps(event, sort_keys=True).encode())


def encode_stream(info: StreamInfo, t_ns: int = 0) -> bytes:
    """A STREAM record declaring ``info``."""
    return encode_record(RecordKind.STREAM, info.id, t_ns,
                         json.dumps(info.to_json(), sort_keys=True).encode())


@dataclass(slots=True)
class ReadStats:
    """What the reader met besides good records."""

    records: int = 0
    corrupt_records: int = 0
    bytes_skipped: int = 0
    truncated_tail_bytes: int = 0


class RawLogReader:
    """Sans-IO reader: feed bytes, iterate records. Bounded, never raises on content."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self._header_done = False
        self.header: dict[str, Any] = {}
        self.streams: dict[int, StreamInfo] = {}
        self.stats = ReadStats()

    def feed(self, data: bytes) -> Iterator[Record]:
        """Add ``data`` and yield every complete record now available."""
        self._buf += data
        if not self._header_done and not self._read_header():
            return
        yield from self._records(eof=False)

    def _read_header(self) -> bool:
        """Parse the header line; False while more bytes are needed."""
        buf = self._buf
        if len(buf) < len(HEADER_PREFIX) and HEADER_PREFIX.startswith(bytes(buf)):
            return False
        self._header_done = True
        if not buf.startswith(HEADER_PREFIX):
            return True  # no header: read records anyway
        start = len(HEADER_PREFIX)
        try:
            # The JSON object itself says where the header ends, so a damaged
            # newline cannot make the header swallow the records behind it.
            # latin-1: one character per byte, so ``end`` is a byte offset too (the
            # writer's JSON is ASCII).
            doc, end = json.JSONDecoder().raw_decode(buf[start : start + MAX_HEADER_LINE]
                                                     .decode("latin-1"))
        except (ValueError, RecursionError):
            if b"\n" not in buf and len(buf) < MAX_HEADER_LINE:
                self._header_done = False  # not all here yet
                return False
            del buf[:start]  # unreadable header: resync on the records
            return True
        if not isinstance(doc, dict):
            doc = {}
        self.header = doc
        cut = start + end
        if buf[cut : cut + 1] == b"\n":
            cut += 1
        del buf[:cut]
        return True

    def _records(self, eof: bool) -> Iterator[Record]:
        """Every record in the buffer (the hot loop of every replay: kept flat)."""
        buf = self._buf
        mv = memoryview(buf)
        pos = 0
        stats = self.stats
        size = len(buf)
        hsize, csize = _REC.size, _CRC.size
        unpack_head, unpack_crc, crc32 = _REC.unpack_from, _CRC.unpack_from, zlib.crc32
        kinds = _KINDS
        stream_kind = RecordKind.STREAM
        new = tuple.__new__  # Record without its Python-level __new__
        try:
            while True:
                if buf[pos : pos + 2] != MAGIC:
                    start = buf.find(MAGIC, pos)
                    if start < 0:
                        keep = 0 if eof or buf[-1:] != MAGIC[:1] else 1
                        stats.bytes_skipped += size - keep - pos
                        pos = size - keep
                        return
                    stats.bytes_skipped += start - pos
                    pos = start
                need = size - pos < hsize  # True: wait for more bytes
                bad = False
                if not need:
                    _, kind, stream, flags, t_ns, length, hcrc = unpack_head(buf, pos)
                    kind_e = kinds.get(kind)
                    bad = kind_e is None or length > MAX_PAYLOAD
                    if not bad:
                        end = pos + hsize + length + csize
                        need = size < end
                        if need:  # HCRC rejects a false MAGIC at once, whatever LEN it claims
                            bad = crc32(mv[pos + 2 : pos + hsize - 2]) & 0xFFFF != hcrc
                        else:  # the CRC-32 covers the header, HCRC included: one check
                            bad = crc32(mv[pos + 2 : end - csize]) & 0xFFFFFFFF != unpack_crc(
                                buf, end - csize)[0]
                if need and not bad:
                    if not eof:
                        return  # wait for the rest of this record
                    if buf.find(MAGIC, pos + 1) < 0:  # at the end: a torn record
                        stats.truncated_tail_bytes += size - pos
                        pos = size
                        return
                    bad = True  # a damaged header claiming more than there is
                if bad:
                    stats.corrupt_records += 1
                    stats.bytes_skipped += 1
                    pos += 1
                    continue
                rec = new(Record, (kind_e, stream, t_ns, bytes(mv[pos + hsize : end - csize]),
                                   flags))
                pos = end
                stats.records += 1
                if kind_e is stream_kind:
                    self._declare(rec)
                yield rec
        finally:
            mv.release()
            del buf[:pos]

    def close(self) -> list[Record]:
        """End of input: the records still recoverable; the rest is a torn tail."""
        if not self._header_done:
            self._header_done = True
        out = list(self._records(eof=True))
        self.stats.truncated_tail_bytes += len(self._buf)
        self._buf.clear()
        return out

    def _declare(self, rec: Record) -> None:
        try:
            doc = json.loads(rec.payload)
            self.streams[rec.stream] = StreamInfo(
                id=rec.stream, name=str(doc.get("name", rec.stream)),
                protocol=str(doc.get("protocol", "")), transport=str(doc.get("transport", "")),
                extra=dict(doc.get("extra", {})))
        except (ValueError, AttributeError, TypeError, RecursionError):
            self.stats.corrupt_records += 1


def iter_records(fh: BinaryIO, reader: RawLogReader,
                 progress: Callable[[int], None] | None = None,
                 chunk: int = 1 << 20) -> Iterator[Record]:
    """Stream a log's records (bounded memory), the ones ``close`` recovers included,
    reporting bytes read to ``progress``."""
    while data := fh.read(chunk):
        yield from reader.feed(data)
        if progress is not None:
            progress(len(data))
    yield from reader.close()


def read_file(path: str, chunk: int = 1 << 20) -> tuple[list[Record], RawLogReader]:
    """Read a whole log file; returns its records and the reader (streams, stats)."""
    reader = RawLogReader()
    with open(path, "rb") as fh:
        records = list(iter_records(fh, reader, chunk=chunk))
    return records, reader


class RawLogWriter:
    """Append records to an open binary file, one ``write`` a call (crash safe)."""

    def __init__(self, fh: BinaryIO, streams: list[StreamInfo] | None = None,
                 meta: dict[str, Any] | None = None, *, unbuffered: bool = False) -> None:
        """``unbuffered``: ``fh`` writes through (no ``flush`` after each write)."""
        self._fh = fh
        self._flush = None if unbuffered else fh.flush
        self.streams: dict[int, StreamInfo] = {}
        self.bytes_written = 0
        self.write(header_line(meta))
        for info in streams or []:
            self.declare(info)

    def write(self, blob: bytes) -> None:
        """Append already-encoded records (``data_records``, ``note_record``): one write."""
        self._fh.write(blob)
        if self._flush is not None:
            self._flush()
        self.bytes_written += len(blob)

    def declare(self, info: StreamInfo, t_ns: int = 0) -> None:
        """Declare a stream id (also after rotation)."""
        self.streams[info.id] = info
        self.write(encode_stream(info, t_ns))

    def data(self, stream: int, t_ns: int, payload: bytes, tx: bool = False) -> None:
        """Record device bytes received (or sent, ``tx=True``) at ``t_ns``."""
        self.write(data_records(stream, t_ns, payload, tx))

    def note(self, t_ns: int, event: dict[str, Any], stream: int = 0) -> None:
        """Record an event (JSON)."""
        self.write(note_record(t_ns, event, stream))

    def close(self) -> None:
        """Close the file."""
        self._fh.close()
