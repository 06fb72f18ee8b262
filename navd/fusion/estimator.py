"""``Navigator``: the one entry point of the fusion core (daemon, replay, tests).

Measurements are queued by ``add`` in arrival order; ``step(t)`` processes every
queued measurement with ``t_rx <= t`` in ``t_rx`` order, propagates to ``t`` and
returns a ``NavSolution``. Time comes only from the measurements and from the
``t`` given to ``step``/``predict``: no clock is read, and the same inputs give
bit-identical outputs.

IMU samples only move the attitude (device orientation, else eq. 1-2) and the
open motion segment (``models``); the filter itself is touched at DVL and USBL
updates. ``paper`` mode applies the updates of an epoch at the step time, USBL
first then DVL (eq. 20-23); ``enhanced`` mode applies each at its own time, and
reports no position (NaN; flag ALIGNING, no DEAD_RECKONING) until its start-up
consensus of USBL fixes and then its alignment: the position's 1-sigma below
``init_align_std_m`` or ``init_align_max_s`` after the consensus (``enhanced``).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from navd.fusion.attitude import AttitudeFilter
from navd.fusion.config import FusionConfig
from navd.fusion.enhanced import EnhancedFilter
from navd.fusion.frames import TWO_PI, dcm_body_to_ned_f
from navd.fusion.models import Seg, dvl_correct, new_segment, usbl_correct, usbl_noise
from navd.fusion.paper import PaperFilter
from navd.fusion.solution import (
    NavFlags,
    NavSolution,
    SensorTable,
    aiding_count,
    make_solution,
)
from navd.geodesy import LocalFrame
from navd.measurements import DepthSample, DvlVelocity, ImuSample, Measurement, UsblFix

MODES = ("paper", "enhanced")
SENSORS = ("imu", "dvl", "usbl", "depth")
PIECE_S = 0.1
"""Longest motion piece logged for rollbacks (s)."""
_DEG = 180.0 / math.pi


class Navigator:
    """IMU/DVL/USBL/depth navigator in ``paper`` or ``enhanced`` mode.

    Args:
        config: fusion parameters.
        mode: ``"paper"`` (Liu et al. 2024 as published) or ``"enhanced"``.
        origin: (lat_deg, lon_deg, h_m) of the local NED origin.
    """

    def __init__(self, config: FusionConfig, mode: str = "paper",
                 origin: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self.config = cfg = config
        self.mode = mode
        self.frame = LocalFrame(*origin)
        if mode == "enhanced":  # anchor the fast lat/lon at the origin, not at the first
            self.frame.to_latlon_fast(0.0, 0.0)  # (output-rate dependent) valid position
        self.filter: PaperFilter = EnhancedFilter(cfg) if mode == "enhanced" else PaperFilter(cfg)
        self.att = AttitudeFilter(cfg.tau_s, cfg.gravity_m_s2,
                                  math.radians(cfg.mag_declination_deg))
        self._queue: deque[Measurement] = deque()
        self._last_rx = -math.inf
        self._sorted = True
        self._t = -math.inf            # latest step time
        self._t_step = -math.inf       # the last step's time (``solution``)
        self._t0 = math.inf            # first step time (timeouts before any data)
        self._open: Seg = new_segment()
        self._t_acc: float | None = None   # motion integrated up to here
        self._t_piece = -math.inf      # start of the open piece
        self._Crows = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0)
        self._C_t = math.nan
        self._att_ring: deque[tuple[float, float, float, float]] = deque(maxlen=4096)
        self._ring_t = -math.inf
        self._v_dvl, self._depth = (0.0, 0.0, 0.0), 0.0
        self._dr: list[float] | None = None
        self._fix: tuple[float, float, float] | None = None
        self._fix_out = True  # the last step's solution carried ``_fix``
        self._paper_usbl: list[tuple[float, tuple[float, float], np.ndarray]] = []
        self._paper_dvl: list[tuple[float, tuple[float, float, float], np.ndarray]] = []
        # Sensor bookkeeping, index order of SENSORS: last fused validity time,
        # anything seen, last one rejected, counters.
        self._last = [-math.inf] * 4
        self._seen = [False] * 4
        self._rejected_last = [False] * 4
        self._acc, self._rej = [0] * 4, [0] * 4
        self._n_imu, self._seen_imu, self._dirty = 0, False, True
        self._deadline = -math.inf
        self._states: tuple[str, ...] = ()
        self._flags = NavFlags.NONE
        self._limits = (cfg.timeout_imu_s, cfg.timeout_dvl_s, cfg.timeout_usbl_s,
                        cfg.timeout_depth_s)
        self._eye3 = np.eye(3)
        self._var_yaw = math.radians(cfg.imu_yaw_std_deg) ** 2
        self._reporting = mode == "paper"
        """A position is reported (enhanced: after the start-up consensus and alignment)."""
        self._R_dvl = self._eye3 * cfg.dvl_std_m_s ** 2

    # ------------------------------------------------------------------ input

    def add(self, m: Measurement) -> None:
        """Queue a measurement (in arrival order; out-of-order ``t_rx`` is sorted)."""
        if m.t_rx < self._last_rx:
            self._sorted = False
        else:
            self._last_rx = m.t_rx
        self._queue.append(m)

    def step(self, t: float, solution: bool = True) -> NavSolution | None:
        """Process every queued measurement with ``t_rx <= t``, propagate to ``t``.

        With ``solution=False`` the filter steps exactly the same but builds no
        ``NavSolution`` (returns None): a replay that writes fewer rows than it
        steps saves the cost. A USBL fix consumed on such a step is reported by
        the next solution that is built.
        """
        q = self._queue
        if not self._sorted:
            self._queue = q = deque(sorted(q, key=lambda m: m.t_rx))
            self._sorted = True
            self._last_rx = q[-1].t_rx if q else -math.inf
        if self._t0 == math.inf:
            self._t0 = t
        if self._fix_out:
            self._fix = None
        last: ImuSample | None = None  # newest device-orientation sample not yet applied
        n_imu = 0
        while q and q[0].t_rx <= t:
            m = q.popleft()
            tp = type(m)
            if tp is ImuSample:
                if m.yaw_rad is not None and m.roll_rad is not None and m.pitch_rad is not None:
                    last = m  # only the newest attitude matters (see _extend)
                    n_imu += 1
                    continue
                if last is not None:
                    self._apply_imu(last, n_imu)
                    last, n_imu = None, 0
                self._imu(m)
                continue
            if last is not None:
                self._apply_imu(last, n_imu)
                last, n_imu = None, 0
            if tp is DvlVelocity:
                self._dvl(m)
            elif tp is UsblFix:
                self._usbl(m)
            elif tp is DepthSample:
                self._depth = m.depth_m
                self._mark(3, m.t, True)
            else:
                raise TypeError(f"not a measurement: {tp.__name__}")
        if last is not None:
            self._apply_imu(last, n_imu)
        if not self._reporting and self.filter.aligned_at(t):  # type: ignore[attr-defined]
            self._reporting = self._dirty = True
        self._extend(t)
        if t - self._t_piece >= PIECE_S:
            self._close_piece()
        if self._paper_usbl or self._paper_dvl:
            self._paper_epoch()
        if t > self._t:
            self._t = t
        self._t_step = t
        self._fix_out = solution
        if not solution:
            return None
        return self._solution(t, self._open)

    def solution(self) -> NavSolution | None:
        """The last ``step``'s solution, built now: what ``step(t)`` would have returned,
        for a caller that stepped with ``solution=False`` and only then found it needs
        one (valid until the next ``add`` or ``step``). None before the first step."""
        if self._t_step == -math.inf:
            return None
        self._fix_out = True
        return self._solution(self._t_step, self._open)

    def aiding_taken(self) -> int:
        """DVL reports and USBL fixes fused or rejected so far (``SensorTable.aiding_taken``
        of the next solution)."""
        return aiding_count(self._acc, self._rej)

    def predict(self, t: float) -> NavSolution:
        """The solution extrapolated to ``t`` (>= last step) without changing any state."""
        saved = (list(self._open), self._t_acc, self._Crows, self._ring_t)
        self._ring_t = math.inf  # no ring entry from a prediction
        self._extend(t)
        seg = self._open
        self._open, self._t_acc, self._Crows, self._ring_t = saved
        return self._solution(t, seg)

    # ----------------------------------------------------------------- sensors

    def _apply_imu(self, m: ImuSample, n: int) -> None:
        """Take the device orientation of the newest of ``n`` IMU samples."""
        att = self.att
        att.roll, att.pitch, att.yaw = m.roll_rad, m.pitch_rad, m.yaw_rad  # type: ignore[assignment]
        att.gyro = m.gyro_body_rad_s
        att.t = m.t
        att.valid = True
        if self._t_acc is None:
            self._t_acc = self._t_piece = m.t
        self._n_imu += n
        if not self._seen_imu:
            self._seen_imu = True
            self._dirty = True

    def _imu(self, m: ImuSample) -> None:
        """No device orientation: eq. (1)-(2) on gyro, accelerometer and magnetometer."""
        if self.att.update(m.t, m.gyro_body_rad_s, m.accel_body_m_s2, m.mag_body,
                           m.roll_rad, m.pitch_rad, m.yaw_rad):
            if self._t_acc is None:
                self._t_acc = self._t_piece = m.t
            self._n_imu += 1
        if not self._seen_imu:
            self._seen_imu = True
            self._dirty = True

    def _extend(self, t: float) -> None:
        """Integrate the motion from the last integration time to ``t`` with the
        current attitude (eq. 18's ``C_b^n Δt``; the attitude changes by well under
        0.1° between 50 Hz steps), and the angle turned from the gyro's z rate."""
        ta = self._t_acc
        if ta is None or t <= ta:
            return
        att = self.att
        if att.t != self._C_t:
            self._C_t = att.t
            cf, sf = math.cos(att.roll), math.sin(att.roll)
            ct, st = math.cos(att.pitch), math.sin(att.pitch)
            cp, sp = math.cos(att.yaw), math.sin(att.yaw)
            self._Crows = (cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf,
                           sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf)
        c00, c01, c02, c10, c11, c12 = self._Crows
        dt = t - ta
        seg = self._open
        seg[0] += c00 * dt
        seg[1] += c01 * dt
        seg[2] += c02 * dt
        seg[3] += c10 * dt
        seg[4] += c11 * dt
        seg[5] += c12 * dt
        seg[6] += dt
        seg[7] += abs(att.gyro[2]) * dt
        self._t_acc = t
        if t - self._ring_t >= 0.02:
            self._ring_t = t
            self._att_ring.append((t, att.roll, att.pitch, att.yaw))

    def _close_piece(self) -> None:
        """Hand the open motion piece to the filter (and to the DVL-only baseline)."""
        seg = self._open
        if self._t_acc is None:
            return
        dr = self._dr
        if dr is not None:
            v = self._v_dvl
            dr[0] += seg[0] * v[0] + seg[1] * v[1] + seg[2] * v[2]
            dr[1] += seg[3] * v[0] + seg[4] * v[1] + seg[5] * v[2]
        self.filter.add_piece(self._t_acc, seg, None)
        self._open = new_segment()
        self._t_piece = self._t_acc

    def _dvl(self, m: DvlVelocity) -> None:
        if not m.valid:
            self._mark(1, m.t, False)
            return
        cfg = self.config
        z = dvl_correct(m.velocity_body_m_s, self.att.gyro, cfg.lever_arm_dvl_m, cfg.dvl_scale)
        self._v_dvl = z
        fom = m.fom_m_s
        R = self._R_dvl if fom is None or fom <= cfg.dvl_std_m_s else self._eye3 * (fom * fom)
        if self.mode == "paper":
            self._paper_dvl.append((m.t, z, R))
            return
        # Applied at the newest IMU time: the ~0.1 s DVL processing delay is far
        # shorter than the time the body velocity takes to change.
        self._close_piece()
        t_apply = self._t_acc if self._t_acc is not None else m.t
        self._mark(1, m.t, self.filter.update_dvl(t_apply, z, R) is not None)

    def _usbl(self, m: UsblFix) -> None:
        """Eq. (15) with the corrected heading; in enhanced mode a reverse fix is first
        re-resolved with it (``heading`` H3, navd's addition: not in the paper)."""
        cfg, f = self.config, self.filter
        r, p, psi = self._attitude_at(m.t)
        y = psi - f.heading_bias(psi)[0]
        zt = usbl_correct(m.position_ned_m, dcm_body_to_ned_f(r, p, y), cfg.lever_arm_usbl_m)
        z = (zt[0], zt[1])
        self._fix = (m.t, z[0], z[1])  # the fix as given (the raw-USBL baseline)
        if self._dr is None:
            self._dr = [z[0], z[1]]
        z, lin = f.resolve_fix(z, m, psi, y)
        std = max(cfg.usbl_std_floor_m, cfg.usbl_std_m if m.std_m is None else m.std_m)
        if self.mode == "paper":
            self._paper_usbl.append((m.t, z, np.diag([std * std, std * std])))
            return
        station = m.beacon_ned_m if m.beacon_ned_m is not None else cfg.usbl_station_ned_m
        if station is None:
            R = np.diag([std * std, std * std])
        else:  # range/cross-range ellipse about the station (``models.usbl_noise``)
            R = usbl_noise(m.position_ned_m, station, std, m.range_m, cfg.usbl_range_std_m,
                           cfg.usbl_range_scale_std)
        self._close_piece()
        f.update_usbl(m.t, z, R, lin)
        marks = f.marks  # type: ignore[attr-defined]  # (t, fused); none while buffering
        for tm, ok in marks:
            self._mark(2, tm, ok)
        marks.clear()

    def _attitude_at(self, t: float) -> tuple[float, float, float]:
        """Attitude nearest before ``t`` from the ring (for eq. 15 of a late fix)."""
        att = self.att
        ring = self._att_ring
        if not ring or t >= att.t:
            return att.roll, att.pitch, att.yaw
        for i in range(len(ring) - 1, -1, -1):
            if ring[i][0] <= t:
                return ring[i][1], ring[i][2], ring[i][3]
        return ring[0][1], ring[0][2], ring[0][3]

    def _paper_epoch(self) -> None:
        """Eq. (20)-(23): USBL sub-update first, then DVL, at this epoch."""
        self._close_piece()
        f = self.filter
        for t, z, R in self._paper_usbl:
            f.update_usbl(t, z, R)
            self._mark(2, t, True)
        for t, zv, Rv in self._paper_dvl:
            f.update_dvl(t, zv, Rv)
            self._mark(1, t, True)
        self._paper_usbl.clear()
        self._paper_dvl.clear()

    def _mark(self, i: int, t: float, ok: bool) -> None:
        """Count a measurement of sensor ``i`` as fused (ok) or rejected."""
        if not self._seen[i] or self._rejected_last[i] == ok or self._last[i] == -math.inf:
            self._dirty = True
        self._seen[i] = True
        self._rejected_last[i] = not ok
        if ok:
            self._acc[i] += 1
            if t > self._last[i]:
                self._last[i] = t
        else:
            self._rej[i] += 1

    # ----------------------------------------------------------------- output

    def _refresh_states(self, t: float) -> None:
        """Recompute sensor states and flags (on events and at timeout deadlines)."""
        self._seen[0] = self._seen_imu
        if self.att.valid:
            self._last[0] = self.att.t
        out = []
        deadline = math.inf
        for i in range(4):
            lim = self._limits[i]
            ref = max(self._last[i], self._t0)
            if t - ref > lim:
                out.append("timeout")
            else:
                deadline = min(deadline, ref + lim)
                if not self._seen[i]:
                    out.append("waiting")
                elif self._rejected_last[i]:
                    out.append("rejected")
                elif i == 0:
                    out.append("valid" if self.att.valid else "received")
                else:
                    out.append("valid" if self._last[i] > -math.inf else "received")
        s_imu, s_dvl, s_usbl, s_depth = out
        f = NavFlags.ENHANCED if self.mode == "enhanced" else NavFlags.NONE
        f |= NavFlags.IMU_TIMEOUT if s_imu == "timeout" else (
            NavFlags.IMU_OK if self.att.valid else NavFlags.NONE)
        f |= NavFlags.DVL_TIMEOUT if s_dvl == "timeout" else (
            NavFlags.DVL_AIDING if self._last[1] > -math.inf else NavFlags.NONE)
        if s_usbl == "timeout" or self._last[2] == -math.inf:
            if self._reporting:  # no DR claim without a position
                f |= NavFlags.DEAD_RECKONING
            if s_usbl == "timeout":
                f |= NavFlags.USBL_TIMEOUT
        else:
            f |= NavFlags.USBL_AIDING
        f |= NavFlags.DEPTH_TIMEOUT if s_depth == "timeout" else (
            NavFlags.DEPTH_OK if self._seen[3] else NavFlags.NONE)
        if self._rejected_last[2]:
            f |= NavFlags.USBL_REJECTED
        if self._rejected_last[1]:
            f |= NavFlags.DVL_REJECTED
        if not self._reporting:
            f |= NavFlags.ALIGNING
        self._states = tuple(out)
        self._flags = f
        self._deadline = deadline
        self._dirty = False

    def _solution(self, t: float, seg: Seg) -> NavSolution:
        if self._dirty or t > self._deadline:
            self._refresh_states(t)
        f = self.filter
        x, pp, pv = f.extrapolate(seg)
        enh = f.has_extras
        if enh:  # δψ at the current heading, its variance and k (cached by extrapolate)
            b, var_b, k = f.output_extras(x)  # type: ignore[attr-defined]
        else:
            b, var_b, k = 0.0, self._var_yaw, None
        att = self.att
        c00, c01, c02, c10, c11, c12 = self._Crows
        u, v, w = x[2], x[3], x[4]
        vn = c00 * u + c01 * v + c02 * w
        ve = c10 * u + c11 * v + c12 * w
        if enh:  # C_b^n(ψ - δψ) = Rz(-δψ) C_b^n(ψ); cos/sin cached by the filter's motion()
            cb, sb = f.cb, f.sb  # type: ignore[attr-defined]
            vn, ve = cb * vn + sb * ve, cb * ve - sb * vn
        n, e = x[0], x[1]
        if self._reporting:
            lat, lon = self.frame.to_latlon_fast(n, e, self._depth)
        else:  # enhanced, before the start-up consensus and alignment: no position (NaN)
            n = e = lat = lon = math.nan
        dr = self._dr
        if dr is None:
            drn = dre = math.nan
        else:
            vd = self._v_dvl
            drn = dr[0] + seg[0] * vd[0] + seg[1] * vd[1] + seg[2] * vd[2]
            dre = dr[1] + seg[3] * vd[0] + seg[4] * vd[1] + seg[5] * vd[2]
        acc = self._acc
        acc[0] = self._n_imu
        return make_solution(
            t, n, e, self._depth, lat, lon, u, v, w,
            vn, ve,
            att.roll * _DEG, att.pitch * _DEG, ((att.yaw - b) % TWO_PI) * _DEG,
            pp[0], pp[1], pp[2], pv[0], pv[1], pv[2], math.sqrt(var_b) * _DEG,
            self._flags, SensorTable(self._states, tuple(acc), tuple(self._rej)), drn, dre,
            self._fix, b * _DEG if enh else None, k)
