"""The recorder: every device byte into rotating raw-log files (``navd.rawlog``).

* Files are ``navd-YYYYmmddTHHMMSS.mmmZ.rawlog`` (UTC at opening) in one directory,
  created exclusively (never overwriting) with mode 0640.
* A file is rotated when it passes ``rotate_bytes`` or is ``rotate_s`` old (0 = no
  limit); rotation happens between records, and every new file starts with the log
  header and the declaration of every stream, so each file stands alone. The old
  file ends with a ``rotate`` NOTE naming the next one.
* ``reopen()`` (wire it to SIGHUP) closes the current file and starts a new one:
  logrotate-friendly, and the way to resume after a full disk.
* ``fsync``: ``never``, ``interval`` (every ``fsync_interval_s`` and on rotation and
  close) or ``always`` (after each record).
* Each ``data()`` call is exactly one record (payloads up to ``rawlog.MAX_PAYLOAD``),
  written with one all-or-nothing write: a short write is retried, and a write that
  fails half-way is cut back to the last whole record.
* A full disk (``ENOSPC``/``EDQUOT``) or any other I/O error **stops** recording:
  one error is logged, ``status.state`` says why, later records are counted as
  dropped, and no exception reaches the caller. ``reopen()`` (or the automatic retry
  every ``retry_s``) resumes when space is back.
"""

from __future__ import annotations

import contextlib
import errno
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

import structlog

from navd.rawlog import RawLogWriter, StreamInfo, data_records, note_record

__all__ = ["Recorder", "RecorderStatus"]

log = structlog.get_logger("navd.recorder")

FsyncPolicy = Literal["never", "interval", "always"]
RecorderState = Literal["recording", "disk_full", "error", "closed"]
_DISK_FULL = (errno.ENOSPC, errno.EDQUOT)
SUFFIX = ".rawlog"


@dataclass(slots=True)
class RecorderStatus:
    """What the recorder is doing (for STATUS=, the JSON feed and tests)."""

    state: RecorderState = "closed"
    path: str = ""
    error: str = ""
    files_opened: int = 0
    records_written: int = 0
    bytes_written: int = 0  # over all files, headers and declarations included
    records_dropped: int = 0
    bytes_dropped: int = 0

    @property
    def disk_full(self) -> bool:
        """True while stopped for lack of space."""
        return self.state == "disk_full"


class _RecordFile:
    """The file object under ``RawLogWriter``: each ``write`` is all or nothing."""

    def __init__(self, fd: int, write: Callable[[int, bytes], int]) -> None:
        self.fd = fd
        self.size = 0
        self._write = write

    def write(self, data: bytes) -> int:
        total, done = len(data), 0
        try:
            while done < total:
                n = self._write(self.fd, data[done:] if done else data)
                if n <= 0:
                    raise OSError(errno.ENOSPC, "no byte written")
                done += n
        except OSError:
            if done:  # drop the torn record: ftruncate frees space, it works on a full disk
                with contextlib.suppress(OSError):
                    os.ftruncate(self.fd, self.size)
            raise
        self.size += done
        return done

    def close(self) -> None:
        if self.fd >= 0:
            fd, self.fd = self.fd, -1
            os.close(fd)


