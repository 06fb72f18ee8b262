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
    assert s.flags & NavFlags.ALIGNING
    s = feed(nav, run.measurements, 3.5, 2.5)  # the third agrees (1 m fixes: aligned at once)
    assert not s.flags & NavFlags.ALIGNING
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


def _steps(nav: Navigator, ms: list, t_end: float, rate: float = 50.0) -> list:
    """Every step's solution over (0, t_end]."""
    out, t = [], 0.0
    while t < t_end - 1e-9:
        out.append(feed(nav, ms, t + 1.0 / rate, t, rate))
        t += 1.0 / rate
    return out


def _major_sigma(s) -> float:
    a, b, c = s.var_n_m2, s.var_e_m2, s.cov_ne_m2
    return math.sqrt(0.5 * (a + b) + math.sqrt(0.25 * (a - b) ** 2 + c * c))


def test_no_position_until_aligned() -> None:
    # 5 m fixes: three agree long before their mean is within 2 m.
    run = make_run(seed=37, duration_s=60.0, usbl_std=5.0)
    cfg = FusionConfig(init_align_std_m=2.0, init_align_max_s=120.0)
    sols = _steps(Navigator(cfg, "enhanced", (0.0, 0.0, 0.0)), run.measurements, 60.0)
    consensus = next(i for i, s in enumerate(sols) if s.sensors["usbl"].accepted > 0)
    first = next(i for i, s in enumerate(sols) if math.isfinite(s.north_m))
    assert first > consensus  # waited beyond the consensus...
    assert sols[first].sensors["usbl"].accepted > cfg.init_consensus_count  # ...for more fixes
    for s in sols[:first]:
        assert math.isnan(s.north_m)
        assert math.isnan(s.lat_deg)
        assert s.flags & NavFlags.ALIGNING
        assert not s.flags & NavFlags.DEAD_RECKONING
    for s in sols[consensus:first]:
        assert _major_sigma(s) > cfg.init_align_std_m
        assert s.flags & NavFlags.USBL_AIDING  # the fixes are fused meanwhile
    for s in sols[first:]:  # latched: reported from then on
        assert math.isfinite(s.north_m)
        assert math.isfinite(s.lat_deg)
        assert not s.flags & NavFlags.ALIGNING
    assert _major_sigma(sols[first]) <= cfg.init_align_std_m


def test_alignment_time_is_bounded() -> None:
    run = make_run(seed=38, duration_s=40.0, usbl_std=5.0)
    cfg = FusionConfig(init_align_std_m=0.01, init_align_max_s=12.0)  # never that good
    sols = _steps(Navigator(cfg, "enhanced", (0.0, 0.0, 0.0)), run.measurements, 40.0)
    consensus = next(s.t for s in sols if s.sensors["usbl"].accepted > 0)
    first = next(s.t for s in sols if math.isfinite(s.north_m))
    assert first == pytest.approx(consensus + cfg.init_align_max_s, abs=0.021)
    tn, te = _truth_at(run, first)
    s = next(s for s in sols if s.t == first)
    assert math.hypot(s.north_m - tn, s.east_m - te) < 4.0 * _major_sigma(s)


def test_sinks_send_no_fix_while_aligning() -> None:
    from navd.sinks.json_feed import feed_document
    from navd.sinks.nmea import Fix

    run = make_run(seed=39, duration_s=20.0, usbl_std=5.0)
    cfg = FusionConfig(init_align_std_m=0.01, init_align_max_s=60.0)
    s = feed(Navigator(cfg, "enhanced", (10.0, 20.0, 0.0)), run.measurements, 20.0)
    assert s.sensors["usbl"].accepted > 0
    assert s.flags & NavFlags.ALIGNING
    assert not Fix.from_solution(s).valid  # NMEA: q=0, V/N, empty position fields
    doc = feed_document(s, 0)
    assert doc["position"]["lat_deg"] is None
    assert doc["position"]["north_m"] is None
    assert "ALIGNING" in doc["flags"]
    assert "DEAD_RECKONING" not in doc["flags"]
