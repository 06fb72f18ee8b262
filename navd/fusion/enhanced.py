"""``enhanced`` mode: the paper's filter plus heading-error and DVL-scale states,
χ² gating, late-fix handling (roll back and re-propagate) and re-acquisition.

State ``x = [n e u v w b0 a1 b1 a2 b2 k]`` (11): the paper's eq. (10) plus
(none of it is in the paper; navd additions):

* ``β = [b0 a1 b1 a2 b2]`` (rad): the IMU heading error as a function of the
  IMU heading, ``ψ_IMU = ψ_true + δψ(ψ_IMU)`` with ``δψ(ψ) = f(ψ) · β`` (``heading``
  H1): b0 the part that does not depend on heading, a random walk that grows
  with time and, a little, with the angle turned (``q_heading_bias_*``); a1..b2
  the magnetic deviation's first and second harmonics, nearly constant
  (``q_deviation_rad2_s``) with a prior of a couple of degrees. Position is
  propagated with ``ψ_IMU - δψ``; since yaw is the outermost rotation of eq.
  (8), ``C_b^n(ψ - δψ) = Rz(-δψ) C_b^n(ψ)``, so a motion segment ``A`` (see
  ``models``) becomes ``R2(-δψ) A``, with δψ at the segment's heading.
* ``k`` (-): the residual DVL scale, ``Ṽ_DVL = k · [u v w] + noise`` (eq. 13-14
  with ``h(x) = k v``); ``k - 1`` is what ``δk`` left uncorrected (Table 3: 1 %).

Both become observable from USBL fixes: δψ rotates and k stretches the
DVL-integrated track against the acoustic positions (eq. 25-28, Table 2). The
harmonics separate from b0 only across headings: a lawnmower sees two (the
even and odd parts of δψ there are learned, the rest stays at its prior), a
rectangle four. A reverse-mode fix is re-resolved with navd's heading and so
depends on β too (``heading`` H3-H4); with a single beacon it cannot observe a
common heading error, so β are consider states of such a fix (``_apply``).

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
recovers instead of rejecting every fix thereafter, but only if those rejected
fixes agree with each other (their innovations are one offset: a real jump),
never on a burst of multipath outliers scattered around the truth.

Start-up (``_startup``): the position is not taken from the first fix, which may
be an outlier accepted under the large prior. Fixes are buffered as offsets
``z - p̂(t)`` from the dead-reckoned position at their time (an offset does not
change as the dead reckoning carries on), and the position is initialised when
``init_consensus_count`` of them agree (``history.consensus``): at their
information-weighted mean, with its covariance, so the very next fix is gated.
Until then ``initialised`` is False and the navigator reports no position; nor
does it after the consensus until the filter has aligned (``aligned_at``): three
agreeing fixes of a far station are still metres off across the line of sight,
and the position is reported only once its 1-sigma is below
``init_align_std_m``, or after ``init_align_max_s`` at most.

USBL noise (``models.usbl_noise``, in the navigator): with the station known
(a reverse fix's beacon, or ``usbl_station_ned_m`` for relay fixes) a fix's R
is the range/cross-range ellipse about it rather than the circle of ``std_m``.
"""

from __future__ import annotations

import math

import numpy as np

from navd.fusion.config import FusionConfig
from navd.fusion.ekf import UpdateResult, chi2_ppf, update
from navd.fusion.heading import (
    N_BIAS,
    Basis,
    UsblLin,
    basis,
    heading_error,
    heading_error_var,
    reverse_fix,
    segment_basis,
    usbl_bias_rows,
)
from navd.fusion.history import RollbackHistory, agree, consensus, position_at
from navd.fusion.models import Seg, new_segment, process_noise
from navd.fusion.paper import PaperFilter, _position_block
from navd.measurements import UsblFix

N_STATE = 11
IB = 5
"""Index of b0, the first heading-error state (β = x[IB:IB+5])."""
IK = IB + N_BIAS
"""Index of the DVL scale k."""
BETA = slice(IB, IK)
H_USBL = np.hstack([np.eye(2), np.zeros((2, N_STATE - 2))])
"""USBL rows of H for a fix that does not depend on heading: position only (eq. 16)."""

