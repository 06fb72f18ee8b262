"""FixedRateLoop and the replay loop's ordering of feeds and steps."""

from __future__ import annotations

import io

import pytest

from drivers import xsens
from drivers.xsens.messages import MTData2
from navd.rawlog import RawLogReader, RawLogWriter, StreamInfo
from navd.replay import FixedRateLoop, iter_records, run_loop
from navd.sources import Sources


def test_ticks_on_period_multiples():
    loop = FixedRateLoop(50.0)
    loop.start(1_010_000_000)  # 1.01 s
    assert loop.next_deadline() == pytest.approx(1.02)
    assert loop.due(1_060_000_000, inclusive=False) == pytest.approx([1.02, 1.04])
    assert loop.due(1_060_000_000, inclusive=True) == pytest.approx([1.06])
    assert loop.due(1_061_000_000) == []


def test_start_on_a_tick_and_catchup_limit():
    loop = FixedRateLoop(10.0, max_catchup=3)
    loop.start(2_000_000_000)
    assert loop.due(2_000_000_000) == pytest.approx([2.0])
    assert loop.due(3_000_000_000) == pytest.approx([2.8, 2.9, 3.0])
    assert loop.skipped == 7


def test_bad_rate():
    with pytest.raises(ValueError, match="positive"):
        FixedRateLoop(0.0)


class FakeNav:
    """Records the order of add/step calls."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, float]] = []

    def add(self, m):
        self.calls.append(("add", m.t_rx))

    def step(self, t):
        self.calls.append(("step", t))
        return ("sol", t)


def _log(times_s):
    buf = io.BytesIO()
    w = RawLogWriter(buf, [StreamInfo(0, "imu", "xsens", "serial")], {"origin": [31.0, 121.0]})
    for k, t in enumerate(times_s):
        w.data(0, round(t * 1e9), xsens.encode(MTData2.from_values(gyr=(0, 0, 0.01 * k))))
    w.data(0, round(times_s[-1] * 1e9) + 1, b"\x01\x02", tx=True)  # host->device: ignored
    return buf.getvalue()


def test_tick_sees_data_received_at_or_before_it():
    data = _log([0.005, 0.020, 0.031, 0.040])
    reader = RawLogReader()
    nav = FakeNav()
    sols = []
    stats = run_loop(iter_records(io.BytesIO(data), reader), reader, Sources(),
                     lambda r: nav, FixedRateLoop(50.0), sols.append)
    assert nav.calls == [("add", 0.005), ("add", 0.020), ("step", 0.02), ("add", 0.031),
                         ("add", 0.040), ("step", 0.04)]
    assert stats.epochs == 2
    assert stats.measurements == 4
    assert sols == [("sol", 0.02), ("sol", 0.04)]
    assert stats.log["origin"] == [31.0, 121.0]
    assert stats.streams["imu"].messages == 4


def test_records_of_undeclared_streams_are_counted():
    buf = io.BytesIO()
    w = RawLogWriter(buf)
    w.data(7, 1_000_000, b"xyz")
    reader = RawLogReader()
    stats = run_loop(iter_records(io.BytesIO(buf.getvalue()), reader), reader, Sources(),
                     lambda r: FakeNav(), FixedRateLoop(), lambda s: None)
    assert stats.unknown_stream_records == 1
    assert stats.epochs == 0


def test_stream_of_unknown_protocol_is_skipped():
    buf = io.BytesIO()
    w = RawLogWriter(buf, [StreamInfo(0, "gps", "nmea"), StreamInfo(1, "imu", "xsens")])
    w.data(0, 1_000_000, b"$GPGGA,,,*00\r\n")
    w.data(1, 2_000_000, xsens.encode(MTData2.from_values(gyr=(0, 0, 0))))
    reader = RawLogReader()
    nav = FakeNav()
    stats = run_loop(iter_records(io.BytesIO(buf.getvalue()), reader), reader, Sources(),
                     lambda r: nav, FixedRateLoop(), lambda s: None)
    assert stats.unknown_stream_records == 1
    assert stats.measurements == 1


def test_corrupt_record_is_skipped_and_counted():
    data = bytearray(_log([0.005, 0.010, 0.015]))
    frame_len = len(xsens.encode(MTData2.from_values(gyr=(0, 0, 0))))
    data[-(2 * frame_len + 40)] ^= 0xFF  # inside the second-to-last records
    reader = RawLogReader()
    nav = FakeNav()
    stats = run_loop(iter_records(io.BytesIO(bytes(data)), reader), reader, Sources(),
                     lambda r: nav, FixedRateLoop(), lambda s: None)
    assert stats.read.corrupt_records >= 1
    assert 1 <= stats.measurements < 3


def test_align_to_a_recorded_grid():
    loop = FixedRateLoop(50.0)
    loop.align(1_003_000_000, 10.0)  # daemon: t0 = 1.003 s, 10 Hz, first tick t0 + 0.1
    assert loop.next_deadline() == pytest.approx(1.103)
    assert loop.due(1_303_000_000) == pytest.approx([1.103, 1.203, 1.303])


def test_recorded_loop_note_sets_the_grid():
    buf = io.BytesIO()
    w = RawLogWriter(buf, [StreamInfo(0, "imu", "xsens")])
    w.note(500_000_000, {"event": "loop", "t0_ns": 500_000_000, "rate_hz": 20.0})
    for t_ms in (640, 660, 760):
        w.data(0, t_ms * 1_000_000, xsens.encode(MTData2.from_values(gyr=(0, 0, 0))))
    reader = RawLogReader()
    nav = FakeNav()
    stats = run_loop(iter_records(io.BytesIO(buf.getvalue()), reader), reader, Sources(),
                     lambda r: nav, FixedRateLoop(50.0), lambda s: None)
    steps = [t for what, t in nav.calls if what == "step"]
    assert steps == pytest.approx([0.55, 0.60, 0.65, 0.70, 0.75])  # from t0 + 1/20 s on
    assert stats.log_duration_s == pytest.approx(0.12)
    nav2 = FakeNav()
    reader2 = RawLogReader()
    run_loop(iter_records(io.BytesIO(buf.getvalue()), reader2), reader2, Sources(),
             lambda r: nav2, FixedRateLoop(50.0), lambda s: None, follow_grid=False)
    assert next(t for what, t in nav2.calls if what == "step") == pytest.approx(0.64)
