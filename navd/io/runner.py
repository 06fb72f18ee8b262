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
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import structlog

from navd.clock import Clock
from navd.io.links import Backoff, Link, Opener
from navd.measurements import Measurement

log = structlog.get_logger("navd.io")

#: bytes queued for a device that does not read them before new writes are dropped
MAX_TX_BUFFER = 64 * 1024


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

    def data(self, stream: int, t_ns: int, payload: bytes, tx: bool = False) -> bool | None:
        """Record one chunk (False: dropped, e.g. the disk is full)."""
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
    bytes_unrecorded: int = 0  # rx bytes the recorder could not keep (disk full, I/O error)
    tx_dropped: int = 0  # bytes not sent: the link's write buffer was full
    adapter_errors: int = 0  # exceptions out of the adapter (bugs; the link is reopened)
    idle_reconnects: int = 0  # links dropped for silence (``idle_timeout_s``)
    connected: bool = False
    last_rx: float | None = None
    last_measurement_rx: float | None = None  # t_rx of the last chunk that made measurements
    last_connect: float | None = None
    last_error: str = ""
    reconnect_times_s: deque[float] = field(default_factory=lambda: deque(maxlen=64))


class MeasurementQueue:
    """Bounded FIFO from drivers to the fusion loop; drops the oldest when full."""

    def __init__(self, maxlen: int = 4096) -> None:
        self._q: deque[Measurement] = deque()
        self.maxlen = maxlen
        self.dropped = 0

    def put_all(self, ms: list[Measurement]) -> None:
        """Append ``ms`` in order (never blocks); past ``maxlen`` the oldest are dropped."""
        q = self._q
        q.extend(ms)
        over = len(q) - self.maxlen
        if over > 0:
            for _ in range(over):
                q.popleft()
            self.dropped += over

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
                 idle_timeout_s: float | None = None,
                 max_tx_buffer: int = MAX_TX_BUFFER,
                 on_measurements: Callable[[float], None] | None = None) -> None:
        self.adapter = adapter
        #: told the ``t_rx`` of each chunk that gave measurements (after they are queued)
        self.on_measurements = on_measurements
        self._opener = opener
        self._clock = clock
        self._queue = queue
        self._stream = stream_id
        self._recorder = recorder
        self._backoff = backoff or Backoff()
        self._open_timeout = open_timeout_s
        self._idle = idle_timeout_s
        self._max_tx = max_tx_buffer
        self._link: Link | None = None
        self._wake = asyncio.Event()
        self._lost_at: float | None = None
        self.stats = LinkStats()

    def _record(self, t: float, data: bytes, tx: bool) -> None:
        if self._recorder is not None and self._recorder.data(
                self._stream, int(t * 1e9), data, tx) is False and not tx:
            self.stats.bytes_unrecorded += len(data)

    def _send(self, chunks: list[bytes]) -> None:
        link = self._link
        if link is None:
            return
        now = self._clock.now()
        for data in chunks:
            if data:
                if link.buffered() + len(data) > self._max_tx:  # the device does not read
                    self.stats.tx_dropped += len(data)
                    continue
                link.write(data)
                self.stats.bytes_tx += len(data)
                self._record(now, data, True)
        self._wake.set()

    def _on_data(self, t_rx: float, data: bytes) -> None:
        stats = self.stats
        stats.bytes_rx += len(data)
        stats.last_rx = t_rx
        if self._recorder is not None:
            self._record(t_rx, data, False)
        try:
            replies, measurements = self.adapter.feed(t_rx, data)
        except Exception as exc:  # a codec bug must not take the device down
            self.stats.adapter_errors += 1
            if self.stats.adapter_errors <= 10 or self.stats.adapter_errors % 1000 == 0:
                log.error("adapter_error", device=self.adapter.name, error=repr(exc),
                          count=self.stats.adapter_errors)
            return
        if measurements:
            self._queue.put_all(measurements)
            stats.last_measurement_rx = t_rx  # each measurement of a chunk has its t_rx
            if self.on_measurements is not None:
                self.on_measurements(t_rx)
        if replies:
            self._send(replies)

    async def run(self) -> None:
        """Connect, serve, reconnect — until cancelled. No device fault ends it."""
        while True:
            try:
                link = await asyncio.wait_for(self._opener(self._clock, self._on_data),
                                              self._open_timeout)
            except (TimeoutError, OSError, ValueError) as exc:
                # ValueError: pyserial's answer to some bad port settings/paths
                self._open_failed(exc)
                await asyncio.sleep(self._backoff.next_delay())
                continue
            except Exception as exc:  # an opener bug: log it, keep trying
                self._open_failed(exc, unexpected=True)
                await asyncio.sleep(self._backoff.next_delay())
                continue
            try:
                await self._serve(link)
            except Exception as exc:  # an adapter bug: drop the link, start over
                self.stats.adapter_errors += 1
                log.error("device_error", device=self.adapter.name, error=repr(exc))
            await asyncio.sleep(self._backoff.next_delay())

    def _open_failed(self, exc: BaseException, unexpected: bool = False) -> None:
        self.stats.open_failures += 1
        msg = f"{type(exc).__name__}: {exc}"
        if msg != self.stats.last_error:  # one line per distinct cause, not per retry
            (log.error if unexpected else log.warning)(
                "device_open_failed", device=self.adapter.name, error=msg)
        self.stats.last_error = msg

    def _timeout(self) -> float | None:
        """Seconds until the adapter's next deadline or the idle limit, whichever is first."""
        now = self._clock.now()
        deadline = self.adapter.next_deadline()
        if self._idle is not None:
            ref = self.stats.last_rx if self.stats.last_rx is not None else now
            ref = max(ref, self.stats.last_connect or ref)
            idle_at = ref + self._idle
            deadline = idle_at if deadline is None else min(deadline, idle_at)
        return None if deadline is None else max(0.0, deadline - now)

    def _silent(self) -> bool:
        if self._idle is None:
            return False
        ref = max(self.stats.last_rx or -math.inf, self.stats.last_connect or -math.inf)
        return self._clock.now() - ref >= self._idle

    async def _serve(self, link: Link) -> None:
        self._link = link
        self.stats.connects += 1
        self.stats.connected = True
        now = self._clock.now()
        self.stats.last_connect = now
        if self._lost_at is not None:
            self.stats.reconnect_times_s.append(now - self._lost_at)
        log.info("device_connected", device=self.adapter.name, link=link.description)
        closed = asyncio.ensure_future(link.wait_closed())
        try:
            self._send(self.adapter.connected(now))
            while not closed.done():
                timeout = self._timeout()
                self._wake.clear()
                wake = asyncio.ensure_future(self._wake.wait())
                await asyncio.wait({closed, wake}, timeout=timeout,
                                   return_when=asyncio.FIRST_COMPLETED)
                wake.cancel()
                if closed.done():
                    break
                if self._silent():
                    self.stats.idle_reconnects += 1
                    log.warning("device_silent", device=self.adapter.name,
                                seconds=self._idle, action="reconnect")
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
                "bytes_rx": s.bytes_rx, "bytes_tx": s.bytes_tx, "last_error": s.last_error,
                "bytes_unrecorded": s.bytes_unrecorded, "tx_dropped": s.tx_dropped,
                "adapter_errors": s.adapter_errors, "idle_reconnects": s.idle_reconnects}
