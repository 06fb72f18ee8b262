"""Supervise one device: connect, pump bytes through its adapter, reconnect.

The runner is the only read loop. For every chunk it (1) stamps ``t_rx`` (done by
the link), (2) hands the bytes to the recorder, (3) feeds the sans-IO adapter,
(4) writes the adapter's replies and (5) queues the measurements for the fusion
loop. Timers (request timeouts, periodic pings) come from the adapter's
``next_deadline``. A lost or failed device is reopened with capped back-off; a
device fault never ends the runner.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import structlog

from navd.clock import Clock
from navd.io.links import Backoff, Link, Opener
from navd.measurements import Measurement

log = structlog.get_logger("navd.io")


class Adapter(Protocol):
    """The sans-IO side of one device (codec + session + conversion)."""

    name: str

    def connected(self, now: float) -> list[bytes]:
        """Bytes to send right after the link opens."""
        ...

    def feed(self, t_rx: float, data: bytes) -> tuple[list[bytes], list[Measurement]]:
        """Decode ``data``; return replies to send and measurements made."""
        ...

    def poll(self, now: float) -> list[bytes]:
        """Run timers due at ``now``; return bytes to send."""
        ...

    def next_deadline(self) -> float | None:
        """When ``poll`` next needs calling, or None."""
        ...

    def disconnected(self) -> None:
        """The link went away."""
        ...

    def failure(self) -> str | None:
        """Why the device is unusable (reconnect to retry), or None."""
        ...


class Recorder(Protocol):
    """Where every byte goes (``navd.recorder.Recorder``)."""

    def data(self, stream: int, t_ns: int, payload: bytes, tx: bool = False) -> None:
        """Record one chunk."""
        ...


@dataclass
class LinkStats:
    """What the runner saw of its link."""

    connects: int = 0
    disconnects: int = 0
    open_failures: int = 0
    bytes_rx: int = 0
    bytes_tx: int = 0
    queue_dropped: int = 0
    connected: bool = False
    last_rx: float | None = None
    last_error: str = ""
    reconnect_times_s: list[float] = field(default_factory=list)


class MeasurementQueue:
    """Bounded FIFO from drivers to the fusion loop; drops the oldest when full."""

    def __init__(self, maxlen: int = 4096) -> None:
        self._q: deque[Measurement] = deque()
        self.maxlen = maxlen
        self.dropped = 0

    def put(self, m: Measurement) -> None:
        """Append ``m`` (never blocks)."""
        if len(self._q) >= self.maxlen:
            self._q.popleft()
            self.dropped += 1
        self._q.append(m)

    def drain(self) -> list[Measurement]:
        """Everything queued, oldest first."""
        out = list(self._q)
        self._q.clear()
        return out

    def __len__(self) -> int:
        return len(self._q)


class DeviceRunner:
    """Own one device link for the daemon's lifetime."""

    def __init__(self, adapter: Adapter, opener: Opener, clock: Clock, queue: MeasurementQueue,
                 stream_id: int, recorder: Recorder | None = None,
                 backoff: Backoff | None = None, open_timeout_s: float = 2.0,
                 on_measurement: Callable[[Measurement], None] | None = None) -> None:
        self.adapter = adapter
        self._opener = opener
        self._clock = clock
        self._queue = queue
        self._stream = stream_id
        self._recorder = recorder
        self._backoff = backoff or Backoff()
        self._open_timeout = open_timeout_s
        self._on_measurement = on_measurement
        self._link: Link | None = None
        self._wake = asyncio.Event()
        self._lost_at: float | None = None
        self.stats = LinkStats()

    def _record(self, t: float, data: bytes, tx: bool) -> None:
        if self._recorder is not None:
            self._recorder.data(self._stream, int(t * 1e9), data, tx)

    def _send(self, chunks: list[bytes]) -> None:
        link = self._link
        if link is None:
            return
        now = self._clock.now()
        for data in chunks:
            if data:
                link.write(data)
                self.stats.bytes_tx += len(data)
                self._record(now, data, True)
        self._wake.set()

    def _on_data(self, t_rx: float, data: bytes) -> None:
        self.stats.bytes_rx += len(data)
        self.stats.last_rx = t_rx
        self._record(t_rx, data, False)
        try:
            replies, measurements = self.adapter.feed(t_rx, data)
        except Exception as exc:  # a codec bug must not take the device down
            log.error("adapter_error", device=self.adapter.name, error=repr(exc))
            return
        for m in measurements:
            self._queue.put(m)
            if self._on_measurement is not None:
                self._on_measurement(m)
        if replies:
            self._send(replies)

    async def run(self) -> None:
        """Connect, serve, reconnect — until cancelled."""
        while True:
            try:
                link = await asyncio.wait_for(self._opener(self._clock, self._on_data),
                                              self._open_timeout)
            except (TimeoutError, OSError) as exc:
                self.stats.open_failures += 1
                msg = f"{type(exc).__name__}: {exc}"
                if msg != self.stats.last_error:
                    log.warning("device_open_failed", device=self.adapter.name, error=msg)
                self.stats.last_error = msg
                await asyncio.sleep(self._backoff.next_delay())
                continue
            await self._serve(link)
            await asyncio.sleep(self._backoff.next_delay())

    async def _serve(self, link: Link) -> None:
        self._link = link
        self.stats.connects += 1
        self.stats.connected = True
        now = self._clock.now()
        if self._lost_at is not None:
            self.stats.reconnect_times_s.append(now - self._lost_at)
        log.info("device_connected", device=self.adapter.name, link=link.description)
        self._send(self.adapter.connected(now))
        closed = asyncio.ensure_future(link.wait_closed())
        try:
            while not closed.done():
                deadline = self.adapter.next_deadline()
                timeout = None if deadline is None else max(0.0, deadline - self._clock.now())
                self._wake.clear()
                wake = asyncio.ensure_future(self._wake.wait())
                await asyncio.wait({closed, wake}, timeout=timeout,
                                   return_when=asyncio.FIRST_COMPLETED)
                wake.cancel()
                if closed.done():
                    break
                self._send(self.adapter.poll(self._clock.now()))
                reason = self.adapter.failure()
                if reason:
                    log.error("device_failed", device=self.adapter.name, reason=reason)
                    self.stats.last_error = reason
                    break
                self._backoff.reset()
        finally:
            closed.cancel()
            link.close()
            self._link = None
            self.stats.connected = False
            self.stats.disconnects += 1
            self._lost_at = self._clock.now()
            self.adapter.disconnected()
            log.warning("device_disconnected", device=self.adapter.name)
            with contextlib.suppress(Exception):
                await asyncio.sleep(0)

    def status(self) -> dict[str, Any]:
        """Counters for the JSON feed and logs."""
        s = self.stats
        return {"connected": s.connected, "connects": s.connects, "open_failures": s.open_failures,
                "bytes_rx": s.bytes_rx, "bytes_tx": s.bytes_tx, "last_error": s.last_error}
