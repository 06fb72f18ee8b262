"""USBL fixes weighted as range/cross-range ellipses about the station (enhanced mode)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from navd.fusion import FusionConfig
from navd.fusion.models import usbl_noise
from navd.measurements import UsblFix
from tests.fusion.simgen import Run, errors, make_run, replay

STATION = (-150.0, 350.0, 0.5)


def _axes(R: np.ndarray) -> tuple[float, float, np.ndarray]:
    """(minor sigma, major sigma, unit minor axis) of a 2x2 covariance."""
    w, v = np.linalg.eigh(R)
    return math.sqrt(w[0]), math.sqrt(w[1]), v[:, 0]


def test_far_fix_is_tight_along_the_line_of_sight() -> None:
    fix = (100.0, 50.0, 2.0)
    R = usbl_noise(fix, (0.0, 0.0, 0.5), 5.0, None, 0.1, 0.002)
    lo, hi, axis = _axes(R)
    u = np.array([100.0, 50.0]) / math.hypot(100.0, 50.0)
    assert hi == pytest.approx(5.0)  # across: the fix's own std
    assert lo < 0.5  # along: range noise, sound speed, bearing and elevation terms
    assert abs(float(axis @ u)) == pytest.approx(1.0, abs=1e-9)  # minor axis = line of sight
    assert np.allclose(R, R.T)


def test_along_sigma_grows_with_range_and_never_exceeds_std() -> None:
    sig = [_axes(usbl_noise((h, 0.0, 2.0), (0.0, 0.0, 0.0), 0.02 * h, None, 0.1, 0.002))[0]
           for h in (50.0, 200.0, 800.0)]
    assert sig[0] < sig[1] < sig[2]
    assert sig[0] >= 0.1  # at least the range noise
    # Close to the station the bearing is unknown: the circle of std.
    for h in (0.0, 0.3, 2.0):
        R = usbl_noise((h, 0.0, 2.0), (0.0, 0.0, 0.0), 3.0, None, 0.1, 0.002)
        lo, hi, _ = _axes(R)
        assert hi == pytest.approx(3.0)
        assert lo == pytest.approx(3.0, rel=0.05)


def test_depth_offset_and_measured_range_widen_the_along_axis() -> None:
    flat = _axes(usbl_noise((30.0, 0.0, 0.5), (0.0, 0.0, 0.5), 1.0, None, 0.1, 0.0))[0]
    deep = _axes(usbl_noise((30.0, 0.0, 20.5), (0.0, 0.0, 0.5), 1.0, None, 0.1, 0.0))[0]
    unknown_depth = usbl_noise((30.0, 0.0, math.nan), (0.0, 0.0, 0.5), 1.0, None, 0.1, 0.0)
    by_range = _axes(usbl_noise((30.0, 0.0, math.nan), (0.0, 0.0, 0.5), 1.0,
                                math.hypot(30.0, 20.0), 0.1, 0.0))[0]
    assert deep > 2 * flat  # elevation error times the vertical offset
    assert np.all(np.isfinite(unknown_depth))
    assert by_range == pytest.approx(deep, rel=1e-6)  # the range knows the offset too


def _cross_range_fixes(run: Run, station: tuple[float, float, float], angle_std_deg: float,
                       seed: int) -> list:
    """The run's (near-exact) fixes with USBL errors about ``station``: 0.1 m in range,
    ``angle_std_deg`` times the range across, and that as the fix's ``std_m``."""
    rng = np.random.default_rng(seed)
    out = []
    for m in run.measurements:
        if isinstance(m, UsblFix):
            n, e, d = m.position_ned_m
            dn, de = n - station[0], e - station[1]
            h = math.hypot(dn, de)
            un, ue = dn / h, de / h
            sc = h * math.radians(angle_std_deg)
            a, c = rng.normal(0.0, 0.1), rng.normal(0.0, sc)
            m = m._replace(position_ned_m=(n + a * un - c * ue, e + a * ue + c * un, d),
                           std_m=math.hypot(0.1, sc))
        out.append(m)
    return out


def test_station_known_beats_the_circle_on_far_fixes() -> None:
    run = make_run(seed=51, duration_s=400.0, usbl_std=0.01)
    run = dataclasses.replace(run, measurements=_cross_range_fixes(run, STATION, 1.5, 7))
    circle = FusionConfig()
    ellipse = FusionConfig(usbl_station_ned_m=STATION)
    a, b = replay(run, "enhanced", circle), replay(run, "enhanced", ellipse)
    ea, eb = errors(run, a, 100.0), errors(run, b, 100.0)
    assert eb["mean"] < 0.7 * ea["mean"]
    assert eb["max"] < ea["max"]
    # The solution's own ellipse: tight towards the station, wide across.
    s = b[-1]
    R = np.array([[s.var_n_m2, s.cov_ne_m2], [s.cov_ne_m2, s.var_e_m2]])
    lo, hi, axis = _axes(R)
    u = np.array([np.interp(s.t, run.t, run.north) - STATION[0],
                  np.interp(s.t, run.t, run.east) - STATION[1]])
    assert lo < 0.5 * hi
    assert abs(float(axis @ u)) / np.linalg.norm(u) > 0.9


def test_paper_mode_keeps_the_circle() -> None:
    run = make_run(seed=52, duration_s=60.0)
    a = replay(run, "paper", FusionConfig())
    b = replay(run, "paper", FusionConfig(usbl_station_ned_m=STATION))
    assert a == b


def test_replay_of_a_simulated_log_knows_the_station() -> None:
    from types import SimpleNamespace

    from navd.commands.replay import _fusion_config

    scen = {"station": {"north_m": 250.0, "east_m": 150.0, "down_m": 0.5},
            "lever_arms": {"dvl_m": [0.0, 0.0, -0.05], "usbl_m": [0.5, 0.0, 0.05]}}
    assert _fusion_config(None, scen).usbl_station_ned_m == (250.0, 150.0, 0.5)
    assert _fusion_config(None, {}).usbl_station_ned_m is None
    # A --config is the vehicle's own: taken as it is (the daemon runs with the same).
    mine = FusionConfig()
    assert _fusion_config(SimpleNamespace(fusion=mine), scen) is mine
