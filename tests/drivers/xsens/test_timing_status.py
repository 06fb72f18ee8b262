"""SampleTimeFine helpers and StatusWord/StatusByte bit accessors (notes §3.2, §4)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers.xsens import (
    WRAP_MTI_100,
    WRAP_UINT32,
    StatusByte,
    StatusWord,
    TickUnwrapper,
    tick_delta,
    tick_diff,
)


def test_tick_delta_across_the_g710_day_wrap() -> None:
    assert tick_delta(50, WRAP_MTI_100 - 50) == 100
    assert tick_delta(5, 2**32 - 5, WRAP_UINT32) == 10
    assert tick_diff(WRAP_MTI_100 - 100, 0) == -100
    assert tick_diff(100, 0) == 100


def test_unwrapper_is_monotonic_and_tolerates_older_samples() -> None:
    u = TickUnwrapper()
    seq = [WRAP_MTI_100 - 200, WRAP_MTI_100 - 100, 0, 100, 50, 200]
    out = [u.update(t) for t in seq]
    assert out == [WRAP_MTI_100 - 200, WRAP_MTI_100 - 100, WRAP_MTI_100, WRAP_MTI_100 + 100,
                   WRAP_MTI_100 + 50, WRAP_MTI_100 + 200]
    assert u.seconds(300) == (WRAP_MTI_100 + 300) / 10_000


@settings(max_examples=100)
@given(st.integers(0, WRAP_UINT32 - 1), st.lists(st.integers(0, 50_000), max_size=50))
def test_unwrap_recovers_true_time(start: int, steps: list[int]) -> None:
    u, true = TickUnwrapper(WRAP_UINT32), start
    assert u.update(start) == start
    for s in steps:
        true += s
        assert u.update(true % WRAP_UINT32) == true


@pytest.mark.parametrize(("word", "expected"), [
    (0x01800007, {"selftest": 1, "filter_valid": 1, "gnss_fix": 1, "filter_mode": 3}),
    (0x00000005, {"selftest": 1, "gnss_fix": 1}),
    (0x00400003, {"selftest": 1, "filter_valid": 1, "sync_out": 1}),
    (0x00481401, {"selftest": 1, "clip_acc_z": 1, "clip_gyr_y": 1, "clipping": 1,
                  "sync_out": 1}),
    (0x10000018, {"no_rotation_update": 3, "rtk_status": 2}),
])
def test_status_word_real_values(word: int, expected: dict[str, int]) -> None:
    sw = StatusWord(word)
    assert sw.flags() == expected
    assert sw.filter_mode == expected.get("filter_mode", 0)
    assert sw.filter_valid is bool(word & 2)
    assert sw.bit("gnss_time_pulse") == 0


def test_status_byte_shares_the_low_bits() -> None:
    sb = StatusByte(0x07)
    assert sb.selftest
    assert sb.filter_valid
    assert sb.gnss_fix
    assert not sb.clipping
