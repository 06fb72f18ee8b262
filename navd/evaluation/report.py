"""One evaluation: the solution's metrics and both baselines, as a dict or a table."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from navd.evaluation.baselines import dead_reckoning_metrics, usbl_metrics
from navd.evaluation.metrics import (
    PositionMetrics,
    SolutionMetrics,
    TruthTrack,
    solution_metrics,
    truth_track,
)
from navd.evaluation.navfile import NavFileError, Table, parse_origin


@dataclass(frozen=True, slots=True)
class Evaluation:
    """Everything ``navd evaluate`` reports."""

    solution: SolutionMetrics
    dead_reckoning: PositionMetrics
    usbl_raw: PositionMetrics
    track: TruthTrack
    mode: str
    log: str

    def as_dict(self) -> dict[str, Any]:
        """The ``--json`` object (NaN as None)."""
        doc: dict[str, Any] = {"mode": self.mode, "log": self.log, **self.solution.as_dict(),
                               "baselines": {"dvl_dead_reckoning": self.dead_reckoning.as_dict(),
                                             "usbl_raw": self.usbl_raw.as_dict()}}
        return _nan_to_none(doc)

    def table(self) -> str:
        """A human-readable table, the solution beside both baselines."""
        s, d, u = self.solution.position, self.dead_reckoning, self.usbl_raw
        rows = [
            ("samples", f"{s.n_samples}", f"{d.n_samples}", f"{u.n_samples}"),
            ("mean position error (m)", _f(s.mean_position_error_m), _f(d.mean_position_error_m),
             _f(u.mean_position_error_m)),
            ("max position error (m)", _f(s.max_position_error_m), _f(d.max_position_error_m),
             _f(u.max_position_error_m)),
            ("final position error (m)", _f(s.final_position_error_m),
             _f(d.final_position_error_m), _f(u.final_position_error_m)),
            ("final error / distance (%)", _f(100 * s.final_error_ratio, 3),
             _f(100 * d.final_error_ratio, 3), _f(100 * u.final_error_ratio, 3)),
            ("mean velocity error (m/s)", _f(self.solution.mean_velocity_error_mps, 4), "-", "-"),
            ("mean yaw error (deg)", _f(self.solution.mean_yaw_error_deg, 3), "-", "-"),
            ("time to first position (s)", _f(self.solution.first_position_s, 1), "-", "-"),
            ("position coverage (%)", _f(100 * self.solution.position_coverage, 2), "-", "-"),
        ]
        head = ("", "solution", "DVL-only DR", "raw USBL")
        w0 = max(len(r[0]) for r in rows)
        lines = [f"navd evaluate: mode {self.mode or '?'}, log {self.log or '?'}, "
                 f"duration {_f(self.solution.duration_s, 1)} s, "
                 f"distance travelled {_f(s.distance_m, 1)} m",
                 f"{head[0]:<{w0}}  {head[1]:>12}  {head[2]:>12}  {head[3]:>12}"]
        lines += [f"{r[0]:<{w0}}  {r[1]:>12}  {r[2]:>12}  {r[3]:>12}" for r in rows]
        return "\n".join(lines) + "\n"


def _f(x: float, digits: int = 2) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def _nan_to_none(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def evaluate(nav: Table, truth: Table) -> Evaluation:
    """Evaluate a NAV solution against truth.

    Raises:
        NavFileError: the two do not overlap in time.
    """
    track = truth_track(truth, parse_origin(nav.meta.get("origin")))
    sol = solution_metrics(track, nav)
    if sol.position.n_samples == 0:
        t0, t1 = track.span
        raise NavFileError(f"{nav.path} and {truth.path} do not overlap in time "
                           f"(truth {t0:.1f}..{t1:.1f} s)")
    t = nav["t"][track.covers(nav["t"])]
    span = (float(t[0]), float(t[-1]))
    return Evaluation(sol, dead_reckoning_metrics(track, nav, span), usbl_metrics(track, nav, span),
                      track, nav.meta.get("mode", ""), nav.meta.get("log", ""))
