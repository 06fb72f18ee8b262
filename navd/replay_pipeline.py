"""Two-core replay: the IMU stream is decoded in a second process.

At 100 Hz the Xsens stream is nine in ten records of a log, and reading the log
plus decoding and converting those frames costs about as much as the whole
fusion loop. ``pipelined_records`` moves that work to a child process: the
child reads the file, turns every Xsens DATA record into its measurements with
the same ``Sources`` code the in-process replay uses (one decoder and one
converter per stream, fed the same records in the same order), and streams the
records to the parent in pickled batches. The parent sees the same records in
the same order, the Xsens ones already decoded (``Predecoded``), so its output
is byte-identical to a one-process replay (tested).

IMU samples cross the pipe packed in flat arrays (``_ImuPacker``), not pickled
one by one: half a million small objects would cost more to pickle than to
decode. Floats pass through ``array('d')`` bit for bit.
"""

from __future__ import annotations

import contextlib
import fcntl
import math
import multiprocessing as mp
import pickle
import struct
from array import array
from collections.abc import Callable, Iterator
from typing import Any, NamedTuple

from navd.measurements import ImuSample
from navd.rawlog import FLAG_TX, RawLogReader, RecordKind, iter_records
from navd.sources import Sources

CHUNK = 1 << 20
BATCH = 4096
#: pipe buffer asked for: about two batches (the default 64 KiB is a seventh of one)
PIPE_BYTES = 1 << 20
#: protocols decoded in the child
CHILD_PROTOCOLS = frozenset({"xsens", "waterlinked"})
_NAN = math.nan
_HAS_ACC, _HAS_MAG, _HAS_RPY = 1, 2, 4
_HAS_ALL = _HAS_ACC | _HAS_MAG | _HAS_RPY
_FLOATS = 14  #: per packed sample: t, t_rx, gyro, accel, mag, roll, pitch, yaw


class Predecoded(NamedTuple):
    """A DATA record whose bytes the child already decoded: ``payload`` = measurements."""

    kind: RecordKind
    stream: int
    t_ns: int
    payload: list[Any]
    flags: int = 0


class _ImuPacker:
    """IMU records of one batch as arrays: per record (t_ns, n), per sample 14 floats."""

    def __init__(self) -> None:
        self.t_ns = array("q")
        self.count = array("H")
        self.flags = array("B")
        self.values = array("d")

    def add(self, t_ns: int, ms: list[Any]) -> None:
        self.t_ns.append(t_ns)
        self.count.append(len(ms))
        vals, flags = self.values, self.flags
        for m in ms:
            t, t_rx, g, a, b, r, p, y = m
            if a is not None and b is not None and r is not None:  # the usual sample
                vals.extend((t, t_rx, *g, *a, *b, r, p, y))
                flags.append(_HAS_ALL)
                continue
            f = 0
            vals.append(m.t)
            vals.append(m.t_rx)
            vals.extend(m.gyro_body_rad_s)
            if m.accel_body_m_s2 is not None:
                f |= _HAS_ACC
                vals.extend(m.accel_body_m_s2)
            else:
                vals.extend((_NAN, _NAN, _NAN))
            if m.mag_body is not None:
                f |= _HAS_MAG
                vals.extend(m.mag_body)
            else:
                vals.extend((_NAN, _NAN, _NAN))
            if m.roll_rad is not None:
                f |= _HAS_RPY
                vals.extend((m.roll_rad, m.pitch_rad, m.yaw_rad))
            else:
                vals.extend((_NAN, _NAN, _NAN))
            flags.append(f)

    def state(self) -> tuple[bytes, bytes, bytes, bytes]:
        return (self.t_ns.tobytes(), self.count.tobytes(), self.flags.tobytes(),
                self.values.tobytes())


def _unpack_imu(state: tuple[bytes, bytes, bytes, bytes]) -> Iterator[tuple[int, list[Any]]]:
    t_ns, count, flags = array("q"), array("H"), array("B")
    t_ns.frombytes(state[0])
    count.frombytes(state[1])
    flags.frombytes(state[2])
    rows = struct.iter_unpack(f"={_FLOATS}d", state[3])  # one 14-float tuple per sample
    fl = iter(flags)
    new, cls = tuple.__new__, ImuSample  # without the Python-level __new__ (hot path)
    for t, n in zip(t_ns, count, strict=True):
        ms = []
        for _ in range(n):
            f = next(fl)
            v = next(rows)
            if f == _HAS_ALL:  # the usual sample
                ms.append(new(cls, (v[0], v[1], v[2:5], v[5:8], v[8:11], v[11], v[12], v[13])))
                continue
            rpy = f & _HAS_RPY
            ms.append(new(cls, (
                v[0], v[1], v[2:5], v[5:8] if f & _HAS_ACC else None,
                v[8:11] if f & _HAS_MAG else None,
                v[11] if rpy else None, v[12] if rpy else None, v[13] if rpy else None)))
        yield t, ms


