"""The bench's transports on their own: pty peer detection and restart, TCP restart, no leaks."""

from __future__ import annotations

import asyncio
import contextlib
import os
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import serial
import serial_asyncio_fast

from navd.bench.ports import SETTLE_S, PtyPort, TcpServerPort
from tests.system.conftest import open_fds

pytestmark = pytest.mark.timeout(30)


@pytest.fixture(autouse=True)
def no_fd_leak() -> Iterator[None]:
    """Every fd a test opens is closed when it ends."""
    before = open_fds()
    yield
    assert open_fds() - before == set()


class _Rx(asyncio.Protocol):
    def __init__(self) -> None:
        self.data = bytearray()
        self.got = asyncio.Event()
        self.lost = asyncio.Event()

    def data_received(self, data: bytes) -> None:
        self.data += data
        self.got.set()

    def connection_lost(self, exc: Exception | None) -> None:
        self.lost.set()


async def _open_serial(path: Path) -> tuple[asyncio.BaseTransport, _Rx]:
    loop = asyncio.get_running_loop()
    return await serial_asyncio_fast.create_serial_connection(  # type: ignore[no-any-return]
        loop, _Rx, str(path), baudrate=115200)


def test_pty_writes_only_to_an_open_peer_and_survives_restart(tmp_path: Path) -> None:
    async def main() -> None:
        got_host: list[bytes] = []
        connected = asyncio.Event()
        port = PtyPort(tmp_path / "dev", lambda d, t: got_host.append(d))
        port.on_connect = connected.set
        await port.start()
        try:
            assert not port.write(b"early")  # nobody has the slave open
            assert port.stats.dropped_unconnected == 5
            tr, rx = await _open_serial(port.path)
            async with asyncio.timeout(5):
                await connected.wait()
            assert port.write(b"hello")
            async with asyncio.timeout(5):
                await rx.got.wait()
            assert bytes(rx.data) == b"hello"
            tr.write(b"cmd")  # type: ignore[attr-defined]
            async with asyncio.timeout(5):
                while not got_host:
                    await asyncio.sleep(0.01)  # poll interval of the check, not a sync
            assert b"".join(got_host) == b"cmd"
            connected.clear()
            await port.restart()  # the "cable" is pulled: the reader sees the pty go away
            async with asyncio.timeout(5):
                await rx.lost.wait()
            tr.close()
            tr2, rx2 = await _open_serial(port.path)
            async with asyncio.timeout(5):
                await connected.wait()
            assert port.write(b"again")
            async with asyncio.timeout(5):
                await rx2.got.wait()
            assert bytes(rx2.data) == b"again"
            assert port.stats.connects == 2
            assert port.stats.bytes_written == 10
            assert port.slave_name  # the symlink now names the new pty's slave
            assert os.readlink(port.path) == port.slave_name
            tr2.close()
        finally:
            await port.stop()
        assert not port.path.exists()

    asyncio.run(main())


def test_an_unplug_waits_for_the_last_write_to_settle(tmp_path: Path) -> None:
    """A write reaches the slave's FIONREAD through the kernel's flip buffer a moment
    later: an unplug right after a write must not take an empty FIONREAD for "all
    read" and close the master on bytes still in flight (uncounted: a fault run saw
    one 83-byte IMU frame vanish so). It waits ``SETTLE_S`` after the last write; what
    the host has not read by then is counted as discarded at close."""

    async def main() -> None:
        connected = asyncio.Event()
        port = PtyPort(tmp_path / "dev", lambda d, t: None)
        port.on_connect = connected.set
        await port.start()
        try:
            tr, rx = await _open_serial(port.path)
            async with asyncio.timeout(5):
                await connected.wait()
            assert port.write(b"frame")
            t0 = time.monotonic()
            unread = await port.unplug(drain_timeout_s=1.0)
            assert time.monotonic() - t0 >= SETTLE_S
            assert bytes(rx.data) == b"frame"  # read while the unplug waited
            assert unread == 0
            assert port.stats.discarded_at_close == 0
            tr.close()
        finally:
            await port.stop()

    asyncio.run(main())


def test_tcp_server_broadcasts_and_restarts_on_the_same_port() -> None:
    async def main() -> None:
        server = TcpServerPort(lambda c, data, t: b"re:" + data)
        await server.start()
        try:
            port = server.port
            r1, w1 = await asyncio.open_connection("127.0.0.1", port)
            r2, w2 = await asyncio.open_connection("127.0.0.1", port)
            async with asyncio.timeout(5):
                while len(server._clients) < 2:
                    await asyncio.sleep(0.01)  # poll interval of the check, not a sync
                assert server.broadcast(b"line\n") == 2
                assert await r1.readline() == b"line\n"
                assert await r2.readline() == b"line\n"
                w1.write(b"get\n")
                assert await r1.readexactly(7) == b"re:get\n"
            await server.restart()
            assert server.port == port
            async with asyncio.timeout(5):
                try:
                    rest = await r1.read()
                except ConnectionResetError:  # abort() sends a RST
                    rest = b""
            assert rest == b""  # the restart dropped the client
            for w in (w1, w2):
                w.close()
                with contextlib.suppress(ConnectionError):
                    await w.wait_closed()
            _r3, w3 = await asyncio.open_connection("127.0.0.1", port)
            async with asyncio.timeout(5):
                while server.stats.connects < 3:
                    await asyncio.sleep(0.01)  # poll interval of the check, not a sync
            w3.close()
            await w3.wait_closed()
        finally:
            await server.stop()

    asyncio.run(main())


def test_pty_start_stop_leaves_nothing_behind(tmp_path: Path) -> None:
    async def main() -> None:
        port = PtyPort(tmp_path / "dev", lambda d, t: None)
        for _ in range(3):
            await port.start()
            assert port.path.is_symlink()
            await port.stop()
        assert not port.path.exists()
        assert not [t for t in asyncio.all_tasks() if t is not asyncio.current_task()]

    asyncio.run(main())


def test_serial_open_flushes_what_was_written_before() -> None:
    """Why the pty never writes to a closed peer: pyserial drops pending input on open."""
    m, s = os.openpty()
    try:
        os.write(m, b"stale")
        name = os.ttyname(s)
        with serial.Serial(name, 115200, timeout=0) as sp:
            assert sp.read(100) == b""
    finally:
        os.close(m)
        os.close(s)
