"""Accuracy metrics of a navigation solution against truth (paper section 4, Table 4).

The paper reports, per trajectory: the average and maximum horizontal position
error, the average velocity error, the average heading (yaw) error, the terminal
(end-point) deviation and its ratio to the total length travelled. Here truth is
interpolated linearly to the solution's epochs (yaw on the unwrapped angle, so a
359° → 1° step interpolates through 0°); epochs outside the truth's time span
are left out rather than extrapolated.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from navd.evaluation.navfile import NavFileError, Table, parse_origin


def wrap_deg(a: np.ndarray | float) -> np.ndarray:
    """Wrap angles (deg) to [-180, 180)."""
    return (np.asarray(a, dtype=float) + 180.0) % 360.0 - 180.0


def interp_angle_deg(t: np.ndarray, tp: np.ndarray, ap: np.ndarray) -> np.ndarray:
    """Interpolate angles ``ap`` (deg) sampled at ``tp`` to ``t``, wrap-safely.

    Returns:
        angles in [0, 360).
    """
    unwrapped = np.rad2deg(np.unwrap(np.deg2rad(ap)))
    return np.interp(t, tp, unwrapped) % 360.0


def path_length(tp: np.ndarray, n: np.ndarray, e: np.ndarray, t0: float, t1: float) -> float:
    """Horizontal length (m) of the piecewise-linear path ``(n, e)(tp)`` over ``[t0, t1]``."""
    inside = (tp > t0) & (tp < t1)
    ts = np.concatenate(([t0], tp[inside], [t1]))
    pn = np.interp(ts, tp, n)
    pe = np.interp(ts, tp, e)
    return float(np.sum(np.hypot(np.diff(pn), np.diff(pe))))


@dataclass(frozen=True, slots=True)
class TruthTrack:
    """Truth in the solution's local frame: horizontal position, velocity and yaw."""

    t: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray
    vn_m_s: np.ndarray
    ve_m_s: np.ndarray
    yaw_deg: np.ndarray

    @property
    def span(self) -> tuple[float, float]:
        """First and last truth time."""
        return float(self.t[0]), float(self.t[-1])

    def covers(self, t: np.ndarray) -> np.ndarray:
        """Mask of times inside the truth's span (no extrapolation)."""
        t0, t1 = self.span
        return (t >= t0) & (t <= t1) & np.isfinite(t)

    def position_at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Interpolated (north, east) at ``t``."""
        return np.interp(t, self.t, self.north_m), np.interp(t, self.t, self.east_m)

    def distance(self, t0: float, t1: float) -> float:
        """Distance travelled (m, truth path length) between ``t0`` and ``t1``."""
        return path_length(self.t, self.north_m, self.east_m, t0, t1)


def truth_track(truth: Table, nav_origin: tuple[float, float, float] | None = None) -> TruthTrack:
    """Truth columns as a ``TruthTrack`` in the frame of ``nav_origin``.

    If the solution's origin is known and differs from the truth's own origin
    (its ``# origin:`` line), truth north/east are recomputed from its lat/lon
    about ``nav_origin``; otherwise both are taken to share one local frame.

    Raises:
        NavFileError: fewer than two truth samples.
    """
    if len(truth) < 2:
        raise NavFileError(f"{truth.path}: need at least two truth samples")
    north, east = truth["north_m"], truth["east_m"]
    truth_origin = parse_origin(truth.meta.get("origin"))
    if (nav_origin is not None and "lat_deg" in truth and "lon_deg" in truth
            and (truth_origin is None
                 or max(abs(truth_origin[0] - nav_origin[0]),
                        abs(truth_origin[1] - nav_origin[1])) > 1e-9)):
        import pymap3d  # only needed when the frames differ

        h = nav_origin[2] - truth["down_m"] if "down_m" in truth else np.full(len(truth),
                                                                               nav_origin[2])
        north, east, _ = pymap3d.geodetic2ned(truth["lat_deg"], truth["lon_deg"], h, *nav_origin)
        north, east = np.asarray(north, float), np.asarray(east, float)
    return TruthTrack(truth["t"], north, east, truth["vn_m_s"], truth["ve_m_s"], truth["yaw_deg"])


def _mean(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if x.size else math.nan


def _max(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.max(x)) if x.size else math.nan


@dataclass(frozen=True, slots=True)
class PositionMetrics:
    """Horizontal position error statistics of one track against truth."""

    n_samples: int
    mean_position_error_m: float
    max_position_error_m: float
    final_position_error_m: float
    distance_m: float
    final_error_ratio: float

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (NaN kept; the JSON writer turns it into null)."""
        return asdict(self)


def position_errors(track: TruthTrack, t: np.ndarray, north: np.ndarray,
                    east: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal error (m) at each usable epoch, and those epochs' times.

    Usable: inside the truth's span with a finite position.
    """
    ok = track.covers(t) & np.isfinite(north) & np.isfinite(east)
    tn, te = track.position_at(t[ok])
    return t[ok], np.hypot(north[ok] - tn, east[ok] - te)


def position_metrics(track: TruthTrack, t: np.ndarray, north: np.ndarray,
                     east: np.ndarray, distance_span: tuple[float, float] | None = None
                     ) -> PositionMetrics:
    """Mean, max and final horizontal error, and final error / distance travelled.

    Args:
        track: truth.
        t, north, east: the estimate, shape (N,).
        distance_span: times over which the distance is measured (default: first
            to last usable epoch of this track).
    """
    tu, err = position_errors(track, t, north, east)
    if not err.size:
        return PositionMetrics(0, math.nan, math.nan, math.nan, math.nan, math.nan)
    t0, t1 = distance_span or (float(tu[0]), float(tu[-1]))
    dist = track.distance(t0, t1)
    final = float(err[-1])
    return PositionMetrics(int(err.size), _mean(err), _max(err), final, dist,
                           final / dist if dist > 0 else math.nan)


def velocity_errors(track: TruthTrack, t: np.ndarray, vn: np.ndarray,
                    ve: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Magnitude (m/s) of the horizontal velocity vector error, and its times."""
    ok = track.covers(t) & np.isfinite(vn) & np.isfinite(ve)
    tvn = np.interp(t[ok], track.t, track.vn_m_s)
    tve = np.interp(t[ok], track.t, track.ve_m_s)
    return t[ok], np.hypot(vn[ok] - tvn, ve[ok] - tve)


def yaw_errors(track: TruthTrack, t: np.ndarray, yaw_deg: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Signed yaw error (deg, estimate − truth, wrapped to [-180, 180)), and its times."""
    ok = track.covers(t) & np.isfinite(yaw_deg)
    ty = interp_angle_deg(t[ok], track.t, track.yaw_deg)
    return t[ok], wrap_deg(yaw_deg[ok] - ty)


@dataclass(frozen=True, slots=True)
class SolutionMetrics:
    """Table 4's figures for the navigation solution, and how much of the run has one.

    The position figures cover only the epochs that report a position; a solution
    that reports none while it starts up (``enhanced``: consensus and alignment)
    is judged by ``first_position_s`` and ``position_coverage`` as well:

    Attributes:
        first_position_s: time from the first epoch (inside the truth's span) to the
            first one with a position (s); NaN if there is none.
        position_coverage: fraction of the epochs (inside the truth's span) with a
            position, 0..1.
    """

    position: PositionMetrics
    mean_velocity_error_mps: float
    max_velocity_error_mps: float
    mean_yaw_error_deg: float
    max_yaw_error_deg: float
    duration_s: float
    first_position_s: float = math.nan
    position_coverage: float = math.nan

    def as_dict(self) -> dict[str, Any]:
        """Flat dict: position fields, velocity and yaw fields."""
        return {**self.position.as_dict(),
                "mean_velocity_error_mps": self.mean_velocity_error_mps,
                "max_velocity_error_mps": self.max_velocity_error_mps,
                "mean_yaw_error_deg": self.mean_yaw_error_deg,
                "max_yaw_error_deg": self.max_yaw_error_deg,
                "duration_s": self.duration_s,
                "first_position_s": self.first_position_s,
                "position_coverage": self.position_coverage}


def position_availability(track: TruthTrack, t: np.ndarray, north: np.ndarray,
                          east: np.ndarray) -> tuple[float, float]:
    """(time from the first epoch to the first with a position (s), fraction of epochs
    with a position), over the epochs inside the truth's span; (NaN, NaN) if none is."""
    inside = track.covers(t)
    ti = t[inside]
    if not ti.size:
        return math.nan, math.nan
    has = np.isfinite(north[inside]) & np.isfinite(east[inside])
    first = float(ti[int(np.argmax(has))] - ti[0]) if has.any() else math.nan
    return first, float(np.count_nonzero(has)) / ti.size


def solution_metrics(track: TruthTrack, nav: Table) -> SolutionMetrics:
    """Every section 4 metric of the NAV solution ``nav`` against ``track``."""
    t = nav["t"]
    pos = position_metrics(track, t, nav["north_m"], nav["east_m"])
    _, verr = velocity_errors(track, t, nav["vn_m_s"], nav["ve_m_s"])
    _, yerr = yaw_errors(track, t, nav["yaw_deg"])
    inside = t[track.covers(t)]
    duration = float(inside[-1] - inside[0]) if inside.size else math.nan
    first, coverage = position_availability(track, t, nav["north_m"], nav["east_m"])
    return SolutionMetrics(pos, _mean(verr), _max(verr), _mean(np.abs(yerr)),
                           _max(np.abs(yerr)), duration, first, coverage)
