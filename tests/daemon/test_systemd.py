"""navd.systemd (sd_notify against a real AF_UNIX socket) and navd.logging."""

from __future__ import annotations

import io
import json
import os
import socket
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
import structlog

from navd.logging import configure_logging, under_journal
from navd.systemd import Notifier, watchdog_interval


@pytest.fixture
def notify_socket(tmp_path: Path) -> Iterator[tuple[socket.socket, str]]:
    path = tmp_path / "notify"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(str(path))
    sock.settimeout(2.0)
    yield sock, str(path)
    sock.close()


def _recv(sock: socket.socket) -> str:
    return sock.recv(4096).decode()


def test_notify_messages(notify_socket: tuple[socket.socket, str]) -> None:
    sock, path = notify_socket
    n = Notifier({"NOTIFY_SOCKET": path})
    assert n.enabled
    assert n.ready("3 devices up")
    assert _recv(sock) == "READY=1\nSTATUS=3 devices up"
    assert n.status("line one\nline two")
    assert _recv(sock) == "STATUS=line one line two"
    assert n.watchdog()
    assert _recv(sock) == "WATCHDOG=1"
    assert n.reloading()
    assert _recv(sock).startswith("RELOADING=1\nMONOTONIC_USEC=")
    assert n.stopping()
    assert _recv(sock) == "STOPPING=1"
    n.close()
    n.close()


def test_abstract_socket_name() -> None:
    name = f"navd-test-{uuid.uuid4().hex}"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(b"\0" + name.encode())
    sock.settimeout(2.0)
    try:
        n = Notifier({"NOTIFY_SOCKET": "@" + name})
        assert n.ready()
        assert _recv(sock) == "READY=1"
        n.close()
    finally:
        sock.close()


def test_noop_without_systemd() -> None:
    n = Notifier({})
    assert not n.enabled
    assert not n.ready()
    assert not n.watchdog_due()
    assert not n.ping_if_due()
    assert not Notifier({"NOTIFY_SOCKET": "vsock:2:123"}).enabled


def test_send_failure_is_counted_not_raised(tmp_path: Path) -> None:
    n = Notifier({"NOTIFY_SOCKET": str(tmp_path / "nobody-listens")})
    assert not n.ready()
    assert n.errors == 1


def test_watchdog_interval_and_pacing(notify_socket: tuple[socket.socket, str]) -> None:
    sock, path = notify_socket
    assert watchdog_interval({"WATCHDOG_USEC": "5000000"}) == 5.0
    assert watchdog_interval({"WATCHDOG_USEC": "5000000", "WATCHDOG_PID": "1"}) is None \
        or os.getpid() == 1
    assert watchdog_interval({"WATCHDOG_USEC": "5000000",
                              "WATCHDOG_PID": str(os.getpid())}) == 5.0
    assert watchdog_interval({"WATCHDOG_USEC": "junk"}) is None
    assert watchdog_interval({"WATCHDOG_USEC": "0"}) is None
    assert watchdog_interval({}) is None
    now = [0.0]
    n = Notifier({"NOTIFY_SOCKET": path, "WATCHDOG_USEC": "4000000"}, monotonic=lambda: now[0])
    assert n.ping_if_due()  # first call pings
    assert _recv(sock) == "WATCHDOG=1"
    now[0] = 1.9
    assert not n.ping_if_due()
    now[0] = 2.0  # half the interval
    assert n.ping_if_due()
    assert _recv(sock) == "WATCHDOG=1"
    n.close()


# ---------------------------------------------------------------- logging

@pytest.fixture(autouse=True)
def _restore_logging() -> Iterator[None]:
    import logging

    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    yield
    structlog.reset_defaults()
    root.handlers[:] = handlers
    root.setLevel(level)


def test_logging_json_under_journal(tmp_path: Path) -> None:
    with open(tmp_path / "log", "w+") as fh:
        st = os.fstat(fh.fileno())
        env = {"JOURNAL_STREAM": f"{st.st_dev}:{st.st_ino}"}
        assert under_journal(fh, env)
        assert configure_logging("info", "auto", fh, env) == "journal"
        structlog.get_logger().warning("dvl_lost", seconds=3)
        structlog.get_logger().debug("hidden")
        fh.seek(0)
        lines = fh.read().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("<4>{")
    doc = json.loads(lines[0][3:])
    assert doc == {"seconds": 3, "event": "dvl_lost", "level": "warning"}


def test_logging_other_journal_stream_is_not_ours(tmp_path: Path) -> None:
    with open(tmp_path / "log", "w") as fh:
        assert not under_journal(fh, {"JOURNAL_STREAM": "1:2"})
        assert not under_journal(fh, {})


def test_logging_json_when_asked_or_not_a_tty() -> None:
    buf = io.StringIO()
    assert configure_logging("debug", "auto", buf, {}) == "json"  # not a terminal
    structlog.get_logger().debug("x", a=1)
    doc = json.loads(buf.getvalue())
    assert doc["event"] == "x"
    assert "timestamp" in doc


def test_logging_console() -> None:
    buf = io.StringIO()
    assert configure_logging("info", "console", buf, {}) == "console"
    structlog.get_logger().info("usbl_fix", range_m=12.5)
    out = buf.getvalue()
    assert "usbl_fix" in out
    assert "range_m=12.5" in out
    assert not out.lstrip().startswith("{")
