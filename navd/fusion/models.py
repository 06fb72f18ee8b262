"""Measurement corrections and the motion model (paper eq. 12, 13, 15, 18).

Propagation works on *motion segments*: between two filter events the body
velocity state is constant (eq. 11-12 give it no dynamics), so the position
change over many IMU epochs is ``A · [u v w]`` with ``A = Σ C_b^n[0:2, :] Δt_i``,
the horizontal rows of eq. (8) integrated over the attitude samples. Because
the position rows of ``F`` only ever multiply velocity states, ``F_i F_j = 0``
and the product of the per-epoch transition matrices of eq. (18) is exactly
``I + [[0, A], [0, 0]]``. The filter therefore takes one step per measurement
update instead of one per IMU sample, with the same result.
"""

from __future__ import annotations

import math

import numpy as np

from navd.fusion.frames import Mat3, Vec3, dcm_body_to_ned_f

Seg = list[float]
"""A motion segment ``[A00, A01, A02, A10, A11, A12, dt, turn]``: ``A`` the
integrated horizontal rows of C_b^n (s), ``dt`` its duration (s), ``turn`` the
absolute heading change inside it (rad)."""


def new_segment() -> Seg:
    """An empty motion segment."""
    return [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]


def accumulate(seg: Seg, C: Mat3, dt: float) -> None:
    """Add ``C_b^n[0:2, :] · dt`` (eq. 18's position rows) to a segment in place."""
    r0, r1 = C[0], C[1]
    seg[0] += r0[0] * dt
    seg[1] += r0[1] * dt
    seg[2] += r0[2] * dt
    seg[3] += r1[0] * dt
    seg[4] += r1[1] * dt
    seg[5] += r1[2] * dt
    seg[6] += dt


def dvl_correct(v_raw: Vec3, omega: Vec3, lever_arm: Vec3, dk: float) -> Vec3:
    """Eq. (13): ``Ṽ_DVL = δk V_raw - ω × l_DVL``, the velocity at the IMU (body, m/s).

    Args:
        v_raw: DVL velocity, body FRD (m/s), shape (3,).
        omega: body rate from the IMU (rad/s), shape (3,).
        lever_arm: ``l_DVL`` (m), shape (3,).
        dk: scale factor δk.
    """
    wx, wy, wz = omega
    lx, ly, lz = lever_arm
    return (dk * v_raw[0] - (wy * lz - wz * ly),
            dk * v_raw[1] - (wz * lx - wx * lz),
            dk * v_raw[2] - (wx * ly - wy * lx))


def usbl_correct(p_raw: Vec3, C: Mat3, lever_arm: Vec3) -> Vec3:
    """Eq. (15): ``P̃_USBL = P_raw - C_b^n l_USBL``, the fix moved to the IMU (NED, m).

    Args:
        p_raw: USBL head position, NED (m), shape (3,).
        C: ``C_b^n`` at the fix's time, eq. (8), shape (3, 3).
        lever_arm: ``l_USBL`` (m), shape (3,).
    """
    lx, ly, lz = lever_arm
    return tuple(p_raw[i] - (C[i][0] * lx + C[i][1] * ly + C[i][2] * lz)  # type: ignore[return-value]
                 for i in range(3))


