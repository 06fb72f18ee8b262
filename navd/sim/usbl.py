"""SeaTrac USBL and depth error models, as wire values plus host times.

Geometry: the vehicle's USBL head is at ``p + C_nb l_USBL`` (section 2.4). The
acoustic fix is formed in spherical coordinates about the X150 doing the
measuring: range + N(0, ``range_std_m``) (Table 3, +-0.1 m), azimuth and
elevation each + N(0, ``angle_std_deg``) (Table 3, ~+-1 deg, i.e. about 2 % of the
range horizontally); with ``outlier_prob`` the fix is displaced ``outlier_min_m``
..``outlier_max_m`` in a random horizontal direction (multipath); with
``miss_prob`` there is no fix.

``relay`` (the paper's set-up): the surface X150 at the station interrogates the
vehicle's X110 every ``1 / rate_hz`` s. The fix is valid when the X110 replied
(ping + range/c + response time), reaches the surface range/c later, is
processed (``processing_s``), sent down in a DAT packet (``dat_s_per_byte`` per
payload byte of air time) and arrives range/c after that: ``t_rx - t`` is 1-2 s.
The station knows its own position and attitude, so the fix is the head's local
NED position.

``reverse``: the vehicle's X150 pings the beacon at the station's surveyed
position; the PING_RESP ACOFIX carries the beacon relative to the vehicle in the
X150's own (magnetic) axes, so the X150 AHRS heading error
(``ahrs_heading_bias_deg`` + noise) rotates the fix. Valid at reception.

Depth: the SeaTrac's pressure sensor in CID_STATUS at ``depth_sensor.rate_hz``,
depth = true depth of the head + bias + noise, sent in decimetres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from drivers.seatrac import NAVFIX_LEN
from navd.sim import frames
from navd.sim.link import arrival_times
from navd.sim.noise import F64, Streams
from navd.sim.params import ScenarioParams
from navd.sim.truth import Truth

I64 = NDArray[np.int64]


@dataclass(frozen=True, slots=True)
class UsblData:
    """One row per interrogation cycle (fixes and misses)."""

    t_ping: F64  #: when the interrogation was sent (host seconds)
    t: F64  #: time of validity of the fix
    t_rx: F64  #: host receive time of the message carrying it
    t_send: F64  #: relay: DAT_SEND start at the station (AGE_MS = t_send - t)
    air_s: float  #: relay: air time of the DAT packet
    ok: NDArray[np.bool_]  #: False = missed (no reply / no packet)
    outlier: NDArray[np.bool_]
    position_ned_m: F64  #: (N, 3) measured head position, local NED (before quantising)
    rel_ned_m: F64  #: (N, 3) measured station - head (reverse) / head - station (relay)
    rel_local_m: F64  #: (N, 3) the same vector in the measuring X150's axes
    range_m: F64  #: measured slant range
    range_time_s: F64  #: round-trip acoustic time minus turnaround (reverse)
    std_m: F64  #: horizontal 1-sigma accuracy the model reports
    attitude_deg: F64  #: (N, 3) yaw, pitch, roll of the vehicle SeaTrac (its AHRS)
    depth_local_m: F64  #: true depth of the vehicle's USBL head


@dataclass(frozen=True, slots=True)
class DepthData:
    """CID_STATUS ENVIRONMENT reports."""

    t: F64
    t_rx: F64
    depth_m: F64  #: what the sensor reads (before the 0.1 m wire resolution)
    pressure_mbar: F64
    timestamp_ms: I64  #: STATUS TIMESTAMP: ms since power-up


def head_positions(sc: ScenarioParams, truth: Truth, t: F64) -> tuple[F64, F64]:
    """USBL head position (N, 3) local NED, and C_nb (N, 3, 3), at times ``t``."""
    s = truth.at(t)
    c_nb = frames.dcm_from_euler(*(np.radians(s[k]) for k in ("roll_deg", "pitch_deg",
                                                               "yaw_deg")))
    p = np.stack([s["north_m"], s["east_m"], s["down_m"]], axis=1)
    return p + frames.rotate(c_nb, np.broadcast_to(np.asarray(sc.lever_arms.usbl_m), p.shape)), c_nb


def _spherical_noise(rng: Streams, rel: F64, sc: ScenarioParams) -> tuple[F64, F64]:
    """Measured vector and range from true ``rel`` (N, 3) in the measuring frame."""
    m = sc.usbl
    n = len(rel)
    r = np.linalg.norm(rel, axis=1)
    az = np.arctan2(rel[:, 1], rel[:, 0])
    el = np.arcsin(np.clip(rel[:, 2] / np.maximum(r, 1e-9), -1, 1))
    r_m = r + rng("usbl.range_noise").standard_normal(n) * m.range_std_m
    ang = rng("usbl.angle_noise").standard_normal((n, 2)) * np.radians(m.angle_std_deg)
    az, el = az + ang[:, 0], el + ang[:, 1]
    out = np.stack([r_m * np.cos(el) * np.cos(az), r_m * np.cos(el) * np.sin(az),
                    r_m * np.sin(el)], axis=1)
    return out, r_m


def simulate_usbl(sc: ScenarioParams, truth: Truth, rng: Streams) -> UsblData:
    """Every USBL interrogation cycle of the run, in the scenario's mode."""
    m, st, c = sc.usbl, sc.station, sc.environment.sound_speed_m_s
    station = np.array([st.north_m, st.east_m, st.down_m])
    period = 1.0 / m.rate_hz
    t_end = float(truth.t[-1]) - 3.0
    t_ping = np.arange(period, max(t_end, period), period)
    t_ping = t_ping[t_ping < t_end]
    n = len(t_ping)
    head0, _ = head_positions(sc, truth, t_ping)
    r0 = np.linalg.norm(head0 - station, axis=1)
    if m.mode == "relay":
        t_fix = t_ping + r0 / c + m.response_time_s  # the X110's reply leaves the vehicle
    else:
        t_fix = t_ping + 2 * r0 / c + m.response_time_s  # the beacon's reply reaches it
    head, c_nb = head_positions(sc, truth, t_fix)
    # The vehicle SeaTrac's AHRS (reported in ACOFIX; resolves the fix in reverse mode).
    roll, pitch, yaw = frames.euler_from_dcm(c_nb)
    yaw_err = np.radians(m.ahrs_heading_bias_deg) + rng("usbl.ahrs").standard_normal(
        n) * np.radians(m.ahrs_heading_noise_deg)
    att = np.degrees(np.stack([(yaw + yaw_err) % (2 * np.pi), pitch, roll], axis=1))
    if m.mode == "relay":
        rel_true = head - station  # measured by the surface X150, whose attitude is known
        c_true = c_meas = frames.dcm_from_euler(np.zeros(n), np.zeros(n), np.zeros(n))
    else:
        rel_true = station - head
        c_true, c_meas = c_nb, frames.dcm_from_euler(roll, pitch, yaw + yaw_err)
    local_true = frames.rotate_t(c_true, rel_true)  # in the measuring X150's axes
    local, r_m = _spherical_noise(rng, local_true, sc)
    rel = frames.rotate(c_meas, local)  # the device resolves with what it believes
    outlier = rng("usbl.outlier").random(n) < m.outlier_prob
    size = rng("usbl.outlier_size").uniform(m.outlier_min_m, m.outlier_max_m, n)
    ang = rng("usbl.outlier_dir").uniform(0, 2 * np.pi, n)
    jump = np.stack([size * np.cos(ang), size * np.sin(ang), np.zeros(n)], axis=1)
    rel = rel + np.where(outlier[:, None], jump, 0.0)
    local = np.where(outlier[:, None], frames.rotate_t(c_meas, rel), local)
    ok = rng("usbl.miss").random(n) >= m.miss_prob
    pos = station + rel if m.mode == "relay" else station - rel
    if m.mode == "relay":  # MSG_REQX: the depth is the vehicle's own pressure sensor's
        ds = sc.depth_sensor
        noise = rng("usbl.remote_depth").standard_normal(n) * ds.noise_m
        pos[:, 2] = head[:, 2] + ds.bias_m + noise
    std = np.sqrt(m.range_std_m ** 2 + (r_m * np.radians(m.angle_std_deg)) ** 2)
    air = NAVFIX_LEN * m.dat_s_per_byte if m.mode == "relay" else 0.0
    if m.mode == "relay":
        t_send = t_fix + r0 / c + m.processing_s
        t_out = t_send + air + np.linalg.norm(head - station, axis=1) / c
    else:
        t_send = t_out = t_fix + 0.005  # the X150 formats PING_RESP right after reception
    t_rx = arrival_times(rng("usbl.link"), t_out, m.link)
    return UsblData(t_ping=t_ping, t=t_fix, t_rx=t_rx, t_send=t_send, air_s=air, ok=ok,
                    outlier=outlier, position_ned_m=pos, rel_ned_m=rel, rel_local_m=local,
                    range_m=r_m, range_time_s=2 * r0 / c, std_m=std, attitude_deg=att,
                    depth_local_m=head[:, 2])


def simulate_depth(sc: ScenarioParams, truth: Truth, rng: Streams) -> DepthData:
    """CID_STATUS depth reports from the vehicle SeaTrac's pressure sensor."""
    m, env = sc.depth_sensor, sc.environment
    period = 1.0 / m.rate_hz
    t = np.arange(period, float(truth.t[-1]) - 0.5, period)
    head, _ = head_positions(sc, truth, t)
    depth = head[:, 2] + m.bias_m + rng("depth.noise").standard_normal(len(t)) * m.noise_m
    pressure = env.atmosphere_mbar + env.water_density_kg_m3 * env.gravity_m_s2 * depth / 100.0
    stamp = np.round((t + sc.usbl.clock_offset_s) * 1e3).astype(np.int64)
    return DepthData(t=t, t_rx=arrival_times(rng("depth.link"), t + 0.002, sc.usbl.link),
                     depth_m=depth, pressure_mbar=pressure, timestamp_ms=stamp)


@dataclass(frozen=True, slots=True)
class UsblWire:
    """The integer fields the SeaTrac messages carry for each cycle (resolution as sent)."""

    north_cm: I64  #: relay navfix: head north / east / depth, cm; sigma cm; age ms
    east_cm: I64
    depth_cm: I64
    sigma_cm: I64
    age_ms: I64
    rel_dm: I64  #: reverse ACOFIX position block (easting, northing, depth from surface), dm
    range_dm: I64  #: ACOFIX RANGE_DIST, dm
    range_time_100ns: I64  #: ACOFIX RANGE_TIME
    azimuth_dd: I64  #: ACOFIX USBL_AZIMUTH 0.1 deg (0-360), elevation 0.1 deg
    elevation_dd: I64
    attitude_dd: I64  #: (N, 3) yaw, pitch, roll, 0.1 deg
    depth_local_dm: I64


def _r(x: F64) -> I64:
    return np.round(x).astype(np.int64)


def usbl_wire(u: UsblData) -> UsblWire:
    """Quantise a cycle table to the wire's integer fields."""
    rel = u.rel_ned_m
    local = u.rel_local_m
    hor = np.hypot(local[:, 0], local[:, 1])
    az = np.degrees(np.arctan2(local[:, 1], local[:, 0])) % 360.0
    el = np.degrees(np.arctan2(-local[:, 2], hor))  # positive up (unverified on hardware)
    yaw = u.attitude_deg[:, 0] % 360.0
    att = np.stack([np.where(_r(yaw * 10) >= 3600, 0, _r(yaw * 10)), _r(u.attitude_deg[:, 1] * 10),
                    _r(u.attitude_deg[:, 2] * 10)], axis=1)
    return UsblWire(
        north_cm=_r(u.position_ned_m[:, 0] * 100), east_cm=_r(u.position_ned_m[:, 1] * 100),
        depth_cm=np.clip(_r(u.position_ned_m[:, 2] * 100), 0, 65534),
        sigma_cm=np.clip(_r(u.std_m * 100), 0, 65534),
        age_ms=np.clip(_r((u.t_send - u.t) * 1e3), 0, 65535),
        rel_dm=np.stack([_r(rel[:, 1] * 10), _r(rel[:, 0] * 10),
                         _r((u.depth_local_m + rel[:, 2]) * 10)], axis=1),
        range_dm=_r(u.range_m * 10), range_time_100ns=_r(u.range_time_s * 1e7),
        azimuth_dd=np.where(_r(az * 10) >= 3600, 0, _r(az * 10)), elevation_dd=_r(el * 10),
        attitude_dd=att, depth_local_dm=np.clip(_r(u.depth_local_m * 10), 0, 65535))
