"""The fusion loop's schedule on the event loop: ``tick(t_k)`` at ``t_k = t0 + k / rate``.

Each tick is a timer callback (``loop.call_at``), not a task sleeping between
ticks: a tick costs one pass of the event loop, with no future to resolve and no
task to step. A tick found late is still run (at its own ``t_k``: the grid a
replay steps); one found more than five periods late is an overrun, and the
owner says whether to run the missed ticks back to back or to skip them.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable

from navd.clock import Clock


class Ticker:
    """Calls ``tick(t_k)`` at ``t_k = t0 + k * period`` (k >= 1) from the event loop's
    timer queue; a tick found more than five periods late goes to ``behind(k, late_s,
    ticks_behind)`` (once per stall, not again for the ticks it made due), which says
    which tick to go on from (missed ticks are then run back to back). ``start()``
    resolves only with what a tick raised."""

    def __init__(self, loop: asyncio.AbstractEventLoop, clock: Clock, t0: float,
                 period: float, tick: Callable[[float], None],
                 behind: Callable[[int, float, int], int]) -> None:
        self._loop, self._clock = loop, clock
        self._t0, self._period = t0, period
        self._tick, self._behind = tick, behind
        self._k = 0
        self._reported = 0  # the last tick made due by an overrun already reported
        self._handle: asyncio.TimerHandle | asyncio.Handle | None = None
        self._failed: asyncio.Future[None] = loop.create_future()

    def start(self) -> asyncio.Future[None]:
        """Arm the first tick; the future fails with what a tick raised."""
        self._arm(self._t0 + self._period - self._clock.now())
        return self._failed

    def stop(self) -> None:
        """No more ticks."""
        if self._handle is not None:
            self._handle.cancel()
            self._handle = None

    def _arm(self, delay: float) -> None:
        loop = self._loop
        self._handle = (loop.call_at(loop.time() + delay, self._run) if delay > 0
                        else loop.call_soon(self._run))

    def _run(self) -> None:
        """The armed tick, then each one already due, then arm the next."""
        self._handle = None
        t0, period, now = self._t0, self._period, self._clock.now
        try:
            k = self._k + 1
            t_k = t0 + k * period
            while True:
                late = now() - t_k
                if late > 5 * period and k > self._reported:  # once per stall
                    n = int(late / period)  # ticks k .. k + n are all due
                    self._reported = k + n
                    k = self._behind(k, late, n)
                    t_k = t0 + k * period
                self._k = k
                self._tick(t_k)
                k += 1
                t_k = t0 + k * period
                delay = t_k - now()
                if delay > 0:
                    self._arm(delay)
                    return
        except Exception as exc:  # what a tick could not contain ends the loop
            if not self._failed.done():
                self._failed.set_exception(exc)