def usbl_noise(fix: Vec3, station: Vec3, std: float, range_m: float | None,
               range_std: float, range_scale_std: float) -> np.ndarray:
    """Horizontal noise of a USBL fix made by (or of) a USBL at ``station``: R (m²), (2, 2).

    Not in the paper (its R is a circle, eq. 22); a navd addition. A USBL measures
    the slant range ``r`` (Table 3: ±0.1 m) and two angles (~±1°), so the fix's
    error is ``std`` (the angles times the range, what the device reports) across
    the line of sight but far smaller along it, the horizontal direction
    ``u = (fix - station) / h``, ``h`` the horizontal distance:

    ``σ_along² = range_std² + (range_scale_std r)² + (std dz / r)² + (std² / h)²``

    the range noise, a sound-speed scale error, the elevation error times the
    vertical offset ``dz`` (``δh = cos(el) δr - dz δel``), and the fix's own bearing
    error ``std / h`` (rad), which turns ``std / h`` of the across error into the
    along direction and also shortens the fix by the chord of an angular error
    (``h σ_angle²``, the same size). ``σ_along`` never exceeds ``std``, so close
    to (or below) the station the ellipse becomes the circle of ``std``.
    ``R = σ_along² u uᵀ + std² (I - u uᵀ)``.

    Args:
        fix: the fix (USBL head), local NED (m); its down may be NaN (unknown).
        station: the other end of the acoustic path (relay station or reverse beacon).
        std: the fix's horizontal 1-sigma (m), > 0.
        range_m: measured slant range (m), or None to use the fix-station distance.
        range_std: range 1-sigma (m).
        range_scale_std: relative range 1-sigma (-).
    """
    dn, de = fix[0] - station[0], fix[1] - station[1]
    h = math.hypot(dn, de)
    var = std * std
    if not h > 0.0:
        return np.diag([var, var])
    dz = fix[2] - station[2]
    if not math.isfinite(dz):
        dz = 0.0
    r = math.hypot(h, dz)
    if range_m is not None and math.isfinite(range_m) and range_m > r:
        dz = math.sqrt(range_m * range_m - h * h)  # the range knows the depth offset too
        r = range_m
    sr = range_scale_std * r
    se = std * dz / r
    sb = var / h
    va = min(var, range_std * range_std + sr * sr + se * se + sb * sb)
    un, ue = dn / h, de / h
    d = va - var
    return np.array([[var + d * un * un, d * un * ue], [d * un * ue, var + d * ue * ue]])


def F_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """System matrix F of eq. (12) for X = [x y u v w] (eq. 10). Shape (5, 5)."""
    C = dcm_body_to_ned_f(roll, pitch, yaw)
    F = np.zeros((5, 5))
    F[0, 2:5] = C[0]
    F[1, 2:5] = C[1]
    return F


def Phi_matrix(roll: float, pitch: float, yaw: float, dt: float) -> np.ndarray:
    """Transition matrix Φ = I + F Δt of eq. (18). Shape (5, 5)."""
    return np.eye(5) + F_matrix(roll, pitch, yaw) * dt


def Phi_segment(seg: Seg) -> np.ndarray:
    """Eq. (18) composed over a motion segment: ``I + [[0, A], [0, 0]]``. Shape (5, 5)."""
    Phi = np.eye(5)
    Phi[0, 2:5] = seg[0:3]
    Phi[1, 2:5] = seg[3:6]
    return Phi


def process_noise(seg: Seg, q_pos: float, q_vel: float, n: int = 5) -> np.ndarray:
    """Discrete Q over a segment for [x y u v w ...] (first five states). Shape (n, n).

    White position noise ``q_pos`` and a body-velocity random walk ``q_vel``
    integrated exactly along the segment, with ``A ≈ C T`` and ``C_h C_h^T = I``:
    ``Q_pp = (q_pos T + q_vel T³/3) I``, ``Q_pv = q_vel A T/2``, ``Q_vv = q_vel T I``.
    """
    T = seg[6]
    qp = q_pos * T + q_vel * T * T * T / 3.0
    qv = q_vel * T
    h = 0.5 * qv
    a0, a1, a2, b0, b1, b2 = (h * s for s in seg[0:6])
    Q = np.zeros((n, n))
    Q[0:5, 0:5] = ((qp, 0.0, a0, a1, a2), (0.0, qp, b0, b1, b2), (a0, b0, qv, 0.0, 0.0),
                   (a1, b1, 0.0, qv, 0.0), (a2, b2, 0.0, 0.0, qv))
    return Q
