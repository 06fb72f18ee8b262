"""Each error model's statistics match its parameters on a seeded run."""

from __future__ import annotations

import numpy as np
import pytest

from navd.measurements import DvlVelocity, ImuSample, UsblFix
from navd.sim import SimResult, load_scenario, simulate
from navd.sim.dvl import true_dvl_velocity
from navd.sim.imu import heading_deviation
from navd.sim.usbl import head_positions


def _of(res: SimResult, cls: type) -> list:
    return [m for m in res.measurements if isinstance(m, cls)]


def test_measurements_sorted_and_causal(relay_run: SimResult) -> None:
    t_rx = np.array([m.t_rx for m in relay_run.measurements])
    assert np.all(np.diff(t_rx) >= 0)
    assert all(m.t <= m.t_rx for m in relay_run.measurements)


def test_dvl_scale_noise_and_validity(relay_run: SimResult) -> None:
    sc = relay_run.scenario
    dvl = _of(relay_run, DvlVelocity)
    t = np.array([m.t for m in dvl])
    v = np.array([m.velocity_body_m_s for m in dvl])
    ok = np.array([m.valid for m in dvl])
    truth = true_dvl_velocity(sc, relay_run.truth, t)
    resid = v - (1 + sc.dvl.scale_error) * truth
    good = ok & np.all(np.abs(resid) < 0.06, axis=1)  # drop spikes
    scale = np.sum(v[good] * truth[good]) / np.sum(truth[good] ** 2)
    assert scale - 1 == pytest.approx(0.0101, abs=5e-4)  # Table 3: 1.01 %
    assert np.std(resid[good]) == pytest.approx(sc.dvl.noise_m_s, rel=0.05)
    assert 1 - ok.mean() == pytest.approx(sc.dvl.invalid_prob, abs=0.004)
    spikes = ok & ~good
    assert 0 < spikes.sum() < 4 * sc.dvl.spike_prob * len(dvl) + 5
    period = np.diff(t)
    assert np.median(period) == pytest.approx(1 / sc.dvl.rate_hz, rel=0.02)
    assert period.max() > 1.0  # dropout bursts leave gaps
    lat = np.array([m.t_rx - m.t for m in dvl])
    assert np.median(lat) == pytest.approx(sc.dvl.processing_s + sc.dvl.link.latency_s, abs=0.01)


def _tangential_errors(res: SimResult, fixes: list[UsblFix]) -> tuple[np.ndarray, np.ndarray]:
    sc = res.scenario
    t = np.array([f.t for f in fixes])
    meas = np.array([f.position_ned_m for f in fixes])
    head, _ = head_positions(sc, res.truth, t)
    st = np.array([sc.station.north_m, sc.station.east_m])
    r = head[:, :2] - st
    err = meas[:, :2] - head[:, :2]
    tang = (r[:, 0] * err[:, 1] - r[:, 1] * err[:, 0]) / np.sum(r ** 2, axis=1)  # rad
    return tang, np.hypot(err[:, 0], err[:, 1])


@pytest.mark.parametrize("run", ["relay_run", "reverse_run"])
def test_usbl_angle_outliers_misses(run: str, request: pytest.FixtureRequest) -> None:
    res: SimResult = request.getfixturevalue(run)
    sc, dev = res.scenario, res.devices.usbl
    fixes = _of(res, UsblFix)
    assert len(fixes) == int(dev.ok.sum())
    assert 1 - dev.ok.mean() == pytest.approx(sc.usbl.miss_prob, abs=0.02)
    outl = dev.outlier[dev.ok]
    assert outl.mean() == pytest.approx(sc.usbl.outlier_prob, abs=0.012)
    tang, herr = _tangential_errors(res, fixes)
    if sc.usbl.mode == "reverse":  # the X150's AHRS heading bias rotates the fix
        tang = tang - np.radians(sc.usbl.ahrs_heading_bias_deg)
        assert np.degrees(np.median(tang)) == pytest.approx(0.0, abs=0.2)
    angle_std = np.degrees(np.std(tang[~outl]))
    expected = np.hypot(sc.usbl.angle_std_deg, sc.usbl.ahrs_heading_noise_deg) \
        if sc.usbl.mode == "reverse" else sc.usbl.angle_std_deg
    assert angle_std == pytest.approx(expected, rel=0.1)  # Table 3: ~1 deg
    assert np.min(herr[outl]) > 0.5 * sc.usbl.outlier_min_m
    assert np.median(herr[~outl]) < np.median(herr[outl]) / 3


