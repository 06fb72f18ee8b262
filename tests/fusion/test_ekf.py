"""Eq. (19)-(23): predict/update, Joseph form, sequential = stacked, χ² helpers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from navd.fusion.ekf import chi2_cdf, chi2_ppf, innovation, predict, update, wrap_residual
from navd.fusion.paper import H_DVL, H_USBL


def test_eq19_predict_hand() -> None:
    x = np.array([1.0, 2.0])
    P = np.diag([1.0, 4.0])
    Phi = np.array([[1.0, 0.5], [0.0, 1.0]])
    Q = np.diag([0.1, 0.2])
    x2, P2 = predict(x, P, Phi, Q)
    np.testing.assert_allclose(x2, [2.0, 2.0])
    # Φ P Φ^T = [[1 + 0.25*4, 0.5*4], [2, 4]] + Q
    np.testing.assert_allclose(P2, [[2.1, 2.0], [2.0, 4.2]])


def test_eq19_update_hand_scalar() -> None:
    # P = 4, R = 1: K = 0.8; x = 0 + 0.8 (5 - 0) = 4; P = 0.2^2*4 + 0.8^2*1 = 0.8.
    res = update(np.array([0.0]), np.array([[4.0]]), np.array([5.0]), np.array([[1.0]]),
                 np.array([[1.0]]))
    assert res.K[0, 0] == pytest.approx(0.8)
    assert res.x[0] == pytest.approx(4.0)
    assert res.P[0, 0] == pytest.approx(0.8)
    assert res.y[0] == pytest.approx(5.0)
    assert res.S[0, 0] == pytest.approx(5.0)
    assert res.nis == pytest.approx(5.0)


def _random_spd(rng: np.random.Generator, n: int) -> np.ndarray:
    L = rng.normal(size=(n, n))
    return L @ L.T + n * np.eye(n)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_eq20_23_sequential_equals_stacked(seed: int) -> None:
    # USBL block (eq. 22) then DVL block (eq. 23) == one update with eq. (20)'s stacked H, R.
    rng = np.random.default_rng(seed)
    x = rng.normal(size=5)
    P = _random_spd(rng, 5)
    z1, z2 = rng.normal(size=2), rng.normal(size=3)
    R1, R2 = _random_spd(rng, 2) * 0.1, _random_spd(rng, 3) * 0.01
    a = update(x, P, z1, R1, H_USBL)
    b = update(a.x, a.P, z2, R2, H_DVL)
    H = np.vstack([H_USBL, H_DVL])
    R = np.zeros((5, 5))
    R[:2, :2], R[2:, 2:] = R1, R2
    s = update(x, P, np.concatenate([z1, z2]), R, H)
    np.testing.assert_allclose(b.x, s.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.P, s.P, rtol=0, atol=1e-12)


def test_eq19_joseph_equals_simple_form_and_stays_psd() -> None:
    rng = np.random.default_rng(5)
    x = np.zeros(7)
    P = np.diag([1e6, 1e6, 1.0, 1.0, 1.0, 1e-3, 1e-4])
    for k in range(300):
        H = rng.normal(size=(3, 7)) if k % 3 else np.hstack([np.eye(2), np.zeros((2, 5))])[:, :7]
        m = H.shape[0]
        R = np.eye(m) * 1e-6
        res = update(x, P, rng.normal(size=m), R, H)
        simple = (np.eye(7) - res.K @ H) @ P  # eq. (19) as printed
        assert np.allclose(res.P, simple, atol=1e-6 * max(1.0, np.abs(simple).max()))
        x, P = res.x, res.P
        assert np.array_equal(P, P.T)
        assert np.linalg.eigvalsh(P).min() > -1e-12
        P = P + np.eye(7) * 1e-3


def test_innovation_matches_update() -> None:
    rng = np.random.default_rng(7)
    x, P = rng.normal(size=5), _random_spd(rng, 5)
    z, R = rng.normal(size=2), np.eye(2)
    y, S, nis = innovation(x, P, z, R, H_USBL)
    res = update(x, P, z, R, H_USBL)
    np.testing.assert_allclose(y, res.y)
    np.testing.assert_allclose(S, res.S)
    assert nis == pytest.approx(res.nis)


def test_wrapped_residual() -> None:
    res = wrap_residual((0,))
    y = res(np.array([math.radians(1)]), np.array([math.radians(359)]))
    assert y[0] == pytest.approx(math.radians(2))


def test_chi2() -> None:
    assert chi2_ppf(0.999, 2) == pytest.approx(-2 * math.log(0.001), rel=1e-9)
    assert chi2_ppf(0.95, 1) == pytest.approx(3.841458820694124, rel=1e-9)
    assert chi2_ppf(0.999, 3) == pytest.approx(16.26623619623813, rel=1e-9)
    assert chi2_ppf(0.975, 400) == pytest.approx(457.3054819660683, rel=1e-8)
    assert chi2_cdf(chi2_ppf(0.3, 5), 5) == pytest.approx(0.3, abs=1e-10)
