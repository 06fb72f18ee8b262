"""Serial links on a real pty: reads through a ``ReadGate`` happen once per release."""

from __future__ import annotations

import asyncio
import contextlib
import os
import tty
from collections.abc import AsyncIterator

import pytest

from navd.clock import MonotonicClock
from navd.io.links import FULL_READ, Link, ReadGate, serial_opener

pytestmark = pytest.mark.timeout(30)


async def _until(cond, timeout: float = 5.0) -> None:  # type: ignore[no-untyped-def]
    async with asyncio.timeout(timeout):
        while not cond():
            await asyncio.sleep(0.005)


class _Pty:
    """A raw pty whose slave a serial link opens; ``chunks``: ``(t_rx, data)`` it read."""

    def __init__(self) -> None:
        self.master, slave = os.openpty()
        tty.setraw(slave)
        self.path = os.ttyname(slave)
        os.close(slave)
        self.chunks: list[tuple[float, bytes]] = []

    @property
    def data(self) -> list[bytes]:
        return [d for _, d in self.chunks]

    def unplug(self) -> None:
        os.close(self.master)
        self.master = -1


@contextlib.asynccontextmanager
async def _link(gate: ReadGate | None = None) -> AsyncIterator[tuple[_Pty, Link]]:
    """A link on a fresh pty, both closed at the end."""
    pty = _Pty()
    link = await serial_opener(pty.path, 115200, gate)(
        MonotonicClock(), lambda t, d: pty.chunks.append((t, d)))
    try:
        yield pty, link
    finally:
        link.close()
        if pty.master >= 0:
            with contextlib.suppress(OSError):
                os.close(pty.master)


def test_gated_link_reads_what_arrived_in_one_go_at_each_release() -> None:
    async def main() -> None:
        gate = ReadGate()
        async with _link(gate) as (pty, _):
            os.write(pty.master, b"first")
            await _until(lambda: len(pty.chunks) == 1)
            assert gate.holds == 1  # the transport stopped reading after that chunk
            os.write(pty.master, b"second")
            await asyncio.sleep(0.05)
            os.write(pty.master, b"third")
            await asyncio.sleep(0.05)
            assert len(pty.chunks) == 1, "nothing may be read before the gate is released"
            t_release = MonotonicClock().now()
            gate.release()
            await _until(lambda: len(pty.chunks) == 2)
            assert pty.chunks[1][1] == b"secondthird"  # both writes, one read
            assert pty.chunks[1][0] >= t_release  # stamped when read, not when written
            assert gate.holds == 2

    asyncio.run(main())


def test_ungated_link_reads_every_chunk_as_it_arrives() -> None:
    async def main() -> None:
        async with _link() as (pty, _):
            for i, part in enumerate((b"a", b"b", b"c")):
                os.write(pty.master, part)
                await _until(lambda want=i + 1: len(pty.chunks) == want)
            assert pty.data == [b"a", b"b", b"c"]

    asyncio.run(main())


def test_a_gated_link_still_sees_its_device_go_away() -> None:
    async def main() -> None:
        gate = ReadGate()
        async with _link(gate) as (pty, link):
            os.write(pty.master, b"x")
            await _until(lambda: pty.data == [b"x"])
            pty.unplug()  # while the transport is held
            gate.release()
            async with asyncio.timeout(5):
                await link.wait_closed()
            gate.release()  # a closed transport is skipped, not resumed

    asyncio.run(main())


def test_a_gated_link_keeps_reading_while_reads_come_back_full() -> None:
    """More than one full read waiting at a release is all read then, not one per tick:
    a device faster than 1 kB per tick must not fall behind."""

    async def main() -> None:
        gate = ReadGate()
        async with _link(gate) as (pty, _):
            os.write(pty.master, b"x")
            await _until(lambda: len(pty.chunks) == 1)  # held now
            blob = bytes(range(256)) * (3 * FULL_READ // 256 + 1)  # > 3 full reads
            os.write(pty.master, blob)
            await asyncio.sleep(0.05)
            gate.release()
            await _until(lambda: sum(map(len, pty.data)) == 1 + len(blob))
            assert b"".join(pty.data[1:]) == blob
            assert gate.holds == 2  # held again only after the last, short read

    asyncio.run(main())


def test_a_release_reads_in_the_call_itself_and_an_idle_port_stays_held() -> None:
    """The tick reads the held port's fd itself: what waited is delivered before
    ``release`` returns (no event-loop round trip), and a release with nothing
    waiting leaves the port held (no reader armed, so no wake-up of its own)."""

    async def main() -> None:
        gate = ReadGate()
        async with _link(gate) as (pty, _):
            os.write(pty.master, b"x")
            await _until(lambda: len(pty.chunks) == 1)  # held now
            gate.release()  # nothing waiting
            assert gate.holds == 1
            assert len(pty.chunks) == 1
            os.write(pty.master, b"late")
            await asyncio.sleep(0.05)
            assert len(pty.chunks) == 1, "an idle release must not re-arm the reader"
            gate.release()
            assert pty.data == [b"x", b"late"]  # read during release(), synchronously
            assert gate.holds == 2

    asyncio.run(main())


def test_bytes_the_device_sent_before_the_port_opened_are_read_not_flushed() -> None:
    """pyserial's ``open()`` ends by flushing the kernel's input (TCIFLUSH): a frame a
    100 Hz device sent while the port was being opened would be lost unread (a replug
    race the fault bench caught). navd opens without that flush: what the kernel holds
    at open is delivered like any later byte, and the recorder keeps it."""

    async def main() -> None:
        pty = _Pty()
        frame = bytes(range(83))  # one MTData2 frame's worth
        os.write(pty.master, frame)  # queued in the slave's input before anyone opens it
        link = await serial_opener(pty.path, 115200)(
            MonotonicClock(), lambda t, d: pty.chunks.append((t, d)))
        try:
            os.write(pty.master, b"after")
            await _until(lambda: sum(map(len, pty.data)) >= len(frame) + 5)
            assert b"".join(pty.data) == frame + b"after"
            link.transport.serial.reset_input_buffer()  # the method itself is pyserial's again
        finally:
            link.close()
            os.close(pty.master)

    asyncio.run(main())
