"""systemd integration with the stdlib only: ``sd_notify`` and the watchdog interval.

Under ``Type=notify`` systemd puts the path of an ``AF_UNIX``/``SOCK_DGRAM`` socket in
``$NOTIFY_SOCKET`` (a leading ``@`` means the Linux abstract namespace, i.e. a NUL
byte) and, with ``WatchdogSec=``, the interval in ``$WATCHDOG_USEC`` (for the process
``$WATCHDOG_PID``, if set). Messages are newline-separated ``KEY=value`` assignments:
``READY=1``, ``STATUS=...``, ``WATCHDOG=1``, ``STOPPING=1``, ``RELOADING=1``.

Outside systemd every call is a no-op, so the daemon runs the same on a terminal.
The watchdog ping must prove the daemon works: send ``WATCHDOG=1`` from the fusion
loop after an epoch has completed, not from a separate timer.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable, Mapping

import structlog

__all__ = ["Notifier", "watchdog_interval"]

log = structlog.get_logger("navd.systemd")


def watchdog_interval(environ: Mapping[str, str] | None = None) -> float | None:
    """The watchdog timeout in seconds from ``$WATCHDOG_USEC``, or ``None`` if not enabled.

    ``None`` too when ``$WATCHDOG_PID`` names another process. Ping at least every half
    of it (``Notifier.watchdog_due`` does).
    """
    env = os.environ if environ is None else environ
    usec = env.get("WATCHDOG_USEC", "")
    pid = env.get("WATCHDOG_PID", "")
    if pid and pid.isdigit() and int(pid) != os.getpid():
        return None
    try:
        value = int(usec)
    except ValueError:
        return None
    return value / 1e6 if value > 0 else None


def _address(path: str) -> str | bytes | None:
    if not path:
        return None
    if path.startswith("@"):
        return b"\0" + path[1:].encode()
    if path.startswith("/"):
        return path
    return None  # vsock (vsock:CID:PORT) and relative paths are not supported


class Notifier:
    """Sends state notifications to the service manager (no-op when not under systemd).

    Args:
        environ: environment to read ``NOTIFY_SOCKET``/``WATCHDOG_USEC`` from
            (default ``os.environ``).
        monotonic: clock for ``watchdog_due`` (injectable for tests).
    """

    def __init__(self, environ: Mapping[str, str] | None = None,
                 monotonic: Callable[[], float] | None = None) -> None:
        env = os.environ if environ is None else environ
        self.address = _address(env.get("NOTIFY_SOCKET", ""))
        self.watchdog_s = watchdog_interval(env)
        self._now = monotonic or time.monotonic
        self._sock: socket.socket | None = None
        self._last_ping: float | None = None
        self.errors = 0

    @property
    def enabled(self) -> bool:
        """True when running under a service manager that listens."""
        return self.address is not None

    def notify(self, **fields: str | int) -> bool:
        """Send ``KEY=value`` lines (``notify(READY=1, STATUS="running")``).

        Returns:
            True if sent; False if not under systemd or the send failed (counted in
            ``errors``, logged; never raised).
        """
        if self.address is None:
            return False
        msg = "\n".join(f"{k}={v}" for k, v in fields.items()).encode()
        try:
            if self._sock is None:
                self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
            self._sock.sendto(msg, self.address)
        except OSError as exc:
            self.errors += 1
            if self.errors <= 3:
                log.warning("sd_notify_failed", error=repr(exc), address=repr(self.address))
            return False
        return True

    def ready(self, status: str | None = None) -> bool:
        """``READY=1`` (plus ``STATUS=``): start-up done, systemd may start dependants."""
        return self.notify(READY=1, **({"STATUS": status} if status else {}))

    def status(self, text: str) -> bool:
        """``STATUS=text``: shown by ``systemctl status navd``."""
        return self.notify(STATUS=text.replace("\n", " "))

    def watchdog(self) -> bool:
        """``WATCHDOG=1`` now."""
        self._last_ping = self._now()
        return self.notify(WATCHDOG=1)

    def watchdog_due(self) -> bool:
        """True if half the watchdog interval has passed since the last ping."""
        if self.watchdog_s is None or self.address is None:
            return False
        return self._last_ping is None or self._now() - self._last_ping >= self.watchdog_s / 2

    def ping_if_due(self) -> bool:
        """Call once per healthy loop iteration: pings when ``watchdog_due``."""
        return self.watchdog() if self.watchdog_due() else False

    def reloading(self) -> bool:
        """``RELOADING=1`` (SIGHUP handling); send ``ready()`` when done."""
        return self.notify(RELOADING=1, MONOTONIC_USEC=time.clock_gettime_ns(
            time.CLOCK_MONOTONIC) // 1000)

    def stopping(self, status: str | None = None) -> bool:
        """``STOPPING=1``: shutdown has begun."""
        return self.notify(STOPPING=1, **({"STATUS": status} if status else {}))

    def close(self) -> None:
        """Close the socket (idempotent)."""
        if self._sock is not None:
            self._sock.close()
            self._sock = None
