"""``paper`` mode: eq. (10)-(23) as published, through the Navigator."""

from __future__ import annotations

import numpy as np
import pytest

from navd.fusion import FusionConfig, Navigator
from navd.fusion.paper import H_DVL, H_USBL, PaperFilter
from navd.measurements import DvlVelocity, ImuSample, UsblFix
from tests.fusion.simgen import errors, feed, make_run, replay


def test_measurement_matrices_eq16_eq14() -> None:
    x = np.arange(5.0)
    np.testing.assert_array_equal(H_USBL @ x, [0.0, 1.0])       # (x, y)
    np.testing.assert_array_equal(H_DVL @ x, [2.0, 3.0, 4.0])   # (u, v, w): eq. (21)'s order


def test_usbl_first_then_dvl_within_an_epoch() -> None:
    nav = Navigator(FusionConfig(), "paper", (0.0, 0.0, 0.0))
    calls: list[str] = []
    f = nav.filter
    orig_u, orig_d = f.update_usbl, f.update_dvl
    f.update_usbl = lambda *a: calls.append("usbl") or orig_u(*a)  # type: ignore[method-assign]
    f.update_dvl = lambda *a: calls.append("dvl") or orig_d(*a)  # type: ignore[method-assign]
    nav.add(ImuSample(0.0, 0.0, (0.0, 0.0, 0.0), roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0))
    nav.add(DvlVelocity(0.01, 0.01, (1.0, 0.0, 0.0)))
    nav.add(UsblFix(0.005, 0.015, (3.0, 4.0, 1.0), std_m=1.0))
    nav.step(0.02)
    assert calls == ["usbl", "dvl"]


def test_paper_filter_follows_eq19_by_hand() -> None:
    # One USBL update from the prior: K = P H^T (H P H^T + R)^-1 with P_pos = 100² I.
    cfg = FusionConfig()
    f = PaperFilter(cfg)
    R = np.eye(2) * 4.0
    res = f.update_usbl(0.0, (10.0, -5.0), R)
    k = 1e4 / (1e4 + 4.0)
    np.testing.assert_allclose(res.x[:2], [10.0 * k, -5.0 * k])
    assert res.P[0, 0] == pytest.approx(1e4 * 4.0 / (1e4 + 4.0))


def test_paper_mode_tracks_and_takes_depth_from_sensor() -> None:
    run = make_run(seed=3, duration_s=300.0, turn_deg=-180.0, leg_s=100.0)
    sols = replay(run, "paper")
    err = errors(run, sols)
    assert err["mean"] < 3.0
    assert all(s.down_m == 5.0 for s in sols[-100:])
    assert sols[-1].heading_bias_deg is None
    assert sols[-1].dvl_scale is None


def test_paper_mode_fuses_outliers() -> None:
    # No gating in the paper: a 30 m multipath fix pulls the solution.
    run = make_run(seed=4, duration_s=200.0)
    nav = Navigator(FusionConfig(), "paper", (0.0, 0.0, 0.0))
    before = feed(nav, run.measurements, 150.0)
    nav.add(UsblFix(150.0, 150.0, (before.north_m + 30.0, before.east_m, 5.0), std_m=1.0))
    after = nav.step(150.01)
    assert after.north_m - before.north_m > 1.0  # K ≈ P/(P+R): ~10 % of 30 m
    assert after.sensors["usbl"].rejected == 0
