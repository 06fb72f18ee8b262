"""When the daemon's loop wakes (``Daemon._next_wake``): every tick is stepped, but the
loop wakes only for an output epoch, the tick before it, and at least every 0.1 s."""

from __future__ import annotations

from typing import Any

import pytest

from navd.config import config_from_dict
from navd.daemon import Daemon

T0 = 1000.0


def _daemon(outputs: list[dict[str, Any]], rate_hz: float = 50.0) -> Daemon:
    cfg = config_from_dict({
        "devices": {"imu": {"port": "/dev/null"}},
        "origin": {"lat_deg": 47.0, "lon_deg": 8.0},
        "loop": {"rate_hz": rate_hz},
        "outputs": outputs,
        "recorder": {"enabled": False},
    })
    d = Daemon(cfg)
    d._t0 = T0
    return d


NMEA_JSON_10HZ = [{"type": "nmea_udp", "host": "127.0.0.1", "port": 9, "rate_hz": 10},
                  {"type": "json_udp", "host": "127.0.0.1", "port": 9, "rate_hz": 10}]


@pytest.fixture
def outputs_at_10_hz() -> Any:
    d = _daemon(NMEA_JSON_10HZ)
    yield d
    d.close()


def test_before_the_first_epoch_every_tick_may_be_one(outputs_at_10_hz: Daemon) -> None:
    assert outputs_at_10_hz._next_wake(0) == 1
    assert outputs_at_10_hz._next_wake(7) == 8


def test_after_an_epoch_it_wakes_for_the_tick_before_the_next_and_for_that_one(
        outputs_at_10_hz: Daemon) -> None:
    d = outputs_at_10_hz
    for sink in d.sinks.sinks:  # both sent an epoch at tick 5 (t0 + 0.1 s)
        assert sink.gate.due(T0 + 0.1)
    assert d._next_wake(5) == 9  # tick 9 reads the serial ports for tick 10
    assert d._next_wake(9) == 10
    assert d._next_wake(10) == 11  # tick 10 not sent yet: due at once


def test_the_earliest_output_sets_the_wake(outputs_at_10_hz: Daemon) -> None:
    d = outputs_at_10_hz
    nmea, feed = d.sinks.sinks
    nmea.gate.due(T0 + 0.1)  # next at tick 10
    feed.gate.due(T0 + 0.06)  # next at tick 8
    assert d._next_wake(3) == 7


def test_without_outputs_it_still_wakes_every_tenth_of_a_second() -> None:
    d = _daemon([])
    try:
        assert d._next_wake(0) == 5
        assert d._next_wake(12) == 17
    finally:
        d.close()
    d = _daemon([], rate_hz=20.0)
    try:
        assert d._next_wake(0) == 2
    finally:
        d.close()


def test_an_output_slower_than_the_gap_does_not_stretch_it() -> None:
    d = _daemon([{"type": "json_udp", "host": "127.0.0.1", "port": 9, "rate_hz": 1}])
    try:
        d.sinks.sinks[0].gate.due(T0 + 0.1)  # next at t0 + 1.1 s, tick 55
        assert d._next_wake(5) == 10
        assert d._next_wake(50) == 54
        assert d._next_wake(54) == 55
    finally:
        d.close()
