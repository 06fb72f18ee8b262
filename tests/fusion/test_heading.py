"""Heading-error model (harmonic deviation) and reverse-USBL re-resolution (``heading``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from navd.fusion import FusionConfig
from navd.fusion.enhanced import IB, IK, EnhancedFilter
from navd.fusion.heading import (
    basis,
    heading_error,
    heading_error_var,
    reresolve,
    reverse_fix,
    segment_basis,
    usbl_bias_rows,
)
from navd.measurements import UsblFix
from tests.fusion.simgen import make_run, replay

D = math.radians


def test_harmonic_deviation_against_hand_values() -> None:
    # δψ(ψ) = b0 + a1 sin ψ + b1 cos ψ + a2 sin 2ψ + b2 cos 2ψ (H1), by hand at 30° and 135°.
    beta = [D(-3.0), D(1.5), D(1.0), D(0.5), D(-0.5)]
    # 30°: -3 + 1.5·0.5 + 1.0·0.866025 + 0.5·0.866025 - 0.5·0.5 = -1.200962°
    assert math.degrees(heading_error(beta, basis(D(30.0)))) == pytest.approx(-1.200962, abs=1e-6)
    # 135°: -3 + 1.5·0.707107 - 1.0·0.707107 + 0.5·(-1) - 0.5·0 = -3.146447°
    assert math.degrees(heading_error(beta, basis(D(135.0)))) == pytest.approx(-3.146447, abs=1e-6)
    assert basis(0.0) == pytest.approx((1.0, 0.0, 1.0, 0.0, 1.0))
    # A motion segment's heading comes from its integrated C_b^n rows (eq. 8).
    yaw, pitch = D(250.0), D(4.0)
    seg = [math.cos(yaw) * math.cos(pitch) * 0.1, 0.0, 0.0,
           math.sin(yaw) * math.cos(pitch) * 0.1, 0.0, 0.0, 0.1, 0.0]
    assert segment_basis(seg, basis(0.0)) == pytest.approx(basis(yaw))
    assert segment_basis([0.0] * 8, basis(1.0)) == basis(1.0)  # no motion: keep the last
    # Var(f·β) = f^T P f
    rng = np.random.default_rng(1)
    A = rng.normal(size=(11, 11))
    P = A @ A.T
    f = basis(D(77.0))
    fv = np.array(f)
    assert heading_error_var(P.tolist(), IB, f) == pytest.approx(fv @ P[IB:IK, IB:IK] @ fv)


def test_filter_prior_and_output_use_the_harmonics() -> None:
    cfg = FusionConfig()
    flt = EnhancedFilter(cfg)
    assert flt.state_names() == ("n", "e", "u", "v", "w", "b0", "a1", "b1", "a2", "b2", "k")
    flt.x[IB:IK] = [D(1.0), D(2.0), 0.0, 0.0, D(-1.0)]
    b, var = flt.heading_bias(D(90.0))  # 1 + 2·1 - 1·cos 180° = 4°
    assert math.degrees(b) == pytest.approx(4.0)
    prior = D(cfg.init_heading_bias_std_deg) ** 2 + 2 * D(cfg.init_deviation_std_deg) ** 2
    assert var == pytest.approx(prior)  # f(90°) = [1, 1, 0, 0, -1]


def test_deviation_learned_at_two_visited_headings() -> None:
    # Lawnmower-like legs at 10° and 190° (turns of 30 s), a first-harmonic deviation of
    # 3°: through the turn onto 190° and 30 s on, the heading error the second time
    # is much smaller than the first time (one random-walk bias re-learns it each time:
    # its ratio is ~1 on these runs).
    ratios = []
    for seed in (21, 22, 23):
        run = make_run(seed=seed, duration_s=600.0, turn_deg=-180.0, leg_s=120.0,
                       bias_deg=1.0, deviation_deg=3.0, usbl_std=2.0, usbl_latency_s=1.0,
                       turn_rate_deg_s=6.0)
        sols = replay(run, "enhanced")
        ts = np.array([s.t for s in sols])
        yaw = np.radians([s.yaw_deg for s in sols])
        ty = np.interp(ts, run.t, run.yaw)
        err = np.degrees(np.abs((yaw - ty + np.pi) % (2 * np.pi) - np.pi))
        first = err[(ts >= 120.0) & (ts < 180.0)].mean()   # turns onto 190°: 120 s, 420 s
        second = err[(ts >= 420.0) & (ts < 480.0)].mean()
        assert first > 1.0
        ratios.append(second / first)
    assert max(ratios) < 0.6
    assert float(np.mean(ratios)) < 0.5


def test_reresolution_against_hand_rotation() -> None:
    # The X150 said the beacon is 100 m north of it with heading 32°; navd's corrected
    # heading is 30°: r_c = R2(-2°) (100, 0) = (99.939083, -3.489950) (H3).
    rel = reresolve((100.0, 0.0), D(30.0), D(32.0))
    assert rel == pytest.approx((99.939083, -3.489950), abs=1e-6)
    beacon = (250.0, 150.0, 20.0)
    head = (150.0, 150.0, 3.0)
    z, r = reverse_fix((149.5, 150.2), head, beacon, D(32.0), D(30.0))
    # the head moves by r - r_c = (0.060917, 3.489950); z (after eq. 15) by as much
    assert r == pytest.approx(rel)
    assert z == pytest.approx((149.5 + 0.060917, 150.2 + 3.489950), abs=1e-6)


def test_reverse_jacobian_matches_finite_difference() -> None:
    # ∂(beacon - r_c)/∂β = -J r f for the fix as navd forms it (H4), at r = beacon - p.
    beacon, head, hu = (250.0, 150.0, 20.0), (40.0, -60.0, 3.0), D(100.0)
    psi = D(97.0)
    f = basis(psi)
    beta = np.array([D(1.0), D(0.5), D(-0.3), D(0.2), D(0.1)])

    def z_of(b: np.ndarray) -> np.ndarray:
        return np.array(reverse_fix((0.0, 0.0), head, beacon, hu, psi - float(np.dot(f, b)))[0])

    h = 1e-7
    num = np.column_stack([(z_of(beta + h * e) - z_of(beta - h * e)) / (2 * h) for e in np.eye(5)])
    r = reverse_fix((0.0, 0.0), head, beacon, hu, psi - float(np.dot(f, beta)))[1]
    # z formed with the estimate moves with +J r_c f; the model row for the true β is its negative
    assert -num == pytest.approx(np.array(usbl_bias_rows(r, f)), abs=1e-4)


def _reverse_run(seed: int) -> tuple:
    """A run whose fixes the vehicle's X150 resolved with a compass 3° off."""
    run = make_run(seed=seed, duration_s=500.0, turn_deg=90.0, leg_s=100.0, bias_deg=0.5,
                   deviation_deg=0.3, usbl_std=0.3)
    beacon, err = (250.0, 150.0, 20.0), D(3.0)
    ms = []
    for m in run.measurements:
        if isinstance(m, UsblFix):
            j = round(m.t * 100)
            p = m.position_ned_m
            rel = reresolve((beacon[0] - p[0], beacon[1] - p[1]), err, 0.0)
            m = m._replace(position_ned_m=(beacon[0] - rel[0], beacon[1] - rel[1], p[2]),
                           beacon_ned_m=beacon, heading_used_rad=float(run.yaw[j]) + err)
        ms.append(m)
    run.measurements = ms
    return run


