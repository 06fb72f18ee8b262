"""The two baselines every solution is compared with.

* **DVL-only dead reckoning** (``dr_north_m``/``dr_east_m``): the DVL velocity
  rotated by the attitude and integrated with no USBL, carried in the NAV file
  by the navigator. It shows what USBL aiding buys (paper Table 2: its error
  grows like Δψ·L and Δk·L).
* **Raw USBL fixes** (``usbl_t``/``usbl_north_m``/``usbl_east_m``): each fix
  against truth at its own time of validity. It shows what the filter buys over
  the acoustic positions alone.

Both are measured over the same span as the solution, so ``final_error_ratio``
divides by the same distance travelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from navd.evaluation.metrics import PositionMetrics, TruthTrack, position_errors, position_metrics
from navd.evaluation.navfile import Table


def dead_reckoning_metrics(track: TruthTrack, nav: Table,
                           span: tuple[float, float] | None = None) -> PositionMetrics:
    """Position metrics of the DVL-only dead-reckoning columns."""
    return position_metrics(track, nav["t"], nav["dr_north_m"], nav["dr_east_m"], span)


@dataclass(frozen=True, slots=True)
class UsblFixes:
    """The distinct raw USBL fixes found in a NAV file."""

    t: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray


def usbl_fixes(nav: Table) -> UsblFixes:
    """Distinct fixes (by time of validity), in time order."""
    t = nav["usbl_t"]
    ok = np.isfinite(t) & np.isfinite(nav["usbl_north_m"]) & np.isfinite(nav["usbl_east_m"])
    t, n, e = t[ok], nav["usbl_north_m"][ok], nav["usbl_east_m"][ok]
    if t.size:
        # A fix may be repeated in several epochs: keep its first appearance.
        _, first = np.unique(t, return_index=True)
        first.sort()
        t, n, e = t[first], n[first], e[first]
        order = np.argsort(t, kind="stable")
        t, n, e = t[order], n[order], e[order]
    return UsblFixes(t, n, e)


def usbl_metrics(track: TruthTrack, nav: Table,
                 span: tuple[float, float] | None = None) -> PositionMetrics:
    """Position metrics of the raw USBL fixes against truth at their time of validity."""
    fixes = usbl_fixes(nav)
    if not fixes.t.size:
        return PositionMetrics(0, math.nan, math.nan, math.nan, math.nan, math.nan)
    return position_metrics(track, fixes.t, fixes.north_m, fixes.east_m, span)


def usbl_errors(track: TruthTrack, nav: Table) -> tuple[np.ndarray, np.ndarray]:
    """Times and horizontal errors (m) of the raw USBL fixes (for plots)."""
    fixes = usbl_fixes(nav)
    return position_errors(track, fixes.t, fixes.north_m, fixes.east_m)
