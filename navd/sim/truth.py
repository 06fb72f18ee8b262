"""True vehicle kinematics at the IMU rate: path, speed, depth, attitude, rates.

The horizontal path is the waypoint polyline with every corner replaced by a
circular arc of radius ``speed / max_turn_rate`` (clipped to fit the legs). The
course along arclength is then smoothed over ``turn_smoothing_s`` of travel, so
the yaw rate ramps in and out (no step in turn rate), and positions are the
integral of that course, so position, velocity and attitude agree exactly.
Speed along the path is acceleration limited (start from rest after
``hold_start_s``, stop at the end). Heading is course plus a slow sideslip; roll
and pitch are small waves plus turn heel and the flight-path angle of the depth
profile. Body rates come from the Euler-angle rates, specific force from the
NED acceleration minus gravity.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from navd.sim import frames
from navd.sim.noise import F64, Streams, gauss_markov, moving_average, smooth_knots
from navd.sim.params import ScenarioParams, Trajectory

TRUTH_COLUMNS = ("t", "north_m", "east_m", "down_m", "lat_deg", "lon_deg", "vn_m_s", "ve_m_s",
                 "vd_m_s", "u_m_s", "v_m_s", "w_m_s", "roll_deg", "pitch_deg", "yaw_deg")
_DS = 0.1  # arclength grid step (m)


@dataclass(frozen=True, slots=True)
class Truth:
    """Truth arrays, one row per IMU epoch (shape ``(N,)``); angles in degrees.

    The first 15 fields are the ``truth.csv`` columns. ``gyro_body_rad_s`` and
    ``accel_ned_m_s2`` (shape ``(N, 3)``) are extra, for the sensor models.
    """

    t: F64
    north_m: F64
    east_m: F64
    down_m: F64
    lat_deg: F64
    lon_deg: F64
    vn_m_s: F64
    ve_m_s: F64
    vd_m_s: F64
    u_m_s: F64
    v_m_s: F64
    w_m_s: F64
    roll_deg: F64
    pitch_deg: F64
    yaw_deg: F64
    gyro_body_rad_s: F64
    accel_ned_m_s2: F64

    def columns(self) -> dict[str, F64]:
        """The ``truth.csv`` columns in order."""
        return {f.name: getattr(self, f.name) for f in fields(self)[: len(TRUTH_COLUMNS)]}

    @property
    def path_length_m(self) -> float:
        """Horizontal distance travelled."""
        return float(np.sum(np.hypot(np.diff(self.north_m), np.diff(self.east_m))))

    def at(self, t: F64) -> dict[str, F64]:
        """Linear interpolation of the position/velocity/attitude columns at times ``t``."""
        out = {}
        for name in TRUTH_COLUMNS[1:]:
            col = getattr(self, name)
            if name == "yaw_deg":
                un = np.unwrap(np.radians(col))
                out[name] = np.degrees(np.interp(t, self.t, un)) % 360.0
            else:
                out[name] = np.interp(t, self.t, col)
        return out


def waypoints(tr: Trajectory, speed: float) -> tuple[F64, F64]:
    """Waypoints ``(M, 2)`` (north, east) and leg speeds ``(M-1,)`` for a trajectory."""
    h = np.radians(tr.heading_deg)
    fwd, stb = np.array([np.cos(h), np.sin(h)]), np.array([-np.sin(h), np.cos(h)])
    start = np.array([tr.start_north_m, tr.start_east_m])
    if tr.pattern == "waypoints":
        pts = np.array([w[:2] for w in tr.waypoints], dtype=float)
        sp = np.array([w[2] if len(w) == 3 else speed for w in tr.waypoints[:-1]], dtype=float)
        return pts, sp
    if tr.pattern == "rectangle":
        corners = [np.zeros(2), tr.length_m * fwd, tr.length_m * fwd + tr.width_m * stb,
                   tr.width_m * stb]
        rel = [*corners * tr.laps, np.zeros(2)]
    else:  # lawnmower
        rel, pos = [np.zeros(2)], np.zeros(2)
        for leg in range(tr.legs):
            pos = pos + (tr.length_m if leg % 2 == 0 else -tr.length_m) * fwd
            rel.append(pos)
            if leg < tr.legs - 1:
                pos = pos + tr.spacing_m * stb
                rel.append(pos)
    pts = start + np.array(rel)
    return pts, np.full(len(pts) - 1, speed)


def _course_profile(pts: F64, radius: float) -> tuple[F64, F64, float]:
    """Course breakpoints (arclength, unwrapped course) of the filleted path; its length."""
    d = np.diff(pts, axis=0)
    keep = np.hypot(d[:, 0], d[:, 1]) > 1e-6
    d = d[keep]
    leg = np.hypot(d[:, 0], d[:, 1])
    chi = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    turn = np.diff(chi)  # signed turn at each interior waypoint
    half = np.minimum(np.abs(turn), np.radians(179.0)) / 2
    tan_len = np.minimum(radius * np.tan(half), 0.5 * np.minimum(leg[:-1], leg[1:]))
    r_eff = np.where(half > 1e-9, tan_len / np.maximum(np.tan(half), 1e-12), 0.0)
    s_bp, c_bp, s = [0.0], [chi[0]], 0.0
    for i in range(len(leg)):
        straight = leg[i] - (tan_len[i - 1] if i > 0 else 0.0) - (tan_len[i] if i < len(turn)
                                                                   else 0.0)
        s += max(straight, 0.0)
        s_bp.append(s)
        c_bp.append(chi[i])
        if i < len(turn):
            s += r_eff[i] * abs(turn[i])
            s_bp.append(s)
            c_bp.append(chi[i + 1])
    return np.array(s_bp), np.array(c_bp), s


def _speed_profile(s: F64, s_legs: F64, leg_speed: F64, accel: float) -> F64:
    """Acceleration-limited speed along arclength, 0 at both ends."""
    idx = np.clip(np.searchsorted(s_legs, s, side="right") - 1, 0, len(leg_speed) - 1)
    v2 = leg_speed[idx] ** 2
    v2[0] = v2[-1] = 0.0
    fwd = np.minimum.accumulate(v2 - 2 * accel * s) + 2 * accel * s
    rs = s[-1] - s[::-1]
    bwd = (np.minimum.accumulate(v2[::-1] - 2 * accel * rs) + 2 * accel * rs)[::-1]
    return np.sqrt(np.maximum(np.minimum(v2, np.minimum(fwd, bwd)), 0.0))


def _depth_profile(sc: ScenarioParams, t: F64) -> F64:
    prof = np.array(sc.depth.profile, dtype=float)
    order = np.argsort(prof[:, 0], kind="stable")
    target = np.interp(t, prof[order, 0], prof[order, 1])
    dt = t[1] - t[0] if len(t) > 1 else 1.0
    # Rate limit by following the target with a bounded step (sequential but trivial at 1 Hz).
    coarse_t = np.arange(t[0], t[-1] + 1.0, 1.0)
    tgt = np.interp(coarse_t, t, target)
    d = np.empty_like(tgt)
    d[0] = tgt[0]
    step = sc.depth.max_rate_m_s
    for k in range(1, len(tgt)):
        d[k] = d[k - 1] + np.clip(tgt[k] - d[k - 1], -step, step)
    fine = np.interp(t, coarse_t, d)
    return moving_average(fine, round(sc.depth.smoothing_s / dt))


def make_truth(sc: ScenarioParams, rng: Streams) -> Truth:
    """Simulate the true vehicle motion for a scenario (vectorised, IMU rate)."""
    import pymap3d  # local import: only truth needs geodesy

    m = sc.motion
    pts, leg_speed = waypoints(sc.trajectory, m.speed_m_s)
    radius = m.speed_m_s / np.radians(m.max_turn_rate_deg_s)
    s_bp, c_bp, length = _course_profile(pts, radius)
    s = np.arange(0.0, length + _DS, _DS)
    s[-1] = length
    leg_len = np.hypot(*np.diff(pts, axis=0).T)
    s_legs = np.concatenate([[0.0], np.cumsum(leg_len)[:-1]]) * (length / max(leg_len.sum(), 1e-9))
    v_s = _speed_profile(s, s_legs, leg_speed, m.accel_m_s2)
    v_s = np.maximum(v_s + smooth_knots(rng("truth.surge"), s, m.surge_noise_m_s, 20.0)
                     * (v_s > 0.3 * m.speed_m_s), 0.0)
    chi_s = np.interp(s, s_bp, c_bp)
    win = max(1, round(m.turn_smoothing_s * m.speed_m_s / _DS))
    chi_s = moving_average(chi_s, win)
    ds = np.diff(s)
    cmid = 0.5 * (chi_s[1:] + chi_s[:-1])
    n_s = pts[0, 0] + np.concatenate([[0.0], np.cumsum(np.cos(cmid) * ds)])
    e_s = pts[0, 1] + np.concatenate([[0.0], np.cumsum(np.sin(cmid) * ds)])
    vmid = np.maximum(0.5 * (v_s[1:] + v_s[:-1]), 1e-3)
    t_s = m.hold_start_s + np.concatenate([[0.0], np.cumsum(ds / vmid)])
    natural = float(t_s[-1])
    duration = sc.duration_s if sc.duration_s is not None else natural
    dt = 1.0 / sc.imu.rate_hz
    t = np.arange(int(np.floor(duration / dt + 1e-9)) + 1) * dt
    s_t = np.interp(t, t_s, s, left=0.0, right=length)
    north, east = np.interp(s_t, s, n_s), np.interp(s_t, s, e_s)
    chi = np.interp(s_t, s, chi_s)
    speed = np.where((t > m.hold_start_s) & (t < natural), np.interp(s_t, s, v_s), 0.0)
    beta = np.radians(gauss_markov(rng("truth.sideslip"), t, m.sideslip_std_deg,
                                   m.sideslip_tau_s)[:, 0]) * np.minimum(speed / m.speed_m_s, 1)
    beta = moving_average(beta, round(3.0 / dt))  # C1: no kinks from the coarse grid
    yaw = chi + beta
    down = _depth_profile(sc, t)
    vd = np.gradient(down, dt) if len(t) > 1 else np.zeros_like(t)
    v_ned = np.stack([speed * np.cos(chi), speed * np.sin(chi), vd], axis=1)
    yaw_rate = np.gradient(yaw, dt) if len(t) > 1 else np.zeros_like(t)
    heel = moving_average(yaw_rate, round(2.0 / dt))
    moving = np.minimum(speed / m.speed_m_s, 1.0)
    ph = rng("truth.waves").uniform(0, 2 * np.pi, 2)
    roll = (np.radians(m.roll_wave_deg) * np.sin(2 * np.pi * t / m.roll_wave_period_s + ph[0])
            - m.roll_per_turn_rate * heel)
    pitch = (np.radians(m.pitch_wave_deg) * np.sin(2 * np.pi * t / m.pitch_wave_period_s + ph[1])
             - np.arctan2(vd, np.maximum(speed, 0.5)) * moving)
    c_nb = frames.dcm_from_euler(roll, pitch, yaw)
    uvw = frames.rotate_t(c_nb, v_ned)
    gyro = _body_rates(roll, pitch, yaw, dt)
    acc_ned = np.gradient(v_ned, dt, axis=0) if len(t) > 1 else np.zeros_like(v_ned)
    o = sc.origin
    lat, lon, _ = pymap3d.ned2geodetic(north, east, down, o.lat_deg, o.lon_deg, o.alt_m)
    return Truth(t=t, north_m=north, east_m=east, down_m=down, lat_deg=lat, lon_deg=lon,
                 vn_m_s=v_ned[:, 0], ve_m_s=v_ned[:, 1], vd_m_s=v_ned[:, 2],
                 u_m_s=uvw[:, 0], v_m_s=uvw[:, 1], w_m_s=uvw[:, 2],
                 roll_deg=np.degrees(roll), pitch_deg=np.degrees(pitch),
                 yaw_deg=np.degrees(yaw) % 360.0, gyro_body_rad_s=gyro, accel_ned_m_s2=acc_ned)


def _body_rates(roll: F64, pitch: F64, yaw: F64, dt: float) -> F64:
    """Body rates (p, q, r) from Euler-angle rates (ZYX kinematics)."""
    if len(roll) < 2:
        return np.zeros((len(roll), 3))
    dr, dp, dy = (np.gradient(a, dt) for a in (roll, pitch, yaw))
    sr, cr, sp, cp = np.sin(roll), np.cos(roll), np.sin(pitch), np.cos(pitch)
    p = dr - dy * sp
    q = dp * cr + dy * cp * sr
    r = -dp * sr + dy * cp * cr
    return np.stack([p, q, r], axis=1)
