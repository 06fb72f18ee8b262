"""Sans-IO client session for the TCP JSON API: configure the DVL after connect.

Plan (notes §5, §11): ``get_config`` (and optionally ``get_version_info``), then
``set_config`` with the wanted parameters, then ``get_config`` again to confirm
("read back with get_config to confirm", DOCS-JSON). One command is in flight at
a time and a response is matched on ``response_to`` (responses carry no request
id). ``success: false`` or a timeout puts the session in ``FAILED`` with an
``error_message``; after a timeout the caller should reconnect, because a late
response could not be told from the next one (SUNFISH). No I/O and no clock:
``now`` (seconds, any monotonic origin) is passed in.
"""

from __future__ import annotations

import enum
import math
from collections import deque
from typing import Any, Final

from drivers._core import FrameError
from drivers.waterlinked.json_codec import encode
from drivers.waterlinked.messages import Command, Message, Response


class State(enum.Enum):
    """Where the session is."""

    IDLE = "idle"  # not connected
    STARTING = "starting"  # running the configure plan
    READY = "ready"  # configured; user commands allowed
    FAILED = "failed"  # see error_message; reconnect to retry


#: Per-command response timeouts, s (notes §11: >=20 s for calibrate_gyro, which
#: takes up to 15 s since 2.4.4; a few seconds for the others).
TIMEOUTS: Final = {"calibrate_gyro": 20.0}
DEFAULT_TIMEOUT: Final = 5.0
NTP_MARGIN: Final = 5.0  # force_sync_ntp: timeout_seconds + margin (§11)
#: Commands whose failure does not fail the plan: get_version_info exists only
#: from firmware 2.7.2 (json_v3.3, DOCS-JSON).
OPTIONAL: Final = frozenset({"get_version_info"})


def timeout_for(cmd: Command) -> float:
    """Seconds to wait for the response to ``cmd``."""
    if cmd.command == "force_sync_ntp":
        return float((cmd.parameters or {}).get("timeout_seconds", 10)) + NTP_MARGIN
    return TIMEOUTS.get(cmd.command, DEFAULT_TIMEOUT)


def _same(want: Any, got: Any) -> bool:
    if isinstance(want, bool) or isinstance(got, bool):
        return want is got
    if isinstance(want, int | float) and isinstance(got, int | float):
        return math.isclose(want, got, abs_tol=1e-3)  # device prints 1475.00
    return bool(want == got)


class Session:
    """Drive the configure plan and user commands; see the module docstring."""

    def __init__(self, wanted: dict[str, Any] | None = None, version_info: bool = True,
                 max_results: int = 32) -> None:
        self.wanted = dict(wanted or {})
        self.version_info = version_info
        self.state = State.IDLE
        self.error_message = ""
        self.config: dict[str, Any] = {}
        self.version: dict[str, Any] = {}
        self.results: deque[Response] = deque(maxlen=max_results)  # user-command responses
        self.unexpected = 0  # responses nobody was waiting for
        self._plan: deque[Command] = deque()
        self._user: deque[Command] = deque()
        self._inflight: Command | None = None
        self._deadline: float | None = None

    def connect(self, now: float) -> list[bytes]:
        """A new connection: start the plan; return the bytes to send."""
        self.state, self.error_message = State.STARTING, ""
        self._plan.clear()
        self._inflight = self._deadline = None
        self._plan.append(Command("get_config"))
        if self.version_info:
            self._plan.append(Command("get_version_info"))
        if self.wanted:
            self._plan.append(Command("set_config", dict(self.wanted)))
            self._plan.append(Command("get_config"))
        return self._send_next(now)

    def disconnect(self) -> None:
        """The connection went away; the plan reruns on the next ``connect``."""
        self.state = State.IDLE
        self._inflight = self._deadline = None

    def request(self, cmd: Command, now: float) -> list[bytes]:
        """Queue a user command (sent when READY and nothing is in flight)."""
        self._user.append(cmd)
        return self._send_next(now)

    def next_deadline(self) -> float | None:
        """When ``handle(None, now)`` must be called if nothing arrives first."""
        return self._deadline

    def handle(self, msg: Message | FrameError | None, now: float) -> list[bytes]:
        """Feed a decoded event (or ``None`` for a timer tick); return bytes to send."""
        if self._deadline is not None and now >= self._deadline and self._inflight:
            return self._fail(f"no response to {self._inflight.command} "
                              f"within {timeout_for(self._inflight):g} s")
        if not isinstance(msg, Response):
            return []
        cmd = self._inflight
        if cmd is None or msg.response_to != cmd.command:
            self.unexpected += 1  # another client's, or late: not ours (§5, §13 q1)
            return []
        self._inflight = self._deadline = None
        if self.state is State.STARTING:
            return self._plan_response(cmd, msg, now)
        self.results.append(msg)
        return self._send_next(now)

    def _plan_response(self, cmd: Command, msg: Response, now: float) -> list[bytes]:
        if not msg.success:
            if cmd.command in OPTIONAL:
                return self._send_next(now)
            return self._fail(f"{cmd.command} failed: {msg.error_message}")
        if cmd.command == "get_config" and isinstance(msg.result, dict):
            self.config = dict(msg.result)
            if not self._plan and self.wanted:  # the read-back after set_config
                bad = sorted(k for k, v in self.wanted.items()
                             if not _same(v, self.config.get(k)))
                if bad:
                    return self._fail(f"config not applied: {', '.join(bad)}")
        elif cmd.command == "get_version_info" and isinstance(msg.result, dict):
            self.version = dict(msg.result)
        return self._send_next(now)

    def _send_next(self, now: float) -> list[bytes]:
        if self._inflight is not None or self.state in (State.IDLE, State.FAILED):
            return []
        if self.state is State.STARTING and not self._plan:
            self.state = State.READY
        queue = self._plan if self.state is State.STARTING else self._user
        if not queue:
            return []
        cmd = queue.popleft()
        self._inflight, self._deadline = cmd, now + timeout_for(cmd)
        return [encode(cmd)]

    def _fail(self, why: str) -> list[bytes]:
        self.state, self.error_message = State.FAILED, why
        self._inflight = self._deadline = None
        return []