def test_usbl_latency(relay_run: SimResult, reverse_run: SimResult) -> None:
    relay = np.array([f.t_rx - f.t for f in _of(relay_run, UsblFix)])
    assert np.all(relay > 1.0)  # fix relayed down through a DAT packet (18 B x 80 ms)
    reverse = np.array([f.t_rx - f.t for f in _of(reverse_run, UsblFix)])
    assert np.all((reverse > 0) & (reverse < 0.1))


def test_imu_heading_error_model(relay_run: SimResult) -> None:
    sc, tr = relay_run.scenario, relay_run.truth
    imu = _of(relay_run, ImuSample)
    yaw_true = np.radians(tr.yaw_deg)
    yaw = np.array([m.yaw_rad for m in imu])
    err = np.angle(np.exp(1j * (yaw - yaw_true))) - heading_deviation(yaw_true,
                                                                      sc.imu.deviation_deg)
    first = tr.t < 60
    assert np.degrees(err[first].mean()) == pytest.approx(sc.imu.heading_bias_deg, abs=0.1)
    white = np.degrees(np.std(np.diff(err))) / np.sqrt(2)
    assert white == pytest.approx(sc.imu.heading_noise_deg, rel=0.1)
    roll = np.array([m.roll_rad for m in imu])
    assert np.degrees(np.mean(roll - np.radians(tr.roll_deg))) == pytest.approx(
        sc.imu.roll_bias_deg, abs=0.01)


def test_imu_inertial_noise(relay_run: SimResult) -> None:
    sc, tr = relay_run.scenario, relay_run.truth
    imu = _of(relay_run, ImuSample)
    gyro = np.array([m.gyro_body_rad_s for m in imu])
    g_err = gyro - tr.gyro_body_rad_s
    expected = np.radians(sc.imu.gyro_noise_deg_s_sqrt_hz) * np.sqrt(sc.imu.rate_hz)
    assert np.std(g_err, axis=0) == pytest.approx([expected] * 3, rel=0.03)
    bias = np.degrees(np.mean(g_err, axis=0)) * 3600  # deg/h
    assert np.all(np.abs(bias) < 4 * sc.imu.gyro_bias_instability_deg_h)
    acc = np.array([m.accel_body_m_s2 for m in imu])
    assert np.mean(acc[:, 2]) == pytest.approx(-sc.environment.gravity_m_s2, abs=0.01)
    a_std = np.std(np.diff(acc[:1000], axis=0), axis=0) / np.sqrt(2)
    assert a_std == pytest.approx([80e-6 * 9.80665 * 10] * 3, rel=0.15)


def test_lever_arms_without_noise() -> None:
    quiet = {"dvl": {"noise_m_s": 0.0, "scale_error": 0.0, "spike_prob": 0.0,
                     "invalid_prob": 0.0, "dropout_prob": 0.0},
             "usbl": {"range_std_m": 0.0, "angle_std_deg": 0.0, "outlier_prob": 0.0,
                      "miss_prob": 0.0}, "duration_s": 200.0,
             "lever_arms": {"dvl_m": [0.0, 0.3, -0.05]}}
    res = simulate(load_scenario("rectangle", quiet), seed=3)
    sc, tr = res.scenario, res.truth
    dvl = _of(res, DvlVelocity)
    t = np.array([m.t for m in dvl])
    v = np.array([m.velocity_body_m_s for m in dvl])
    body = np.stack([np.interp(t, tr.t, c) for c in (tr.u_m_s, tr.v_m_s, tr.w_m_s)], axis=1)
    w = np.stack([np.interp(t, tr.t, tr.gyro_body_rad_s[:, i]) for i in range(3)], axis=1)
    np.testing.assert_allclose(v, body + np.cross(w, [0.0, 0.3, -0.05]), atol=1e-5)
    fixes = _of(res, UsblFix)
    head, _ = head_positions(sc, tr, np.array([f.t for f in fixes]))
    meas = np.array([f.position_ned_m for f in fixes])
    np.testing.assert_allclose(meas[:, :2], head[:, :2], atol=0.006)  # cm on the wire
