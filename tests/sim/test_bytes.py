"""Byte level: raw.navdlog reads cleanly, decodes with the codecs, and gives back the
measurements exactly (the conventions in navd/sim/conventions.md)."""

from __future__ import annotations

from collections import defaultdict
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers import seatrac, waterlinked, xsens
from drivers._core import FrameError
from navd import rawlog
from navd.measurements import DepthSample, DvlVelocity, ImuSample, UsblFix
from navd.sim import SimResult, load_scenario, simulate
from navd.sim import frames as fr
from navd.sim.link import chunk_stream
from navd.sim.output import raw_log_bytes, truth_csv_text
from navd.sim.params import Link


def decode_log(data: bytes) -> tuple[rawlog.RawLogReader, dict[int, list[tuple[float, Any]]],
                                     list[Any]]:
    """Records -> (reader, stream -> [(t_rx, message)], decoders)."""
    reader = rawlog.RawLogReader()
    records = list(reader.feed(data))
    reader.close()
    decs = [xsens.Decoder(), waterlinked.Decoder(), seatrac.Decoder()]
    out: dict[int, list[tuple[float, Any]]] = defaultdict(list)
    for rec in records:
        if rec.kind is not rawlog.RecordKind.DATA or rec.tx:
            continue
        dec = decs[rec.stream]
        dec.receive_data(rec.payload)
        while (ev := dec.next_event()) is not None:
            out[rec.stream].append((rec.t, ev))
    return reader, out, decs


def _packets(msg: xsens.MTData2) -> dict[str, Any]:
    return {type(p).__name__: p for p in msg.packets}


def check_roundtrip(res: SimResult, data: bytes) -> None:
    reader, events, decs = decode_log(data)
    assert reader.stats.corrupt_records == 0
    assert reader.stats.bytes_skipped == 0
    for dec in decs:
        assert dec.stats.checksum_errors == 0
        assert dec.stats.bytes_skipped == 0
    assert not any(isinstance(e, FrameError) for evs in events.values() for _, e in evs)
    sc = res.scenario
    imu = [m for m in res.measurements if isinstance(m, ImuSample)]
    assert len(events[0]) == len(imu)
    sample = range(0, len(imu), 97)
    q = np.array([[getattr(_packets(events[0][i][1])["Quaternion"], f"q{k}") for k in range(4)]
                  for i in sample])
    roll, pitch, yaw = fr.euler_from_xsens_quat(q)
    yaw = yaw % (2 * np.pi)
    for j, i in enumerate(sample):
        t_rx, msg = events[0][i]
        p = _packets(msg)
        m = imu[i]
        assert t_rx == m.t_rx
        g = p["RateOfTurn"]
        assert (g.gyr_x_radps, -g.gyr_y_radps, -g.gyr_z_radps) == m.gyro_body_rad_s
        assert (roll[j], pitch[j], yaw[j]) == pytest.approx((m.roll_rad, m.pitch_rad, m.yaw_rad),
                                                            abs=1e-12)
    dvl = [m for m in res.measurements if isinstance(m, DvlVelocity)]
    assert len(events[1]) == len(dvl)
    for (t_rx, msg), m in zip(events[1], dvl, strict=True):
        assert t_rx == m.t_rx
        assert (msg.vx, msg.vy, msg.vz) == m.velocity_body_m_s
        assert msg.velocity_valid == m.valid
        assert msg.fom == m.fom_m_s
        off = (msg.time_of_validity * 1e-6 - sc.dvl.clock_offset_s)
        assert off == pytest.approx(m.t, abs=1e-5)
    depth = [m for m in res.measurements if isinstance(m, DepthSample)]
    status = [(t, e) for t, e in events[2] if isinstance(e, seatrac.Status)]
    assert [(t, e.environment.depth_m) for t, e in status] == [(m.t_rx, m.depth_m) for m in depth]
    fixes = [m for m in res.measurements if isinstance(m, UsblFix)]
    got = []
    for t_rx, e in events[2]:
        if isinstance(e, seatrac.DatReceive):
            nf = seatrac.decode_navfix(e.packet_data)
            assert nf is not None
            got.append((t_rx, (nf.north_m, nf.east_m, nf.depth_m), nf.sigma_h_m))
        elif isinstance(e, seatrac.PingResp):
            pos = e.fix.position
            got.append((t_rx, (sc.station.north_m - pos.northing_m,
                               sc.station.east_m - pos.easting_m, e.fix.depth_local_m), None))
    assert len(got) == len(fixes)
    for (t_rx, pos, sigma), m in zip(got, fixes, strict=True):
        assert t_rx == m.t_rx
        assert pos == pytest.approx(m.position_ned_m, abs=1e-9)
        if sigma is not None:
            assert sigma == m.std_m


@pytest.mark.parametrize("mode", ["relay", "reverse"])
def test_raw_log_round_trip(mode: str) -> None:
    res = simulate(load_scenario("rectangle", {"duration_s": 240, "usbl.mode": mode}), seed=5)
    data, counts = raw_log_bytes(res)
    assert all(counts.values())
    check_roundtrip(res, data)


def test_same_seed_same_bytes_different_seed_differs() -> None:
    sc = load_scenario("lawnmower", {"duration_s": 90})
    a, b, c = simulate(sc, 7), simulate(sc, 7), simulate(sc, 8)
    assert raw_log_bytes(a)[0] == raw_log_bytes(b)[0]
    assert truth_csv_text(a) == truth_csv_text(b)
    assert raw_log_bytes(a)[0] != raw_log_bytes(c)[0]


def test_sub_streams_are_independent() -> None:
    base = simulate(load_scenario("rectangle", {"duration_s": 60}), 4)
    other = simulate(load_scenario("rectangle", {"duration_s": 60, "dvl.noise_m_s": 0.05,
                                                 "usbl.outlier_prob": 0.5}), 4)
    imu_a = [m for m in base.measurements if isinstance(m, ImuSample)]
    imu_b = [m for m in other.measurements if isinstance(m, ImuSample)]
    assert imu_a == imu_b
    assert np.array_equal(base.truth.north_m, other.truth.north_m)


@settings(max_examples=60, deadline=None)
@given(sizes=st.lists(st.integers(1, 40), min_size=1, max_size=30),
       gaps=st.lists(st.sampled_from([0, 0, 1, 5, 200]), min_size=30, max_size=30),
       seed=st.integers(0, 2**16), split=st.floats(0, 1), across=st.floats(0, 1))
def test_chunking_preserves_bytes_and_receive_times(sizes: list[int], gaps: list[int],
                                                     seed: int, split: float,
                                                     across: float) -> None:
    frames = [bytes([i % 256]) * n for i, n in enumerate(sizes)]
    t_rx = np.cumsum(np.array(gaps[: len(sizes)], dtype=float) * 1e-3) + 1.0
    link = Link(split_prob=split, split_across_prob=across)
    chunks = chunk_stream(np.random.default_rng(seed), frames, t_rx, link)
    assert b"".join(c for _, c in chunks) == b"".join(frames)
    stamps = [t for t, _ in chunks]
    assert stamps == sorted(stamps)
    ends = np.cumsum(sizes)
    pos = np.cumsum([len(c) for _, c in chunks])
    for k, e in enumerate(ends):  # the record holding a frame's last byte has its t_rx
        rec = int(np.searchsorted(pos, e))
        assert stamps[rec] == round(t_rx[k] * 1e9)