LATE_TOLERANCE_S = 1e-3
"""Fixes older than the newest motion piece by less than this are applied now."""


class EnhancedFilter(RollbackHistory, PaperFilter):
    """The 11-state EKF ``[n e u v w b0 a1 b1 a2 b2 k]`` with gating and a rollback history.

    Attributes:
        x: committed state, shape (11,).
        P: covariance, shape (11, 11).
        log: motion pieces ``("p", t0, t1, seg)`` and updates ``[kind, t, (K, H)
            or None if gated out, Φ since the previous update, x, P]`` since
            ``base``, oldest first.
        rollbacks: number of late fixes applied by rolling back.
    """

    n = N_STATE
    has_extras = True

    def __init__(self, cfg: FusionConfig) -> None:
        super().__init__(cfg)
        self.x[IK] = 1.0
        self.P[IB, IB] = math.radians(cfg.init_heading_bias_std_deg) ** 2
        for i in range(IB + 1, IB + N_BIAS):
            self.P[i, i] = math.radians(cfg.init_deviation_std_deg) ** 2
        self.P[IK, IK] = cfg.init_dvl_scale_std ** 2
        self.gate2 = chi2_ppf(cfg.gate_probability, 2)
        self.gate3 = chi2_ppf(cfg.gate_probability, 3)
        self.log: list = []
        self.base: tuple[float, np.ndarray, np.ndarray] = (-math.inf, self.x.copy(), self.P.copy())
        self.t_end = -math.inf
        self.usbl_rejects = 0
        self.dvl_rejects = 0
        self.rollbacks = 0
        self._b, self.cb, self.sb = 0.0, 1.0, 0.0
        self._f: Basis = (1.0, 0.0, 1.0, 0.0, 1.0)
        self.beta_frozen = False
        """Reverse fixes seen: β are consider states from then on (``_apply``)."""
        self._var_b = float(self.P[IB, IB] + self.P[IB + 2, IB + 2] + self.P[IB + 4, IB + 4])
        self.initialised = False
        """A position consensus was reached (before it, positions are meaningless)."""
        self.aligned = False
        """The alignment after the consensus is over: the position may be reported."""
        self._t_init: float | None = None
        self._boot: list[tuple[float, np.ndarray, np.ndarray]] = []
        self._rej: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.marks: list[tuple[float, bool]] = []
        """USBL fixes decided since the navigator last looked: (t, fused)."""

    # ------------------------------------------------------------------ time update

    def add_piece(self, t_end: float, seg: Seg, C: object) -> None:
        """Accumulate a closed motion piece and log it for rollbacks."""
        super().add_piece(t_end, seg, C)
        t0 = self.t_end if self.t_end > -math.inf else t_end - seg[6]
        self.log.append(("p", t0, t_end, seg))
        self.t_end = t_end

    def motion(self, x: list[float], seg: Seg) -> tuple[float, float, list[list[float]]]:
        """Position change ``R2(-δψ) A v`` and the position rows of ``Φ - I``.

        δψ = f(ψ_seg) · β (``heading`` H1) at the segment's heading;
        ``∂Δp/∂v = R2(-δψ) A``; ``∂Δp/∂δψ = (Δe, -Δn)``, so ``∂Δp/∂β = (Δe, -Δn) f``
        (H2); ``∂Δp/∂k = 0``. Shape of ``rows``: (2, 9).
        """
        u, v, w = x[2], x[3], x[4]
        s0, s1, s2, s3, s4, s5 = seg[0], seg[1], seg[2], seg[3], seg[4], seg[5]
        f = self._f = segment_basis(seg, self._f)
        b = x[5] + x[6] * f[1] + x[7] * f[2] + x[8] * f[3] + x[9] * f[4]
        dn0 = s0 * u + s1 * v + s2 * w
        de0 = s3 * u + s4 * v + s5 * w
        if b != self._b:  # cache δψ's cosine and sine (also used for the output velocity)
            self._b, self.cb, self.sb = b, math.cos(b), math.sin(b)
        cb, sb = self.cb, self.sb
        dn = cb * dn0 + sb * de0
        de = cb * de0 - sb * dn0
        _, f1, f2, f3, f4 = f
        return dn, de, [[cb * s0 + sb * s3, cb * s1 + sb * s4, cb * s2 + sb * s5,
                         de, de * f1, de * f2, de * f3, de * f4, 0.0],
                        [cb * s3 - sb * s0, cb * s4 - sb * s1, cb * s5 - sb * s2,
                         -dn, -dn * f1, -dn * f2, -dn * f3, -dn * f4, 0.0]]

    def process_noise(self, seg: Seg) -> np.ndarray:
        """Q over ``seg``: the paper's plus the β and k random walks. Shape (11, 11).

        b0 grows with time and angle turned, the harmonics with time only (see
        ``FusionConfig``).
        """
        cfg = self.cfg
        Q = process_noise(seg, cfg.q_position_m2_s, cfg.q_velocity_m2_s3, self.n)
        T = seg[6]
        Q[IB, IB] = cfg.q_heading_bias_rad2_s * T + cfg.q_heading_bias_turn_rad2_rad * seg[7]
        qd = cfg.q_deviation_rad2_s * T
        Q[6, 6] = Q[7, 7] = Q[8, 8] = Q[9, 9] = qd
        Q[IK, IK] = cfg.q_dvl_scale_1_s * T
        return Q

    def position_var(self, pl: list[list[float]], m0: list[float], m1: list[float],
                     ) -> tuple[float, float, float]:
        """Position block of ``Φ P Φ^T``, the β columns folded into one δψ column (H2).

        ``m0``/``m1`` from ``motion`` (whose basis ``f`` it reuses): their β part
        is ``(Δe, -Δn) f`` with ``f[0] = 1``, i.e. ``(Δe, -Δn)`` times δψ = f·β, whose
        covariances with the other states are ``P[:, β] f``.
        """
        _, f1, f2, f3, f4 = self._f  # f0 = 1; indices IB..IB+4 = 5..9 written out (hot path)
        pb = [p[5] + p[6] * f1 + p[7] * f2 + p[8] * f3 + p[9] * f4 for p in pl[:IK]]
        self._var_b = pb[5] = pb[5] + pb[6] * f1 + pb[7] * f2 + pb[8] * f3 + pb[9] * f4
        return _position_block(pl, m0[:4], m1[:4], pb[:6])

    # ----------------------------------------------------------- measurement updates

    def _apply(self, kind: str, x: np.ndarray, P: np.ndarray, z: np.ndarray, R: np.ndarray,
               inflate: np.ndarray | None, lin: UsblLin | None = None,
               ) -> tuple[UpdateResult, tuple] | None:
        """One gated EKF update of (x, P); returns (result, (K, H)) or None if gated out.

        ``(K, H)`` is kept in the log for late fixes (``I - K H``, formed only then).
        A reverse fix (``lin``) gets the β columns ``-J r f``, ``r = beacon - p̂``
        (``heading`` H4), and ``h(x) = p + H_β (β - β_lin)``: z was formed with
        ``β_lin``, so a prior with another β (a rolled-back one) predicts it to
        first order; only with ``reverse_heading_jacobian``, else the re-resolved
        fix is taken as a position (H = [I 0]). Either way, from the first reverse
        fix on, β are consider states of every update (``ekf.update``;
        ``beta_frozen``): the fixes cannot tell a heading error common to them and
        the dead reckoning (``heading``: a rigid turn about the beacon), and an
        EKF that let them, or the DVL pings correlated with them, move β gains
        spurious heading information from its linearisation (and from the IMU
        heading noise in the re-resolution) and drifts or diverges (seen: 10-15°).
        """
        if inflate is not None:
            P = P + inflate
        if kind == "u":
            if lin is None or not self.cfg.reverse_heading_jacobian:
                if lin is not None:
                    self.beta_frozen = True
                H = H_USBL
                res = update(x, P, z, R, H, consider=BETA if self.beta_frozen else None)
            else:
                (bn, be), f, b_lin = lin
                H = np.zeros((2, self.n))
                H[0, 0] = H[1, 1] = 1.0
                H[0, IB:IK], H[1, IB:IK] = usbl_bias_rows((bn - x[0], be - x[1]), f)
                self.beta_frozen = True
                res = update(x, P, z, R, H, hx=x[0:2] + H[:, IB:IK] @ (x[IB:IK] - b_lin),
                             consider=BETA)
            gate = self.gate2
        else:
            k = x[IK]
            H = np.zeros((3, self.n))
            H[0, 2] = H[1, 3] = H[2, 4] = k
            H[:, IK] = x[2:5]
            res = update(x, P, z, R, H, hx=k * x[2:5],
                         consider=BETA if self.beta_frozen else None)
            gate = self.gate3
        if inflate is None and res.nis > gate:
            return None
        return res, (res.K, H)

    def _gated(self, kind: str, x: np.ndarray, P: np.ndarray, z: np.ndarray, R: np.ndarray,
               lin: UsblLin | None = None) -> tuple[UpdateResult, tuple] | None:
        """A gated update with re-acquisition after ``gate_reacquire_count`` rejections.

        A USBL re-acquisition also needs the rejected fixes' innovations (the
        latest ``gate_reacquire_count``) to agree with each other: a jump of the
        truth away from the estimate moves them all alike, multipath does not.
        """
        out = self._apply(kind, x, P, z, R, None, lin)
        n_rej = self.usbl_rejects if kind == "u" else self.dvl_rejects
        n = self.cfg.gate_reacquire_count
        if out is None:
            n_rej += 1
            ok = n_rej >= n
            if kind == "u":
                rej = self._rej
                rej.append((self.t_end, z - x[0:2], R))
                del rej[:-n]
                ok = ok and len(rej) == n and all(
                    agree(a, b, self.gate2, self.cfg.q_position_m2_s)
                    for i, a in enumerate(rej) for b in rej[i + 1:])
            if ok:
                out = self._apply(kind, x, P, z, R, self._inflation(kind, x, z), lin)
                n_rej = 0
                self._rej = []
        else:
            n_rej = 0
            if kind == "u":
                self._rej = []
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
            y = z / max(x[IK], 0.5) - x[2:5]
            Qi[2:5, 2:5] = np.outer(y, y) + np.eye(3) * float(y @ y)
        return Qi

    def _live(self, kind: str, t: float, z: np.ndarray, R: np.ndarray,
              lin: UsblLin | None = None) -> UpdateResult | None:
        """Commit the pending motion and apply an update now; log it."""
        Phi = self.commit()
        out = self._gated(kind, self.x, self.P, z, R, lin)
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

    def resolve_fix(self, z: tuple[float, float], m: UsblFix, psi: float, psi_c: float,
                    ) -> tuple[tuple[float, float], UsblLin | None]:
        """A reverse fix re-resolved with navd's corrected heading ``psi_c`` (``heading``
        H3) and its dependence on β at IMU heading ``psi``; other fixes as given."""
        if m.beacon_ned_m is None or m.heading_used_rad is None:
            return z, None
        z = reverse_fix(z, m.position_ned_m, m.beacon_ned_m, m.heading_used_rad, psi_c)[0]
        return z, ((m.beacon_ned_m[0], m.beacon_ned_m[1]), basis(psi), self.x[IB:IK].copy())

    def update_usbl(self, t: float, z: tuple[float, float], R: np.ndarray,
                    lin: UsblLin | None = None) -> UpdateResult | None:
        """USBL update (eq. 15-16), χ²(2)-gated, applied at the fix's time ``t``.

        A fix older than the newest motion piece is applied at ``t`` by rolling
        back (``_late``); one older than the history is dropped (None). ``lin``:
        a re-resolved reverse fix's dependence on β (``heading`` H3-H4).
        """
        zz = np.asarray(z, dtype=float)
        if not self.initialised:
            self._startup(t, zz, R)
            return None
        live = t >= self.t_end - LATE_TOLERANCE_S
        res = self._live("u", t, zz, R, lin) if live else self._late(t, zz, R, lin)
        self.marks.append((t, res is not None))
        return res

    def _startup(self, t: float, z: np.ndarray, R: np.ndarray) -> None:
        """Buffer a fix as an offset from the dead reckoning; initialise on consensus.

        The offset ``z - p̂(t)`` uses the committed position at ``t`` (a live fix
        commits and logs itself as a gated-out update; a late one is interpolated
        between the logged updates, or dropped as rejected if older than them).
        On consensus (``history.consensus``) the position becomes ``p̂ + d̄`` with
        covariance ``cov(d̄)`` and no correlation with the other states, in the
        committed state and in every logged posterior alike (a constant shift
        of the position is exact for the dead reckoning), so later late fixes
        roll back onto initialised states. Fixes outside the consensus, or
        pushed out of the ``init_consensus_window``, are rejected.
        """
        cfg = self.cfg
        if t >= self.t_end - LATE_TOLERANCE_S:
            Phi = self.commit()
            p = self.x[0:2].copy()
            self.log.append(["u", t, None, Phi, self.x, self.P])
            self._trim(t)
        else:
            now = np.asarray(self.extrapolate(new_segment())[0])
            p = position_at(self.log, self.base, t, (self.t_end, now))
            if p is None:
                self.marks.append((t, False))
                return
        boot = self._boot
        boot.append((t, z - p, R))
        if len(boot) > cfg.init_consensus_window:
            self.marks.append((boot.pop(0)[0], False))
        found = consensus(boot, self.gate2, cfg.q_position_m2_s, cfg.init_consensus_count)
        if found is None:
            return
        members, d, cov = found
        self.marks += [(f[0], i in members) for i, f in enumerate(boot)]
        self._boot = []
        self.initialised = True

        def shift(x: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            x = x.copy()
            x[0:2] += d
            P = P.copy()
            P[0:2, :] = 0.0
            P[:, 0:2] = 0.0
            P[0:2, 0:2] = cov
            return x, P

        self.x, self.P = shift(self.x, self.P)
        self._pl = None
        self.base = (self.base[0], *shift(self.base[1], self.base[2]))
        for ev in self.log:
            if ev[0] != "p":
                ev[4], ev[5] = shift(ev[4], ev[5])

    def aligned_at(self, t: float) -> bool:
        """Whether the start-up is over at step time ``t``: the consensus was reached
        and then either the position's horizontal 1-sigma (the major semi-axis of its
        error ellipse, committed covariance) came below ``init_align_std_m`` or
        ``init_align_max_s`` passed since the first step that saw the consensus.

        The navigator asks at every step until it is True (latched), so the answer
        depends only on the measurements and the step times (deterministic).
        """
        if self.aligned or not self.initialised:
            return self.aligned
        cfg = self.cfg
        if self._t_init is None:
            self._t_init = t
        a, b, c = float(self.P[0, 0]), float(self.P[1, 1]), float(self.P[0, 1])
        major = 0.5 * (a + b) + math.sqrt(0.25 * (a - b) ** 2 + c * c)
        if major <= cfg.init_align_std_m ** 2 or t - self._t_init >= cfg.init_align_max_s:
            self.aligned = True
        return self.aligned

    # ----------------------------------------------------------------- accessors

    def heading_bias(self, psi: float = 0.0) -> tuple[float, float]:
        """Heading error δψ(ψ) = f(ψ)·β at IMU heading ``psi`` and its variance
        (rad, rad²), ``heading`` H1."""
        f = basis(psi)
        return (heading_error(self.x[IB:IK].tolist(), f),
                heading_error_var(self.P.tolist(), IB, f))

    def output_extras(self, x: list[float]) -> tuple[float, float, float]:
        """(δψ, its variance, k) for a solution, right after ``extrapolate(seg)``.

        δψ is taken at the heading of the extrapolated motion (pending + ``seg``),
        which ``motion`` and ``position_var`` evaluated already: the current
        heading to within the turn since the last DVL ping (under 0.5°, where the
        deviation changes by under 0.03°).
        """
        return self._b, self._var_b, x[IK]

    def dvl_scale(self) -> float | None:
        """Residual DVL scale k (``Ṽ = k v``)."""
        return float(self.x[IK])

    def state_names(self) -> tuple[str, ...]:
        """Names of the state components."""
        return ("n", "e", "u", "v", "w", "b0", "a1", "b1", "a2", "b2", "k")
