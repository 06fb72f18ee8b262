"""Eq. (7)-(9) and the section 2.4 ENU/FLU -> NED/FRD conversions, on hand-worked cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from navd.fusion import frames as fr

D90 = math.pi / 2


def test_eq7_elementary_rotations() -> None:
    # C_1^n(90°) maps body x (forward) to east: rotation about z-down is clockwise seen from above.
    np.testing.assert_allclose(fr.rot_z(D90) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    # C_2^1(θ): nose-up pitch lifts the nose: x -> (cos θ, 0, -sin θ) (z is down).
    th = math.radians(30)
    np.testing.assert_allclose(fr.rot_y(th) @ [1, 0, 0], [math.cos(th), 0, -math.sin(th)])
    # C_b^2(φ): starboard-down roll sends body y (starboard) down.
    ph = math.radians(10)
    np.testing.assert_allclose(fr.rot_x(ph) @ [0, 1, 0], [0, math.cos(ph), math.sin(ph)])


def test_eq8_is_product_of_eq7() -> None:
    r, p, y = 0.1, -0.2, 2.5
    np.testing.assert_allclose(fr.dcm_body_to_ned(r, p, y),
                               fr.rot_z(y) @ fr.rot_y(p) @ fr.rot_x(r), atol=1e-15)


def test_eq8_hand_entries() -> None:
    # ψ = 90°, θ = 0, φ = 0: [[0, -1, 0], [1, 0, 0], [0, 0, 1]].
    np.testing.assert_allclose(fr.dcm_body_to_ned(0, 0, D90), [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
                               atol=1e-15)
    # θ = 90°: body x points up (-down), body z points north.
    C = fr.dcm_body_to_ned(0, D90, 0)
    np.testing.assert_allclose(C[:, 0], [0, 0, -1], atol=1e-15)
    np.testing.assert_allclose(C[:, 2], [1, 0, 0], atol=1e-15)


def test_eq9_velocity_to_ned() -> None:
    # Heading 30°, 2 m/s forward: v_n = 2 (cos 30°, sin 30°, 0).
    v = fr.dcm_body_to_ned(0, 0, math.radians(30)) @ [2, 0, 0]
    np.testing.assert_allclose(v, [math.sqrt(3), 1.0, 0.0], atol=1e-15)


@pytest.mark.parametrize("angles", [(0.0, 0.0, 0.3), (0.2, -0.4, 5.9), (-1.0, 1.2, 3.0)])
def test_euler_from_dcm_roundtrip(angles: tuple[float, float, float]) -> None:
    r, p, y = fr.euler_from_dcm(fr.dcm_body_to_ned(*angles))
    assert (r, p) == pytest.approx(angles[:2], abs=1e-12)
    assert y == pytest.approx(angles[2] % (2 * math.pi), abs=1e-12)


def _quat(axis: tuple[float, float, float], angle: float) -> tuple[float, float, float, float]:
    s = math.sin(angle / 2)
    return (math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s)


def _qmul(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, float, float, float]:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def test_xsens_identity_faces_east() -> None:
    # Xsens identity: sensor x (forward) along ENU x = east -> NED yaw 90°, level.
    r, p, y = fr.quat_enu_flu_to_euler_ned_frd((1.0, 0.0, 0.0, 0.0))
    assert (r, p, math.degrees(y)) == pytest.approx((0.0, 0.0, 90.0), abs=1e-12)


def test_xsens_facing_north() -> None:
    # Rotate +90° about ENU up (counter-clockwise): forward points north -> yaw 0.
    r, p, y = fr.quat_enu_flu_to_euler_ned_frd(_quat((0, 0, 1), D90))
    assert (r, p) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert min(y, 2 * math.pi - y) == pytest.approx(0.0, abs=1e-12)


def test_xsens_facing_west_is_270() -> None:
    _r, _p, y = fr.quat_enu_flu_to_euler_ned_frd(_quat((0, 0, 1), math.pi))
    assert math.degrees(y) == pytest.approx(270.0, abs=1e-9)


def test_xsens_nose_up() -> None:
    # Facing north, nose up 10°: in FLU a nose-up pitch is a negative rotation about y (left).
    q = _qmul(_quat((0, 0, 1), D90), _quat((0, 1, 0), -math.radians(10)))
    r, p, y = fr.quat_enu_flu_to_euler_ned_frd(q)
    assert math.degrees(p) == pytest.approx(10.0, abs=1e-9)
    assert r == pytest.approx(0.0, abs=1e-12)
    assert min(y, 2 * math.pi - y) == pytest.approx(0.0, abs=1e-9)


def test_xsens_starboard_down_roll() -> None:
    # Facing east (identity), roll about forward so the left side goes up: FRD roll positive.
    r, _p, y = fr.quat_enu_flu_to_euler_ned_frd(_quat((1, 0, 0), math.radians(5)))
    assert math.degrees(r) == pytest.approx(5.0, abs=1e-9)
    assert math.degrees(y) == pytest.approx(90.0, abs=1e-9)


def test_euler_enu_to_ned_matches_quaternion_path() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        re, pe, ye = rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), rng.uniform(-3, 3)
        R = fr.rot_z(ye) @ fr.rot_y(pe) @ fr.rot_x(re)
        ref = fr.euler_from_dcm(fr.dcm_enu_flu_to_ned_frd(R))
        assert fr.euler_enu_to_ned(re, pe, ye) == pytest.approx(ref, abs=1e-12)


def test_vector_conversions() -> None:
    assert fr.vec_enu_to_ned((1.0, 2.0, 3.0)) == (2.0, 1.0, -3.0)
    assert fr.vec_ned_to_enu(fr.vec_enu_to_ned((1.0, 2.0, 3.0))) == (1.0, 2.0, 3.0)
    assert fr.vec_flu_to_frd((1.0, 2.0, 3.0)) == (1.0, -2.0, -3.0)
    assert fr.vec_frd_to_flu(fr.vec_flu_to_frd((1.0, 2.0, 3.0))) == (1.0, 2.0, 3.0)
    # Gravity reaction at rest: +g up in FLU becomes -g (up) in FRD.
    assert fr.vec_flu_to_frd((0.0, 0.0, 9.8))[2] == -9.8


def test_wrap() -> None:
    assert fr.wrap_pi(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert fr.wrap_2pi(-0.1) == pytest.approx(2 * math.pi - 0.1)
