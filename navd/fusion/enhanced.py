"""``enhanced`` mode: the paper's filter plus heading-bias and DVL-scale states,
χ² gating, late-fix handling (roll back and re-propagate) and re-acquisition.

State ``x = [n e u v w δψ k]`` (7): the paper's eq. (10) plus

* ``δψ`` (rad): the IMU heading error, ``ψ_IMU = ψ_true + δψ``. Position is
  propagated with ``ψ_IMU - δψ``; since yaw is the outermost rotation of eq. (8),
  ``C_b^n(ψ - δψ) = Rz(-δψ) C_b^n(ψ)``, so a motion segment ``A`` (see
  ``models``) becomes ``R2(-δψ) A``. The error of a magnetic heading depends on
  heading (deviation) and on location, so δψ is a random walk whose variance
  grows with time *and* with the angle turned (``q_heading_bias_turn_rad2_rad``).
* ``k`` (-): the residual DVL scale, ``Ṽ_DVL = k · [u v w] + noise`` (eq. 13-14
  with ``h(x) = k v``); ``k - 1`` is what ``δk`` left uncorrected (Table 3: 1 %).

Both become observable from USBL fixes: δψ rotates and k stretches the
DVL-integrated track against the acoustic positions (eq. 25-28, Table 2).

A USBL fix older than the filter (acoustic latency, relay: 1-2 s) is applied
at its time of validity: the filter keeps a log of motion pieces and updates
for ``history_s``, restores the posterior of the last update before the fix,
propagates it to the fix time, applies the fix and re-propagates the correction
through the later updates with their stored Φ and gains (exact for the linear
part; the later gains are not re-optimised, which costs nothing measurable and
keeps a late fix at ~10 µs per later update instead of a full re-run). A fix or DVL ping
whose NIS exceeds the χ² gate is counted and not fused; after
``gate_reacquire_count`` consecutive USBL rejections the position covariance is
inflated by the innovation and the fix taken, so a filter that has drifted
recovers instead of rejecting every fix thereafter.
"""

from __future__ import annotations

import math

import numpy as np

from navd.fusion.config import FusionConfig
from navd.fusion.ekf import UpdateResult, chi2_ppf, update
from navd.fusion.models import Seg, new_segment, process_noise
from navd.fusion.paper import PaperFilter

H_USBL = np.hstack([np.eye(2), np.zeros((2, 5))])
"""USBL rows of H for the 7-state: position only (eq. 16 extended)."""

LATE_TOLERANCE_S = 1e-3
"""Fixes older than the newest motion piece by less than this are applied now."""


def _add(acc: Seg, seg: Seg) -> None:
    """``acc += seg`` for motion segments."""
    for i in range(8):
        acc[i] += seg[i]


