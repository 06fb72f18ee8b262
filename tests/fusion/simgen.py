"""A tiny measurement generator for the fusion unit tests (not the project simulator).

Straight legs joined by constant-rate turns; the IMU reports a heading with a
constant bias, a heading-dependent deviation and white noise; the DVL has a
scale error and noise; USBL fixes have noise, optional outliers and latency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from navd.fusion import FusionConfig, Navigator, NavSolution
from navd.fusion.frames import dcm_body_to_ned
from navd.measurements import DepthSample, DvlVelocity, ImuSample, Measurement, UsblFix


@dataclass
class Run:
    """Truth (100 Hz) and the measurements (sorted by ``t_rx``)."""

    t: np.ndarray
    north: np.ndarray
    east: np.ndarray
    yaw: np.ndarray
    bias: np.ndarray
    measurements: list[Measurement] = field(default_factory=list)
    dvl_scale: float = 1.0


def make_run(seed: int = 0, duration_s: float = 600.0, speed: float = 1.5, leg_s: float = 120.0,
             turn_deg: float = 90.0, turn_rate_deg_s: float = 3.0, yaw0_deg: float = 10.0,
             bias_deg: float = 2.0, deviation_deg: float = 1.5, yaw_noise_deg: float = 0.2,
             dvl_scale_err: float = 0.0101, dvl_std: float = 0.01, dvl_hz: float = 8.0,
             usbl_std: float = 1.0, usbl_hz: float = 1.0, usbl_latency_s: float = 0.0,
             outlier_prob: float = 0.0, outlier_m: float = 30.0, imu_hz: float = 100.0,
             dvl_gap: tuple[float, float] | None = None,
             usbl_gap: tuple[float, float] | None = None,
             cfg: FusionConfig | None = None) -> Run:
    """Simulate one run; ``turn_deg`` alternates sign when negative legs are wanted."""
    cfg = cfg or FusionConfig()
    rng = np.random.default_rng(seed)
    dt = 1.0 / imu_hz
    n = int(duration_s * imu_hz) + 1
    t = np.arange(n) * dt
    rate = np.zeros(n)
    turn_s = abs(turn_deg) / turn_rate_deg_s
    period = leg_s + turn_s
    phase = t % period
    k = (t // period).astype(int)
    sign = np.where((k // 2) % 2 == 0, 1.0, -1.0) if turn_deg < 0 else np.ones(n)
    rate[phase >= leg_s] = math.radians(turn_rate_deg_s)
    rate *= sign
    yaw = math.radians(yaw0_deg) + np.concatenate([[0.0], np.cumsum(rate[:-1]) * dt])
    u = np.full(n, speed)
    v = 0.05 * np.sin(2 * math.pi * t / 97.0)
    vn = np.cos(yaw) * u - np.sin(yaw) * v
    ve = np.sin(yaw) * u + np.cos(yaw) * v
    north = np.concatenate([[0.0], np.cumsum(vn[:-1]) * dt])
    east = np.concatenate([[0.0], np.cumsum(ve[:-1]) * dt])
    bias = math.radians(bias_deg) + math.radians(deviation_deg) * np.sin(yaw + 0.7)
    yaw_meas = yaw + bias + rng.normal(0, math.radians(yaw_noise_deg), n)
    ms: list[Measurement] = []
    gyro_noise = rng.normal(0, 1e-3, (n, 3))
    for i in range(n):
        ms.append(ImuSample(float(t[i]), float(t[i]) + 0.002,
                            (float(gyro_noise[i, 0]), float(gyro_noise[i, 1]),
                             float(rate[i] + gyro_noise[i, 2])),
                            roll_rad=0.0, pitch_rad=0.0,
                            yaw_rad=float(yaw_meas[i] % (2 * math.pi))))
    ldvl = np.array(cfg.lever_arm_dvl_m)
    step = round(imu_hz / dvl_hz)
    for i in range(0, n, step):
        if dvl_gap and dvl_gap[0] <= t[i] < dvl_gap[1]:
            continue
        om = np.array([0.0, 0.0, rate[i]])
        vb = (1.0 + dvl_scale_err) * (np.array([u[i], v[i], 0.0]) + np.cross(om, ldvl))
        vb = vb + rng.normal(0, dvl_std, 3)
        ms.append(DvlVelocity(float(t[i]), float(t[i]) + 0.01, tuple(float(c) for c in vb)))
    lus = np.array(cfg.lever_arm_usbl_m)
    step = round(imu_hz / usbl_hz)
    for i in range(step, n, step):
        if usbl_gap and usbl_gap[0] <= t[i] < usbl_gap[1]:
            continue
        head = np.array([north[i], east[i], 5.0]) + dcm_body_to_ned(0.0, 0.0, yaw[i]) @ lus
        noise = rng.normal(0, usbl_std, 2)
        if rng.random() < outlier_prob:
            a = rng.uniform(0, 2 * math.pi)
            noise = noise + outlier_m * np.array([math.cos(a), math.sin(a)])
        p = (float(head[0] + noise[0]), float(head[1] + noise[1]), 5.0)
        ms.append(UsblFix(float(t[i]), float(t[i]) + usbl_latency_s + 0.05, p, std_m=usbl_std))
    for i in range(0, n, 10):
        ms.append(DepthSample(float(t[i]), float(t[i]) + 0.001, 5.0))
    ms.sort(key=lambda m: m.t_rx)
    return Run(t, north, east, yaw, bias, ms, 1.0 + dvl_scale_err)


def replay(run: Run, mode: str, cfg: FusionConfig | None = None, rate_hz: float = 50.0,
           ) -> list[NavSolution]:
    """Feed a run to a Navigator and step it at ``rate_hz``."""
    nav = Navigator(cfg or FusionConfig(), mode, (59.0, 10.0, 0.0))
    out: list[NavSolution] = []
    ms = run.measurements
    i, N = 0, len(ms)
    tend = float(run.t[-1])
    k = 1
    while True:
        ts = k / rate_hz
        if ts > tend:
            break
        while i < N and ms[i].t_rx <= ts:
            nav.add(ms[i])
            i += 1
        out.append(nav.step(ts))
        k += 1
    return out


def feed(nav: Navigator, ms: list[Measurement], t_end: float, t_start: float = 0.0,
         rate: float = 50.0) -> NavSolution:
    """Step ``nav`` at ``rate`` over (t_start, t_end], adding the measurements received."""
    sel = iter([m for m in ms if t_start < m.t_rx <= t_end])
    nxt = next(sel, None)
    k = round(t_start * rate) + 1
    sol = None
    while k / rate <= t_end + 1e-9:
        ts = k / rate
        while nxt is not None and nxt.t_rx <= ts:
            nav.add(nxt)
            nxt = next(sel, None)
        sol = nav.step(ts)
        k += 1
    assert sol is not None
    return sol


def errors(run: Run, sols: list[NavSolution], t_min: float = 60.0) -> dict[str, float]:
    """Mean/max horizontal error and mean |yaw error| (deg) after ``t_min``."""
    ts = np.array([s.t for s in sols])
    n = np.array([s.north_m for s in sols])
    e = np.array([s.east_m for s in sols])
    yaw = np.radians([s.yaw_deg for s in sols])
    tn = np.interp(ts, run.t, run.north)
    te = np.interp(ts, run.t, run.east)
    ty = np.interp(ts, run.t, run.yaw)
    m = ts >= t_min
    err = np.hypot(n - tn, e - te)[m]
    dy = np.degrees(np.abs((yaw - ty + np.pi) % (2 * np.pi) - np.pi))[m]
    return {"mean": float(err.mean()), "max": float(err.max()), "yaw": float(dy.mean())}
