"""navd.recorder: rotation, SIGHUP reopen, full disk, and every byte read back."""

from __future__ import annotations

import asyncio
import errno
import os
import signal
from collections.abc import Iterator
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest

from navd.clock import ManualClock
from navd.config import RecorderConfig
from navd.rawlog import RecordKind, StreamInfo, read_file
from navd.recorder import Recorder

STREAMS = [StreamInfo(1, "imu", "xsens", "serial:/dev/ttyUSB0"),
           StreamInfo(2, "dvl", "waterlinked-json", "tcp:192.168.194.95:16171")]


class FakeUtc:
    """Advances 1 ms per call so file names are distinct and ordered."""

    def __init__(self) -> None:
        self.t = datetime(2024, 12, 12, 10, 0, 0, tzinfo=UTC)

    def __call__(self) -> datetime:
        self.t += timedelta(milliseconds=1)
        return self.t


class Disk:
    """An os.write stand-in with a byte quota: past it, ENOSPC (after a short write)."""

    def __init__(self, free: int | None = None) -> None:
        self.free = free

    def write(self, fd: int, data: bytes) -> int:
        if self.free is None:
            return os.write(fd, data)
        if self.free <= 0:
            raise OSError(errno.ENOSPC, "No space left on device")
        n = os.write(fd, data[: self.free])  # a short write first, as a real disk does
        self.free -= n
        return n


def _files(directory: Path) -> list[Path]:
    return sorted(directory.glob("navd-*.rawlog"))


def _payloads(directory: Path) -> tuple[dict[int, bytes], list[dict[int, str]], int]:
    """Per-stream bytes over all files, the streams each file declares, corrupt count."""
    data: dict[int, bytes] = {}
    declared: list[dict[int, str]] = []
    corrupt = 0
    for path in _files(directory):
        records, reader = read_file(str(path))
        corrupt += reader.stats.corrupt_records + reader.stats.truncated_tail_bytes
        declared.append({k: v.name for k, v in reader.streams.items()})
        for rec in records:
            if rec.kind is RecordKind.DATA:
                data[rec.stream] = data.get(rec.stream, b"") + rec.payload
    return data, declared, corrupt


def _chunk(i: int) -> bytes:
    return bytes((i * 7 + k) % 256 for k in range(1 + i % 97))


def test_rotation_by_size_keeps_every_byte(tmp_path: Path) -> None:
    clock = ManualClock()
    rec = Recorder(tmp_path, STREAMS, rotate_bytes=4000, fsync="always", clock=clock.now,
                   utc=FakeUtc())
    sent: dict[int, bytes] = {1: b"", 2: b""}
    for i in range(400):
        stream = 1 + i % 2
        assert rec.data(stream, i * 1000, _chunk(i))
        sent[stream] += _chunk(i)
        clock.advance(0.01)
    rec.close()
    files = _files(tmp_path)
    assert len(files) > 3
    assert all(p.stat().st_size < 4000 + 200 for p in files)
    data, declared, corrupt = _payloads(tmp_path)
    assert data == sent
    assert corrupt == 0
    assert all(d == {1: "imu", 2: "dvl"} for d in declared)  # every file stands alone
    assert rec.status.records_written == 400
    assert rec.status.bytes_written == sum(p.stat().st_size for p in files)
    assert rec.status.state == "closed"


def test_rotation_by_age(tmp_path: Path) -> None:
    clock = ManualClock()
    rec = Recorder(tmp_path, STREAMS, rotate_s=10.0, fsync="never", clock=clock.now,
                   utc=FakeUtc())
    for i in range(35):
        rec.data(1, i, b"x")
        clock.advance(1.0)
    rec.close()
    assert len(_files(tmp_path)) == 4  # 0-9, 10-19, 20-29, 30-34
    assert _payloads(tmp_path)[0] == {1: b"x" * 35}


def test_declare_later_stream_appears_in_new_files(tmp_path: Path) -> None:
    rec = Recorder(tmp_path, STREAMS[:1], utc=FakeUtc())
    rec.declare(StreamInfo(3, "usbl", "seatrac"))
    rec.data(3, 1, b"$01...")
    rec.reopen()
    rec.data(3, 2, b"ok")
    rec.close()
    data, declared, _ = _payloads(tmp_path)
    assert declared == [{1: "imu", 3: "usbl"}, {1: "imu", 3: "usbl"}]
    assert data == {3: b"$01...ok"}


def test_sighup_reopens(tmp_path: Path) -> None:
    rec = Recorder(tmp_path, STREAMS, utc=FakeUtc())
    rec.data(1, 1, b"before")

    async def main() -> None:
        loop = asyncio.get_running_loop()
        reopened = asyncio.Event()

        def on_hup() -> None:
            rec.reopen()
            reopened.set()

        loop.add_signal_handler(signal.SIGHUP, on_hup)
        try:
            os.kill(os.getpid(), signal.SIGHUP)
            async with asyncio.timeout(5):
                await reopened.wait()
        finally:
            loop.remove_signal_handler(signal.SIGHUP)

    asyncio.run(main())
    rec.data(1, 2, b"after")
    rec.close()
    files = _files(tmp_path)
    assert len(files) == 2
    first, _ = read_file(str(files[0]))
    assert first[-1].kind is RecordKind.NOTE
    assert b"reopen" in first[-1].payload
    assert _payloads(tmp_path)[0] == {1: b"beforeafter"}