@pytest.mark.parametrize("jacobian", [False, True])
def test_reverse_fix_is_re_resolved_in_enhanced_mode_only(jacobian: bool) -> None:
    run = _reverse_run(31)
    cfg = FusionConfig(reverse_heading_jacobian=jacobian)
    sols = {mode: replay(run, mode, cfg) for mode in ("paper", "enhanced")}
    plain = [m._replace(beacon_ned_m=None, heading_used_rad=None) if isinstance(m, UsblFix)
             else m for m in run.measurements]
    plain_run = type(run)(run.t, run.north, run.east, run.yaw, run.bias, plain)
    as_given = replay(plain_run, "enhanced")
    j = np.array([round(s.t * 100) for s in sols["paper"]])
    m = j > 6000

    def err(ss: list) -> float:
        n = np.array([s.north_m for s in ss])
        e = np.array([s.east_m for s in ss])
        return float(np.hypot(n - run.north[j], e - run.east[j])[m].mean())

    # paper mode takes the fix as given, whatever the extra fields say
    paper_plain = replay(plain_run, "paper", cfg)
    assert [(s.north_m, s.east_m) for s in paper_plain[::500]] == [
        (s.north_m, s.east_m) for s in sols["paper"][::500]]
    assert err(sols["enhanced"]) < 0.5 * err(as_given)
    assert err(sols["enhanced"]) < 0.5 * err(sols["paper"])
