"""Eq. (1)-(2): accelerometer/magnetometer angles and the complementary filter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from navd.fusion.attitude import AttitudeFilter, accel_mag_attitude, complementary_step
from navd.fusion.frames import dcm_body_to_ned

G = 9.80665
# Earth field, NED: horizontal north component and a downward dip (46°).
B_NED = np.array([math.cos(math.radians(46)), 0.0, math.sin(math.radians(46))])


def _sensors(roll: float, pitch: float, yaw: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Specific force and field seen in body FRD at rest with the given attitude."""
    Cnb = dcm_body_to_ned(roll, pitch, yaw).T
    f = Cnb @ np.array([0.0, 0.0, -G])  # accelerometer: minus gravity
    m = Cnb @ B_NED
    return tuple(f.tolist()), tuple(m.tolist())


def test_eq1_level_facing_north() -> None:
    f, m = _sensors(0, 0, 0)
    assert f == pytest.approx((0.0, 0.0, -G))
    assert accel_mag_attitude(f, m) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_eq1_level_facing_east_hand() -> None:
    # Facing east the field is on the port side: m = (0, -Bh, Bz); ψ = atan2(Bh, 0) = 90°.
    bh, bz = B_NED[0], B_NED[2]
    r, p, y = accel_mag_attitude((0.0, 0.0, -G), (0.0, -bh, bz))
    assert (r, p, math.degrees(y)) == pytest.approx((0.0, 0.0, 90.0), abs=1e-12)


def test_eq1_pitch_hand() -> None:
    # Nose up 30°: f_x = g sin 30° -> θ = asin(-a_x/g) with a = -f.
    f = (G * 0.5, 0.0, -G * math.cos(math.radians(30)))
    _, p, _ = accel_mag_attitude(f, (1.0, 0.0, 0.0))
    assert math.degrees(p) == pytest.approx(30.0)


@pytest.mark.parametrize("angles_deg", [(10, -20, 135), (-25, 15, 300), (30, 30, 200)])
def test_eq1_tilt_compensated_heading(angles_deg: tuple[float, float, float]) -> None:
    # The corrected denominator (m_y sφ sθ) recovers the heading under roll and pitch;
    # the printed one (m_y cφ sθ) does not.
    r, p, y = (math.radians(a) for a in angles_deg)
    f, m = _sensors(r, p, y)
    er, ep, ey = accel_mag_attitude(f, m)
    assert (er, ep) == pytest.approx((r, p), abs=1e-12)
    assert ey == pytest.approx(y % (2 * math.pi), abs=1e-12)
    cr, cp, sp = math.cos(r), math.cos(p), math.sin(p)
    printed_den = m[0] * cp + m[1] * cr * sp + m[2] * cr * sp
    num = m[1] * math.cos(r) - m[2] * math.sin(r)
    printed = math.atan2(-num, printed_den) % (2 * math.pi)
    assert abs(printed - y % (2 * math.pi)) > math.radians(0.5)


def test_eq1_declination() -> None:
    _, _, y = accel_mag_attitude((0.0, 0.0, -G), (1.0, 0.0, 0.5), declination_rad=math.radians(5))
    assert math.degrees(y) == pytest.approx(5.0)


def test_eq2_hand() -> None:
    # τ = 0.9, Ts = 0.1: weights 0.9 and 0.1. φ: 0.9 (0.1 + 0.1*1.0) + 0.1*0.5 = 0.23.
    out = complementary_step((0.1, 0.2, 1.0), (1.0, 0.0, 0.5), (0.5, 0.0, 1.2), 0.1, 0.9)
    assert out == pytest.approx((0.23, 0.18, 0.9 * 1.05 + 0.1 * 1.2))


def test_eq2_yaw_wraps() -> None:
    # 359° predicted, 1° measured, equal weights: 0°, not 180°.
    out = complementary_step((0.0, 0.0, math.radians(359)), (0.0, 0.0, 0.0),
                             (0.0, 0.0, math.radians(1)), 1.0, 1.0)
    assert min(out[2], 2 * math.pi - out[2]) == pytest.approx(0.0, abs=1e-12)


def test_filter_uses_device_orientation_when_given() -> None:
    a = AttitudeFilter(2.0, G)
    assert a.update(0.0, (0, 0, 0), None, None, 0.1, 0.2, -0.5)
    assert (a.roll, a.pitch, a.yaw) == pytest.approx((0.1, 0.2, 2 * math.pi - 0.5))


def test_filter_converges_to_accel_mag() -> None:
    r, p, y = 0.1, -0.05, 4.0
    f, m = _sensors(r, p, y)
    a = AttitudeFilter(0.5, G)
    a.update(0.0, (0, 0, 0), f, m, None, None, None)
    # Knock the estimate off, then let eq. (2) pull it back with zero gyro.
    a.yaw, a.roll = 3.0, 0.5
    for k in range(1, 400):
        a.update(k * 0.01, (0.0, 0.0, 0.0), f, m, None, None, None)
    assert (a.roll, a.pitch, a.yaw) == pytest.approx((r, p, y), abs=1e-3)


def test_filter_gyro_only_integrates() -> None:
    a = AttitudeFilter(1.0, G)
    a.update(0.0, (0, 0, 0), None, None, 0.0, 0.0, 0.0)
    a.update(1.0, (0.0, 0.0, 0.1), None, None, None, None, None)
    assert a.yaw == pytest.approx(0.1)