def _worker(path: str, conn: Any) -> None:
    """Child: read ``path``, decode the Xsens streams, send batches of records."""
    try:
        reader = RawLogReader()
        sources = Sources()
        feed = sources.feed
        child: dict[int, str] = {}
        xsens: set[int] = set()  # the child streams whose records are packed
        batch: list[Any] = []
        imu = _ImuPacker()
        sent_header = False
        read = [0]  # bytes read since the last batch (the parent's progress bar)
        data_kind, stream_kind = RecordKind.DATA, RecordKind.STREAM
        with open(path, "rb") as fh:
            for rec in iter_records(fh, reader,
                                    lambda n: read.__setitem__(0, read[0] + n), CHUNK):
                kind = rec.kind
                if kind is data_kind:
                    sid = rec.stream
                    name = child.get(sid)
                    if name is not None and not rec.flags & FLAG_TX:
                        ms = feed(name, rec.t_ns / 1e9, rec.payload)
                        if sid in xsens:
                            imu.add(rec.t_ns, ms)
                            rec = sid  # placeholder: "the next packed IMU record"
                        else:
                            rec = Predecoded(kind, sid, rec.t_ns, ms, rec.flags)
                elif kind is stream_kind:
                    info = reader.streams.get(rec.stream)
                    if info is not None and info.protocol in CHILD_PROTOCOLS:
                        if info.name not in sources.streams:
                            sources.add_stream(info.name, info.protocol)
                        child[rec.stream] = info.name
                        if info.protocol == "xsens":
                            xsens.add(rec.stream)
                        else:
                            xsens.discard(rec.stream)
                    else:
                        child.pop(rec.stream, None)
                        xsens.discard(rec.stream)
                if not sent_header:
                    conn.send_bytes(pickle.dumps(("header", reader.header), 5))
                    sent_header = True
                batch.append(rec)
                if len(batch) >= BATCH:
                    conn.send_bytes(pickle.dumps(("batch", read[0], batch, imu.state()), 5))
                    batch, read[0], imu = [], 0, _ImuPacker()
        conn.send_bytes(pickle.dumps(("batch", read[0], batch, imu.state()), 5))
        conn.send_bytes(pickle.dumps(("end", reader.header, reader.stats, sources.streams), 5))
    except Exception as exc:  # reported to the parent, which raises it
        conn.send_bytes(pickle.dumps(("error", f"{type(exc).__name__}: {exc}"), 5))
    finally:
        conn.close()


def _widen(fd: int) -> None:
    """Give the pipe room for whole batches (Linux ``F_SETPIPE_SZ``; best effort)."""
    with contextlib.suppress(OSError, AttributeError):
        fcntl.fcntl(fd, fcntl.F_SETPIPE_SZ, PIPE_BYTES)


class Pipeline:
    """Start the child at once (before any thread exists); iterate its records."""

    def __init__(self, path: str, reader: RawLogReader) -> None:
        ctx = mp.get_context("spawn")
        self._conn, child_conn = ctx.Pipe(duplex=False)
        _widen(self._conn.fileno())
        self._proc = ctx.Process(target=_worker, args=(path, child_conn), daemon=True,
                                 name="navd-replay-decoder")
        self._proc.start()
        child_conn.close()
        self.reader = reader
        #: the child's per-stream statistics (name -> StreamStats), after the end
        self.child_streams: dict[str, Any] = {}

    def records(self, progress: Callable[[int], None] | None = None) -> Iterator[Any]:
        """The log's records in file order (Xsens DATA ones as ``Predecoded``)."""
        reader = self.reader
        declare = reader._declare  # the same stream bookkeeping as an in-process read
        data_kind = RecordKind.DATA
        new = tuple.__new__  # the NamedTuple without its Python-level __new__ (hot path)
        try:
            while True:
                try:
                    # our own child over a private pipe: trusted data
                    msg = pickle.loads(self._conn.recv_bytes())  # noqa: S301
                except EOFError as exc:
                    raise OSError("the replay decoder process ended unexpectedly") from exc
                tag = msg[0]
                if tag == "batch":
                    if progress is not None:
                        progress(msg[1])
                    imu = _unpack_imu(msg[3])
                    for rec in msg[2]:
                        if type(rec) is int:  # a packed IMU record of stream ``rec``
                            t_ns, ms = next(imu)
                            yield new(Predecoded, (data_kind, rec, t_ns, ms, 0))
                            continue
                        if rec.kind is RecordKind.STREAM:
                            declare(rec)
                        yield rec
                elif tag == "header":
                    reader.header = msg[1]
                elif tag == "end":
                    reader.header, reader.stats, self.child_streams = msg[1], msg[2], msg[3]
                    return
                else:
                    raise OSError(f"replay decoder: {msg[1]}")
        finally:
            self.close()

    def close(self) -> None:
        """Stop the child (idempotent)."""
        self._conn.close()
        if self._proc.is_alive():
            self._proc.terminate()
        self._proc.join(timeout=5)
