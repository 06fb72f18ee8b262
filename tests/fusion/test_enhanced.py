"""``enhanced`` mode: bias/scale states, gating, late fixes, re-acquisition, timeouts, NEES."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from navd.fusion import FusionConfig, NavFlags, Navigator
from navd.fusion.ekf import chi2_ppf
from navd.measurements import UsblFix
from tests.fusion.simgen import errors, feed, make_run, replay


def test_enhanced_beats_paper_and_estimates_bias_and_scale() -> None:
    run = make_run(seed=11, duration_s=600.0, turn_deg=-180.0, leg_s=120.0, bias_deg=2.5,
                   usbl_latency_s=1.2)
    pe, en = errors(run, replay(run, "paper")), None
    sols = replay(run, "enhanced")
    en = errors(run, sols)
    assert en["mean"] < 0.5 * pe["mean"]
    assert en["yaw"] < 0.6
    assert sols[-1].dvl_scale == pytest.approx(run.dvl_scale, abs=0.006)
    assert sols[-1].flags & NavFlags.ENHANCED


def test_gate_rejects_30m_outlier_accepts_normal_fix() -> None:
    run = make_run(seed=5, duration_s=200.0)
    nav = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    s = feed(nav, run.measurements, 150.0)
    rej0 = s.sensors["usbl"].rejected
    acc0 = s.sensors["usbl"].accepted
    nav.add(UsblFix(s.t, s.t, (s.north_m + 30.0, s.east_m + 0.5, 5.0), std_m=1.0))
    s2 = nav.step(s.t + 0.01)
    assert s2.sensors["usbl"].rejected == rej0 + 1
    assert s2.flags & NavFlags.USBL_REJECTED
    assert s2.usbl_fix is not None
    assert abs(s2.north_m - s.north_m) < 0.5
    nav.add(UsblFix(s2.t, s2.t, (s2.north_m + 0.8, s2.east_m - 0.5, 5.0), std_m=1.0))
    s3 = nav.step(s2.t + 0.01)
    assert s3.sensors["usbl"].accepted == acc0 + 1
    assert not s3.flags & NavFlags.USBL_REJECTED


def test_late_fix_equals_on_time_fix() -> None:
    # Same noise draws; fixes 1.6 s late vs 0.05 s late, compared once both have them all.
    kw = dict(seed=6, duration_s=300.0, turn_deg=90.0, leg_s=60.0, usbl_gap=(280.0, 400.0))
    on_time = replay(make_run(usbl_latency_s=0.0, **kw), "enhanced")
    late = replay(make_run(usbl_latency_s=1.6, **kw), "enhanced")
    a, b = on_time[-1], late[-1]
    assert np.hypot(a.north_m - b.north_m, a.east_m - b.east_m) < 0.05
    assert a.heading_bias_deg == pytest.approx(b.heading_bias_deg, abs=0.05)
    assert a.var_n_m2 == pytest.approx(b.var_n_m2, rel=0.05)


def test_late_fix_inside_uncommitted_motion_is_exact() -> None:
    # No DVL update after the fix's time: the pending motion is split at the fix.
    run = make_run(seed=7, duration_s=100.0, dvl_gap=(75.0, 100.0), usbl_gap=(75.0, 100.0))
    late = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    feed(late, run.measurements, 80.0)
    on_time = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    s = feed(on_time, run.measurements, 79.0)
    fix = (s.north_m + 1.0, s.east_m - 1.0, 5.0)
    on_time.add(UsblFix(79.0, 79.0, fix, std_m=1.0))
    feed(on_time, run.measurements, 80.0, 79.0)
    n0 = late.filter.rollbacks
    late.add(UsblFix(79.0, 80.0, fix, std_m=1.0))
    a, b = on_time.step(80.02), late.step(80.02)
    assert late.filter.rollbacks == n0 + 1
    assert (b.north_m, b.east_m) == pytest.approx((a.north_m, a.east_m), abs=1e-3)
    assert b.var_n_m2 == pytest.approx(a.var_n_m2, rel=1e-3)


def test_fix_older_than_history_is_dropped() -> None:
    cfg = dataclasses.replace(FusionConfig(), history_s=2.0)
    run = make_run(seed=8, duration_s=60.0)
    nav = Navigator(cfg, "enhanced", (0.0, 0.0, 0.0))
    s = feed(nav, run.measurements, 50.0)
    rej = s.sensors["usbl"].rejected
    nav.add(UsblFix(s.t - 20.0, s.t, (s.north_m, s.east_m, 5.0), std_m=1.0))
    assert nav.step(s.t + 0.02).sensors["usbl"].rejected == rej + 1


def test_reacquires_after_consistent_rejections() -> None:
    # The fixes jump 40 m for good (e.g. a re-surveyed station): not locked out forever.
    run = make_run(seed=9, duration_s=240.0)
    ms = [m if not (isinstance(m, UsblFix) and m.t > 120.0) else
          m._replace(position_ned_m=(m.position_ned_m[0] + 40.0,
                                                 *m.position_ned_m[1:]))
          for m in run.measurements]
    nav = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    s = feed(nav, ms, 240.0)
    j = len(run.t) - 1
    assert s.north_m - run.north[j] == pytest.approx(40.0, abs=2.0)
    assert s.sensors["usbl"].rejected >= FusionConfig().gate_reacquire_count - 1


def test_timeouts_dead_reckoning_and_growing_covariance() -> None:
    run = make_run(seed=10, duration_s=200.0, usbl_gap=(100.0, 200.0), dvl_gap=(150.0, 200.0))
    nav = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    s1 = feed(nav, run.measurements, 99.0)
    assert s1.flags & NavFlags.USBL_AIDING
    assert not s1.flags & NavFlags.DEAD_RECKONING
    s2 = feed(nav, run.measurements, 130.0, 99.0)
    assert s2.flags & NavFlags.DEAD_RECKONING
    assert s2.flags & NavFlags.USBL_TIMEOUT
    assert s2.sensors["usbl"].state == "timeout"
    assert s2.var_n_m2 + s2.var_e_m2 > 2.0 * (s1.var_n_m2 + s1.var_e_m2)
    s3 = feed(nav, run.measurements, 190.0, 130.0)
    assert s3.flags & NavFlags.DVL_TIMEOUT
    assert not s3.flags & NavFlags.DVL_AIDING
    assert s3.var_u_m2_s2 > 10.0 * s2.var_u_m2_s2
    assert s3.var_n_m2 > s2.var_n_m2
    s4 = nav.step(191.0)  # IMU, DVL, depth all stop: nothing queued any more
    s5 = nav.step(195.0)
    assert s5.flags & NavFlags.IMU_TIMEOUT
    assert not s5.flags & NavFlags.IMU_OK
    assert s5.var_n_m2 > s4.var_n_m2


def test_nees_consistent_on_untuned_runs() -> None:
    # Monte Carlo ANEES of the horizontal position at well-separated epochs, on
    # trajectories/error settings the defaults were not tuned on.
    nees = []
    for seed in range(6):
        run = make_run(seed=100 + seed, duration_s=400.0, turn_deg=-180.0 if seed % 2 else 90.0,
                       leg_s=70.0 + 15 * seed, speed=1.0 + 0.15 * seed, bias_deg=-3.0 + seed,
                       deviation_deg=0.5 + 0.3 * seed, usbl_std=0.8 + 0.4 * seed,
                       usbl_latency_s=0.5 + 0.2 * seed, outlier_prob=0.02)
        sols = replay(run, "enhanced")
        for t in (160.0, 240.0, 320.0, 400.0):
            s = sols[round(t * 50) - 1]
            j = round(s.t * 100)
            e = np.array([s.north_m - run.north[j], s.east_m - run.east[j]])
            P = np.array([[s.var_n_m2, s.cov_ne_m2], [s.cov_ne_m2, s.var_e_m2]])
            nees.append(float(e @ np.linalg.solve(P, e)))
    n = len(nees)
    lo, hi = chi2_ppf(0.025, 2 * n) / n, chi2_ppf(0.975, 2 * n) / n
    assert lo <= float(np.mean(nees)) <= hi
