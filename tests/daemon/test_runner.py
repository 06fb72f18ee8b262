"""The device runner's queue and per-chunk bookkeeping (the I/O is tested end to end)."""

from __future__ import annotations

import itertools

import pytest

from navd.clock import MonotonicClock
from navd.io.runner import DeviceRunner, MeasurementQueue
from navd.measurements import DepthSample


def _depth(i: int) -> DepthSample:
    return DepthSample(float(i), float(i), float(i))


@pytest.mark.parametrize(("maxlen", "batches"), [(4, [3, 0, 2, 5, 1]), (3, [7]), (10, [2, 2])])
def test_put_all_keeps_the_newest_in_order(maxlen: int, batches: list[int]) -> None:
    """Batches keep their order; past ``maxlen`` the oldest are dropped and counted."""
    queue = MeasurementQueue(maxlen)
    n = itertools.count()
    everything: list[DepthSample] = []
    for size in batches:
        batch = [_depth(next(n)) for _ in range(size)]
        everything += batch
        queue.put_all(batch)
        assert len(queue) == min(len(everything), maxlen)
        assert queue.dropped == max(0, len(everything) - maxlen)
    assert queue.drain() == everything[-maxlen:]


class _Adapter:
    """Two measurements from a chunk that says ``data``, none otherwise."""

    name = "depth"

    def feed(self, t_rx: float, data: bytes) -> tuple[list[bytes], list[DepthSample]]:
        if data != b"data":
            return [], []
        return [], [DepthSample(t_rx, t_rx, 1.0), DepthSample(t_rx, t_rx, 2.0)]


async def _never(*_: object) -> None:
    raise AssertionError("not opened in this test")


def test_a_chunk_with_measurements_sets_last_measurement_rx() -> None:
    queue = MeasurementQueue()
    runner = DeviceRunner(_Adapter(), _never, MonotonicClock(), queue, 3)  # type: ignore[arg-type]
    runner._on_data(5.0, b"data")
    runner._on_data(6.0, b"noise")  # bytes, but no measurement
    s = runner.stats
    assert (s.bytes_rx, s.last_rx, s.last_measurement_rx) == (9, 6.0, 5.0)
    assert [m.depth_m for m in queue.drain()] == [1.0, 2.0]
