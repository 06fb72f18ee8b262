"""Vectorised rotations and the frame changes the simulator needs.

Conventions (paper section 2.4 and eq. (7)-(8)): the navigation frame is NED, the
body frame FRD (x forward, y starboard, z down) centred on the IMU, and
``C_nb = Rz(yaw) Ry(pitch) Rx(roll)`` maps body vectors into NED. Every function
takes arrays of shape ``(N,)`` (angles, rad) or ``(N, 3)`` / ``(N, 3, 3)`` /
``(N, 4)`` and works on all rows at once.

The Xsens device frames (protocols/xsens.md section 5): its local frame L is ENU
and its sensor frame S is x forward, y left, z up (FLU) when mounted as
recommended, so ``R_LS = P_ENU_NED C_nb D`` with ``P`` swapping north/east and
negating down and ``D = diag(1, -1, -1)`` taking FLU to FRD.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]

#: ENU <- NED: (n, e, d) -> (e, n, -d).
P_ENU_NED: F64 = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FRD <- FLU (and FLU <- FRD): (x, y, z) -> (x, -y, -z).
D_FRD_FLU: F64 = np.diag([1.0, -1.0, -1.0])


def dcm_from_euler(roll: F64, pitch: F64, yaw: F64) -> F64:
    """``C_nb`` (body FRD -> NED) of eq. (8), shape (N, 3, 3)."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    c = np.empty((np.size(roll), 3, 3))
    c[:, 0, 0] = cy * cp
    c[:, 0, 1] = cy * sp * sr - sy * cr
    c[:, 0, 2] = cy * sp * cr + sy * sr
    c[:, 1, 0] = sy * cp
    c[:, 1, 1] = sy * sp * sr + cy * cr
    c[:, 1, 2] = sy * sp * cr - cy * sr
    c[:, 2, 0] = -sp
    c[:, 2, 1] = cp * sr
    c[:, 2, 2] = cp * cr
    return c


def euler_from_dcm(c: F64) -> tuple[F64, F64, F64]:
    """(roll, pitch, yaw) in rad from ``C_nb``; yaw in (-pi, pi]."""
    roll = np.arctan2(c[:, 2, 1], c[:, 2, 2])
    pitch = -np.arcsin(np.clip(c[:, 2, 0], -1.0, 1.0))
    yaw = np.arctan2(c[:, 1, 0], c[:, 0, 0])
    return roll, pitch, yaw


def quat_from_dcm(r: F64) -> F64:
    """Unit quaternions (w, x, y, z), w >= 0, of rotation matrices ``r`` (N, 3, 3)."""
    w = 0.5 * np.sqrt(np.maximum(0.0, 1.0 + r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]))
    x = 0.5 * np.sqrt(np.maximum(0.0, 1.0 + r[:, 0, 0] - r[:, 1, 1] - r[:, 2, 2]))
    y = 0.5 * np.sqrt(np.maximum(0.0, 1.0 - r[:, 0, 0] + r[:, 1, 1] - r[:, 2, 2]))
    z = 0.5 * np.sqrt(np.maximum(0.0, 1.0 - r[:, 0, 0] - r[:, 1, 1] + r[:, 2, 2]))
    x = np.copysign(x, r[:, 2, 1] - r[:, 1, 2])
    y = np.copysign(y, r[:, 0, 2] - r[:, 2, 0])
    z = np.copysign(z, r[:, 1, 0] - r[:, 0, 1])
    q = np.stack([w, x, y, z], axis=1)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def dcm_from_quat(q: F64) -> F64:
    """Rotation matrices of quaternions (w, x, y, z), normalised first."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    r = np.empty((q.shape[0], 3, 3))
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - w * z)
    r[:, 0, 2] = 2 * (x * z + w * y)
    r[:, 1, 0] = 2 * (x * y + w * z)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - w * x)
    r[:, 2, 0] = 2 * (x * z - w * y)
    r[:, 2, 1] = 2 * (y * z + w * x)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def xsens_quat_from_euler(roll: F64, pitch: F64, yaw: F64) -> F64:
    """The quaternion an MTi outputs (S=FLU -> L=ENU) for a NED/FRD attitude."""
    r_ls = P_ENU_NED @ dcm_from_euler(roll, pitch, yaw) @ D_FRD_FLU
    return quat_from_dcm(r_ls)


def euler_from_xsens_quat(q: F64) -> tuple[F64, F64, F64]:
    """NED/FRD (roll, pitch, yaw) in rad from an MTi quaternion (S=FLU -> L=ENU)."""
    c_nb = P_ENU_NED.T @ dcm_from_quat(q) @ D_FRD_FLU
    return euler_from_dcm(c_nb)


def rotate(c: F64, v: F64) -> F64:
    """``c[i] @ v[i]`` for each row: (N, 3, 3) x (N, 3) -> (N, 3)."""
    return np.einsum("nij,nj->ni", c, v)


def rotate_t(c: F64, v: F64) -> F64:
    """``c[i].T @ v[i]`` for each row (NED -> body with ``C_nb``)."""
    return np.einsum("nji,nj->ni", c, v)


def wrap_pi(a: F64) -> F64:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi
