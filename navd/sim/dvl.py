"""Water Linked DVL A125 error model: velocity reports as arrays of wire values.

Pings at ``rate_hz`` (with timing jitter) measure the bottom-track velocity of
the DVL itself, ``v_dvl = v_body + omega x l_DVL`` (the lever arm of section 2.4,
so eq. (13) has something to remove), in the DVL frame (x fwd, y right, z down;
mounted aligned with the body, ``mounting_rotation_offset`` 0). Errors: scale
``(1 + scale_error)`` (Table 3, 1.01 %), white noise per axis, valid spikes on
one axis, invalid reports (``velocity_valid`` false, altitude -1, the constant
fom the device sends when all beams are lost) and dropout bursts (reports
missing). Times: ``time_of_validity`` = ping centre, ``time_of_transmission`` =
validity + processing, both Unix µs on the DVL clock = host time + offset
(+ drift); the host receives the report after the TCP latency.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from navd.sim.link import arrival_times
from navd.sim.noise import F64, Streams
from navd.sim.params import ScenarioParams
from navd.sim.truth import Truth

F32 = NDArray[np.float32]
FOM_LOST = 2.661566972732544  # fom the DVL reports with every beam lost (dvl.md section 3)
BEAM_TILT_RAD = np.radians(22.5)  # Janus beams, 22.5 deg from vertical (dvl.md section 2)
BEAM_AZIMUTH_RAD = np.radians([135.0, 225.0, 315.0, 45.0])  # ids 0..3, from +x toward +y


@dataclass(frozen=True, slots=True)
class DvlData:
    """Velocity reports: wire values plus host times (one row per report sent)."""

    t: F64  #: time of validity, host seconds
    t_rx: F64  #: host receive time
    time_of_validity_us: NDArray[np.int64]  #: DVL clock, Unix µs
    time_of_transmission_us: NDArray[np.int64]
    time_ms: F64  #: ms since the previous report (the ``time`` field)
    velocity: F32  #: (N, 3) m/s, DVL frame = body FRD at the DVL
    valid: NDArray[np.bool_]
    fom: F32
    sigma: F32  #: per-axis 1-sigma the covariance diagonal carries
    altitude: F32  #: m, -1 when invalid


def beam_unit_vectors() -> F64:
    """Unit vectors of beams 0..3 in the DVL frame, shape (4, 3)."""
    s, c = np.sin(BEAM_TILT_RAD), np.cos(BEAM_TILT_RAD)
    return np.stack([s * np.cos(BEAM_AZIMUTH_RAD), s * np.sin(BEAM_AZIMUTH_RAD),
                     np.full(4, c)], axis=1)


def true_dvl_velocity(sc: ScenarioParams, truth: Truth, t: F64) -> F64:
    """Error-free velocity at the DVL, body frame: ``v + omega x l_DVL`` at times ``t``."""
    uvw = np.stack([np.interp(t, truth.t, c) for c in (truth.u_m_s, truth.v_m_s, truth.w_m_s)],
                   axis=1)
    w = np.stack([np.interp(t, truth.t, truth.gyro_body_rad_s[:, i]) for i in range(3)], axis=1)
    return uvw + np.cross(w, np.asarray(sc.lever_arms.dvl_m))


def _dropped(rng: np.random.Generator, t: F64, prob: float, mean_s: float) -> NDArray[np.bool_]:
    """Mask of reports lost in dropout bursts (burst starts with ``prob`` per report)."""
    drop = np.zeros(len(t), dtype=bool)
    starts = np.flatnonzero(rng.random(len(t)) < prob)
    lengths = rng.exponential(mean_s, len(starts))
    for i, dur in zip(starts, lengths, strict=True):  # a handful of bursts per hour
        drop[i: np.searchsorted(t, t[i] + dur, side="right")] = True
    return drop


def simulate_dvl(sc: ScenarioParams, truth: Truth, rng: Streams) -> DvlData:
    """Every velocity report the DVL sends during the run."""
    m = sc.dvl
    period = 1.0 / m.rate_hz
    t_end = float(truth.t[-1]) - m.processing_s - 0.5  # reports must arrive within the run
    nominal = np.arange(period, max(t_end, period), period)
    t = nominal + rng("dvl.timing").uniform(-m.rate_jitter_s, m.rate_jitter_s, len(nominal))
    t = t[(t > 0) & (t < t_end)]
    n = len(t)
    v_true = true_dvl_velocity(sc, truth, t)
    v = (1.0 + m.scale_error) * v_true + rng("dvl.noise").standard_normal((n, 3)) * m.noise_m_s
    spike = rng("dvl.spike").random(n) < m.spike_prob
    axis = rng("dvl.spike_axis").integers(0, 3, n)
    mag = rng("dvl.spike_size").standard_normal(n) * m.spike_m_s
    v[spike, axis[spike]] += mag[spike]
    valid = rng("dvl.invalid").random(n) >= m.invalid_prob
    altitude = sc.environment.bottom_depth_m - np.interp(t, truth.t, truth.down_m)
    altitude = np.where(valid, np.maximum(altitude, 0.05), -1.0)
    fom_scale = rng("dvl.fom").uniform(0.8, 1.2, n)
    fom = np.where(valid, m.noise_m_s * fom_scale, FOM_LOST)
    sigma = np.where(valid, m.noise_m_s * fom_scale, 1.0)
    lost = rng("dvl.lost_velocity").standard_normal((n, 3)) * 0.05
    v = np.where(valid[:, None], v, lost)  # invalid: small garbage, as real units send
    keep = ~_dropped(rng("dvl.dropout"), t, m.dropout_prob, m.dropout_mean_s)
    t, v, valid, fom, sigma, altitude = (a[keep] for a in (t, v, valid, fom, sigma, altitude))
    t_tx = t + m.processing_s + rng("dvl.processing").uniform(
        -m.processing_jitter_s, m.processing_jitter_s, len(t))
    t_tx = np.maximum.accumulate(t_tx)
    drift = 1.0 + m.clock_drift_ppm * 1e-6
    tov = np.round((t * drift + m.clock_offset_s) * 1e6).astype(np.int64)
    tot = np.round((t_tx * drift + m.clock_offset_s) * 1e6).astype(np.int64)
    time_ms = np.diff(np.concatenate([[t[0] - period] if len(t) else [], t])) * 1e3
    return DvlData(
        t=t, t_rx=arrival_times(rng("dvl.link"), t_tx, m.link), time_of_validity_us=tov,
        time_of_transmission_us=tot, time_ms=time_ms, velocity=v.astype(np.float32),
        valid=valid, fom=fom.astype(np.float32), sigma=sigma.astype(np.float32),
        altitude=altitude.astype(np.float32))
