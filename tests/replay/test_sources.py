"""navd.sources: device messages -> measurements, on hand-built messages."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drivers import waterlinked, xsens
from drivers.waterlinked import VelocityReport
from drivers.xsens.messages import MTData2
from drivers.xsens.packet_base import Coord
from navd.fusion.frames import quat_enu_flu_to_euler_ned_frd
from navd.measurements import DvlVelocity, ImuSample
from navd.sources import Sources, quat_enu_flu_to_rpy


def _quat_about_z(angle_rad: float) -> tuple[float, float, float, float]:
    return (math.cos(angle_rad / 2), 0.0, 0.0, math.sin(angle_rad / 2))


@pytest.fixture
def src():
    s = Sources()
    s.add_stream("imu", "xsens")
    s.add_stream("dvl", "waterlinked")
    return s


def _imu(src, t_rx, **values):
    out = src.feed("imu", t_rx, xsens.encode(MTData2.from_values(**values)))
    assert len(out) == 1
    assert isinstance(out[0], ImuSample)
    return out[0]


def test_facing_east_in_enu_is_yaw_90_ned(src):
    # Identity quaternion: sensor x along ENU x = east.
    m = _imu(src, 1.0, quaternion=(1, 0, 0, 0), gyr=(0, 0, 0))
    assert math.degrees(m.yaw_rad) == pytest.approx(90.0, abs=1e-4)
    assert m.roll_rad == pytest.approx(0.0, abs=1e-6)
    assert m.pitch_rad == pytest.approx(0.0, abs=1e-6)


def test_facing_north_and_west(src):
    # Rotating +90 deg about ENU up (counter-clockwise) turns x from east to north.
    north = _imu(src, 1.0, quaternion=_quat_about_z(math.pi / 2), gyr=(0, 0, 0))
    assert math.degrees(north.yaw_rad) % 360 == pytest.approx(0.0, abs=1e-4) or \
        math.degrees(north.yaw_rad) == pytest.approx(360.0, abs=1e-4)
    west = _imu(src, 1.1, quaternion=_quat_about_z(math.pi), gyr=(0, 0, 0))
    assert math.degrees(west.yaw_rad) == pytest.approx(270.0, abs=1e-4)


def test_euler_fallback_and_nose_up(src):
    # ENU Euler: yaw 0 = east (counter-clockwise), FLU pitch positive = nose down.
    m = _imu(src, 1.0, euler_deg=(2.0, -5.0, 30.0), gyr=(0, 0, 0))
    assert math.degrees(m.yaw_rad) == pytest.approx(60.0, abs=1e-4)
    assert math.degrees(m.pitch_rad) == pytest.approx(5.0, abs=1e-4)
    assert math.degrees(m.roll_rad) == pytest.approx(2.0, abs=1e-4)


def test_vectors_flu_to_frd(src):
    m = _imu(src, 1.0, gyr=(0.1, 0.2, 0.3), acc=(0.0, 0.0, 9.81), mag=(0.5, 0.1, -0.8))
    assert m.gyro_body_rad_s == pytest.approx((0.1, -0.2, -0.3), abs=1e-6)
    assert m.accel_body_m_s2 == pytest.approx((0.0, 0.0, -9.81), abs=1e-5)
    assert m.mag_body == pytest.approx((0.5, -0.1, 0.8), abs=1e-6)
    assert m.yaw_rad is None


def test_ned_coordinate_bits_pass_through(src):
    m = _imu(src, 1.0, quaternion=_quat_about_z(math.radians(30)), gyr=(0, 0, 0),
             coord=Coord.NED)
    assert math.degrees(m.yaw_rad) == pytest.approx(30.0, abs=1e-4)


def test_nwu_coordinate_bits(src):
    # NWU: +30 deg about up turns x from north toward west: NED yaw 330.
    m = _imu(src, 1.0, quaternion=_quat_about_z(math.radians(30)), gyr=(0, 0, 0),
             coord=Coord.NWU)
    assert math.degrees(m.yaw_rad) == pytest.approx(330.0, abs=1e-4)


def test_fast_quaternion_matches_frames_helper():
    rng = np.random.default_rng(7)
    for q in rng.normal(size=(200, 4)):
        q = q / np.linalg.norm(q)
        got = quat_enu_flu_to_rpy(*q)
        ref = quat_enu_flu_to_euler_ned_frd(tuple(q))
        assert got[0] == pytest.approx(ref[0], abs=1e-9)
        assert got[1] == pytest.approx(ref[1], abs=1e-9)
        d = (got[2] - ref[2] + math.pi) % (2 * math.pi) - math.pi
        assert d == pytest.approx(0.0, abs=1e-9)


def test_imu_sample_time_mapped_to_host(src):
    ts = []
    for k in range(50):
        t_true = 10.0 + 0.01 * k
        ticks = round((t_true + 1234.5) * 10_000)
        t_rx = t_true + 0.006 + (0.004 if k % 3 else 0.0)
        ts.append(_imu(src, t_rx, sample_time_fine=ticks, gyr=(0, 0, 0)).t - t_true)
    assert max(abs(e - 0.006) for e in ts[3:]) < 2e-5  # slew creep between minima


def test_non_data_message_gives_nothing(src):
    from drivers.xsens.messages import GoToConfigAck

    assert src.feed("imu", 1.0, xsens.encode(GoToConfigAck())) == []
    assert src.streams["imu"].messages == 1


def _report(tov_us, valid=True, v=(0.5, -0.1, 0.02), water=False):
    return waterlinked.encode(VelocityReport(
        vx=v[0], vy=v[1], vz=v[2], velocity_valid=valid, time=125.0, fom=0.01,
        altitude=9.5 if valid else -1.0, time_of_validity=tov_us,
        time_of_transmission=tov_us + 100_000, format="json_v3.1", water=water))


def test_dvl_velocity_and_time(src):
    offset_us = 1_700_000_000_000_000
    out = []
    for k in range(20):
        t_true = 5.0 + 0.125 * k
        out += src.feed("dvl", t_true + 0.1 + 0.004, _report(offset_us + round(t_true * 1e6)))
    assert len(out) == 20
    m = out[-1]
    assert isinstance(m, DvlVelocity)
    assert m.velocity_body_m_s == pytest.approx((0.5, -0.1, 0.02), abs=1e-6)
    assert m.altitude_m == pytest.approx(9.5)
    assert m.fom_m_s == pytest.approx(0.01)
    assert m.t == pytest.approx(5.0 + 0.125 * 19 + 0.004, abs=1e-5)  # ToV + network latency


def test_dvl_invalid_flagged_water_and_duplicates_dropped(src):
    base = 1_700_000_000_000_000
    assert len(src.feed("dvl", 1.0, _report(base))) == 1
    assert src.feed("dvl", 1.01, _report(base)) == []  # duplicate
    (bad,) = src.feed("dvl", 1.2, _report(base + 125_000, valid=False))
    assert bad.valid is False  # passed on, flagged: the core never fuses it
    assert src.feed("dvl", 1.3, _report(base + 250_000, water=True)) == []
    assert len(src.feed("dvl", 1.4, _report(base + 375_000))) == 1
    dvl = src.source("dvl")
    assert dvl.duplicates == 1
    assert dvl.invalid == 1


def test_decode_errors_counted_per_stream(src):
    good = _report(1_700_000_000_000_000)
    out = src.feed("dvl", 1.0, b"{garbage\n" + good)
    assert len(out) == 1
    assert src.streams["dvl"].decode_errors >= 1
    assert src.streams["imu"].decode_errors == 0


def test_split_bytes_across_feeds(src):
    frame = xsens.encode(MTData2.from_values(gyr=(0, 0, 0.1)))
    assert src.feed("imu", 1.0, frame[:7]) == []
    assert len(src.feed("imu", 1.001, frame[7:])) == 1


def test_unknown_protocol_and_stream():
    s = Sources()
    with pytest.raises(ValueError, match="unknown protocol"):
        s.add_stream("x", "nmea")
    with pytest.raises(KeyError):
        s.feed("nope", 0.0, b"")
