"""The ``Navigator`` API: determinism, predict, ordering, status, output fields."""

from __future__ import annotations

import dataclasses
import math

import pytest

from navd.fusion import FusionConfig, NavFlags, Navigator
from navd.measurements import DepthSample, DvlVelocity, ImuSample, UsblFix
from tests.fusion.simgen import feed, make_run, replay


@pytest.mark.parametrize("mode", ["paper", "enhanced"])
def test_deterministic(mode: str) -> None:
    run = make_run(seed=21, duration_s=120.0, outlier_prob=0.05, usbl_latency_s=1.0)
    a, b = replay(run, mode), replay(run, mode)
    assert a == b  # bit-identical solutions, field by field


def test_predict_does_not_change_state() -> None:
    run = make_run(seed=22, duration_s=60.0)
    nav = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    s = feed(nav, run.measurements, 50.0)
    p = nav.predict(50.5)
    assert p.t == 50.5
    assert math.hypot(p.north_m - s.north_m, p.east_m - s.east_m) == pytest.approx(
        0.5 * math.hypot(s.vn_m_s, s.ve_m_s), rel=0.05)
    assert p.var_n_m2 >= s.var_n_m2
    again = nav.predict(50.0)
    assert (again.north_m, again.east_m, again.var_n_m2) == (s.north_m, s.east_m, s.var_n_m2)
    # Stepping afterwards is as if predict had never been called.
    other = Navigator(FusionConfig(), "enhanced", (0.0, 0.0, 0.0))
    feed(other, run.measurements, 50.0)
    assert feed(nav, run.measurements, 55.0, 50.0) == feed(other, run.measurements, 55.0, 50.0)


def test_out_of_order_arrival_is_sorted() -> None:
    run = make_run(seed=23, duration_s=30.0)
    ms = [m for m in run.measurements if m.t_rx <= 20.0]
    a = Navigator(FusionConfig(), "paper", (0.0, 0.0, 0.0))
    b = Navigator(FusionConfig(), "paper", (0.0, 0.0, 0.0))
    for m in ms:
        a.add(m)
    for i in range(0, len(ms) - 1, 2):  # swap neighbours
        b.add(ms[i + 1])
        b.add(ms[i])
    if len(ms) % 2:
        b.add(ms[-1])
    sa, sb = a.step(20.0), b.step(20.0)
    assert (sa.north_m, sa.east_m) == pytest.approx((sb.north_m, sb.east_m), abs=1e-9)


def test_only_measurements_received_by_t_are_used() -> None:
    nav = Navigator(FusionConfig(), "paper", (0.0, 0.0, 0.0))
    nav.add(ImuSample(0.0, 0.0, (0.0, 0.0, 0.0), roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0))
    nav.add(DepthSample(0.0, 5.0, 3.0))
    assert nav.step(1.0).down_m == 0.0
    assert nav.step(5.0).down_m == 3.0


def test_sensor_states_and_flags() -> None:
    # one fix initialises here (the consensus start-up has its own tests: test_startup.py)
    cfg = FusionConfig(init_consensus_count=1)
    nav = Navigator(cfg, "enhanced", (10.0, 20.0, 0.0))
    s = nav.step(0.0)
    assert {k: v.state for k, v in s.sensors.items()} == dict.fromkeys(
        ("imu", "dvl", "usbl", "depth"), "waiting")
    assert not s.flags & NavFlags.DEAD_RECKONING  # no position yet: nothing to dead-reckon
    assert math.isnan(s.north_m)
    nav.add(ImuSample(0.0, 0.01, (0.0, 0.0, 0.0), roll_rad=0.0, pitch_rad=0.0, yaw_rad=1.0))
    nav.add(DvlVelocity(0.0, 0.02, (1.0, 0.0, 0.0), valid=False))
    nav.add(DepthSample(0.0, 0.03, 2.0))
    nav.add(UsblFix(0.0, 0.04, (1.0, 2.0, 2.0), std_m=1.0))
    s = nav.step(0.05)
    states = {k: v.state for k, v in s.sensors.items()}
    assert states == {"imu": "valid", "dvl": "rejected", "usbl": "valid", "depth": "valid"}
    assert s.sensors["dvl"].rejected == 1
    assert s.sensors["usbl"].accepted == 1
    assert s.flags & NavFlags.IMU_OK
    assert s.flags & NavFlags.USBL_AIDING
    assert s.flags & NavFlags.DEPTH_OK
    assert s.flags & NavFlags.DVL_REJECTED
    assert s.usbl_fix is not None
    assert s.usbl_fix[0] == 0.0
    # Lever arm eq. (15) at yaw 1 rad: fix moved by -C l_USBL.
    assert s.usbl_fix[1] == pytest.approx(1.0 - 0.5 * math.cos(1.0))
    assert nav.step(0.1).usbl_fix is None
    s = nav.step(cfg.timeout_dvl_s + 1.0)
    assert s.flags & NavFlags.DVL_TIMEOUT
    assert s.flags & NavFlags.IMU_TIMEOUT
    assert s.sensors["dvl"].state == "timeout"


