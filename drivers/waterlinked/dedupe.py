"""Spot duplicate velocity reports (sans-IO; notes §7 "Duplicates", §11).

Real json_v1 captures hold runs of byte-identical consecutive reports (MRDVL), so
one line is not always one new ping. On json_v3+ a duplicate is a report whose
``time_of_validity`` was already seen; reports without one (json_v1/v2, serial
``wrx``) are duplicates when equal to the previous such report.
"""

from __future__ import annotations

from collections import deque

from drivers.waterlinked.messages import VelocityReport


class Deduplicator:
    """Remembers the last ``window`` time_of_validity values per tracking mode."""

    __slots__ = ("_last_untimed", "_order", "_seen", "duplicates", "unique", "window")

    def __init__(self, window: int = 64) -> None:
        if window <= 0:
            raise ValueError("window must be positive")
        self.window = window
        self._seen: set[tuple[bool, int]] = set()
        self._order: deque[tuple[bool, int]] = deque()
        self._last_untimed: VelocityReport | None = None
        self.duplicates = 0
        self.unique = 0

    def is_duplicate(self, report: VelocityReport) -> bool:
        """True if ``report`` repeats one already seen; counts either way."""
        tov = report.time_of_validity
        if tov is None:
            dup = self._last_untimed is not None and _same(self._last_untimed, report)
            self._last_untimed = report
        else:
            key = (report.water, tov)
            dup = key in self._seen
            if not dup:
                self._seen.add(key)
                self._order.append(key)
                if len(self._order) > self.window:  # bounded memory
                    self._seen.discard(self._order.popleft())
        if dup:
            self.duplicates += 1
        else:
            self.unique += 1
        return dup

    def reset(self) -> None:
        """Forget history (e.g. after a reconnect or a clock step)."""
        self._seen.clear()
        self._order.clear()
        self._last_untimed = None


def _same(a: VelocityReport, b: VelocityReport) -> bool:
    # NaN != NaN, so compare reprs: byte-identical reports have identical reprs.
    return a == b or repr(a) == repr(b)
