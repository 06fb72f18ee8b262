"""``paper`` mode: the filter of Liu et al. (2024), section 3, as published.

State eq. (10) ``X = [x y u v w]``: x north, y east (NED, m), u v w the body
velocity (FRD, m/s). Eq. (11)-(12): ``Ẋ = F X + W`` with F built from the
latest IMU attitude; eq. (18): ``Φ = I + F Δt``; eq. (19): the EKF. Depth is
not a state (the depth sensor gives it). Measurements, applied when they
arrive (no latency handling, no gating, as in the paper):

* USBL, eq. (15)-(16): ``P̃ = P_raw - C_b^n l_USBL``, ``H(1) = [I2 0]``;
* DVL, eq. (13)-(14): ``Ṽ = δk V_raw - ω × l_DVL``, ``H(2) = [0 I3]``. Eq. (14)
  prints ``Z = [ũ w̃ ṽ]`` but its H selects (u, v, w) in that order, and
  eq. (21) has ``Z(2) = [u v w]``; the consistent order (u, v, w) is used.

Within one epoch the updates are sequential, USBL first then DVL (eq. 20-23).

Default noise (``FusionConfig``): R_USBL from the fix's ``std_m`` (else
``usbl_std_m`` = 2 m, SeaTrac X110 class), R_DVL (2 cm/s)² per axis (A125 class);
Q a body-velocity random walk (0.05 m/s)²/s plus (0.1 m)²/s on position, which
keeps the filter responsive through manoeuvres without trusting the DVL less
than it deserves.
"""

from __future__ import annotations

import math

import numpy as np

from navd.fusion.config import FusionConfig
from navd.fusion.ekf import UpdateResult, update
from navd.fusion.models import Seg, new_segment, process_noise
from navd.measurements import UsblFix

H_USBL = np.hstack([np.eye(2), np.zeros((2, 3))])
"""``H(1)`` of eq. (16)/(21)."""
H_DVL = np.hstack([np.zeros((3, 2)), np.eye(3)])
"""``H(2)`` of eq. (14)/(21), rows ordered u, v, w."""


def _position_block(P: list[list[float]], m0: list[float], m1: list[float],
                    pb: list[float] | None = None) -> tuple[float, float, float]:
    """(var_n, var_e, cov_ne) of ``G P G^T`` with ``G = [[1, 0, m0], [0, 1, m1]]``.

    Plain floats, for the columns 2-4 (u, v, w) and, with ``pb``, a heading
    error δψ as the fourth entry of ``m0``/``m1``; ``pb`` is its covariance with
    (n, e, u, v, w) and its variance (enhanced mode, ``heading`` H2). The DVL
    scale never moves the position. Args: P (n, n) as lists, m0/m1 of length 3
    (or 4 with ``pb``, length 6).
    """
    a0, a1, a2 = m0[0], m0[1], m0[2]
    b0, b1, b2 = m1[0], m1[1], m1[2]
    p0, p1, p2, p3, p4 = P[0], P[1], P[2][2:5], P[3][2:5], P[4][2:5]
    # w = Prr m (rows u, v, w)
    wa0 = p2[0] * a0 + p2[1] * a1 + p2[2] * a2
    wa1 = p3[0] * a0 + p3[1] * a1 + p3[2] * a2
    wa2 = p4[0] * a0 + p4[1] * a1 + p4[2] * a2
    wb0 = p2[0] * b0 + p2[1] * b1 + p2[2] * b2
    wb1 = p3[0] * b0 + p3[1] * b1 + p3[2] * b2
    wb2 = p4[0] * b0 + p4[1] * b1 + p4[2] * b2
    nn = P[0][0] + 2.0 * (a0 * p0[2] + a1 * p0[3] + a2 * p0[4]) + a0 * wa0 + a1 * wa1 + a2 * wa2
    ee = P[1][1] + 2.0 * (b0 * p1[2] + b1 * p1[3] + b2 * p1[4]) + b0 * wb0 + b1 * wb1 + b2 * wb2
    ne = (P[0][1] + a0 * p1[2] + a1 * p1[3] + a2 * p1[4] + b0 * p0[2] + b1 * p0[3] + b2 * p0[4]
          + a0 * wb0 + a1 * wb1 + a2 * wb2)
    if pb is not None and (m0[3] or m1[3]):
        a3, b3 = m0[3], m1[3]
        # terms with the δψ column: 2 m3 (P[i][δψ] + m·P[V][δψ]) + m3² Pδψδψ (V = u, v, w)
        sa = pb[0] + a0 * pb[2] + a1 * pb[3] + a2 * pb[4]
        sb = pb[1] + b0 * pb[2] + b1 * pb[3] + b2 * pb[4]
        nn += 2.0 * a3 * sa + a3 * a3 * pb[5]
        ee += 2.0 * b3 * sb + b3 * b3 * pb[5]
        ne += a3 * sb + b3 * sa + a3 * b3 * pb[5]
    return nn, ee, ne


