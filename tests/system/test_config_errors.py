"""``navd run`` with a bad configuration: the dotted key on stderr, exit 2, no device opened.

The devices are real listeners (a pty behind a symlink, a TCP server) so the test
can tell that the daemon never touched them.
"""

from __future__ import annotations

import asyncio
import copy
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from navd.bench.ports import PtyPort, TcpServerPort

pytestmark = pytest.mark.timeout(60)


def _good(imu: str, dvl_port: int) -> dict[str, Any]:
    return {"devices": {"imu": {"port": imu}, "dvl": {"host": "127.0.0.1", "port": dvl_port}},
            "origin": {"lat_deg": 31.0, "lon_deg": 121.0},
            "recorder": {"enabled": False}}


def _unknown_key(doc: dict[str, Any]) -> None:
    doc["devices"]["dvl"]["prot"] = 16171


def _wrong_type(doc: dict[str, Any]) -> None:
    doc["devices"]["dvl"]["port"] = "abc"


def _missing_device(doc: dict[str, Any]) -> None:
    del doc["devices"]["imu"]


def _bad_nested(doc: dict[str, Any]) -> None:
    doc["loop"] = {"rate_hz": "fast"}


CASES = [
    pytest.param(_unknown_key, "devices.dvl.prot", id="unknown-key"),
    pytest.param(_wrong_type, "devices.dvl.port", id="wrong-type"),
    pytest.param(_missing_device, "devices.imu", id="missing-device"),
    pytest.param(_bad_nested, "loop.rate_hz", id="wrong-type-loop"),
]


@pytest.mark.parametrize(("mutate", "key"), CASES)
def test_bad_config_exits_2_naming_the_key(tmp_path: Path, mutate: Any, key: str) -> None:
    async def main() -> tuple[subprocess.CompletedProcess[str], int, int]:
        pty = PtyPort(tmp_path / "imu", lambda data, t: None)
        tcp = TcpServerPort(lambda client, data, t: b"")
        await pty.start()
        await tcp.start()
        try:
            doc = copy.deepcopy(_good(str(pty.path), tcp.port))
            mutate(doc)
            cfg = tmp_path / "bad.yaml"
            cfg.write_text(yaml.safe_dump(doc))
            proc = await asyncio.create_subprocess_exec(
                sys.executable, "-m", "navd", "run", "--config", str(cfg),
                stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
            async with asyncio.timeout(30):
                out, err = await proc.communicate()
            assert proc.returncode is not None
            done = subprocess.CompletedProcess([], proc.returncode, out.decode(), err.decode())
            return done, pty.stats.connects, tcp.stats.connects
        finally:
            await pty.stop()
            await tcp.stop()

    done, pty_opens, tcp_connects = asyncio.run(main())
    assert done.returncode == 2, done.stderr
    assert key in done.stderr
    assert "Traceback" not in done.stderr
    assert pty_opens == 0
    assert tcp_connects == 0


def test_good_config_checks_ok(tmp_path: Path) -> None:
    """The base document of the cases above is valid (so each case tests one fault)."""
    cfg = tmp_path / "good.yaml"
    cfg.write_text(yaml.safe_dump(_good(str(tmp_path / "imu"), 16171)))
    proc = subprocess.run([sys.executable, "-m", "navd", "run", "--config", str(cfg), "--check"],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0, proc.stderr
