"""The NMEA sink against a real gpsd: UDP on loopback in, ``gpspipe -w`` JSON out.

gpsd reads a UDP feed given as ``udp://ADDRESS:PORT`` (gpsd(8), "UDP feed"); ``-b``
keeps it from writing probe strings back, ``-n`` opens the feed without waiting for
a client, ``-F`` puts the control socket in our temp dir and ``-S`` moves the client
port off 2947. Needs the Debian packages ``gpsd`` and ``gpsd-clients``.
"""

from __future__ import annotations

import asyncio
import json
import shutil
import socket
import subprocess
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from navd.config import NmeaUdpOutput
from navd.sinks.udp import NmeaUdpSink
from tests.daemon.conftest import FakeSolution, Flags

pytestmark = pytest.mark.skipif(
    shutil.which("gpsd") is None or shutil.which("gpspipe") is None,
    reason="gpsd/gpspipe not installed (apt-get install gpsd gpsd-clients)")

STATUS_DR = 5  # gpsd TPV "status": dead reckoning (include/gps.h)


def _free_port(kind: socket.SocketKind) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_listening(port: int, proc: subprocess.Popen[bytes], log: Path,
                    timeout_s: float = 10.0) -> None:
    """Until gpsd accepts TCP connections (polling a real event under a deadline)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"gpsd exited with {proc.returncode}: {log.read_text()[-2000:]}")
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return
        except OSError:
            time.sleep(0.05)  # retry interval of the poll, not a synchronisation
    pytest.fail(f"gpsd did not listen on {port} within {timeout_s} s: {log.read_text()[-2000:]}")


@pytest.fixture
def gpsd(tmp_path: Path) -> Iterator[tuple[int, int]]:
    """A private gpsd; yields (udp_feed_port, client_port) and always terminates it."""
    udp_port, tcp_port = _free_port(socket.SOCK_DGRAM), _free_port(socket.SOCK_STREAM)
    log = tmp_path / "gpsd.log"
    with open(log, "wb") as fh:
        proc = subprocess.Popen(
            ["gpsd", "-N", "-n", "-b", "-F", str(tmp_path / "gpsd.sock"), "-S", str(tcp_port),
             f"udp://127.0.0.1:{udp_port}"], stdout=fh, stderr=subprocess.STDOUT)
    try:
        _wait_listening(tcp_port, proc, log)
        yield udp_port, tcp_port
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


async def _send_forever(sink: NmeaUdpSink, current: dict[str, Any]) -> None:
    """Emit the current solution at the sink's 10 Hz (pacing, not synchronisation)."""
    loop = asyncio.get_running_loop()
    while True:
        now = loop.time()
        sink.emit(replace(current["solution"], t=now), now)
        await asyncio.sleep(0.1)


async def _tpv_until(lines: asyncio.StreamReader, predicate: Any) -> dict[str, Any]:
    while True:
        raw = await lines.readline()
        if not raw:
            raise AssertionError("gpspipe ended")
        try:
            msg = json.loads(raw)
        except ValueError:
            continue
        if msg.get("class") == "TPV" and predicate(msg):
            return msg


def test_gpsd_decodes_our_nmea(gpsd: tuple[int, int]) -> None:
    udp_port, tcp_port = gpsd
    aided = FakeSolution(lat_deg=47.37701234, lon_deg=-8.54156789, vn_m_s=0.0, ve_m_s=0.0)
    dr = replace(aided, lat_deg=-33.85678901, lon_deg=151.21529876,
                 flags=Flags.DVL_AIDING | Flags.DEAD_RECKONING)
    sink = NmeaUdpSink(NmeaUdpOutput(host="127.0.0.1", port=udp_port, rate_hz=10,
                                     profile="strict"))

    async def main() -> tuple[dict[str, Any], dict[str, Any]]:
        current = {"solution": aided}
        pipe = await asyncio.create_subprocess_exec(
            "gpspipe", "-w", f"127.0.0.1:{tcp_port}", stdout=asyncio.subprocess.PIPE,
            stderr=asyncio.subprocess.DEVNULL)
        sender = asyncio.create_task(_send_forever(sink, current))
        try:
            assert pipe.stdout is not None
            async with asyncio.timeout(15):
                first = await _tpv_until(pipe.stdout, lambda m: "lat" in m and "lon" in m
                                         and m.get("mode") == 3)
                current["solution"] = dr
                second = await _tpv_until(pipe.stdout, lambda m: m.get("status") == STATUS_DR
                                          and m.get("lat", 0) < 0)
            return first, second
        finally:
            sender.cancel()
            pipe.terminate()
            await pipe.communicate()  # reads stdout to EOF, so its pipe closes with this loop

    try:
        first, second = asyncio.run(main())
    finally:
        sink.close()
    assert abs(first["lat"] - aided.lat_deg) < 1e-6
    assert abs(first["lon"] - aided.lon_deg) < 1e-6
    assert first.get("status", 1) != STATUS_DR
    assert abs(second["lat"] - dr.lat_deg) < 1e-6
    assert abs(second["lon"] - dr.lon_deg) < 1e-6
    assert second["mode"] == 3  # DR is still a fix for gpsd: RMC 'A' with mode 'E'
    assert sink.stats.send_errors == 0
