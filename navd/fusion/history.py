"""The rollback history of ``enhanced`` mode: late USBL fixes at their time of validity.

Not in the paper (it applies every fix on arrival, eq. 22); a navd addition. The
filter logs its motion pieces ``("p", t0, t1, seg)`` and its updates ``[kind, t,
(K, H) or None if gated out, Φ since the previous update, x, P]`` for
``history_s``. A fix older than the newest piece is applied at its own time by
restoring the posterior of the last update before it, propagating over the
logged motion to the fix, updating, and carrying the correction through the
later updates with their stored Φ and gains (``_late``).
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING, Any

import numpy as np

from navd.fusion.config import FusionConfig
from navd.fusion.ekf import UpdateResult
from navd.fusion.heading import UsblLin
from navd.fusion.models import Seg, new_segment


def _add(acc: Seg, seg: Seg) -> None:
    """``acc += seg`` for motion segments."""
    for i in range(8):
        acc[i] += seg[i]


class RollbackHistory:
    """Mixin of ``EnhancedFilter``: the log, its trimming and late fixes.

    Attributes:
        log: motion pieces and updates since ``base``, oldest first (see module).
        base: (t, x, P) of the newest update forgotten, where the log starts.
        rollbacks: number of late fixes applied by rolling back.
    """

    cfg: FusionConfig
    x: np.ndarray
    P: np.ndarray
    _pl: list[list[float]] | None
    pending: Seg
    log: list
    base: tuple[float, np.ndarray, np.ndarray]
    rollbacks: int

    if TYPE_CHECKING:  # provided by the filter (PaperFilter.propagate, EnhancedFilter._gated)
        def propagate(self, x: np.ndarray, P: np.ndarray, seg: Seg,
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

        def _gated(self, kind: str, x: np.ndarray, P: np.ndarray, z: np.ndarray,
                   R: np.ndarray, lin: UsblLin | None = None,
                   ) -> tuple[UpdateResult, Any] | None: ...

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

    def _late(self, t: float, z: np.ndarray, R: np.ndarray,
              lin: UsblLin | None = None) -> UpdateResult | None:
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
        out = self._gated("u", xs, Ps, z, R, lin)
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


# ------------------------------------------------------------------ start-up consensus

def agree(a: tuple[float, np.ndarray, np.ndarray], b: tuple[float, np.ndarray, np.ndarray],
          gate: float, q_m2_s: float) -> bool:
    """Whether two position offsets ``(t, d, R)`` agree: ``Δd^T S^-1 Δd <= gate`` with
    ``S = R_a + R_b + q |t_a - t_b| I`` (their noises and the dead-reckoning drift
    between them)."""
    dd = a[1] - b[1]
    S = a[2] + b[2] + np.eye(2) * (q_m2_s * abs(a[0] - b[0]))
    return float(dd @ np.linalg.solve(S, dd)) <= gate


def consensus(fixes: list[tuple[float, np.ndarray, np.ndarray]], gate: float, q_m2_s: float,
              n_min: int) -> tuple[list[int], np.ndarray, np.ndarray] | None:
    """The largest set of mutually agreeing offsets ``(t, d, R)``, if it has ``n_min``.

    Each fix in turn is a candidate centre; its set is the fixes that agree with it
    (``agree``) and with every other member. The set's information-weighted mean
    ``d̄ = (Σ R^-1)^-1 Σ R^-1 d`` and its covariance ``(Σ R^-1)^-1`` are returned
    with the members' indices; ties go to the earlier candidate (deterministic).
    """
    best: list[int] = []
    for i, fi in enumerate(fixes):
        members = [i]
        for j, fj in enumerate(fixes):
            if j != i and agree(fi, fj, gate, q_m2_s) and all(
                    agree(fixes[k], fj, gate, q_m2_s) for k in members[1:]):
                members.append(j)
        if len(members) > len(best):
            best = sorted(members)
    if len(best) < n_min:
        return None
    info = sum(np.linalg.inv(fixes[i][2]) for i in best)
    cov = np.linalg.inv(info)
    mean = cov @ sum(np.linalg.solve(fixes[i][2], fixes[i][1]) for i in best)
    return best, mean, cov


def position_at(log: list, base: tuple[float, np.ndarray, np.ndarray], t: float,
                now: tuple[float, np.ndarray]) -> np.ndarray | None:
    """Position at ``t`` interpolated between the logged updates, the base and
    ``now`` (time, state), or None if ``t`` is outside them. Updates are 8 Hz or
    denser (DVL), so the linear interpolation is far inside a USBL fix's noise."""
    pts = [(base[0], base[1])] if base[0] > -np.inf else []
    pts += [(ev[1], ev[4]) for ev in log if ev[0] != "p"]
    pts.append(now)
    for (t0, x0), (t1, x1) in itertools.pairwise(pts):
        if t0 <= t <= t1:
            f = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
            return x0[0:2] + f * (x1[0:2] - x0[0:2])
    return None
