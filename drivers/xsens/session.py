"""Sans-IO host start-up sequence for an MTi: Config, output configuration, Measurement.

``start(now)`` returns the first bytes to send; feed every decoded message to
``handle(msg, now)`` and call ``poll(now)`` once ``now >= next_deadline()``. Both return
the bytes to send. No clocks, no I/O: time is passed in (seconds, any monotonic base).

Facts (notes §2.2, §8): GoToConfig is retried while MTData2 keeps arriving (SDK GoToConfig
timeout 200 ms; up to ~2 s after power-up/Reset); a WakeUp must get WakeUpAck within
500 ms or the MT enters Measurement (LLCP p.10); the SetOutputConfiguration ack carries
the list actually applied and must be compared with what was sent (LLCP p.30); an
Error (0x42) reply fails the request (notes §8.7).
"""

from __future__ import annotations

import enum
from collections.abc import Iterable

from drivers.xsens.codec import encode
from drivers.xsens.messages import (
    Error,
    GoToConfig,
    GoToConfigAck,
    GoToMeasurement,
    GoToMeasurementAck,
    Message,
    OutputConfiguration,
    SetOutputConfiguration,
    WakeUp,
    WakeUpAck,
)
from drivers.xsens.mids import ERROR_CODES

#: Groups whose rate the MT ignores and reports as 0xFFFF: Timestamp 0x10xx, Status 0xE0xx.
_RATELESS_GROUPS = frozenset({0x1000, 0xE000})


class State(enum.Enum):
    """Where the start-up sequence is."""

    IDLE = "idle"
    CONFIG = "waiting for GoToConfigAck"
    OUTPUT = "waiting for OutputConfiguration ack"
    MEASURE = "waiting for GoToMeasurementAck"
    RUNNING = "running"
    FAILED = "failed"


class StartupSession:
    """GoToConfig -> SetOutputConfiguration(entries) -> GoToMeasurement, each ack checked.

    Args:
        output: (XDI, rate Hz) entries to configure (LLCP Table 15 p.30).
        bid: bus id to address (0xFF master; the MT replies with the same BID).
        timeout_s: wait per attempt (SDK reply timeout 500 ms; GoToConfig uses
            ``config_timeout_s``, SDK 200 ms).
        retries: attempts per request before failing (GoToConfig gets ``config_retries``,
            enough for ~2 s after a reset, notes §2.2).
    """

    def __init__(self, output: Iterable[tuple[int, int]], *, bid: int = 0xFF,
                 timeout_s: float = 0.5, retries: int = 3, config_timeout_s: float = 0.2,
                 config_retries: int = 12) -> None:
        self.output = SetOutputConfiguration(tuple(output), bid=bid)
        self.bid = bid
        self.state = State.IDLE
        self.reason: str | None = None
        self.applied: tuple[tuple[int, int], ...] | None = None
        #: (XDI, requested Hz, applied Hz) where the device chose another rate
        self.adjusted: list[tuple[int, int, int]] = []
        self._timeouts = {State.CONFIG: (config_timeout_s, config_retries),
                          State.OUTPUT: (timeout_s, retries), State.MEASURE: (timeout_s, retries)}
        #: state -> (request to (re)send, ack that moves on)
        self._steps: dict[State, tuple[Message, type[Message]]] = {
            State.CONFIG: (GoToConfig(bid=bid), GoToConfigAck),
            State.OUTPUT: (self.output, OutputConfiguration),
            State.MEASURE: (GoToMeasurement(bid=bid), GoToMeasurementAck),
        }
        self._next = {State.CONFIG: State.OUTPUT, State.OUTPUT: State.MEASURE,
                      State.MEASURE: State.RUNNING}
        self._deadline: float | None = None
        self._tries = 0

    @property
    def done(self) -> bool:
        """True once the device acknowledged GoToMeasurement."""
        return self.state is State.RUNNING

    @property
    def failed(self) -> bool:
        """True if the sequence gave up; see ``reason``."""
        return self.state is State.FAILED

    def next_deadline(self) -> float | None:
        """When ``poll`` must next be called, or None if nothing is pending."""
        return self._deadline

    def start(self, now: float = 0.0) -> bytes:
        """Begin (or restart) the sequence; returns GoToConfig to send."""
        return b"".join(self._enter(State.CONFIG, now))

    def _enter(self, state: State, now: float) -> list[bytes]:
        self.state, self._tries = state, 0
        if state not in self._steps:
            self._deadline = None
            return []
        return self._send(now)

    def _send(self, now: float) -> list[bytes]:
        timeout, _ = self._timeouts[self.state]
        self._tries += 1
        self._deadline = now + timeout
        return [encode(self._steps[self.state][0])]

    def _fail(self, reason: str) -> list[bytes]:
        self.state, self.reason, self._deadline = State.FAILED, reason, None
        return []

    def poll(self, now: float) -> list[bytes]:
        """Handle an expired deadline: resend, or fail after the last retry."""
        if self._deadline is None or now < self._deadline:
            return []
        _, retries = self._timeouts[self.state]
        if self._tries >= retries:
            req = type(self._steps[self.state][0]).__name__
            return self._fail(f"no answer to {req} after {self._tries} tries")
        return self._send(now)

    def handle(self, msg: Message, now: float) -> list[bytes]:
        """React to one decoded message from the device; returns bytes to send."""
        if self.state in (State.IDLE, State.FAILED):
            return []
        if isinstance(msg, WakeUp):  # device (re)booted: ack within 500 ms (LLCP p.10)
            return [encode(WakeUpAck(bid=self.bid)), *self._enter(State.CONFIG, now)]
        if self.state is State.RUNNING:
            return []
        out = self.poll(now)
        if self.state is State.FAILED:
            return out
        request, ack = self._steps[self.state]
        if isinstance(msg, Error):
            name = ERROR_CODES.get(msg.code, "unknown")
            return self._fail(f"device replied Error {msg.code} ({name}) "
                              f"to {type(request).__name__}")
        if type(msg) is not ack:
            return out  # e.g. MTData2 still streaming while we wait for GoToConfigAck
        if isinstance(msg, OutputConfiguration):
            problem = self._check_output(msg)
            if problem:
                return self._fail(problem)
        return self._enter(self._next[self.state], now)

    def _check_output(self, ack: OutputConfiguration) -> str | None:
        """Compare the applied list with the request (LLCP p.30): XDIs must match.

        A different rate is not fatal (the MT may cap a rate, notes §2.1); it is
        recorded in ``adjusted``.
        """
        self.applied = ack.entries
        sent = self.output.entries
        if [x for x, _ in ack.entries] != [x for x, _ in sent]:
            return f"output configuration not applied: sent {sent}, device uses {ack.entries}"
        for (xdi, want), (_, got) in zip(sent, ack.entries, strict=True):
            if (xdi & 0xF800) in _RATELESS_GROUPS or want in (0, 0xFFFF):
                continue  # rate ignored or "max" (LLCP p.30, notes 7/10 p.32-33)
            if got != want:
                self.adjusted.append((xdi, want, got))
        return None