def test_disk_full_stops_then_resumes_on_reopen(tmp_path: Path) -> None:
    disk = Disk()
    clock = ManualClock()
    rec = Recorder(tmp_path, STREAMS, retry_s=0, clock=clock.now, utc=FakeUtc(),
                   write=disk.write)
    written = b""
    for i in range(20):
        assert rec.data(1, i, _chunk(i))
        written += _chunk(i)
    disk.free = 150  # the disk fills part-way through the next records
    results = [rec.data(1, 100 + i, _chunk(50 + i)) for i in range(10)]
    ok = results.index(False)
    assert all(results[:ok])
    assert not any(results[ok:])
    written += b"".join(_chunk(50 + i) for i in range(ok))
    assert rec.status.state == "disk_full"
    assert rec.status.disk_full
    assert not rec.recording
    assert rec.status.records_dropped == 10 - ok
    assert rec.reopen() is False  # still full: no new (empty) file left behind
    assert len(_files(tmp_path)) == 1
    disk.free = None  # space is back
    assert rec.reopen() is True
    assert rec.status.state == "recording"
    assert rec.data(2, 999, b"resumed")
    rec.close()
    data, declared, corrupt = _payloads(tmp_path)
    assert corrupt == 0  # the torn record was cut back, not left in the file
    assert data == {1: written, 2: b"resumed"}
    assert declared[-1] == {1: "imu", 2: "dvl"}


def test_disk_full_retry_after_interval(tmp_path: Path) -> None:
    disk = Disk(free=0)
    clock = ManualClock()
    rec = Recorder(tmp_path, STREAMS, retry_s=30.0, clock=clock.now, utc=FakeUtc(),
                   write=disk.write)
    assert rec.status.state == "disk_full"  # could not even write the header
    assert _files(tmp_path) == []
    assert not rec.data(1, 0, b"lost")
    disk.free = None
    clock.advance(10.0)
    assert not rec.data(1, 1, b"lost too")  # before the retry interval
    clock.advance(25.0)
    assert rec.data(1, 2, b"kept")
    rec.close()
    assert _payloads(tmp_path)[0] == {1: b"kept"}
    assert rec.status.bytes_dropped == len(b"lost") + len(b"lost too")


def test_other_io_error_stops_with_error_state(tmp_path: Path) -> None:
    def broken(fd: int, data: bytes) -> int:
        raise OSError(errno.EIO, "Input/output error")

    rec = Recorder(tmp_path / "sub" / "dir", STREAMS, retry_s=0, write=broken)
    assert rec.status.state == "error"
    assert "Input/output" in rec.status.error
    assert not rec.data(1, 0, b"x")
    rec.close()


def test_unwritable_directory_does_not_raise(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    rec = Recorder(blocker / "rec", STREAMS, retry_s=0)
    assert rec.status.state == "error"
    assert not rec.data(1, 0, b"x")


def test_from_config(tmp_path: Path) -> None:
    cfg = RecorderConfig(directory=str(tmp_path), rotate_mb=0.001, rotate_s=0, fsync="never")
    rec = Recorder.from_config(cfg, STREAMS, utc=FakeUtc())
    assert rec.rotate_bytes == 1000
    for i in range(50):
        rec.data(1, i, b"y" * 50)
    rec.note({"event": "test"})
    rec.close()
    assert len(_files(tmp_path)) > 1
    assert _payloads(tmp_path)[0] == {1: b"y" * 2500}


@pytest.mark.parametrize("policy", ["never", "interval", "always"])
def test_fsync_policies(tmp_path: Path, policy: str, monkeypatch: pytest.MonkeyPatch) -> None:
    import threading

    calls: list[str] = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (calls.append(threading.current_thread().name),
                                                 real(fd))[1])
    clock = ManualClock()
    rec = Recorder(tmp_path, STREAMS, fsync=policy, fsync_interval_s=1.0,  # type: ignore[arg-type]
                   clock=clock.now, utc=FakeUtc())
    calls.clear()
    for i in range(10):
        rec.data(1, i, b"z")
        clock.advance(0.25)
        # the periodic fsync runs in a thread: let it finish (bounded wait)
        for _ in range(1000):
            if not rec._fsync_busy.is_set():
                break
            threading.Event().wait(0.001)
    if policy == "never":
        assert calls == []
    elif policy == "always":
        assert len(calls) == 10
    else:
        assert 2 <= len(calls) <= 3
        assert all(name == "navd-fsync" for name in calls)  # never on the caller's thread


@pytest.fixture
def tiny_tmpfs(tmp_path: Path) -> Iterator[Path]:
    """A real 64 KiB filesystem (needs root and mount rights; skipped otherwise)."""
    import shutil
    import subprocess

    mnt = tmp_path / "mnt"
    mnt.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k,mode=0700", "tmpfs", str(mnt)],
                       capture_output=True, timeout=10)
    if r.returncode:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True, timeout=10)


def test_real_full_disk_on_tmpfs(tiny_tmpfs: Path) -> None:
    import subprocess

    rec = Recorder(tiny_tmpfs, STREAMS, retry_s=0, fsync="always", utc=FakeUtc())
    accepted = b""
    for i in range(10_000):
        chunk = _chunk(i) * 4
        if not rec.data(1, i, chunk):
            break
        accepted += chunk
    else:
        pytest.fail("a 64 KiB tmpfs never filled")
    assert rec.status.disk_full
    assert _payloads(tiny_tmpfs)[0] == {1: accepted}
    assert _payloads(tiny_tmpfs)[2] == 0  # no torn record left behind
    subprocess.run(["mount", "-o", "remount,size=1m", str(tiny_tmpfs)], check=True, timeout=10)
    assert rec.reopen()
    assert rec.data(2, 0, b"space is back")
    rec.close()
    assert _payloads(tiny_tmpfs)[0] == {1: accepted, 2: b"space is back"}
