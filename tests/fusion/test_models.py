"""Eq. (12), (13), (15), (18) and the motion-segment composition."""

from __future__ import annotations

import math

import numpy as np
import pytest

from navd.fusion import models as mo
from navd.fusion.frames import dcm_body_to_ned, dcm_body_to_ned_f


def test_eq13_dvl_correction_hand() -> None:
    # δk = 1.01, V_raw = (1, 0, 0), ω = (0, 0, 0.2) rad/s, l = (0, 0, -0.05):
    # ω × l = (0*(-0.05) - 0.2*0, 0.2*0 - 0*(-0.05), 0) = (0, 0, 0) -> Ṽ = (1.01, 0, 0).
    assert mo.dvl_correct((1.0, 0.0, 0.0), (0.0, 0.0, 0.2), (0.0, 0.0, -0.05), 1.01) == \
        pytest.approx((1.01, 0.0, 0.0))
    # l = (0.5, 0, 0), ω = (0, 0, 0.2): ω × l = (0, 0.1, 0) -> Ṽ = (1, -0.1, 0).
    assert mo.dvl_correct((1.0, 0.0, 0.0), (0.0, 0.0, 0.2), (0.5, 0.0, 0.0), 1.0) == \
        pytest.approx((1.0, -0.1, 0.0))
    # Roll rate with the default arm: ω = (0.4, 0, 0), l = (0, 0, -0.05):
    # ω × l = (0, -0.4*(-0.05), 0) = (0, 0.02, 0) -> Ṽ_y = -0.02.
    assert mo.dvl_correct((0.0, 0.0, 0.0), (0.4, 0.0, 0.0), (0.0, 0.0, -0.05), 1.0) == \
        pytest.approx((0.0, -0.02, 0.0))


def test_eq13_matches_cross_product() -> None:
    rng = np.random.default_rng(1)
    v, w, arm = rng.normal(size=(3, 3))
    got = mo.dvl_correct(tuple(v), tuple(w), tuple(arm), 0.98)
    np.testing.assert_allclose(got, 0.98 * v - np.cross(w, arm), atol=1e-15)


def test_eq15_usbl_correction_hand() -> None:
    # Facing east (ψ = 90°), head 0.5 m forward and 0.05 m below the IMU:
    # C l = (0, 0.5, 0.05) -> P̃ = P_raw - (0, 0.5, 0.05).
    C = dcm_body_to_ned_f(0.0, 0.0, math.pi / 2)
    got = mo.usbl_correct((10.0, 20.0, 3.0), C, (0.5, 0.0, 0.05))
    assert got == pytest.approx((10.0, 19.5, 2.95))


def test_eq12_F() -> None:
    r, p, y = 0.05, -0.1, 1.0
    F = mo.F_matrix(r, p, y)
    C = dcm_body_to_ned(r, p, y)
    np.testing.assert_allclose(F[0:2, 2:5], C[0:2, :], atol=1e-15)
    assert np.count_nonzero(F[2:, :]) == 0
    assert np.count_nonzero(F[:, 0:2]) == 0


def test_eq18_Phi_hand() -> None:
    # Level, ψ = 0, Δt = 0.5: x += 0.5 u, y += 0.5 v.
    Phi = mo.Phi_matrix(0.0, 0.0, 0.0, 0.5)
    expect = np.eye(5)
    expect[0, 2] = expect[1, 3] = 0.5
    np.testing.assert_allclose(Phi, expect, atol=1e-15)


def test_segment_equals_product_of_eq18() -> None:
    rng = np.random.default_rng(2)
    seg = mo.new_segment()
    prod = np.eye(5)
    for _ in range(25):
        r, p = rng.normal(0, 0.1, 2)
        y, dt = rng.uniform(0, 6.3), rng.uniform(0, 0.02)
        mo.accumulate(seg, dcm_body_to_ned_f(r, p, y), dt)
        prod = mo.Phi_matrix(r, p, y, dt) @ prod
    np.testing.assert_allclose(mo.Phi_segment(seg), prod, atol=1e-14)


def test_process_noise_shape_and_symmetry() -> None:
    seg = [2.0, 0.0, 0.0, 0.0, 2.0, 0.0, 2.0, 0.0]
    Q = mo.process_noise(seg, 0.01, 0.0025, 7)
    assert Q.shape == (7, 7)
    np.testing.assert_allclose(Q, Q.T)
    assert Q[0, 0] == pytest.approx(0.01 * 2 + 0.0025 * 8 / 3)
    assert Q[2, 2] == pytest.approx(0.0025 * 2)
    assert np.all(np.linalg.eigvalsh(Q) >= -1e-15)
