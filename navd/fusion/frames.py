"""Rotations and frame conversions (paper eq. 7-9, section 2.4).

Conventions used everywhere in ``navd.fusion``:

* navigation frame n = NED (north, east, down) around the configured origin;
* body frame b = FRD (x forward, y starboard, z down), as in section 2.4;
* Euler angles (roll φ, pitch θ, yaw ψ) are the ZYX sequence of eq. (7)-(8):
  ``C_b^n = Rz(ψ) · Ry(θ) · Rx(φ)``, yaw ψ positive clockwise from north seen
  from above, pitch positive nose-up, roll positive starboard-down.

The Xsens MTi reports the orientation of its sensor frame (x forward, y left,
z up: FLU) relative to ENU, and vectors (gyro, accelerometer, magnetometer) in
that FLU sensor frame. The helpers below turn those into the NED/FRD quantities
the filter consumes (``navd.sources`` calls them before building measurements).

Functions taking plain floats (``*_f``) are the hot-path versions: they return
nested tuples, not arrays, because numpy's per-call overhead dominates 3x3 work.
"""

from __future__ import annotations

import math

import numpy as np

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]

TWO_PI = 2.0 * math.pi


def wrap_pi(a: float) -> float:
    """Wrap an angle (rad) to [-π, π)."""
    return (a + math.pi) % TWO_PI - math.pi


def wrap_2pi(a: float) -> float:
    """Wrap an angle (rad) to [0, 2π)."""
    return a % TWO_PI


def rot_x(phi: float) -> np.ndarray:
    """``C_b^2`` of eq. (7): rotation by roll φ about x. Shape (3, 3)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(theta: float) -> np.ndarray:
    """``C_2^1`` of eq. (7): rotation by pitch θ about y. Shape (3, 3)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(psi: float) -> np.ndarray:
    """``C_1^n`` of eq. (7): rotation by yaw ψ about z. Shape (3, 3)."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def dcm_body_to_ned_f(roll: float, pitch: float, yaw: float) -> Mat3:
    """``C_b^n`` of eq. (8) written out, as nested tuples (hot path).

    Eq. (8) as printed lost its column separators; the entries are those of
    ``Rz(ψ) Ry(θ) Rx(φ)`` (eq. 7), row by row (the third row is
    ``-sθ, cθ sφ, cθ cφ``: the print's ``-sφ, cφ sθ`` is a typo of the same kind).
    """
    cf, sf = math.cos(roll), math.sin(roll)
    ct, st = math.cos(pitch), math.sin(pitch)
    cp, sp = math.cos(yaw), math.sin(yaw)
    return (
        (cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf),
        (sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf),
        (-st, ct * sf, ct * cf),
    )


def dcm_body_to_ned(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``C_b^n = C_1^n C_2^1 C_b^2`` of eq. (8); ``v_n = C_b^n v_b`` is eq. (9). Shape (3, 3)."""
    return np.array(dcm_body_to_ned_f(roll, pitch, yaw))


def euler_from_dcm(C: np.ndarray | Mat3) -> tuple[float, float, float]:
    """Inverse of eq. (8): (roll, pitch, yaw) in rad, yaw in [0, 2π).

    Args:
        C: ``C_b^n``, shape (3, 3).
    """
    c20 = max(-1.0, min(1.0, float(C[2][0])))
    roll = math.atan2(float(C[2][1]), float(C[2][2]))
    pitch = -math.asin(c20)
    yaw = wrap_2pi(math.atan2(float(C[1][0]), float(C[0][0])))
    return roll, pitch, yaw


# ENU <-> NED swaps x/y and flips z; FLU <-> FRD flips y and z. Both are their own inverse.
T_ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
T_FLU_FRD = np.diag([1.0, -1.0, -1.0])


def vec_enu_to_ned(v: Vec3) -> Vec3:
    """A vector in ENU expressed in NED: (e, n, u) -> (n, e, -u)."""
    return (float(v[1]), float(v[0]), -float(v[2]))


def vec_ned_to_enu(v: Vec3) -> Vec3:
    """A vector in NED expressed in ENU: (n, e, d) -> (e, n, -d)."""
    return (float(v[1]), float(v[0]), -float(v[2]))


def vec_flu_to_frd(v: Vec3) -> Vec3:
    """A body vector from the Xsens sensor frame (FLU) to FRD: (x, y, z) -> (x, -y, -z)."""
    return (float(v[0]), -float(v[1]), -float(v[2]))


vec_frd_to_flu = vec_flu_to_frd
"""FRD -> FLU is the same flip."""


def quat_to_dcm(q: tuple[float, float, float, float]) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z), Hamilton convention.

    Returns the matrix ``R`` with ``v_ref = R v_sensor``. Shape (3, 3).
    """
    w, x, y, z = (float(c) for c in q)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def dcm_enu_flu_to_ned_frd(R_enu_flu: np.ndarray) -> np.ndarray:
    """``C_b^n`` (FRD to NED) from the Xsens orientation matrix (FLU to ENU).

    ``v_ned = T_ENU_NED v_enu``, ``v_enu = R v_flu``, ``v_flu = T_FLU_FRD v_frd``,
    hence ``C_b^n = T_ENU_NED · R · T_FLU_FRD``. Shape (3, 3).
    """
    return T_ENU_NED @ np.asarray(R_enu_flu, dtype=float) @ T_FLU_FRD


def quat_enu_flu_to_euler_ned_frd(q: tuple[float, float, float, float],
                                  ) -> tuple[float, float, float]:
    """Xsens orientation quaternion (w, x, y, z; FLU sensor relative to ENU) -> NED Euler.

    Returns:
        (roll, pitch, yaw) in rad of the FRD body relative to NED, eq. (8)
        convention, yaw clockwise from north in [0, 2π).
    """
    return euler_from_dcm(dcm_enu_flu_to_ned_frd(quat_to_dcm(q)))


def euler_enu_to_ned(roll_enu: float, pitch_enu: float, yaw_enu: float,
                     ) -> tuple[float, float, float]:
    """Xsens Euler angles (ZYX of FLU relative to ENU, yaw counter-clockwise from east) -> NED.

    With ``C_b^n = T Rz(ψe) Ry(θe) Rx(φe) D`` (see ``dcm_enu_flu_to_ned_frd``),
    ``T = Rz(π/2) Rx(π)`` and ``D = Rx(π)``, conjugating by Rx(π) flips the sign
    of the y and z rotations, so this reduces exactly to ``φ = φe``, ``θ = -θe``
    (an FLU pitch is positive nose-down) and ``ψ = π/2 - ψe``.

    Returns:
        (roll, pitch, yaw) in rad, yaw in [0, 2π).
    """
    return roll_enu, -pitch_enu, wrap_2pi(0.5 * math.pi - yaw_enu)
