"""Non-finite values never reach the fusion core (navd.screening)."""

from __future__ import annotations

import math
from collections import Counter

import pytest

from navd.measurements import DepthSample, DvlVelocity, ImuSample, UsblFix
from navd.screening import screen

NAN, INF = math.nan, math.inf
IMU = ImuSample(1.0, 1.01, (0.0, 0.01, 0.0), (0.0, 0.0, -9.8), (0.3, 0.0, 0.4), 0.0, 0.0, 1.0)


def test_finite_measurements_pass_unchanged() -> None:
    rej: Counter[str] = Counter()
    dvl = DvlVelocity(1.0, 1.1, (1.0, 0.0, 0.0), True, 0.01, 5.0)
    usbl = UsblFix(1.0, 2.0, (10.0, 20.0, NAN), 2.0, 100.0)  # unknown depth is allowed
    for m in (IMU, dvl, usbl, DepthSample(1.0, 1.0, 3.0),
              ImuSample(1.0, 1.0, (0.0, 0.0, 0.0))):
        assert screen(m, rej) is m
    assert not rej


@pytest.mark.parametrize("bad", [
    IMU._replace(gyro_body_rad_s=(0.0, NAN, 0.0)),
    IMU._replace(accel_body_m_s2=(INF, 0.0, 0.0)),
    IMU._replace(mag_body=(0.0, 0.0, -INF)),
    IMU._replace(yaw_rad=NAN),
    IMU._replace(t=NAN),
    UsblFix(1.0, 2.0, (NAN, 20.0, 3.0)),
    DepthSample(1.0, 1.0, INF),
])
def test_non_finite_measurements_are_dropped_and_counted(bad: object) -> None:
    rej: Counter[str] = Counter()
    assert screen(bad, rej) is None  # type: ignore[arg-type]
    assert sum(rej.values()) == 1


def test_dvl_with_non_finite_velocity_becomes_invalid() -> None:
    rej: Counter[str] = Counter()
    out = screen(DvlVelocity(1.0, 1.1, (NAN, 0.0, 0.0), True, NAN, INF), rej)
    assert out is not None
    assert out.valid is False  # the core counts it as rejected and flags DVL_REJECTED
    assert out.fom_m_s is None
    assert out.altitude_m is None
    assert rej["nonfinite"] == 1
