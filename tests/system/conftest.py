"""End-to-end fixtures: one bench run per USBL mode, shared by the tests of a session.

Each run is the real thing: simulated devices on ptys and loopback TCP, ``navd run``
as a child process, its NMEA and JSON outputs over UDP. The relay run also feeds
its NMEA to a private gpsd (if installed) and collects gpsd's first TPV with a
position while the devices stream. The scenarios start moving after 3 s (instead
of 20) so a short run covers motion.
"""

from __future__ import annotations

import asyncio
import json
import os
import shutil
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from navd.bench import BenchOptions, BenchRun, run_bench

RUN_S = 12.0  # wall time each run streams
OVERRIDES = {"motion.hold_start_s": 3.0}
HAVE_GPSD = shutil.which("gpsd") is not None and shutil.which("gpspipe") is not None


def free_port(kind: socket.SocketKind) -> int:
    """A port nobody uses right now on 127.0.0.1."""
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def open_fds() -> set[str]:
    """This process's open file descriptors."""
    return set(os.listdir("/proc/self/fd"))


def _wait_listening(port: int, proc: subprocess.Popen[bytes], timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"gpsd exited with {proc.returncode}")
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return
        except OSError:
            time.sleep(0.05)  # retry interval of the poll, not a synchronisation
    raise RuntimeError(f"gpsd did not listen on {port}")


@pytest.fixture(scope="session")
def gpsd(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[int, int] | None]:
    """A private gpsd reading UDP NMEA: (udp_port, client_port), or None if not installed."""
    if not HAVE_GPSD:
        yield None
        return
    d = tmp_path_factory.mktemp("gpsd")
    udp_port, tcp_port = free_port(socket.SOCK_DGRAM), free_port(socket.SOCK_STREAM)
    with open(d / "gpsd.log", "wb") as fh:
        proc = subprocess.Popen(
            ["gpsd", "-N", "-n", "-b", "-F", str(d / "gpsd.sock"), "-S", str(tcp_port),
             f"udp://127.0.0.1:{udp_port}"], stdout=fh, stderr=subprocess.STDOUT)
    try:
        _wait_listening(tcp_port, proc)
        yield udp_port, tcp_port
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


async def _first_tpv(tcp_port: int, out: dict[str, Any], timeout_s: float = 20.0) -> None:
    """gpspipe -w until a TPV with lat/lon (or the deadline); stored in ``out['tpv']``."""
    pipe = await asyncio.create_subprocess_exec(
        "gpspipe", "-w", f"127.0.0.1:{tcp_port}", stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.DEVNULL)
    try:
        assert pipe.stdout is not None
        async with asyncio.timeout(timeout_s):
            while raw := await pipe.stdout.readline():
                try:
                    msg = json.loads(raw)
                except ValueError:
                    continue
                if msg.get("class") == "TPV" and "lat" in msg and "lon" in msg:
                    out["tpv"] = msg
                    out["t"] = time.monotonic()
                    return
    except TimeoutError:
        out["error"] = "no TPV with a position within the deadline"
    finally:
        if pipe.returncode is None:
            pipe.terminate()
        await pipe.communicate()  # reads stdout to EOF, so its pipe closes with this loop


def _run(workdir: Path, **kw: Any) -> BenchRun:
    opts = BenchOptions(duration_s=RUN_S, seed=3, workdir=workdir,
                        overrides={**OVERRIDES, **kw.pop("overrides", {})}, **kw)
    return asyncio.run(run_bench(opts))


@pytest.fixture(scope="session")
def relay_run(tmp_path_factory: pytest.TempPathFactory,
              gpsd: tuple[int, int] | None) -> tuple[BenchRun, dict[str, Any]]:
    """The rectangle scenario (USBL relay), NMEA forwarded to gpsd while it runs."""
    seen: dict[str, Any] = {}
    kw: dict[str, Any] = {}
    if gpsd is not None:
        udp_port, tcp_port = gpsd

        async def during(run: BenchRun) -> None:
            await _first_tpv(tcp_port, seen)

        kw = {"udp": ("127.0.0.1", udp_port), "during": during}
    return _run(tmp_path_factory.mktemp("relay"), **kw), seen


@pytest.fixture(scope="session")
def reverse_run(tmp_path_factory: pytest.TempPathFactory) -> BenchRun:
    """The rectangle scenario with the vehicle pinging a surveyed beacon (USBL reverse)."""
    return _run(tmp_path_factory.mktemp("reverse"), overrides={"usbl.mode": "reverse"})
