"""The bench's time map: simulated time ``s`` <-> host ``CLOCK_MONOTONIC`` time ``w``.

``s = K * (w - w0)``: the scenario's ``t = 0`` is ``w0`` and it runs ``K`` times faster
than the wall clock. ``w0`` is set once, when the daemon has configured the IMU
(so a run always plays the scenario from its start), and the same map turns the
daemon's JSON time stamps (host monotonic) back into simulated time for the
comparison with truth.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable, Iterable
from typing import TypeVar

T = TypeVar("T")


class SimClock:
    """Simulated time on the host monotonic clock, scaled by ``time_scale``."""

    def __init__(self, time_scale: float = 1.0, now: Callable[[], float] = time.monotonic) -> None:
        if not time_scale > 0:
            raise ValueError("time_scale must be > 0")
        self.k = float(time_scale)
        self.now = now
        self.w0: float | None = None
        self._started = asyncio.Event()

    @property
    def started(self) -> bool:
        """True once ``start`` ran."""
        return self.w0 is not None

    def start(self, w0: float | None = None) -> None:
        """Pin simulated time 0 to host time ``w0`` (default: now); only the first call counts."""
        if self.w0 is None:
            self.w0 = self.now() if w0 is None else w0
            self._started.set()

    async def wait_started(self) -> None:
        """Until ``start`` has been called."""
        await self._started.wait()

    def sim_time(self, w: float) -> float:
        """Simulated time at host time ``w``."""
        assert self.w0 is not None, "clock not started"
        return (w - self.w0) * self.k

    def wall_time(self, s: float) -> float:
        """Host time at which simulated time ``s`` comes."""
        assert self.w0 is not None, "clock not started"
        return self.w0 + s / self.k

    def sim_now(self) -> float:
        """Simulated time now."""
        return self.sim_time(self.now())

    async def sleep_until(self, s: float) -> None:
        """Until simulated time ``s`` (returns at once if it has passed)."""
        await self.wait_started()
        delay = self.wall_time(s) - self.now()
        if delay > 0:
            await asyncio.sleep(delay)


async def play(clock: SimClock, events: Iterable[tuple[float, T]],
               emit: Callable[[float, T], None], until_s: float = float("inf")) -> int:
    """Call ``emit(s, item)`` for each ``(s, item)`` (sorted by ``s``) when ``s`` comes.

    Items already due are emitted together without sleeping (a late wake-up catches
    up rather than drifting). Stops before the first item at or after ``until_s``.
    Returns the number emitted.
    """
    n = 0
    await clock.wait_started()
    for s, item in events:
        if s >= until_s:
            break
        if clock.sim_now() < s:
            await clock.sleep_until(s)
        emit(s, item)
        n += 1
    return n