class Recorder:
    """Rotating raw-log recorder; never raises from ``data``/``note``/``reopen``.

    Args:
        directory: where files go (created if missing).
        streams: the stream declarations repeated at the top of every file.
        rotate_bytes: rotate once a file reaches this size (0 = never).
        rotate_s: rotate once a file is this old (0 = never).
        fsync: the fsync policy (see the module docstring).
        fsync_interval_s: for ``fsync="interval"``.
        retry_s: while stopped, try a new file at most this often (0 = only on reopen).
        clock: monotonic seconds (rotation age, fsync interval, t_ns of notes).
        utc: UTC now, for file names and the header.
        meta: extra header fields (e.g. the config file, the navd version).
        write: ``os.write``-like function (fault injection in tests).
    """

    def __init__(self, directory: str | Path, streams: list[StreamInfo] | None = None, *,
                 rotate_bytes: int = 0, rotate_s: float = 0.0, fsync: FsyncPolicy = "interval",
                 fsync_interval_s: float = 5.0, retry_s: float = 30.0,
                 clock: Callable[[], float] = time.monotonic,
                 utc: Callable[[], datetime] = lambda: datetime.now(UTC),
                 meta: dict[str, Any] | None = None,
                 write: Callable[[int, bytes], int] = os.write) -> None:
        self.directory = Path(directory)
        self.streams: dict[int, StreamInfo] = {s.id: s for s in streams or []}
        self.rotate_bytes = rotate_bytes
        self.rotate_s = rotate_s
        self.fsync = fsync
        self.fsync_interval_s = fsync_interval_s
        self.retry_s = retry_s
        self._clock = clock
        self._utc = utc
        self._meta = dict(meta or {})
        self._write = write
        self.status = RecorderStatus()
        self._fsync_busy = threading.Event()
        self._writer: RawLogWriter | None = None
        self._file: _RecordFile | None = None
        self._opened_at = 0.0
        self._last_fsync = 0.0
        self._stopped_at: float | None = None
        self._counted = 0
        self.files: list[Path] = []
        self._open(reason="start")

    @classmethod
    def from_config(cls, cfg: Any, streams: list[StreamInfo] | None = None,
                    **kwargs: Any) -> Recorder:
        """A recorder from a ``navd.config.RecorderConfig``."""
        return cls(cfg.directory, streams, rotate_bytes=int(cfg.rotate_mb * 1_000_000),
                   rotate_s=cfg.rotate_s, fsync=cfg.fsync,
                   fsync_interval_s=cfg.fsync_interval_s, **kwargs)

    # ----------------------------------------------------------------- public API

    @property
    def recording(self) -> bool:
        """True while records are being written."""
        return self._writer is not None

    def declare(self, info: StreamInfo) -> None:
        """Declare (or re-declare) a stream: now, and at the top of every later file."""
        self.streams[info.id] = info
        if self._writer is not None:
            self._guard(lambda w: w.declare(info, self._t_ns()), 0)

    def data(self, stream: int, t_ns: int, payload: bytes, tx: bool = False) -> bool:
        """Record device bytes (one record). Returns False if they were dropped."""
        return self._record(data_records(stream, t_ns, payload, tx), len(payload))

    def note(self, event: dict[str, Any], t_ns: int | None = None) -> bool:
        """Record an event (a reconnect, a config change...)."""
        return self._record(note_record(self._t_ns() if t_ns is None else t_ns, event), 0)

    def reopen(self) -> bool:
        """Close the current file (if any) and start a new one (SIGHUP). True if recording."""
        self._close_file(next_reason="reopen")
        return self._open(reason="reopen")

    def close(self) -> None:
        """Close the current file (idempotent); the recorder stays closed."""
        self._close_file(next_reason=None)
        self.status.state = "closed"
        self._stopped_at = None

    # ----------------------------------------------------------------- internals

    def _t_ns(self) -> int:
        return int(self._clock() * 1e9)

    def _record(self, blob: bytes, nbytes: int) -> bool:
        """Append one encoded record (``nbytes`` of device data in it), resuming a
        stopped recorder or rotating first when due; False if it was dropped."""
        now = self._clock()
        if self._writer is None:
            if self._stopped_at is not None and self.retry_s > 0 \
                    and now - self._stopped_at >= self.retry_s:
                self._open(reason="retry")
        elif self.rotate_s and now - self._opened_at >= self.rotate_s:
            self._rotate()
        writer = self._writer
        if writer is None:
            return self._drop(nbytes)
        try:
            writer.write(blob)
            if self.fsync != "never":
                self._maybe_fsync(force=self.fsync == "always", now=now)
        except OSError as exc:
            return self._drop(nbytes, exc)
        self.status.records_written += 1
        self._count_bytes()
        if self.rotate_bytes and writer.bytes_written >= self.rotate_bytes:
            self._rotate()
        return True

    def _guard(self, op: Callable[[RawLogWriter], None], nbytes: int) -> bool:
        """Run one write; on an I/O error stop recording (counting the record dropped)."""
        assert self._writer is not None
        try:
            op(self._writer)
            self._maybe_fsync(force=self.fsync == "always")
        except OSError as exc:
            return self._drop(nbytes, exc)
        self._count_bytes()
        return True

    def _drop(self, nbytes: int, exc: OSError | None = None) -> bool:
        """Count one record dropped (``nbytes`` of device data in it); ``exc``, the I/O
        error that lost it, stops recording. Returns False (what ``data`` returns)."""
        self.status.records_dropped += 1
        self.status.bytes_dropped += nbytes
        if exc is not None:
            self._stop(exc)
        return False

    def _count_bytes(self) -> None:
        if self._writer is not None:
            self.status.bytes_written += self._writer.bytes_written - self._counted
            self._counted = self._writer.bytes_written

    def _rotate(self) -> None:
        self._close_file(next_reason="rotate")
        self._open(reason="rotate")

    def _maybe_fsync(self, force: bool = False, now: float | None = None) -> None:
        if self._file is None or self.fsync == "never":
            return
        if now is None:
            now = self._clock()
        if force:
            os.fsync(self._file.fd)
            self._last_fsync = now
        elif now - self._last_fsync >= self.fsync_interval_s:
            self._last_fsync = now
            self._fsync_in_background(self._file.fd)

    def _fsync_in_background(self, fd: int) -> None:
        """The periodic fsync, off the caller's thread: on a slow disk it can take
        hundreds of ms, and the caller is the daemon's event loop. It works on a
        duplicate of the descriptor, so a rotation may close the file meanwhile;
        while one is still running, the next is skipped."""
        if self._fsync_busy.is_set():
            return
        try:
            dup = os.dup(fd)
        except OSError:
            return
        self._fsync_busy.set()

        def work() -> None:
            try:
                os.fsync(dup)
            except OSError as exc:
                log.warning("recording_fsync_failed", error=repr(exc))
            finally:
                os.close(dup)
                self._fsync_busy.clear()

        threading.Thread(target=work, name="navd-fsync", daemon=True).start()

    def _new_path(self) -> tuple[Path, int]:
        stamp = self._utc().astimezone(UTC)
        base = f"navd-{stamp:%Y%m%dT%H%M%S}.{stamp.microsecond // 1000:03d}Z"
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND | os.O_CLOEXEC
        for n in range(1000):
            path = self.directory / (base + (f"-{n}" if n else "") + SUFFIX)
            try:
                return path, os.open(path, flags, 0o640)
            except FileExistsError:
                continue
        raise OSError(errno.EEXIST, "no free file name", str(self.directory))

    def _open(self, reason: str) -> bool:
        path: Path | None = None
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            path, fd = self._new_path()
            self._file = _RecordFile(fd, self._write)
            meta = {**self._meta, "created_utc": self._utc().astimezone(UTC).isoformat(),
                    "opened_because": reason,
                    **({"previous": self.files[-1].name} if self.files else {})}
            self._writer = RawLogWriter(self._file, list(self.streams.values()), meta,
                                        unbuffered=True)
            if self.fsync != "never":
                self._maybe_fsync(force=True)
                _fsync_dir(self.directory)
        except OSError as exc:
            self._stop(exc, path)
            return False
        self._opened_at = self._clock()
        self.files.append(path)
        was_stopped = self.status.state in ("disk_full", "error")
        self.status.state = "recording"
        self.status.path = str(path)
        self.status.error = ""
        self.status.files_opened += 1
        self._counted = 0
        self._count_bytes()
        self._stopped_at = None
        log.info("recording_started" if not was_stopped else "recording_resumed",
                 path=str(path), reason=reason)
        return True

    def _close_file(self, next_reason: str | None) -> None:
        writer, rf = self._writer, self._file
        self._writer = self._file = None
        if writer is None or rf is None:
            return
        try:
            if next_reason is not None:
                writer.note(self._t_ns(), {"event": next_reason})
                self.status.bytes_written += writer.bytes_written - self._counted
            if self.fsync != "never":
                os.fsync(rf.fd)
        except OSError as exc:
            log.warning("recording_close_problem", path=self.status.path, error=repr(exc))
        finally:
            with contextlib.suppress(OSError):
                writer.close()

    def _stop(self, exc: OSError, path: Path | None = None) -> None:
        """Stop recording after an I/O error; remove a file left with nothing in it."""
        full = exc.errno in _DISK_FULL
        rf = self._file
        empty = rf is not None and rf.size == 0
        if rf is not None:
            with contextlib.suppress(OSError):
                rf.close()
        self._writer = self._file = None
        if empty and path is not None:
            with contextlib.suppress(OSError):
                path.unlink()
        self._stopped_at = self._clock()
        state: RecorderState = "disk_full" if full else "error"
        if self.status.state != state:  # one log line per outage, not per record
            log.error("recording_stopped", reason="disk full" if full else "I/O error",
                      error=f"{errno.errorcode.get(exc.errno or 0, '?')}: {exc.strerror or exc}",
                      path=str(path or self.status.path))
        self.status.state = state
        self.status.error = str(exc)


def _fsync_dir(directory: Path) -> None:
    """Make a new directory entry durable (best effort)."""
    try:
        fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
