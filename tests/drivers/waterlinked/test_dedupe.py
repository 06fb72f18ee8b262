"""Duplicate velocity reports (notes §7): by time_of_validity, else by equality."""

from __future__ import annotations

from dataclasses import replace

import pytest

from drivers.waterlinked import Deduplicator
from tests.drivers.waterlinked import samples as s


def test_same_tov_is_duplicate() -> None:
    d = Deduplicator()
    assert d.is_duplicate(s.VEL) is False
    assert d.is_duplicate(replace(s.VEL, vx=9.0)) is True  # same ping, re-sent
    assert d.is_duplicate(replace(s.VEL, time_of_validity=1)) is False
    assert (d.unique, d.duplicates) == (2, 1)


def test_water_and_bottom_tracked_apart() -> None:
    d = Deduplicator()
    d.is_duplicate(s.VEL)
    assert d.is_duplicate(replace(s.VEL, water=True)) is False


def test_untimed_reports_compare_to_previous() -> None:
    d = Deduplicator()
    nan = replace(s.VEL_V1, vx=float("nan"))
    assert [d.is_duplicate(m) for m in (nan, nan, s.VEL_V1, nan)] == [False, True, False, False]


def test_window_is_bounded() -> None:
    d = Deduplicator(window=3)
    for tov in range(10):
        d.is_duplicate(replace(s.VEL, time_of_validity=tov))
    assert d.is_duplicate(replace(s.VEL, time_of_validity=0)) is False  # forgotten
    assert d.is_duplicate(replace(s.VEL, time_of_validity=9)) is True
    d.reset()
    assert d.is_duplicate(replace(s.VEL, time_of_validity=9)) is False
    with pytest.raises(ValueError, match="positive"):
        Deduplicator(window=0)
