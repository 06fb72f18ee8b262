"""Section 4 metrics on hand-made tracks with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from navd.evaluation.metrics import (
    interp_angle_deg,
    path_length,
    solution_metrics,
    truth_track,
    wrap_deg,
)
from navd.evaluation.navfile import read_nav, read_truth
from navd.evaluation.report import evaluate
from tests.evaluation.helpers import solutions, straight_truth, write_nav, write_truth


@pytest.fixture
def truth_file(tmp_path):
    return write_truth(tmp_path / "truth.csv", straight_truth())


def _eval(tmp_path, truth_file, sols):
    nav = read_nav(str(write_nav(tmp_path / "x.nav.csv", sols)))
    return evaluate(nav, read_truth(str(truth_file)))


def test_constant_345_offset_gives_5m(tmp_path, truth_file):
    t = np.arange(0.0, 100.0 + 1e-9, 0.02)
    sols = solutions(t, t + 3.0, np.full(t.size, 4.0), vn=np.ones(t.size))
    ev = _eval(tmp_path, truth_file, sols)
    p = ev.solution.position
    assert p.mean_position_error_m == pytest.approx(5.0, abs=1e-4)
    assert p.max_position_error_m == pytest.approx(5.0, abs=1e-4)
    assert p.final_position_error_m == pytest.approx(5.0, abs=1e-4)
    assert p.distance_m == pytest.approx(100.0, abs=1e-3)
    assert p.final_error_ratio == pytest.approx(0.05, abs=1e-6)
    assert ev.solution.mean_velocity_error_mps == pytest.approx(0.0, abs=1e-6)


def test_growing_error_mean_max_final(tmp_path, truth_file):
    t = np.arange(0.0, 100.0 + 1e-9, 0.5)
    ev = _eval(tmp_path, truth_file, solutions(t, t, 0.1 * t))  # east error = 0.1 t
    p = ev.solution.position
    assert p.max_position_error_m == pytest.approx(10.0, abs=1e-3)
    assert p.final_position_error_m == pytest.approx(10.0, abs=1e-3)
    assert p.mean_position_error_m == pytest.approx(5.0, abs=1e-3)


def test_velocity_error_is_vector_magnitude(tmp_path, truth_file):
    t = np.arange(0.0, 100.0, 0.1)
    ev = _eval(tmp_path, truth_file,
               solutions(t, t, np.zeros(t.size), vn=np.full(t.size, 1.3), ve=np.full(t.size, 0.4)))
    assert ev.solution.mean_velocity_error_mps == pytest.approx(0.5, abs=1e-5)


def test_yaw_359_vs_truth_1_is_2_degrees(tmp_path):
    truth = write_truth(tmp_path / "truth.csv", straight_truth(yaw_deg=1.0))
    t = np.arange(0.0, 100.0, 0.1)
    ev = _eval(tmp_path, truth, solutions(t, t, np.zeros(t.size), yaw=np.full(t.size, 359.0)))
    assert ev.solution.mean_yaw_error_deg == pytest.approx(2.0, abs=1e-4)
    assert ev.solution.max_yaw_error_deg == pytest.approx(2.0, abs=1e-4)


def test_yaw_interpolation_is_wrap_safe():
    tp = np.array([0.0, 1.0, 2.0])
    ap = np.array([358.0, 2.0, 6.0])
    got = interp_angle_deg(np.array([0.5, 1.5]), tp, ap)
    assert got == pytest.approx([0.0, 4.0], abs=1e-9)
    assert wrap_deg(np.array([181.0, -181.0, 360.0])) == pytest.approx([-179.0, 179.0, 0.0])


def test_epochs_outside_truth_are_ignored(tmp_path, truth_file):
    t = np.round(np.arange(-10.0, 110.0, 0.1), 6)
    north = np.where((t < 0) | (t > 100), 1e6, t + 1.0)
    ev = _eval(tmp_path, truth_file, solutions(t, north, np.zeros(t.size)))
    assert ev.solution.position.max_position_error_m == pytest.approx(1.0, abs=1e-3)


def test_no_overlap_is_a_usage_error(tmp_path, truth_file):
    from navd.errors import UsageError

    t = np.arange(200.0, 300.0, 1.0)
    with pytest.raises(UsageError, match="overlap"):
        _eval(tmp_path, truth_file, solutions(t, t, t))


def test_path_length_partial_segments():
    tp = np.array([0.0, 1.0, 2.0])
    assert path_length(tp, np.array([0.0, 3.0, 3.0]), np.array([0.0, 4.0, 8.0]), 0.5, 1.5) == \
        pytest.approx(4.5)


def test_solution_metrics_direct(tmp_path, truth_file):
    t = np.arange(0.0, 50.0, 1.0)
    nav = read_nav(str(write_nav(tmp_path / "n.csv", solutions(t, t + 3, np.full(t.size, -4.0)))))
    m = solution_metrics(truth_track(read_truth(str(truth_file))), nav)
    assert m.position.mean_position_error_m == pytest.approx(5.0, abs=1e-4)
    assert m.duration_s == pytest.approx(49.0)
    assert not math.isnan(m.mean_yaw_error_deg)


def test_truth_reprojected_when_origins_differ(tmp_path):
    import pymap3d

    from navd.evaluation.navfile import NavWriter

    cols = straight_truth(duration=10.0, dt=1.0)
    lat, lon, _ = pymap3d.ned2geodetic(cols["north_m"], cols["east_m"], 0.0, 59.0, 10.0, 0.0)
    cols["lat_deg"], cols["lon_deg"], cols["down_m"] = lat, lon, np.zeros(lat.size)
    truth = write_truth(tmp_path / "truth.csv", cols,
                        comment="origin lat_deg=59.0 lon_deg=10.0 alt_m=0.0")
    # The solution's frame is 100 m north, 50 m east of the truth's.
    o_lat, o_lon, _ = pymap3d.ned2geodetic(100.0, 50.0, 0.0, 59.0, 10.0, 0.0)
    t = cols["t"]
    path = tmp_path / "n.csv"
    with open(path, "w", newline="") as fh:
        NavWriter(fh, {"mode": "paper", "origin": f"{o_lat:.9f},{o_lon:.9f},0.000"}).write_many(
            solutions(t, t - 100.0, np.full(t.size, -50.0)))
    ev = evaluate(read_nav(str(path)), read_truth(str(truth)))
    assert ev.solution.position.max_position_error_m < 0.01


def test_first_position_and_coverage_of_a_late_start(tmp_path, truth_file):
    # No position for the first 12.5 s (enhanced start-up), then 1 m off: the error
    # figures cover only the reported epochs; the start-up is measured on its own.
    t = np.round(np.arange(0.0, 100.0, 0.1), 6)
    north = np.where(t < 12.5, np.nan, t + 1.0)
    east = np.where(t < 12.5, np.nan, 0.0)
    ev = _eval(tmp_path, truth_file, solutions(t, north, east))
    s = ev.solution
    assert s.first_position_s == pytest.approx(12.5, abs=1e-6)
    assert s.position_coverage == pytest.approx(np.count_nonzero(t >= 12.5) / t.size)
    assert s.position.max_position_error_m == pytest.approx(1.0, abs=1e-3)
    d = ev.as_dict()
    assert d["first_position_s"] == pytest.approx(12.5, abs=1e-6)
    assert 0.0 < d["position_coverage"] < 1.0
    table = ev.table()
    assert "time to first position (s)" in table
    assert "12.5" in table
    assert "position coverage (%)" in table


def test_first_position_counts_from_the_first_epoch_inside_truth(tmp_path, truth_file):
    # Epochs before the truth starts are not part of the run.
    t = np.round(np.arange(-5.0, 100.0, 0.5), 6)
    north = np.where(t < 3.0, np.nan, t)
    ev = _eval(tmp_path, truth_file, solutions(t, north, np.zeros(t.size)))
    assert ev.solution.first_position_s == pytest.approx(3.0, abs=1e-6)
    full = _eval(tmp_path, truth_file, solutions(t, t, np.zeros(t.size)))
    assert full.solution.first_position_s == 0.0
    assert full.solution.position_coverage == 1.0
