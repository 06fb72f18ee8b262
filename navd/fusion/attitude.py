"""Attitude: the IMU's own orientation, else the complementary filter of eq. (1)-(2).

Accelerometer convention: ``accel_body_m_s2`` is what an accelerometer measures,
the specific force ``f_b`` (FRD), so a level vehicle at rest reads (0, 0, -g).
Eq. (1) is written for the gravity direction ``g_b = -f_b`` (``θ = asin(-a_x/g)``
with ``a_x = -g sin θ``), so it is applied to ``a = -f_b`` here.
"""

from __future__ import annotations

import math

from navd.fusion.frames import TWO_PI, Vec3, wrap_2pi, wrap_pi


def accel_mag_attitude(accel_body_m_s2: Vec3, mag_body: Vec3, g: float = 9.80665,
                       declination_rad: float = 0.0) -> tuple[float, float, float]:
    """The "prior measurement" angles (φ_m, θ_m, ψ_m) of eq. (1), in rad.

    ``θ_m = asin(-a_x/g)``, ``φ_m = atan2(a_y, a_z)`` (eq. 1, with ``a = -f_b``
    and the quadrant-safe ``atan2``). For the heading, eq. (1) as printed reads
    ``ψ_m = arctan((m_y cφ - m_z sφ) / (m_x cθ + m_y cφ sθ + m_z cφ sθ))``: the
    denominator's middle term is a typo. Levelling the body field with
    ``Ry(θ) Rx(φ)`` gives the horizontal components

        X_h = m_x cθ + m_y sφ sθ + m_z cφ sθ,   Y_h = m_y cφ - m_z sφ,

    i.e. the m_y term carries ``sφ sθ``, not ``cφ sθ``. With yaw clockwise from
    north (NED) a vehicle heading east sees the field on its port side (m_y < 0),
    so ``ψ_m = atan2(-Y_h, X_h)``; the print's missing minus sign is a left-handed
    (ENU-style) heading. Declination turns magnetic into true heading.

    Args:
        accel_body_m_s2: specific force, body FRD (m/s²), shape (3,).
        mag_body: magnetic field, body FRD (any unit), shape (3,).
        g: gravity (m/s²).
        declination_rad: magnetic declination, east positive (rad).

    Returns:
        (roll, pitch, yaw) in rad, yaw in [0, 2π).
    """
    ax, ay, az = -accel_body_m_s2[0], -accel_body_m_s2[1], -accel_body_m_s2[2]
    pitch = math.asin(max(-1.0, min(1.0, -ax / g)))
    roll = math.atan2(ay, az)
    mx, my, mz = mag_body
    cf, sf = math.cos(roll), math.sin(roll)
    ct, st = math.cos(pitch), math.sin(pitch)
    xh = mx * ct + my * sf * st + mz * cf * st
    yh = my * cf - mz * sf
    yaw = wrap_2pi(math.atan2(-yh, xh) + declination_rad)
    return roll, pitch, yaw


def complementary_step(prev: tuple[float, float, float], gyro_body_rad_s: Vec3,
                       measured: tuple[float, float, float], Ts: float,
                       tau: float) -> tuple[float, float, float]:
    """One step of the complementary filter, eq. (2).

    ``x̂(k) = τ/(τ+Ts) · (x̂(k-1) + Ts ω(k)) + Ts/(τ+Ts) · x_m(k)`` for roll, pitch
    and yaw, using body rates (p, q, r) as Euler rates as eq. (2) does (exact at
    zero roll and pitch). Yaw is blended wrap-safe: the measured yaw is moved
    to within π of the gyro prediction first, so 359° and 1° average to 0°, not
    180°; the result is wrapped to [0, 2π).

    Args:
        prev: previous estimate (roll, pitch, yaw), rad.
        gyro_body_rad_s: (p, q, r), rad/s, shape (3,).
        measured: (φ_m, θ_m, ψ_m) from eq. (1), rad.
        Ts: sample interval (s).
        tau: time constant τ (s); 0 means "trust the measurement only".
    """
    a = tau / (tau + Ts) if tau + Ts > 0.0 else 0.0
    b = 1.0 - a
    roll = a * (prev[0] + Ts * gyro_body_rad_s[0]) + b * measured[0]
    pitch = a * (prev[1] + Ts * gyro_body_rad_s[1]) + b * measured[1]
    yaw_pred = prev[2] + Ts * gyro_body_rad_s[2]
    yaw_meas = yaw_pred + wrap_pi(measured[2] - yaw_pred)
    yaw = (a * yaw_pred + b * yaw_meas) % TWO_PI
    return roll, pitch, yaw


class AttitudeFilter:
    """Current attitude from IMU samples: device orientation if given, else eq. (1)-(2).

    Args:
        tau_s: τ of eq. (2) (s).
        gravity_m_s2: g of eq. (1).
        declination_rad: magnetic declination (rad).
    """

    __slots__ = ("decl", "g", "gyro", "pitch", "roll", "t", "tau", "valid", "yaw")

    def __init__(self, tau_s: float, gravity_m_s2: float, declination_rad: float = 0.0) -> None:
        self.tau = tau_s
        self.g = gravity_m_s2
        self.decl = declination_rad
        self.roll = self.pitch = self.yaw = 0.0
        self.gyro: Vec3 = (0.0, 0.0, 0.0)
        self.t = -math.inf
        self.valid = False

    def update(self, t: float, gyro: Vec3, accel: Vec3 | None, mag: Vec3 | None,
               roll: float | None, pitch: float | None, yaw: float | None) -> bool:
        """Take one IMU epoch; returns whether the attitude is (still) valid."""
        self.gyro = gyro
        if roll is not None and pitch is not None and yaw is not None:
            self.roll, self.pitch, self.yaw = roll, pitch, yaw % TWO_PI
            self.valid = True
        elif accel is not None and mag is not None:
            meas = accel_mag_attitude(accel, mag, self.g, self.decl)
            if not self.valid:
                self.roll, self.pitch, self.yaw = meas
                self.valid = True
            else:
                dt = max(0.0, t - self.t)
                self.roll, self.pitch, self.yaw = complementary_step(
                    (self.roll, self.pitch, self.yaw), gyro, meas, dt, self.tau)
        elif self.valid:
            # Gyro only: integrate eq. (2) with no measurement (τ → ∞).
            dt = max(0.0, t - self.t)
            self.roll += dt * gyro[0]
            self.pitch += dt * gyro[1]
            self.yaw = (self.yaw + dt * gyro[2]) % TWO_PI
        self.t = t
        return self.valid
