"""Byte links: a serial port (pyserial-asyncio-fast) or a TCP connection.

A link is opened by an ``Opener`` coroutine and then delivers every chunk it
reads to ``on_data(t_rx, data)`` with ``t_rx`` taken from the injected clock at
the moment the event loop hands the bytes over (the earliest point Python can
see them). ``closed`` resolves when the connection is lost.

A link opened with a ``ReadGate`` is read once per gate release: after a chunk
that emptied the kernel's buffer (shorter than a full read) its transport stops
reading, and at the fusion loop's next tick ``release`` reads what arrived
meanwhile (two 100 Hz IMU frames per 50 Hz tick) straight from the serial
ports' file descriptors, in the tick itself: one ``select`` over the held ports,
then one read of each readable one. A 100 Hz device then
costs no wake-ups of its own and no event-loop round trip per tick (on a
virtual machine one sleep-and-wake costs about 0.1-0.5 ms of CPU, more than
decoding a frame). An error or end of file on that read is left to the
transport: it resumes reading, meets the same condition and closes the link
as it would ungated. The price is up to one loop period of extra latency,
which is why the daemon gates the IMU and the USBL (timed by their device
clocks or slow) and never the DVL (whose report-to-output latency is a target).
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import os
import select
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any

from navd.clock import Clock

OnData = Callable[[float, bytes], None]
#: pyserial-asyncio-fast reads at most this many bytes a time (its ``_max_read_size``)
FULL_READ = 1024


class ReadGate:
    """Transports that stopped reading until the next ``release`` (see the module doc)."""

    __slots__ = ("_held", "holds")

    def __init__(self) -> None:
        #: held transports and their serial ports' fds (-1: not a serial port); a
        #: transport stays in it across releases while its reads come back short
        self._held: dict[asyncio.ReadTransport, int] = {}
        self.holds = 0  #: reads deferred to a release, in all

    def hold(self, transport: asyncio.ReadTransport) -> None:
        """Stop ``transport`` reading until the next ``release``."""
        if transport.is_closing():
            return
        self.holds += 1
        if transport in self._held:  # read by a release: still held
            return
        fd = getattr(getattr(transport, "serial", None), "fd", None)
        transport.pause_reading()
        self._held[transport] = fd if type(fd) is int and fd >= 0 else -1

    def release(self) -> None:
        """Read what every held transport has waiting, now (see the module doc): one
        ``select`` over the held serial ports, then a read of each readable one."""
        held = self._held
        if not held:
            return
        ports: dict[int, asyncio.ReadTransport] = {}
        for transport, fd in list(held.items()):
            if transport.is_closing():
                del held[transport]
            elif fd < 0:
                del held[transport]
                transport.resume_reading()  # not a serial port: the transport reads
            else:
                ports[fd] = transport
        if not ports:
            return
        try:
            readable = select.select(list(ports), [], [], 0)[0]
        except (OSError, ValueError):  # a port closed under us: the transports see to it
            readable = list(ports)
        for fd in readable:  # a port with nothing waiting stays held, no reader armed
            transport = ports[fd]
            if not _read_ready(fd, transport):
                held.pop(transport, None)
                transport.resume_reading()  # the transport meets the error itself
            elif transport.is_closing():
                held.pop(transport, None)


def _read_ready(fd: int, transport: asyncio.ReadTransport) -> bool:
    """Hand ``transport``'s protocol what its readable serial port ``fd`` has waiting.

    A read only follows a ``select`` that found ``fd`` readable, so it cannot block
    whatever the fd's mode. False if the read met an error or end of file (readable
    with nothing to read: the port hung up, as pyserial reads it), or the protocol
    raised: the transport's own read path is then left to meet the same."""
    protocol = transport.get_protocol()
    while True:
        try:
            data = os.read(fd, FULL_READ)
        except BlockingIOError:  # readable, then not: nothing after all
            return True
        except OSError:
            return False
        if not data:
            return False
        try:
            protocol.data_received(data)  # holds the transport again (when short)
        except Exception:
            return False
        if len(data) < FULL_READ or transport.is_closing():
            return True
        try:  # a full read: more may be waiting (after a stall)
            if not select.select([fd], [], [], 0)[0]:
                return True
        except (OSError, ValueError):
            return False


class _LinkProtocol(asyncio.Protocol):
    """Forwards chunks with their arrival time; resolves ``closed`` on loss."""

    def __init__(self, clock: Clock, on_data: OnData, gate: ReadGate | None = None) -> None:
        self._clock = clock
        self._on_data = on_data
        self._gate = gate
        self.closed: asyncio.Future[Exception | None] = asyncio.get_running_loop().create_future()
        self.transport: asyncio.BaseTransport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = transport

    def data_received(self, data: bytes) -> None:
        self._on_data(self._clock.now(), data)
        # a full read means more is waiting: keep reading now, or a fast device would
        # outrun one read per tick
        if self._gate is not None and self.transport is not None and len(data) < FULL_READ:
            self._gate.hold(self.transport)  # type: ignore[arg-type]

    def eof_received(self) -> bool | None:
        return False  # close the transport

    def connection_lost(self, exc: Exception | None) -> None:
        if not self.closed.done():
            self.closed.set_result(exc)


@dataclass
class Link:
    """An open connection to a device."""

    transport: asyncio.BaseTransport
    protocol: _LinkProtocol
    description: str

    def write(self, data: bytes) -> None:
        """Queue ``data`` for the device (never blocks; drops silently if closed)."""
        if data and not self.transport.is_closing():
            self.transport.write(data)  # type: ignore[attr-defined]

    def buffered(self) -> int:
        """Bytes written but not yet taken by the kernel."""
        try:
            return int(self.transport.get_write_buffer_size())  # type: ignore[attr-defined]
        except (AttributeError, TypeError):
            return 0

    async def wait_closed(self) -> Exception | None:
        """Until the device goes away; returns the cause, if any."""
        return await self.protocol.closed

    def close(self) -> None:
        """Close the connection (idempotent)."""
        with contextlib.suppress(Exception):
            self.transport.close()


Opener = Callable[[Clock, OnData], Awaitable[Link]]


def serial_opener(port: str, baudrate: int, gate: ReadGate | None = None) -> Opener:
    """An opener for a serial port (a real tty or a pty), raw 8N1, read through
    ``gate`` if given."""

    async def open_serial(clock: Clock, on_data: OnData) -> Link:
        import serial
        import serial_asyncio_fast

        loop = asyncio.get_running_loop()
        if not os.path.exists(port) and "://" not in port:
            raise FileNotFoundError(errno.ENOENT, "no such serial device", port)
        def factory() -> _LinkProtocol:
            return _LinkProtocol(clock, on_data, gate)

        try:
            if "://" in port:  # a pyserial URL (socket://, rfc2217://...): its own handler
                transport, protocol = await serial_asyncio_fast.create_serial_connection(
                    loop, factory, port, baudrate=baudrate, bytesize=8, parity="N",
                    stopbits=1, exclusive=True)
            else:
                ser = await loop.run_in_executor(None, _open_unflushed, port, baudrate)
                transport, protocol = await serial_asyncio_fast.connection_for_serial(
                    loop, factory, ser)
        except serial.SerialException as exc:
            raise OSError(errno.EIO, str(exc), port) from exc
        return Link(transport, protocol, f"serial {port}@{baudrate}")

    return open_serial


def _open_unflushed(port: str, baudrate: int) -> Any:
    """``port`` opened raw 8N1 by pyserial, without the input flush its ``open()`` ends
    with (``tcflush(TCIFLUSH)``): that flush discards what the device sent between the
    open and the flush (a 100 Hz IMU's first frame after a replug), bytes the
    recorder must keep like any other. A decoder resyncs on a partial frame."""
    import serial

    ser = serial.Serial(None, baudrate=baudrate, bytesize=8, parity="N", stopbits=1,
                        exclusive=True)
    ser.port = port
    patched = hasattr(ser, "_reset_input_buffer")  # POSIX pyserial
    if patched:
        ser._reset_input_buffer = lambda: None  # this object's open() only...
    try:
        ser.open()
    finally:
        if patched:
            del ser._reset_input_buffer  # ...and nothing after it
    return ser


def tcp_opener(host: str, port: int) -> Opener:
    """An opener for a TCP client connection."""

    async def open_tcp(clock: Clock, on_data: OnData) -> Link:
        loop = asyncio.get_running_loop()
        transport, protocol = await loop.create_connection(
            lambda: _LinkProtocol(clock, on_data), host, port)
        return Link(transport, protocol, f"tcp {host}:{port}")

    return open_tcp


@dataclass
class Backoff:
    """Capped exponential back-off for reconnects (reset after a good connection)."""

    initial_s: float = 0.1
    maximum_s: float = 1.0
    factor: float = 2.0
    _next: float = 0.0

    def next_delay(self) -> float:
        """The delay before the next attempt."""
        delay = self._next or self.initial_s
        self._next = min(self.maximum_s, delay * self.factor)
        return delay

    def reset(self) -> None:
        """Forget earlier failures."""
        self._next = 0.0
