"""SampleTimeFine arithmetic: 10 kHz ticks in a wrapping uint32 (LLCP p.47, notes §3.2, §8.6).

The MTi 10/100 series (incl. the MTi-G-710) wrap after exactly one day, 864 000 000
ticks; the MTi 1 and 600 series wrap at 2^32. Pass the right ``wrap``.
"""

from __future__ import annotations

from typing import Final

TICKS_PER_SECOND: Final = 10_000
#: MTi 10/100 series (G-710): one day of 10 kHz ticks (LLCP p.47).
WRAP_MTI_100: Final = 864_000_000
#: MTi 1 and 600 series: full uint32 (LLCP p.47).
WRAP_UINT32: Final = 1 << 32


def tick_delta(later: int, earlier: int, wrap: int = WRAP_MTI_100) -> int:
    """Ticks from ``earlier`` to ``later`` across at most one wrap (result in [0, wrap))."""
    return (later - earlier) % wrap


def tick_diff(later: int, earlier: int, wrap: int = WRAP_MTI_100) -> int:
    """Signed shortest difference in (-wrap/2, wrap/2]: tolerates slightly older samples."""
    d = (later - earlier) % wrap
    return d - wrap if d > wrap // 2 else d


class TickUnwrapper:
    """Turns wrapping SampleTimeFine values into a monotonic 64-bit tick count.

    Sans-IO helper: feed each value in arrival order; a small step backwards (an
    out-of-order GNSS message, notes §8.6) is returned relative to the last value
    without moving the wrap count.
    """

    __slots__ = ("_last", "_total", "wrap")

    def __init__(self, wrap: int = WRAP_MTI_100) -> None:
        self.wrap = wrap
        self._last: int | None = None
        self._total = 0

    def update(self, ticks: int) -> int:
        """The unwrapped tick count for ``ticks``."""
        if self._last is None:
            self._last, self._total = ticks, ticks
            return ticks
        d = tick_diff(ticks, self._last, self.wrap)
        if d >= 0:
            self._last = ticks
            self._total += d
            return self._total
        return self._total + d

    def seconds(self, ticks: int) -> float:
        """``update(ticks)`` in seconds."""
        return self.update(ticks) / TICKS_PER_SECOND
