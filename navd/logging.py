"""structlog configuration: JSON lines for machines, readable lines for people.

``format="auto"`` picks JSON when stderr is the journal (``$JOURNAL_STREAM`` names
the device and inode of our stderr) or is not a terminal, and the console renderer
on a terminal. Under the journal each line is prefixed ``<N>`` with its syslog
priority, which journald strips and stores, so ``journalctl -u navd -p warning``
works and each journal MESSAGE is one clean JSON object.
"""

from __future__ import annotations

import logging as _stdlib_logging
import os
import sys
from collections.abc import Mapping, MutableMapping
from typing import Any, Literal, TextIO

import structlog

__all__ = ["configure_logging", "under_journal"]

_LEVELS = {"debug": 10, "info": 20, "warning": 30, "error": 40, "critical": 50}
_SYSLOG = {"debug": 7, "info": 6, "warning": 4, "error": 3, "critical": 2, "exception": 3}


def under_journal(stream: TextIO | None = None, environ: Mapping[str, str] | None = None) -> bool:
    """True if ``stream`` (default stderr) is connected to the systemd journal."""
    env = os.environ if environ is None else environ
    value = env.get("JOURNAL_STREAM", "")
    if not value:
        return False
    stream = stream or sys.stderr
    try:
        dev, ino = (int(x) for x in value.split(":", 1))
        st = os.fstat(stream.fileno())
    except (ValueError, OSError, AttributeError):
        return True  # set but unverifiable (e.g. a wrapped stream): trust it
    return (st.st_dev, st.st_ino) == (dev, ino)


def _syslog_prefix(_: Any, method: str, event: MutableMapping[str, Any]) -> Any:
    """Processor placed after the JSON renderer: ``<N>`` + line for journald."""
    return f"<{_SYSLOG.get(method, 6)}>{event}"


def configure_logging(level: str = "info",
                      fmt: Literal["auto", "json", "console"] = "auto",
                      stream: TextIO | None = None,
                      environ: Mapping[str, str] | None = None) -> str:
    """Configure structlog (and the stdlib ``logging`` root) for the daemon.

    Args:
        level: minimum level: debug, info, warning, error.
        fmt: ``json``, ``console``, or ``auto`` (see the module docstring).
        stream: where to write (default ``sys.stderr``).
        environ: environment to inspect (default ``os.environ``).

    Returns:
        The format chosen: ``"json"``, ``"journal"`` (JSON with priority prefixes)
        or ``"console"``.
    """
    stream = stream or sys.stderr
    journal = under_journal(stream, environ)
    if fmt == "auto":
        isatty = getattr(stream, "isatty", lambda: False)()
        fmt = "json" if journal or not isatty else "console"
    shared: list[Any] = [
        structlog.contextvars.merge_contextvars,
        structlog.processors.add_log_level,
        structlog.processors.StackInfoRenderer(),
    ]
    renderer: list[Any]
    if fmt == "json":
        if not journal:  # journald stamps its own time
            shared.append(structlog.processors.TimeStamper(fmt="iso", utc=True))
        renderer = [structlog.processors.dict_tracebacks,
                    structlog.processors.JSONRenderer(sort_keys=False)]
        if journal:
            renderer.append(_syslog_prefix)
    else:
        shared.append(structlog.processors.TimeStamper(fmt="%H:%M:%S.%f", utc=False))
        renderer = [structlog.dev.ConsoleRenderer(
            colors=getattr(stream, "isatty", lambda: False)())]
    numeric = _LEVELS.get(level.lower(), 20)
    structlog.configure(
        processors=[*shared, *renderer],
        wrapper_class=structlog.make_filtering_bound_logger(numeric),
        logger_factory=structlog.PrintLoggerFactory(file=stream),
        cache_logger_on_first_use=False,
    )
    root = _stdlib_logging.getLogger()
    root.handlers[:] = [_stdlib_logging.StreamHandler(stream)]
    root.handlers[0].setFormatter(_stdlib_logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    root.setLevel(numeric)
    return "journal" if fmt == "json" and journal else fmt