class PaperFilter:
    """The five-state EKF of eq. (10)-(23).

    The state is committed lazily: motion is accumulated as segments
    (``models.Seg``) and propagated only before a measurement update, which is
    exactly the product of the per-epoch Φ of eq. (18) (see ``models``).

    Attributes:
        x: committed state ``[x y u v w]``, shape (5,).
        P: its covariance, shape (5, 5).
        pending: motion since ``x`` was committed.
    """

    n = 5
    has_extras = False

    def __init__(self, cfg: FusionConfig) -> None:
        self.cfg = cfg
        self.x = np.zeros(self.n)
        self.P = np.zeros((self.n, self.n))
        self.P[0, 0] = self.P[1, 1] = cfg.init_position_std_m ** 2
        self.P[2, 2] = self.P[3, 3] = self.P[4, 4] = cfg.init_velocity_std_m_s ** 2
        self.pending: Seg = new_segment()
        self._eye = np.eye(self.n)
        self._pl: list[list[float]] | None = None
        self._xl: list[float] = []

    # ------------------------------------------------------------------ time update

    def add_piece(self, t_end: float, seg: Seg, C: object) -> None:
        """Append a closed piece of motion (ending at ``t_end``) to the pending segment."""
        p = self.pending
        for i in range(8):
            p[i] += seg[i]

    def motion(self, x: list[float], seg: Seg) -> tuple[float, float, list[list[float]]]:
        """Position change over ``seg`` and the position rows of ``Φ - I`` (eq. 18).

        Returns:
            (Δnorth, Δeast, rows) with ``rows`` the columns 2.. of Φ's position
            rows, shape (2, n-2).
        """
        u, v, w = x[2], x[3], x[4]
        return (seg[0] * u + seg[1] * v + seg[2] * w, seg[3] * u + seg[4] * v + seg[5] * w,
                [seg[0:3], seg[3:6]])

    def process_noise(self, seg: Seg) -> np.ndarray:
        """Q over ``seg`` (see ``models.process_noise``). Shape (n, n)."""
        return process_noise(seg, self.cfg.q_position_m2_s, self.cfg.q_velocity_m2_s3, self.n)

    def propagate(self, x: np.ndarray, P: np.ndarray, seg: Seg,
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Eq. (19)'s time update over a motion segment: returns (x, P, Φ).

        ``Φ = I + [[0, A], [0, 0]]`` is eq. (18) composed over the segment (see
        ``models``); the mean moves by the same motion (for the linear paper
        model exactly ``Φ x``).
        """
        xl = x.tolist()
        dn, de, rows = self.motion(xl, seg)
        Phi = self._eye.copy()
        Phi[0:2, 2:] = rows
        xl[0] += dn
        xl[1] += de
        return np.array(xl), Phi @ P @ Phi.T + self.process_noise(seg), Phi

    def commit(self) -> np.ndarray | None:
        """Propagate ``x, P`` over the pending motion; returns Φ (None if no motion)."""
        seg = self.pending
        if seg[6] <= 0.0 and not (seg[0] or seg[3]):
            return None
        self.x, self.P, Phi = self.propagate(self.x, self.P, seg)
        self.pending = new_segment()
        self._pl = None
        return Phi

    def extrapolate(self, seg: Seg) -> tuple[list[float], tuple[float, float, float],
                                             tuple[float, float, float]]:
        """State and covariance summary over pending + ``seg``, without changing state.

        The position block of ``Φ P Φ^T + Q`` with ``Φ = [[I, M], [0, I]]`` is
        ``Ppp + M Prp + Ppr M^T + M Prr M^T``; it is evaluated in plain floats
        (numpy's call overhead would dominate at 50 Hz).

        Returns:
            (state as floats, (var_n, var_e, cov_ne), (var_u, var_v, var_w)).
        """
        p = self.pending
        tot = [p[0] + seg[0], p[1] + seg[1], p[2] + seg[2], p[3] + seg[3], p[4] + seg[4],
               p[5] + seg[5], p[6] + seg[6], p[7] + seg[7]]
        pl = self._pl
        if pl is None:
            self._xl = self.x.tolist()
            pl = self._pl = self.P.tolist()
        x = list(self._xl)
        dn, de, (m0, m1) = self.motion(x, tot)
        x[0] += dn
        x[1] += de
        T = tot[6]
        qv = self.cfg.q_velocity_m2_s3
        qp = self.cfg.q_position_m2_s * T + qv * T * T * T / 3.0
        qvT = qv * T
        vnn, vee, vne = self.position_var(pl, m0, m1)
        return (x, (vnn + qp, vee + qp, vne), (pl[2][2] + qvT, pl[3][3] + qvT, pl[4][4] + qvT))

    def position_var(self, pl: list[list[float]], m0: list[float], m1: list[float],
                     ) -> tuple[float, float, float]:
        """Position block of ``Φ P Φ^T`` for ``extrapolate`` (``_position_block``)."""
        return _position_block(pl, m0, m1)

    def resolve_fix(self, z: tuple[float, float], m: UsblFix, psi: float, psi_c: float,
                    ) -> tuple[tuple[float, float], object]:
        """The fix to fuse and its heading dependence: as given (the paper's USBL is
        at the surface, eq. 15-16); ``enhanced`` re-resolves reverse fixes."""
        return z, None

    # ----------------------------------------------------------- measurement updates

    def update_usbl(self, t: float, z: tuple[float, float], R: np.ndarray,
                    lin: object = None) -> UpdateResult | None:
        """First sequential sub-update, eq. (22): the USBL position (eq. 15-16).

        Args:
            t: time of the fix (unused: applied now, as in the paper).
            z: ``P̃_USBL`` (north, east), m.
            R: ``R(1)``, shape (2, 2).
            lin: unused (the enhanced mode's heading dependence of a reverse fix).
        """
        self.commit()
        res = update(self.x, self.P, np.asarray(z, dtype=float), R, H_USBL)
        self.x, self.P, self._pl = res.x, res.P, None
        return res

    def update_dvl(self, t: float, z: tuple[float, float, float], R: np.ndarray,
                   ) -> UpdateResult | None:
        """Second sequential sub-update, eq. (23): the DVL velocity (eq. 13-14).

        Args:
            t: time of the ping (unused).
            z: ``Ṽ_DVL`` (u, v, w), m/s.
            R: ``R(2)``, shape (3, 3).
        """
        self.commit()
        res = update(self.x, self.P, np.asarray(z, dtype=float), R, H_DVL)
        self.x, self.P, self._pl = res.x, res.P, None
        return res

    # ----------------------------------------------------------------- accessors

    def heading_bias(self, psi: float = 0.0) -> tuple[float, float]:
        """Heading bias estimate at IMU heading ``psi`` and its variance (rad, rad²):
        none in paper mode."""
        return 0.0, math.radians(self.cfg.imu_yaw_std_deg) ** 2

    def dvl_scale(self) -> float | None:
        """Residual DVL scale estimate: none in paper mode."""
        return None

    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, eq. (10)."""
        return ("x", "y", "u", "v", "w")
