"""Sans-IO host session for one SeaTrac beacon: setup, then one USBL request at a time.

Sequence: ``SYS_INFO`` (the hardware part number tells an X150, the only model
with a USBL array, from an X110 — notes §5, DUNE), ``STATUS_CFG_SET``, then a
periodic ``PING_SEND`` or ``NAV_QUERY_SEND`` to one configured beacon. The link
is half-duplex, so exactly one acoustic request is in flight, and the next is
sent only after its RESP/ERROR or a timeout (notes §7.5; LABUST keeps one
outstanding request, DUNE resends on CST_XCVR_BUSY). A busy transceiver gets
one retry. Responses are matched on the source beacon id; others are counted.

``handle(msg, now)`` and ``poll(now)`` return the frames to write;
``next_deadline()`` says when ``poll`` is next due. Time is only ever passed in.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Literal

from drivers.seatrac._wire import Message
from drivers.seatrac.codec import encode
from drivers.seatrac.commands import NavQuerySendCmd, PingSendCmd, StatusCfgSetCmd, SysInfoCmd
from drivers.seatrac.enums import AmsgType, Cst, NavQueryFlags, StatusMode, StatusOutput
from drivers.seatrac.responses import (
    NavQueryError,
    NavQueryResp,
    NavQuerySendResp,
    PingError,
    PingResp,
    PingSendResp,
    StatusCfgSetResp,
    SysInfo,
)

Fix = PingResp | NavQueryResp
#: DG-p.106: PING_SEND accepts only these message types.
PING_TYPES = (AmsgType.MSG_REQ, AmsgType.MSG_REQU, AmsgType.MSG_REQX)
SETUP_BACKOFF_CAP_S = 8.0


@dataclass(frozen=True, slots=True)
class SessionConfig:
    """What to interrogate, and how often.

    ``response_timeout_s`` guards the wait for RESP/ERROR; keep it above the
    beacon's own timeout (2 x XCVR_RANGE_TMO / VOS + XCVR_RESP_TIME, DG-p.62) so
    the beacon's PING_ERROR normally arrives first.
    """

    beacon_id: int
    mode: Literal["ping", "nav"] = "ping"
    msg_type: AmsgType = AmsgType.MSG_REQU  # ping mode only
    query_flags: int = NavQueryFlags.QRY_DEPTH  # nav mode only (always REQX-like, DG-p.123)
    period_s: float = 1.0
    response_timeout_s: float = 3.0
    ack_timeout_s: float = 0.5
    busy_retry_s: float = 0.2
    setup_timeout_s: float = 1.0
    status_output: int = StatusOutput.ENVIRONMENT | StatusOutput.ATTITUDE
    status_mode: StatusMode = StatusMode.HZ1

    def __post_init__(self) -> None:
        if not 1 <= self.beacon_id <= 15:
            raise ValueError("beacon_id must be 1-15 (BID_E)")
        if self.mode == "ping" and self.msg_type not in PING_TYPES:
            raise ValueError("PING_SEND takes MSG_REQ, MSG_REQU or MSG_REQX (DG-p.106)")


class State(Enum):
    """Where the session is."""

    INFO = "info"  # waiting for SYS_INFO
    CONFIG = "config"  # waiting for the STATUS_CFG_SET reply
    IDLE = "idle"  # next request at the deadline
    ACK = "ack"  # request sent, waiting for its CST_E acknowledgement
    RETRY = "retry"  # CST_XCVR_BUSY: one resend at the deadline
    RESPONSE = "response"  # acknowledged, waiting for RESP/ERROR


@dataclass(slots=True)
class SessionStats:
    """Counters for logs and health checks."""

    requests: int = 0
    fixes: int = 0
    timeouts: int = 0  # our own deadline passed (ack or response)
    busy: int = 0  # CST_XCVR_BUSY acknowledgements
    errors: int = 0  # non-OK acks and *_ERROR messages for our beacon
    foreign: int = 0  # responses/errors from another beacon, ignored
    unexpected: int = 0  # responses with no request in flight
    setup_retries: int = 0


class HostSession:
    """One host <-> beacon conversation (see the module docstring)."""

    def __init__(self, config: SessionConfig) -> None:
        self.config = config
        self.state = State.INFO
        self.stats = SessionStats()
        self.sys_info: SysInfo | None = None
        self._deadline = -math.inf  # first poll sends SYS_INFO
        self._setup_wait = config.setup_timeout_s
        self._retried = False
        self._cycle_start = -math.inf
        self._fixes: deque[Fix] = deque(maxlen=16)

    @property
    def is_x150(self) -> bool:
        """True once SYS_INFO said part 795: only then are USBL angles meaningful."""
        return self.sys_info is not None and self.sys_info.is_x150

    def next_deadline(self) -> float:
        """When ``poll`` must next run (``-inf`` = now)."""
        return self._deadline

    def pop_fixes(self) -> list[Fix]:
        """Matched responses since the last call (oldest first, at most 16 kept)."""
        out = list(self._fixes)
        self._fixes.clear()
        return out

    # --- time -------------------------------------------------------------------------

    def poll(self, now: float) -> list[bytes]:
        """Act on an expired deadline; returns frames to write."""
        if now < self._deadline:
            return []
        return _ON_DEADLINE[self.state](self, now)

    def _send_info(self, now: float) -> list[bytes]:
        return self._setup(SysInfoCmd(), now)

    def _send_cfg(self, now: float) -> list[bytes]:
        return self._setup(StatusCfgSetCmd(self.config.status_output, self.config.status_mode), now)

    def _setup(self, cmd: Message, now: float) -> list[bytes]:
        if self._deadline != -math.inf:  # a resend: back off, capped (no fixed 1 s loop)
            self.stats.setup_retries += 1
            self._setup_wait = min(2 * self._setup_wait, SETUP_BACKOFF_CAP_S)
        self._deadline = now + self._setup_wait
        return [encode(cmd)]

    def _request(self, now: float) -> list[bytes]:
        cfg = self.config
        if self.state is State.IDLE:
            self._cycle_start, self._retried = now, False
            self.stats.requests += 1
        cmd: Message = (
            PingSendCmd(cfg.beacon_id, cfg.msg_type) if cfg.mode == "ping"
            else NavQuerySendCmd(cfg.beacon_id, cfg.query_flags)
        )
        self.state, self._deadline = State.ACK, now + cfg.ack_timeout_s
        return [encode(cmd)]

    def _timed_out(self, now: float) -> list[bytes]:
        self.stats.timeouts += 1
        return self._idle(now)

    def _idle(self, now: float) -> list[bytes]:
        self.state = State.IDLE
        self._deadline = max(now, self._cycle_start + self.config.period_s)
        return []

    # --- messages ---------------------------------------------------------------------

    def handle(self, msg: object, now: float) -> list[bytes]:
        """Feed one decoded message; returns frames to write."""
        action = _TRANSITIONS.get((self.state, type(msg)))
        if action is not None:
            return action(self, msg, now)
        if isinstance(msg, (PingResp, NavQueryResp, PingError, NavQueryError)):
            if _source(msg) != self.config.beacon_id:
                self.stats.foreign += 1
            else:
                self.stats.unexpected += 1
        return []

    def _on_info(self, msg: SysInfo, now: float) -> list[bytes]:
        self.sys_info, self.state = msg, State.CONFIG
        self._deadline, self._setup_wait = -math.inf, self.config.setup_timeout_s
        return self._send_cfg(now)

    def _on_cfg(self, msg: StatusCfgSetResp, now: float) -> list[bytes]:
        if msg.status != Cst.OK:
            self.stats.errors += 1  # status output is a nicety: carry on
        self.state, self._deadline = State.IDLE, now
        return []

    def _on_ack(self, msg: PingSendResp | NavQuerySendResp, now: float) -> list[bytes]:
        if msg.status == Cst.OK:
            self.state = State.RESPONSE
            self._deadline = now + self.config.response_timeout_s
            return []
        if msg.status == Cst.XCVR_BUSY:
            self.stats.busy += 1
            if not self._retried:
                self._retried = True
                self.state, self._deadline = State.RETRY, now + self.config.busy_retry_s
                return []
        else:
            self.stats.errors += 1
        return self._idle(now)

    def _on_response(self, msg: Fix, now: float) -> list[bytes]:
        if not self._expected(msg) or _source(msg) != self.config.beacon_id:
            self.stats.foreign += 1  # another beacon's answer: keep waiting for ours
            return []
        self.stats.fixes += 1
        self._fixes.append(msg)
        return self._idle(now)

    def _on_error(self, msg: PingError | NavQueryError, now: float) -> list[bytes]:
        if not self._expected(msg) or msg.beacon_id != self.config.beacon_id:
            self.stats.foreign += 1
            return []
        self.stats.errors += 1
        return self._idle(now)

    def _expected(self, msg: object) -> bool:
        ping = isinstance(msg, (PingResp, PingError))
        return ping == (self.config.mode == "ping")


def _source(msg: PingResp | NavQueryResp | PingError | NavQueryError) -> int:
    return int(msg.beacon_id) if isinstance(msg, (PingError, NavQueryError)) else int(
        msg.fix.src_id)


_ON_DEADLINE: dict[State, Callable[[HostSession, float], list[bytes]]] = {
    State.INFO: HostSession._send_info,
    State.CONFIG: HostSession._send_cfg,
    State.IDLE: HostSession._request,
    State.RETRY: HostSession._request,
    State.ACK: HostSession._timed_out,
    State.RESPONSE: HostSession._timed_out,
}
#: (state, message type) -> handler: the session's transition table.
_TRANSITIONS: dict[tuple[State, type], Callable[[HostSession, object, float], list[bytes]]] = {
    (State.INFO, SysInfo): HostSession._on_info,  # type: ignore[dict-item]
    (State.CONFIG, StatusCfgSetResp): HostSession._on_cfg,  # type: ignore[dict-item]
    (State.ACK, PingSendResp): HostSession._on_ack,  # type: ignore[dict-item]
    (State.ACK, NavQuerySendResp): HostSession._on_ack,  # type: ignore[dict-item]
    (State.RESPONSE, PingResp): HostSession._on_response,  # type: ignore[dict-item]
    (State.RESPONSE, NavQueryResp): HostSession._on_response,  # type: ignore[dict-item]
    (State.RESPONSE, PingError): HostSession._on_error,  # type: ignore[dict-item]
    (State.RESPONSE, NavQueryError): HostSession._on_error,  # type: ignore[dict-item]
}
