"""``enhanced`` start-up: position by consensus of USBL fixes; re-acquisition only
on fixes that agree with each other."""

from __future__ import annotations

import math

import numpy as np
import pytest

from navd.fusion import FusionConfig, NavFlags, Navigator
from navd.measurements import UsblFix
from tests.fusion.simgen import Run, feed, make_run


def _displace(run: Run, times: dict[int, tuple[float, float]]) -> list:
    """The run's measurements with the fixes at whole seconds ``times`` moved by (dn, de)."""
    out = []
    for m in run.measurements:
        if isinstance(m, UsblFix) and round(m.t) in times and abs(m.t - round(m.t)) < 1e-6:
            dn, de = times[round(m.t)]
            p = m.position_ned_m
            m = m._replace(position_ned_m=(p[0] + dn, p[1] + de, p[2]))
        out.append(m)
    return out


def _truth_at(run: Run, t: float) -> tuple[float, float]:
    return float(np.interp(t, run.t, run.north)), float(np.interp(t, run.t, run.east))


def test_no_position_before_consensus() -> None:
    run = make_run(seed=31, duration_s=10.0)
    nav = Navigator(FusionConfig(), "enhanced", (10.0, 20.0, 0.0))
    s = feed(nav, run.measurements, 0.5)  # IMU, DVL, depth; no fix yet
    assert math.isnan(s.north_m)
    assert math.isnan(s.east_m)
    assert math.isnan(s.lat_deg)
    assert math.isnan(s.lon_deg)
    assert s.sensors["usbl"].state == "waiting"
    assert not s.flags & NavFlags.DEAD_RECKONING
    s = feed(nav, run.measurements, 2.5, 0.5)  # two fixes: not yet a consensus
    assert math.isnan(s.north_m)
    assert s.sensors["usbl"].state == "waiting"
    assert s.sensors["usbl"].accepted == s.sensors["usbl"].rejected == 0
    assert not s.flags & (NavFlags.DEAD_RECKONING | NavFlags.USBL_AIDING)
    s = feed(nav, run.measurements, 3.5, 2.5)  # the third agrees
    assert s.sensors["usbl"].accepted == 3
    assert s.sensors["usbl"].state == "valid"
    assert s.flags & NavFlags.USBL_AIDING
    tn, te = _truth_at(run, s.t)
    assert math.hypot(s.north_m - tn, s.east_m - te) < 3.0
    assert math.isfinite(s.lat_deg)


def test_paper_mode_start_up_unchanged() -> None:
    nav = Navigator(FusionConfig(), "paper", (10.0, 20.0, 0.0))
    s = nav.step(0.0)
    assert s.north_m == 0.0
    assert s.flags & NavFlags.DEAD_RECKONING


@pytest.mark.parametrize("which", [1, 2, 3])
def test_outlier_among_first_fixes_does_not_move_initial_position(which: int) -> None:
    run = make_run(seed=32, duration_s=12.0)
    clean = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    dirty = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    a = feed(clean, run.measurements, 12.0)
    b = feed(dirty, _displace(run, {which: (35.0, -20.0)}), 12.0)
    assert b.sensors["usbl"].rejected == a.sensors["usbl"].rejected + 1
    tn, te = _truth_at(run, b.t)
    assert math.hypot(b.north_m - tn, b.east_m - te) < 3.0
    # Only the outlier's own share of the consensus is missing: well under its 40 m.
    assert math.hypot(b.north_m - a.north_m, b.east_m - a.east_m) < 1.5


def test_single_outlier_right_after_start_up_is_rejected() -> None:
    run = make_run(seed=33, duration_s=12.0)
    a = feed(Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0)), run.measurements, 12.0)
    b = feed(Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0)),
             _displace(run, {4: (0.0, 25.0)}), 12.0)
    assert b.sensors["usbl"].rejected == a.sensors["usbl"].rejected + 1
    assert math.hypot(b.north_m - a.north_m, b.east_m - a.east_m) < 0.5


def test_multipath_burst_after_start_up_is_not_accepted() -> None:
    # Ten consecutive fixes 15-45 m off in scattered directions: all rejected,
    # although that is twice gate_reacquire_count rejections in a row.
    run = make_run(seed=34, duration_s=120.0)
    rng = np.random.default_rng(5)
    burst = {}
    for k in range(60, 70):
        r, a = rng.uniform(15.0, 45.0), rng.uniform(0.0, 2 * math.pi)
        burst[k] = (r * math.cos(a), r * math.sin(a))
    nav = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    ms = _displace(run, burst)
    s0 = feed(nav, ms, 59.5)
    worst = 0.0
    t = 59.5
    while t < 80.0:
        s = feed(nav, ms, t + 0.5, t)
        t += 0.5
        tn, te = _truth_at(run, s.t)
        worst = max(worst, math.hypot(s.north_m - tn, s.east_m - te))
    assert s.sensors["usbl"].rejected - s0.sensors["usbl"].rejected == 10
    assert worst < 2.0


def test_real_jump_is_reacquired() -> None:
    # The fixes move 40 m for good (a re-surveyed station): consistent, so taken.
    run = make_run(seed=35, duration_s=200.0)
    ms = [m._replace(position_ned_m=(m.position_ned_m[0] + 40.0, *m.position_ned_m[1:]))
          if isinstance(m, UsblFix) and m.t > 100.0 else m for m in run.measurements]
    nav = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    s = feed(nav, ms, 200.0)
    tn, _ = _truth_at(run, s.t)
    assert s.north_m - tn == pytest.approx(40.0, abs=2.0)
    assert s.sensors["usbl"].state == "valid"


def test_startup_is_deterministic() -> None:
    run = make_run(seed=36, duration_s=20.0, outlier_prob=0.3)
    a = feed(Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0)), run.measurements, 20.0)
    b = feed(Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0)), run.measurements, 20.0)
    assert (a.north_m, a.east_m, a.var_n_m2) == (b.north_m, b.east_m, b.var_n_m2)