class EnhancedFilter(PaperFilter):
    """The 7-state EKF ``[n e u v w δψ k]`` with gating and a rollback history.

    Attributes:
        x: committed state, shape (7,).
        P: covariance, shape (7, 7).
        log: motion pieces ``("p", t0, t1, seg)`` and updates ``[kind, t, (K, H)
            or None if gated out, Φ since the previous update, x, P]`` since
            ``base``, oldest first.
        rollbacks: number of late fixes applied by rolling back.
    """

    n = 7
    has_extras = True

    def __init__(self, cfg: FusionConfig) -> None:
        super().__init__(cfg)
        self.x[6] = 1.0
        self.P[5, 5] = math.radians(cfg.init_heading_bias_std_deg) ** 2
        self.P[6, 6] = cfg.init_dvl_scale_std ** 2
        self.gate2 = chi2_ppf(cfg.gate_probability, 2)
        self.gate3 = chi2_ppf(cfg.gate_probability, 3)
        self.log: list = []
        self.base: tuple[float, np.ndarray, np.ndarray] = (-math.inf, self.x.copy(), self.P.copy())
        self.t_end = -math.inf
        self.usbl_rejects = 0
        self.dvl_rejects = 0
        self.rollbacks = 0
        self._b, self.cb, self.sb = 0.0, 1.0, 0.0

    # ------------------------------------------------------------------ time update

    def add_piece(self, t_end: float, seg: Seg, C: object) -> None:
        """Accumulate a closed motion piece and log it for rollbacks."""
        super().add_piece(t_end, seg, C)
        t0 = self.t_end if self.t_end > -math.inf else t_end - seg[6]
        self.log.append(("p", t0, t_end, seg))
        self.t_end = t_end

    def motion(self, x: list[float], seg: Seg) -> tuple[float, float, list[list[float]]]:
        """Position change ``R2(-δψ) A v`` and the position rows of ``Φ - I``.

        ``∂Δp/∂v = R2(-δψ) A``; ``∂Δp/∂δψ = (Δe, -Δn)``; ``∂Δp/∂k = 0``. Shape of
        ``rows``: (2, 5).
        """
        u, v, w, b = x[2], x[3], x[4], x[5]
        s0, s1, s2, s3, s4, s5 = seg[0], seg[1], seg[2], seg[3], seg[4], seg[5]
        dn0 = s0 * u + s1 * v + s2 * w
        de0 = s3 * u + s4 * v + s5 * w
        if b != self._b:  # δψ only changes at updates: cache its cosine and sine
            self._b, self.cb, self.sb = b, math.cos(b), math.sin(b)
        cb, sb = self.cb, self.sb
        dn = cb * dn0 + sb * de0
        de = cb * de0 - sb * dn0
        return dn, de, [[cb * s0 + sb * s3, cb * s1 + sb * s4, cb * s2 + sb * s5, de, 0.0],
                        [cb * s3 - sb * s0, cb * s4 - sb * s1, cb * s5 - sb * s2, -dn, 0.0]]

    def process_noise(self, seg: Seg) -> np.ndarray:
        """Q over ``seg``: the paper's plus the δψ and k random walks. Shape (7, 7)."""
        cfg = self.cfg
        Q = process_noise(seg, cfg.q_position_m2_s, cfg.q_velocity_m2_s3, self.n)
        Q[5, 5] = cfg.q_heading_bias_rad2_s * seg[6] + cfg.q_heading_bias_turn_rad2_rad * seg[7]
        Q[6, 6] = cfg.q_dvl_scale_1_s * seg[6]
        return Q

    # ----------------------------------------------------------- measurement updates

    def _apply(self, kind: str, x: np.ndarray, P: np.ndarray, z: np.ndarray, R: np.ndarray,
               inflate: np.ndarray | None) -> tuple[UpdateResult, tuple] | None:
        """One gated EKF update of (x, P); returns (result, (K, H)) or None if gated out.

        ``(K, H)`` is kept in the log for late fixes (``I - K H``, formed only then).
        """
        if inflate is not None:
            P = P + inflate
        if kind == "u":
            H = H_USBL
            res = update(x, P, z, R, H)
            gate = self.gate2
        else:
            k = x[6]
            H = np.zeros((3, 7))
            H[0, 2] = H[1, 3] = H[2, 4] = k
            H[:, 6] = x[2:5]
            res = update(x, P, z, R, H, hx=k * x[2:5])
            gate = self.gate3
        if inflate is None and res.nis > gate:
            return None
        return res, (res.K, H)

    def _gated(self, kind: str, x: np.ndarray, P: np.ndarray, z: np.ndarray, R: np.ndarray,
               ) -> tuple[UpdateResult, tuple] | None:
        """A gated update with re-acquisition after ``gate_reacquire_count`` rejections."""
        out = self._apply(kind, x, P, z, R, None)
        n_rej = self.usbl_rejects if kind == "u" else self.dvl_rejects
        if out is None:
            n_rej += 1
            if n_rej >= self.cfg.gate_reacquire_count:
                out = self._apply(kind, x, P, z, R, self._inflation(kind, x, z))
                n_rej = 0
        else:
            n_rej = 0
        if kind == "u":
            self.usbl_rejects = n_rej
        else:
            self.dvl_rejects = n_rej
        return out

    def _inflation(self, kind: str, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Covariance to add so a persistently disagreeing measurement is taken."""
        Qi = np.zeros((self.n, self.n))
        if kind == "u":
            y = z - x[0:2]
            Qi[0:2, 0:2] = np.outer(y, y) + np.eye(2) * float(y @ y)
        else:
            y = z / max(x[6], 0.5) - x[2:5]
            Qi[2:5, 2:5] = np.outer(y, y) + np.eye(3) * float(y @ y)
        return Qi

    def _live(self, kind: str, t: float, z: np.ndarray, R: np.ndarray) -> UpdateResult | None:
        """Commit the pending motion and apply an update now; log it."""
        Phi = self.commit()
        out = self._gated(kind, self.x, self.P, z, R)
        gain = None
        if out is not None:
            res, gain = out
            self.x, self.P, self._pl = res.x, res.P, None
        self.log.append([kind, t, gain, Phi, self.x, self.P])
        self._trim(t)
        return None if out is None else out[0]

    def update_dvl(self, t: float, z: tuple[float, float, float], R: np.ndarray,
                   ) -> UpdateResult | None:
        """DVL update ``h(x) = k [u v w]`` (eq. 13-14 with the scale state), χ²(3)-gated."""
        return self._live("d", t, np.asarray(z, dtype=float), R)

    def update_usbl(self, t: float, z: tuple[float, float], R: np.ndarray) -> UpdateResult | None:
        """USBL update (eq. 15-16), χ²(2)-gated, applied at the fix's time ``t``.

        A fix older than the newest motion piece is applied at ``t`` by rolling
        back (``_late``); one older than the history is dropped (None).
        """
        zz = np.asarray(z, dtype=float)
        if t >= self.t_end - LATE_TOLERANCE_S:
            return self._live("u", t, zz, R)
        return self._late(t, zz, R)

    # ----------------------------------------------------------------- history

    def _trim(self, t: float) -> None:
        """Forget updates older than ``history_s`` (the newest such becomes the base)."""
        horizon = t - self.cfg.history_s
        cut = -1
        for i, ev in enumerate(self.log):
            if ev[0] == "p":
                if ev[2] >= horizon:
                    break
            elif ev[1] < horizon:
                cut = i
            else:
                break
        if cut >= 0:
            ev = self.log[cut]
            self.base = (ev[1], ev[4], ev[5])
            del self.log[:cut + 1]

    def _late(self, t: float, z: np.ndarray, R: np.ndarray) -> UpdateResult | None:
        """Apply a late fix at its time of validity ``t``.

        Roll back to the last update before ``t`` (its stored posterior), propagate
        over the logged motion to ``t``, apply the fix, then re-propagate the
        correction through every later logged update with its stored transition
        Φ and factor ``I - K H`` (fixed gains: ``δx_i = M_i δx``, ``δP_i = M_i δP
        M_i^T``, ``M_i = (I - K_i H_i) Φ_i M_{i-1}``), which corrects every later
        posterior, the current state included.
        """
        log = self.log
        j = -1
        for i in range(len(log) - 1, -1, -1):
            if log[i][0] != "p" and log[i][1] <= t:
                j = i
                break
        if j < 0 and (t < self.base[0] or (log and log[0][0] == "p" and t < log[0][1])):
            return None  # older than the history: cannot be placed
        x0, P0 = (log[j][4], log[j][5]) if j >= 0 else (self.base[1], self.base[2])
        before: list = []
        after: list = []
        a1, a2 = new_segment(), new_segment()
        k = j + 1
        while k < len(log) and log[k][0] == "p":
            ev = log[k]
            t0, t1, seg = ev[1], ev[2], ev[3]
            if t1 <= t:
                before.append(ev)
                _add(a1, seg)
            elif t0 >= t:
                after.append(ev)
                _add(a2, seg)
            else:
                f = (t - t0) / (t1 - t0)
                first = [c * f for c in seg]
                second = [c - d for c, d in zip(seg, first, strict=True)]
                before.append(("p", t0, t, first))
                after.append(("p", t, t1, second))
                _add(a1, first)
                _add(a2, second)
            k += 1
        tail = log[k:]
        xs, Ps, Phi1 = self.propagate(x0, P0, a1)
        out = self._gated("u", xs, Ps, z, R)
        if out is None:
            return None
        res, gain = out
        self.rollbacks += 1
        new_log = [*log[:j + 1], *before, ["u", t, gain, Phi1, res.x, res.P], *after]
        if not tail:  # the fix falls inside the uncommitted motion
            self.x, self.P, self._pl = res.x, res.P, None
            self.pending = a2
            self.log = new_log
            return res
        dx, dP = res.x - xs, res.P - Ps
        M = self.propagate(res.x, res.P, a2)[2]
        first_update = True
        last = tail[0]
        for ev in tail:
            if ev[0] == "p":
                continue
            if first_update:
                ev[3] = M  # its interval now starts at the fix
                first_update = False
            elif ev[3] is not None:
                M = ev[3] @ M
            if ev[2] is not None:
                K, H = ev[2]
                M = M - K @ (H @ M)
            ev[4] = ev[4] + M @ dx
            ev[5] = ev[5] + M @ dP @ M.T
            last = ev
        self.x, self.P, self._pl = last[4], last[5], None
        self.log = new_log + tail
        self._trim(t)
        return res

    # ----------------------------------------------------------------- accessors

    def heading_bias(self) -> tuple[float, float]:
        """Heading bias δψ and its variance (rad, rad²)."""
        return float(self.x[5]), float(self.P[5, 5])

    def dvl_scale(self) -> float | None:
        """Residual DVL scale k (``Ṽ = k v``)."""
        return float(self.x[6])

    def state_names(self) -> tuple[str, ...]:
        """Names of the state components."""
        return ("n", "e", "u", "v", "w", "dpsi", "k")
