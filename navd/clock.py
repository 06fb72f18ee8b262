"""Clocks, injected wherever time is read (live, replay and tests use the same code)."""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """Seconds on a monotonic time base."""

    def now(self) -> float:
        """Current time in seconds."""
        ...


class MonotonicClock:
    """The host's monotonic clock (live runs)."""

    def now(self) -> float:
        """``time.monotonic()``."""
        return time.monotonic()


class ManualClock:
    """A clock that only moves when told to (replays, simulations, tests)."""

    def __init__(self, t: float = 0.0) -> None:
        self._t = t

    def now(self) -> float:
        """The time last set."""
        return self._t

    def set(self, t: float) -> None:
        """Move to ``t`` (never backwards)."""
        if t < self._t:
            raise ValueError(f"clock moved backwards: {t} < {self._t}")
        self._t = t

    def advance(self, dt: float) -> None:
        """Move forward by ``dt`` seconds."""
        self.set(self._t + dt)
