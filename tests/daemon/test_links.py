"""Serial links on a real pty: reads through a ``ReadGate`` happen once per release."""

from __future__ import annotations

import asyncio
import contextlib
import os
import tty

import pytest

from navd.clock import MonotonicClock
from navd.io.links import ReadGate, serial_opener

pytestmark = pytest.mark.timeout(30)


async def _until(cond, timeout: float = 5.0) -> None:  # type: ignore[no-untyped-def]
    async with asyncio.timeout(timeout):
        while not cond():
            await asyncio.sleep(0.005)


def _pty() -> tuple[int, str]:
    master, slave = os.openpty()
    tty.setraw(slave)
    path = os.ttyname(slave)
    os.close(slave)
    return master, path


def test_gated_link_reads_what_arrived_in_one_go_at_each_release() -> None:
    async def main() -> None:
        master, path = _pty()
        gate = ReadGate()
        chunks: list[tuple[float, bytes]] = []
        link = await serial_opener(path, 115200, gate)(MonotonicClock(),
                                                      lambda t, d: chunks.append((t, d)))
        try:
            os.write(master, b"first")
            await _until(lambda: len(chunks) == 1)
            assert gate.holds == 1  # the transport stopped reading after that chunk
            os.write(master, b"second")
            await asyncio.sleep(0.05)
            os.write(master, b"third")
            await asyncio.sleep(0.05)
            assert len(chunks) == 1, "nothing may be read before the gate is released"
            t_release = MonotonicClock().now()
            gate.release()
            await _until(lambda: len(chunks) == 2)
            assert chunks[1][1] == b"secondthird"  # both writes, one read
            assert chunks[1][0] >= t_release  # stamped when read, not when written
            assert gate.holds == 2
        finally:
            link.close()
            os.close(master)

    asyncio.run(main())


def test_ungated_link_reads_every_chunk_as_it_arrives() -> None:
    async def main() -> None:
        master, path = _pty()
        chunks: list[bytes] = []
        link = await serial_opener(path, 115200)(MonotonicClock(), lambda t, d: chunks.append(d))
        try:
            for i, part in enumerate((b"a", b"b", b"c")):
                os.write(master, part)
                await _until(lambda want=i + 1: len(chunks) == want)
            assert chunks == [b"a", b"b", b"c"]
        finally:
            link.close()
            os.close(master)

    asyncio.run(main())


def test_a_gated_link_still_sees_its_device_go_away() -> None:
    async def main() -> None:
        master, path = _pty()
        gate = ReadGate()
        chunks: list[bytes] = []
        link = await serial_opener(path, 115200, gate)(MonotonicClock(),
                                                      lambda t, d: chunks.append(d))
        try:
            os.write(master, b"x")
            await _until(lambda: chunks == [b"x"])
            os.close(master)  # unplugged while the transport is held
            master = -1
            gate.release()
            async with asyncio.timeout(5):
                await link.wait_closed()
            gate.release()  # a closed transport is skipped, not resumed
        finally:
            link.close()
            if master >= 0:
                with contextlib.suppress(OSError):
                    os.close(master)

    asyncio.run(main())


def test_a_gated_link_keeps_reading_while_reads_come_back_full() -> None:
    """More than one full read waiting at a release is all read then, not one per tick:
    a device faster than 1 kB per tick must not fall behind."""
    from navd.io.links import FULL_READ

    async def main() -> None:
        master, path = _pty()
        gate = ReadGate()
        chunks: list[bytes] = []
        link = await serial_opener(path, 115200, gate)(MonotonicClock(),
                                                      lambda t, d: chunks.append(d))
        try:
            os.write(master, b"x")
            await _until(lambda: len(chunks) == 1)  # held now
            blob = bytes(range(256)) * (3 * FULL_READ // 256 + 1)  # > 3 full reads
            os.write(master, blob)
            await asyncio.sleep(0.05)
            gate.release()
            await _until(lambda: sum(map(len, chunks)) == 1 + len(blob))
            assert b"".join(chunks[1:]) == blob
            assert gate.holds == 2  # held again only after the last, short read
        finally:
            link.close()
            os.close(master)

    asyncio.run(main())
