"""Transports for the simulated devices: a pty the daemon opens as a serial port, a TCP server.

Both are content-blind (pymodbus ``transport/``): they deliver host bytes to a
callback with the host ``CLOCK_MONOTONIC`` time they arrived, write device bytes
through a bounded buffer, and log every byte written (time, count) so the bench
can check "bytes lost" and latency later. Both can be stopped and started again:
a restarted pty is a *new* pty, re-pointed by the same stable symlink (what udev
does for a re-plugged USB adapter); a restarted TCP server binds the same port.

Pty "connected" detection: the bench keeps no slave fd open, so while nobody has
the slave open a read of the master fails with ``EIO`` (and epoll reports
``EPOLLHUP`` constantly). The port then polls the master every ``poll_s`` until a
read stops failing, which is when the daemon has opened the slave. Nothing is
written while disconnected: pyserial flushes the input queue on open, so bytes
written before it would be lost without a trace (they are counted as
``dropped_unconnected`` instead).
"""

from __future__ import annotations

import array
import asyncio
import contextlib
import errno
import fcntl
import os
import socket
import termios
import time
import tty
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

OnData = Callable[[bytes, float], None]
Now = Callable[[], float]

MAX_BUFFER = 64 * 1024  # device bytes waiting for the reader (a real UART FIFO is far smaller)
MAX_LOG = 2_000_000  # write-log entries kept (about 5 h of a 100 Hz stream)
#: how long after its last write a pty's empty FIONREAD is believed at an unplug: a
#: write reaches the slave's line discipline (what FIONREAD counts, and what the
#: host's select sees) through the kernel's flip buffer, pushed by a worker thread a
#: moment later; closing the master first discards it uncounted
SETTLE_S = 0.05


@dataclass
class PortStats:
    """What one port did (all byte counts are device -> host unless named ``rx``)."""

    bytes_written: int = 0
    writes: int = 0
    bytes_rx: int = 0
    connects: int = 0
    disconnects: int = 0
    dropped_unconnected: int = 0
    dropped_overflow: int = 0
    injected: int = 0  # of bytes_written: garbage the bench injected (not the device's data)
    discarded_at_close: int = 0  # written, unread by the host when the port closed (kernel)
    write_log: deque[tuple[float, int]] = field(default_factory=lambda: deque(maxlen=MAX_LOG))

    def wrote(self, t: float, n: int) -> None:
        """Account ``n`` bytes handed to the kernel at ``t``."""
        self.bytes_written += n
        self.writes += 1
        self.write_log.append((t, n))

    @property
    def device_bytes(self) -> int:
        """Bytes of the device's own data written (``bytes_written`` minus ``injected``)."""
        return self.bytes_written - self.injected

    def summary(self) -> dict[str, int]:
        """The counters (no write log)."""
        return {"bytes_written": self.bytes_written, "writes": self.writes,
                "bytes_rx": self.bytes_rx, "connects": self.connects,
                "disconnects": self.disconnects, "dropped_unconnected": self.dropped_unconnected,
                "dropped_overflow": self.dropped_overflow, "injected": self.injected,
                "discarded_at_close": self.discarded_at_close}


