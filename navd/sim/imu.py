"""Xsens MTi-G-700 error model: what the device puts on the wire, as arrays.

Orientation output (the MTi's own filter): true NED roll/pitch/yaw plus
roll/pitch bias and white noise; heading error = constant bias + slow random walk
+ white noise + magnetic deviation ``a1 sin psi + b1 cos psi + a2 sin 2psi +
b2 cos 2psi`` (psi = true heading). Inertial outputs: gyro = true body rate +
Gauss-Markov bias (sigma = bias instability, Table 3) + white noise (noise
density x sqrt(rate)); accelerometer = specific force + Gauss-Markov bias +
white noise; magnetometer = the unit earth field (dip ``mag_inclination_deg``)
seen by a body whose heading is psi + bias + deviation (so eq. (1) on the raw
mag reproduces the orientation output's constant heading errors) + white noise.

Everything is then expressed as an MTi outputs it by default (protocols/xsens.md
section 5): quaternion S=FLU -> L=ENU, vectors in the sensor frame FLU, float32.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from navd.sim import frames
from navd.sim.link import arrival_times
from navd.sim.noise import F64, Streams, gauss_markov, random_walk
from navd.sim.params import ScenarioParams
from navd.sim.truth import Truth

F32 = NDArray[np.float32]
STF_WRAP = 864_000_000  # SampleTimeFine wraps after one day on the MTi 10/100 series
STATUS_OK = 0x00000003  # selftest passed, filter valid (xsens.md section 4)
_UG = 9.80665e-6  # one micro-g in m/s^2


@dataclass(frozen=True, slots=True)
class ImuData:
    """MTData2 content per epoch (wire values) and its host times."""

    t: F64  #: time of validity, host seconds
    t_rx: F64  #: host receive time of the frame's last byte
    packet_counter: NDArray[np.int64]  #: U2, wraps at 65536
    sample_time_fine: NDArray[np.int64]  #: 10 kHz ticks, wraps at 864e6
    quaternion: F32  #: (N, 4) q0..q3, sensor FLU -> ENU
    acc: F32  #: (N, 3) m/s^2, sensor frame FLU
    gyr: F32  #: (N, 3) rad/s, sensor frame FLU
    mag: F32  #: (N, 3) normalised units, sensor frame FLU
    status_word: NDArray[np.int64]


def heading_deviation(yaw: F64, coeffs: tuple[float, float, float, float]) -> F64:
    """Magnetic deviation (rad) at true heading ``yaw`` (rad); ``coeffs`` in degrees."""
    a1, b1, a2, b2 = np.radians(coeffs)
    return a1 * np.sin(yaw) + b1 * np.cos(yaw) + a2 * np.sin(2 * yaw) + b2 * np.cos(2 * yaw)


def heading_error(sc: ScenarioParams, t: F64, yaw: F64, rng: Streams) -> F64:
    """Total orientation-output heading error (rad) at times ``t``, true heading ``yaw``."""
    m = sc.imu
    rw = random_walk(rng("imu.heading_rw"), t, np.radians(m.heading_rw_deg_sqrt_h) / 60.0)
    white = rng("imu.heading_noise").standard_normal(len(t)) * np.radians(m.heading_noise_deg)
    return np.radians(m.heading_bias_deg) + rw + white + heading_deviation(yaw, m.deviation_deg)


def simulate_imu(sc: ScenarioParams, truth: Truth, rng: Streams) -> ImuData:
    """Wire values of every IMU epoch (one per truth row)."""
    m, env = sc.imu, sc.environment
    t = truth.t
    n = len(t)
    roll, pitch, yaw = (np.radians(a) for a in (truth.roll_deg, truth.pitch_deg, truth.yaw_deg))
    rp = rng("imu.attitude_noise").standard_normal((n, 2)) * np.radians(m.roll_pitch_noise_deg)
    roll_m = roll + np.radians(m.roll_bias_deg) + rp[:, 0]
    pitch_m = pitch + np.radians(m.pitch_bias_deg) + rp[:, 1]
    yaw_m = frames.wrap_pi(yaw + heading_error(sc, t, yaw, rng))
    quat = frames.xsens_quat_from_euler(roll_m, pitch_m, yaw_m)

    rate = m.rate_hz
    gyro_bias = gauss_markov(rng("imu.gyro_bias"), t, np.radians(m.gyro_bias_instability_deg_h)
                             / 3600.0, m.gyro_bias_tau_s, dims=3)
    gyro_white = rng("imu.gyro_noise").standard_normal((n, 3)) * np.radians(
        m.gyro_noise_deg_s_sqrt_hz) * np.sqrt(rate)
    gyro = truth.gyro_body_rad_s + gyro_bias + gyro_white

    c_nb = frames.dcm_from_euler(roll, pitch, yaw)
    g = np.array([0.0, 0.0, env.gravity_m_s2])
    f_body = frames.rotate_t(c_nb, truth.accel_ned_m_s2 - g)
    acc_bias = gauss_markov(rng("imu.accel_bias"), t, m.accel_bias_instability_ug * _UG,
                            m.accel_bias_tau_s, dims=3)
    acc_white = rng("imu.accel_noise").standard_normal((n, 3)) * (
        m.accel_noise_ug_sqrt_hz * _UG * np.sqrt(rate))
    acc = f_body + acc_bias + acc_white

    dip = np.radians(env.mag_inclination_deg)
    field = np.array([np.cos(dip), 0.0, np.sin(dip)])  # magnetic-north NED, |B| = 1
    yaw_mag = yaw + np.radians(m.heading_bias_deg) + heading_deviation(yaw, m.deviation_deg)
    c_mag = frames.dcm_from_euler(roll, pitch, yaw_mag)
    mag = frames.rotate_t(c_mag, np.broadcast_to(field, (n, 3)))
    mag = mag + rng("imu.mag_noise").standard_normal((n, 3)) * m.mag_noise

    flu = frames.D_FRD_FLU  # FRD -> FLU is its own inverse
    k = np.arange(n, dtype=np.int64)
    stf = np.round((t + m.clock_offset_s) * 1e4).astype(np.int64) % STF_WRAP
    t_rx = arrival_times(rng("imu.link"), t, m.link)
    return ImuData(
        t=t, t_rx=t_rx, packet_counter=k % 65536, sample_time_fine=stf,
        quaternion=quat.astype(np.float32), acc=(acc @ flu).astype(np.float32),
        gyr=(gyro @ flu).astype(np.float32), mag=(mag @ flu).astype(np.float32),
        status_word=np.full(n, STATUS_OK, dtype=np.int64))
