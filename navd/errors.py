"""navd's error tree. Anything a user can cause is a ``NavdError`` with an exit code."""

from __future__ import annotations


class NavdError(Exception):
    """An error to report to the user in one line, then exit with ``exit_code``."""

    exit_code = 1


class UsageError(NavdError):
    """Bad command-line arguments or unreadable input files."""

    exit_code = 2


class ConfigError(NavdError):
    """A bad configuration value; the message names the dotted key and the reason."""

    exit_code = 2

    def __init__(self, key: str, reason: str) -> None:
        super().__init__(f"config error: {key}: {reason}")
        self.key = key
        self.reason = reason


class DeviceError(NavdError):
    """A device did not behave (no answer, refused configuration)."""

    exit_code = 3