class PtyPort:
    """A pseudo-terminal; the daemon opens ``path`` (a symlink to the slave)."""

    def __init__(self, path: str | Path, on_data: OnData, *, now: Now = time.monotonic,
                 max_buffer: int = MAX_BUFFER, poll_s: float = 0.01) -> None:
        self.path = Path(path)
        self.on_data = on_data
        self.on_connect: Callable[[], None] | None = None
        self.on_disconnect: Callable[[], None] | None = None
        self.stats = PortStats()
        self.slave_name = ""
        self._now = now
        self._max_buffer = max_buffer
        self._poll_s = poll_s
        self._master: int | None = None
        self._buf = bytearray()
        self._writer_on = False
        self._reader_on = False
        self._watch: asyncio.Task[None] | None = None
        self._unplugging = False
        self._segs: deque[list[Any]] = deque()  # [nbytes, injected] of what _buf holds
        self._last_write = -float("inf")  # time.monotonic() of the last write to the kernel
        self.connected = False

    # ------------------------------------------------------------------ life cycle

    async def start(self) -> None:
        """Create a new pty (raw), point the symlink at it, wait for the daemon in background."""
        if self._master is not None:
            return
        master, slave = os.openpty()
        try:
            tty.setraw(slave)
            self.slave_name = os.ttyname(slave)
        finally:
            os.close(slave)
        os.set_blocking(master, False)
        self._master = master
        tmp = self.path.with_name(self.path.name + ".new")
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        tmp.symlink_to(self.slave_name)
        tmp.replace(self.path)  # atomic: the daemon never sees a missing link mid-restart
        self._watch = asyncio.create_task(self._wait_for_peer(), name=f"pty-watch-{self.path.name}")

    async def stop(self, unlink: bool = True) -> None:
        """Close the pty (the daemon sees EOF/EIO); idempotent."""
        if self._watch is not None:
            self._watch.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._watch
            self._watch = None
        if self._master is None:
            return
        self._set_disconnected()
        os.close(self._master)
        self._master = None
        if unlink:
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()

    async def restart(self) -> None:
        """A new pty behind the same symlink (fault injection: cable pulled and replugged)."""
        await self.stop(unlink=False)
        await self.start()

    async def unplug(self, drain_timeout_s: float = 0.2) -> int:
        """Pull the cable: stop writing, give the host ``drain_timeout_s`` to read what the
        kernel holds, then close the pty and remove the symlink (as udev does).

        The kernel discards unread input when a pty's master closes (the slave's
        read returns EOF), so whatever the host had not read by then is counted in
        ``stats.discarded_at_close`` (and returned): the bytes a real cable pull
        loses in flight, measured rather than guessed.
        """
        if self._master is None:
            return 0
        self._unplugging = True
        try:
            unread = await self._drain(drain_timeout_s)
        finally:
            self._unplugging = False
        self.stats.discarded_at_close += unread
        await self.stop(unlink=True)
        return unread

    def unread(self) -> int:
        """Bytes written that the host has not read yet (FIONREAD on the slave; 0 if closed)."""
        if self._master is None or not self.slave_name:
            return 0
        try:
            fd = os.open(self.slave_name, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        except OSError:
            return 0
        try:
            n = array.array("i", [0])
            fcntl.ioctl(fd, termios.FIONREAD, n)
            return int(n[0]) + len(self._buf)
        except OSError:
            return len(self._buf)
        finally:
            os.close(fd)

    async def _drain(self, timeout_s: float) -> int:
        """Until the host has read everything (an empty FIONREAD ``SETTLE_S`` after the
        last write) or ``timeout_s``; the bytes still unread."""
        deadline = time.monotonic() + timeout_s
        while (n := self.unread()) or time.monotonic() - self._last_write < SETTLE_S:
            if time.monotonic() >= deadline:
                break
            await asyncio.sleep(0.005)  # poll period of a level we cannot await
        return n

    # ------------------------------------------------------------------ writing

    def write(self, data: bytes, injected: bool = False) -> bool:
        """Queue ``data`` for the daemon; False (and counted) if nobody listens or it is full.

        ``injected``: bench-made garbage (counted in ``stats.injected`` when written).
        """
        if not data:
            return True
        if not self.connected or self._master is None or self._unplugging:
            self.stats.dropped_unconnected += len(data)
            return False
        if len(self._buf) + len(data) > self._max_buffer:
            self.stats.dropped_overflow += len(data)
            return False
        self._segs.append([len(data), injected])
        self._buf += data
        self._flush()
        return True

    @property
    def pending(self) -> int:
        """Bytes queued but not yet accepted by the kernel."""
        return len(self._buf)

    def _flush(self) -> None:
        assert self._master is not None
        while self._buf:
            t = self._now()  # before the call: the reader may stamp its read before it returns
            try:
                n = os.write(self._master, self._buf)
            except BlockingIOError:
                break
            except OSError as exc:
                if exc.errno == errno.EIO:
                    self._set_disconnected()
                    return
                raise
            self.stats.wrote(t, n)
            self._last_write = time.monotonic()
            self._account(n)
            del self._buf[:n]
        loop = asyncio.get_running_loop()
        if self._buf and not self._writer_on:
            loop.add_writer(self._master, self._flush)
            self._writer_on = True
        elif not self._buf and self._writer_on:
            loop.remove_writer(self._master)
            self._writer_on = False

    def _account(self, n: int) -> None:
        """``n`` bytes of ``_buf`` went out: count the injected share."""
        while n and self._segs:
            seg = self._segs[0]
            k = min(n, seg[0])
            if seg[1]:
                self.stats.injected += k
            seg[0] -= k
            n -= k
            if not seg[0]:
                self._segs.popleft()

    # ------------------------------------------------------------------ reading

    def _read(self) -> bytes | None:
        """One read of the master: bytes, b"" (nothing yet) or None (no peer: EIO)."""
        assert self._master is not None
        try:
            return os.read(self._master, 4096)
        except BlockingIOError:
            return b""
        except OSError as exc:
            if exc.errno == errno.EIO:
                return None
            raise

    def _on_readable(self) -> None:
        data = self._read()
        if data is None:
            self._set_disconnected()
            self._watch = asyncio.create_task(self._wait_for_peer(),
                                              name=f"pty-watch-{self.path.name}")
        elif data:
            self._deliver(data)

    def _deliver(self, data: bytes) -> None:
        self.stats.bytes_rx += len(data)
        self.on_data(data, self._now())

    async def _wait_for_peer(self) -> None:
        while self._master is not None:
            data = self._read()
            if data is not None:
                self._set_connected()
                if data:
                    self._deliver(data)
                return
            await asyncio.sleep(self._poll_s)  # the poll period of a level we cannot await

    def _set_connected(self) -> None:
        assert self._master is not None
        self.connected = True
        self.stats.connects += 1
        asyncio.get_running_loop().add_reader(self._master, self._on_readable)
        self._reader_on = True
        if self.on_connect is not None:
            self.on_connect()

    def _set_disconnected(self) -> None:
        loop = asyncio.get_running_loop()
        if self._master is not None:
            if self._reader_on:
                loop.remove_reader(self._master)
            if self._writer_on:
                loop.remove_writer(self._master)
        self._reader_on = self._writer_on = False
        if self._buf:
            self.stats.dropped_unconnected += len(self._buf)
            self._buf.clear()
        self._segs.clear()
        if self.connected:
            self.connected = False
            self.stats.disconnects += 1
            if self.on_disconnect is not None:
                self.on_disconnect()


class _Client(asyncio.Protocol):
    def __init__(self, server: TcpServerPort) -> None:
        self.server = server
        self.transport: asyncio.Transport | None = None
        self.state: Any = None  # the device's per-client state (e.g. its decoder)

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        assert isinstance(transport, asyncio.Transport)
        self.transport = transport
        sock = transport.get_extra_info("socket")
        if sock is not None:  # a device writes whole lines; Nagle would hold one for the
            # peer's delayed ACK (up to 200 ms on Linux) when the host sends nothing back
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.server._clients.add(self)
        self.server.stats.connects += 1
        if self.server.on_connect is not None:
            self.server.on_connect(self)

    def data_received(self, data: bytes) -> None:
        self.server.stats.bytes_rx += len(data)
        reply = self.server.on_client_data(self, data, self.server._now())
        if reply:
            self.server.send_to(self, reply)

    def connection_lost(self, exc: Exception | None) -> None:
        self.server._clients.discard(self)
        self.server.stats.disconnects += 1


ClientData = Callable[[_Client, bytes, float], bytes]


class TcpServerPort:
    """A TCP server on ``host`` (ephemeral port unless given); device output goes to every
    client. A restart binds the same port again."""

    def __init__(self, on_client_data: ClientData, *, host: str = "127.0.0.1", port: int = 0,
                 now: Now = time.monotonic, max_buffer: int = 256 * 1024) -> None:
        self.on_client_data = on_client_data
        self.on_connect: Callable[[_Client], None] | None = None
        self.host = host
        self.port = port
        self.stats = PortStats()
        self._now = now
        self._max_buffer = max_buffer
        self._server: asyncio.Server | None = None
        self._clients: set[_Client] = set()

    @property
    def connected(self) -> bool:
        """True while at least one client is connected."""
        return bool(self._clients)

    async def start(self) -> None:
        """Listen (idempotent)."""
        if self._server is not None:
            return
        loop = asyncio.get_running_loop()
        self._server = await loop.create_server(lambda: _Client(self), self.host, self.port,
                                                reuse_address=True)
        self.port = int(self._server.sockets[0].getsockname()[1])

    async def stop(self, graceful: bool = False) -> None:
        """Stop listening and drop every client; idempotent.

        ``graceful``: close each connection after its queued bytes (FIN, as a device
        whose server process restarts), instead of resetting it (RST), which loses
        whatever the kernel still held for the peer.
        """
        server, self._server = self._server, None
        if server is not None:
            server.close()
        for c in list(self._clients):
            if c.transport is not None:
                if graceful:
                    c.transport.close()
                else:
                    c.transport.abort()
        self._clients.clear()
        if server is not None:
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(5.0):
                    await server.wait_closed()

    async def restart(self, graceful: bool = False) -> None:
        """Drop the clients and listen again on the same port."""
        await self.stop(graceful)
        await self.start()

    def send_to(self, client: _Client, data: bytes, injected: bool = False) -> bool:
        """Write ``data`` to one client (bounded: dropped and counted when its buffer is full)."""
        t = client.transport
        if t is None or t.is_closing():
            self.stats.dropped_unconnected += len(data)
            return False
        if t.get_write_buffer_size() + len(data) > self._max_buffer:
            self.stats.dropped_overflow += len(data)
            return False
        now = self._now()  # before the call: the reader may stamp its read before it returns
        t.write(data)
        self.stats.wrote(now, len(data))
        if injected:
            self.stats.injected += len(data)
        return True

    def broadcast(self, data: bytes, injected: bool = False) -> int:
        """Write ``data`` to every client; returns how many took it (``last_write`` = when)."""
        if not self._clients:
            self.stats.dropped_unconnected += len(data)
            return 0
        return sum(self.send_to(c, data, injected) for c in list(self._clients))