def test_solution_fields() -> None:
    run = make_run(seed=24, duration_s=120.0, yaw0_deg=350.0, leg_s=200.0)
    sols = replay(run, "enhanced")
    s = sols[-1]
    assert 0.0 <= s.yaw_deg < 360.0
    assert s.heading_bias_deg is not None
    assert s.dvl_scale is not None
    assert s.var_n_m2 > 0
    assert s.var_u_m2_s2 > 0
    assert s.yaw_std_deg > 0
    assert math.isfinite(s.dr_north_m)
    lat, lon, _ = Navigator(FusionConfig(), "paper", (59.0, 10.0, 0.0)).frame.to_geodetic(
        s.north_m, s.east_m, s.down_m)
    assert (s.lat_deg, s.lon_deg) == pytest.approx((lat, lon), abs=1e-9)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.north_m = 0.0  # type: ignore[misc]


def test_bad_mode_and_config() -> None:
    with pytest.raises(ValueError, match="mode"):
        Navigator(FusionConfig(), "kalman", (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="gate_probability"):
        FusionConfig(gate_probability=1.5)


def test_fast_constructor_builds_an_ordinary_solution() -> None:
    run = make_run(seed=25, duration_s=20.0)
    s = replay(run, "paper")[-1]
    again = type(s)(**dataclasses.asdict(s))
    assert again == s
    assert repr(again) == repr(s)



def _same(a: object, b: object) -> bool:
    """Equal, NaN equal to NaN (an enhanced solution has no position before alignment)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


@pytest.mark.parametrize("mode", ["paper", "enhanced"])
def test_a_solution_built_after_a_bare_step_is_the_one_step_would_have_returned(
        mode: str) -> None:
    """The daemon steps with ``solution=False`` and builds ``solution()`` only for the
    epochs an output sends (here a 10 Hz grid plus each epoch that fused or rejected
    a DVL report or USBL fix). Those solutions equal the ones of a navigator that
    built every epoch, but for one thing: a USBL fix taken on an epoch that was not
    built (a fix buffered before the start-up consensus counts as neither fused nor
    rejected) is reported on the next one that is, so no fix is lost from the output."""
    run = make_run(seed=24, duration_s=60.0, outlier_prob=0.05, usbl_latency_s=1.0)
    full = Navigator(FusionConfig(), mode, (0.0, 0.0, 0.0))
    lazy = Navigator(FusionConfig(), mode, (0.0, 0.0, 0.0))
    assert lazy.solution() is None  # before the first step
    ms = iter(sorted(run.measurements, key=lambda m: m.t_rx))
    nxt = next(ms, None)
    fixes_full: list[tuple[float, float, float]] = []
    fixes_lazy: list[tuple[float, float, float]] = []
    built = taken_before = 0
    for k in range(1, 60 * 50 + 1):
        t = k / 50.0
        while nxt is not None and nxt.t_rx <= t:
            full.add(nxt)
            lazy.add(nxt)
            nxt = next(ms, None)
        want = full.step(t)
        assert lazy.step(t, solution=False) is None
        taken = lazy.aiding_taken()
        assert taken == want.sensors.aiding_taken()
        if want.usbl_fix is not None:
            fixes_full.append(want.usbl_fix)
        if k % 5 == 0 or taken != taken_before:
            got = lazy.solution()
            assert got is not None
            built += 1
            for f in dataclasses.fields(got):
                if f.name != "usbl_fix":
                    assert _same(getattr(got, f.name), getattr(want, f.name)), (t, f.name)
            if want.usbl_fix is not None:  # a fix counted on this epoch: reported on it
                assert got.usbl_fix == want.usbl_fix
            if got.usbl_fix is not None:
                fixes_lazy.append(got.usbl_fix)
        taken_before = taken
    assert 600 < built < 3000
    assert len(fixes_full) > 30
    assert fixes_lazy == fixes_full  # every fix, in order, none twice
