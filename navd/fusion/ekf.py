"""The Kalman filter equations, as pure functions (paper eq. 19-23).

``predict`` is the time update of eq. (19); ``update`` its measurement update,
in the Joseph form ``P = (I-KH) P (I-KH)^T + K R K^T`` rather than eq. (19)'s
``(I-KH) P``: the same for the optimal gain, but it stays symmetric and
positive semi-definite under rounding and for any gain. The innovation ``y``,
its covariance ``S`` and the normalised innovation squared ``NIS = y^T S^-1 y``
are returned for gating. Sequential updates (eq. 20-23) are just successive
``update`` calls with the blocks of ``H``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Residual = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True, slots=True)
class UpdateResult:
    """Outcome of one measurement update.

    Attributes:
        x: posterior state, shape (n,).
        P: posterior covariance, shape (n, n).
        y: innovation ``z - H x`` (through ``residual``), shape (m,).
        S: innovation covariance ``H P H^T + R``, shape (m, m).
        K: Kalman gain, shape (n, m).
        nis: ``y^T S^-1 y`` (χ²-distributed with m dof when consistent).
    """

    x: np.ndarray
    P: np.ndarray
    y: np.ndarray
    S: np.ndarray
    K: np.ndarray
    nis: float


def predict(x: np.ndarray, P: np.ndarray, Phi: np.ndarray,
            Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Time update, eq. (19): ``x = Φ x``, ``P = Φ P Φ^T + Q``.

    Args:
        x: state, shape (n,).
        P: covariance, shape (n, n).
        Phi: transition matrix Φ (eq. 18), shape (n, n).
        Q: process noise, shape (n, n).
    """
    return Phi @ x, Phi @ P @ Phi.T + Q


def innovation(x: np.ndarray, P: np.ndarray, z: np.ndarray, R: np.ndarray, H: np.ndarray,
               residual: Residual | None = None,
               hx: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """Innovation ``y``, its covariance ``S`` and the NIS, without updating.

    ``hx`` is the predicted measurement ``h(x)`` of an EKF (defaults to ``H x``).
    """
    pred = H @ x if hx is None else hx
    y = residual(z, pred) if residual is not None else z - pred
    S = H @ P @ H.T + R
    return y, S, float(y @ np.linalg.solve(S, y))


def inv_small(S: np.ndarray) -> np.ndarray:
    """Inverse of a symmetric positive-definite S; closed form for 1x1-3x3 (cheaper
    than LAPACK's call overhead on the hot path), ``numpy.linalg.inv`` otherwise."""
    m = S.shape[0]
    if m == 2:
        a, b, c, d = S.ravel().tolist()
        det = a * d - b * c
        return np.array([[d / det, -b / det], [-c / det, a / det]])
    if m == 3:
        a, b, c, d, e, f, g, h, i = S.ravel().tolist()
        A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
        det = a * A + b * B + c * C
        return np.array([[A, c * h - b * i, b * f - c * e],
                         [B, a * i - c * g, c * d - a * f],
                         [C, b * g - a * h, a * e - b * d]]) / det
    if m == 1:
        return 1.0 / S
    return np.linalg.inv(S)


_EYE: dict[int, np.ndarray] = {}


def update(x: np.ndarray, P: np.ndarray, z: np.ndarray, R: np.ndarray, H: np.ndarray,
           residual: Residual | None = None, hx: np.ndarray | None = None,
           consider: slice | None = None) -> UpdateResult:
    """Measurement update, eq. (19) / (22) / (23), Joseph form.

    ``K = P H^T (H P H^T + R)^-1``, ``x = x + K y``,
    ``P = (I - K H) P (I - K H)^T + K R K^T``.

    ``consider`` (navd's addition, not in the paper): states whose rows of K are
    zeroed (Schmidt-Kalman "consider" states): their uncertainty enters S and the
    cross-covariances, but this measurement does not move them. The Joseph form
    keeps P exact for that sub-optimal gain.

    Args:
        x: prior state, shape (n,).
        P: prior covariance, shape (n, n).
        z: measurement, shape (m,).
        R: measurement noise, shape (m, m).
        H: measurement matrix (the Jacobian of ``h`` for an EKF), shape (m, n).
        residual: ``residual(z, hx) -> y``; replace it for angles (wrap to ±π).
        hx: predicted measurement ``h(x)``, shape (m,); defaults to ``H x``.
        consider: states this update must not move (see above).
    """
    pred = H @ x if hx is None else hx
    y = residual(z, pred) if residual is not None else z - pred
    PHt = P @ H.T
    S = H @ PHt + R
    Sinv = inv_small(S)
    K = PHt @ Sinv
    if consider is not None:
        K[consider] = 0.0
    n = x.shape[0]
    eye = _EYE.get(n)
    if eye is None:
        eye = _EYE[n] = np.eye(n)
    IKH = eye - K @ H
    P_new = IKH @ P @ IKH.T + K @ R @ K.T
    P_new += P_new.T
    P_new *= 0.5
    return UpdateResult(x + K @ y, P_new, y, S, K, float(y @ Sinv @ y))


def wrap_residual(angle_rows: tuple[int, ...]) -> Residual:
    """A ``residual`` that wraps the given rows of ``z - hx`` to [-π, π)."""
    def residual(z: np.ndarray, hx: np.ndarray) -> np.ndarray:
        y = np.asarray(z, dtype=float) - hx
        for i in angle_rows:
            y[i] = (y[i] + math.pi) % (2.0 * math.pi) - math.pi
        return y
    return residual


# ----------------------------------------------------------------- χ² for gating and NEES

def chi2_cdf(x: float, dof: int) -> float:
    """CDF of the χ² distribution: the regularised lower gamma P(dof/2, x/2)."""
    if x <= 0.0:
        return 0.0
    a, h = 0.5 * dof, 0.5 * x
    if h > a + 1.0:  # continued fraction for Q(a, h) (Lentz), converges fast here
        b, c, d = h + 1.0 - a, 1.0 / 1e-300, 1.0 / (h + 1.0 - a)
        f = d
        for i in range(1, 500):
            an = -i * (i - a)
            b += 2.0
            d = an * d + b
            d = 1.0 / (d if abs(d) > 1e-300 else 1e-300)
            c = b + an / c
            c = c if abs(c) > 1e-300 else 1e-300
            f *= d * c
            if abs(d * c - 1.0) < 1e-15:
                break
        return 1.0 - math.exp(-h + a * math.log(h) - math.lgamma(a)) * f
    term = total = 1.0 / a
    n = a
    while term > total * 1e-16:
        n += 1.0
        term *= h / n
        total += term
    return total * math.exp(-h + a * math.log(h) - math.lgamma(a))


def chi2_ppf(p: float, dof: int) -> float:
    """Quantile of the χ² distribution (bisection on ``chi2_cdf``)."""
    if not 0.0 < p < 1.0:
        raise ValueError("p must be in (0, 1)")
    lo, hi = 0.0, max(10.0, 4.0 * dof)
    while chi2_cdf(hi, dof) < p:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if chi2_cdf(mid, dof) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12 * hi:
            break
    return 0.5 * (lo + hi)
