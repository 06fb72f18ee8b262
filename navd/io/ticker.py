"""The fusion loop's schedule on the event loop: ``tick(t_k)`` at ``t_k = t0 + k / rate``.

Each tick is a timer callback (``loop.call_at``), not a task sleeping between
ticks: a wake-up costs one pass of the event loop, with no future to resolve and
no task to step. A tick found late is still run (at its own ``t_k``: the grid a
replay steps); a wake-up found more than five periods late is an overrun, and the
owner says whether to run the missed ticks back to back or to skip them.

Every tick is stepped, but the loop need not wake for each one: ``next_wake`` (the
owner's) names the tick to wake at next, and each wake-up runs, in order, every
tick that has come due since the last. ``wake_by(t)`` brings the next wake-up
forward to the first tick at or after ``t`` (a measurement has arrived that an
output epoch waits for). Without ``next_wake`` the loop wakes for every tick.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable

from navd.clock import Clock


def first_tick_at(t0: float, period: float, t: float) -> int:
    """The index of the first tick ``t0 + k * period`` at or after ``t`` (a time less
    than a nanosecond-scale rounding past a tick counts as that tick)."""
    return math.ceil((t - t0) / period - 1e-9)


class Ticker:
    """Calls ``tick(t_k)`` for ``t_k = t0 + k * period`` (k >= 1), each in order, from
    the event loop's timer queue; then ``after()`` once per wake-up. A wake-up found
    more than five periods late goes to ``behind(k, late_s, ticks_behind)`` (once per
    stall, not again for the ticks it made due), which says which tick to go on from
    (missed ticks are then run back to back). ``start()`` resolves only with what a
    tick raised."""

    def __init__(self, loop: asyncio.AbstractEventLoop, clock: Clock, t0: float,
                 period: float, tick: Callable[[float], None],
                 behind: Callable[[int, float, int], int],
                 next_wake: Callable[[int], int] | None = None,
                 after: Callable[[], None] | None = None) -> None:
        self._loop, self._clock = loop, clock
        self._t0, self._period = t0, period
        self._tick, self._behind = tick, behind
        self._next_wake, self._after = next_wake, after
        self._k = 0
        self._target = 1  # the tick the armed wake-up is for
        self._want: int | None = None  # the earliest tick ``wake_by`` asked for
        self._reported = 0  # the last tick made due by an overrun already reported
        self._handle: asyncio.TimerHandle | asyncio.Handle | None = None
        self._stopped = False
        self._failed: asyncio.Future[None] = loop.create_future()
        self.wakes = 0  #: wake-ups so far

    def start(self) -> asyncio.Future[None]:
        """Arm the first tick; the future fails with what a tick raised."""
        self._arm(1)
        return self._failed

    def stop(self) -> None:
        """No more ticks."""
        self._stopped = True
        if self._handle is not None:
            self._handle.cancel()
            self._handle = None

    def wake_by(self, t: float) -> None:
        """Wake no later than the first tick at or after ``t``."""
        j = max(self._k + 1, first_tick_at(self._t0, self._period, t))
        if self._handle is None:  # a tick is running (or stopped): taken when arming
            if self._want is None or j < self._want:
                self._want = j
        elif j < self._target:
            self._handle.cancel()
            self._arm(j)

    def _arm(self, j: int) -> None:
        if self._stopped:
            return
        self._target = j
        loop = self._loop
        delay = self._t0 + j * self._period - self._clock.now()
        self._handle = (loop.call_at(loop.time() + delay, self._run) if delay > 0
                        else loop.call_soon(self._run))

    def _run(self) -> None:
        """Every tick due since the last wake-up, then ``after``, then arm the next."""
        self._handle = None
        self.wakes += 1
        t0, period, now = self._t0, self._period, self._clock.now
        try:
            k = self._k + 1
            t_k = t0 + k * period
            t_target = t0 + self._target * period  # ticks before it were left by design
            while True:
                t = now()
                late = t - t_k
                if t - max(t_k, t_target) > 5 * period and k > self._reported:
                    n = int(late / period)  # ticks k .. k + n are all due
                    self._reported = k + n
                    k = self._behind(k, late, n)
                    t_k = t0 + k * period
                self._k = k
                self._tick(t_k)
                k += 1
                t_k = t0 + k * period
                if t_k > now():
                    break
            if self._after is not None:
                self._after()
            j = self._next_wake(k - 1) if self._next_wake is not None else k
            if self._want is not None:
                j = min(j, self._want)
                self._want = None
            self._arm(max(j, k))
        except Exception as exc:  # what a tick could not contain ends the loop
            if not self._failed.done():
                self._failed.set_exception(exc)
