"""DVL-only dead reckoning and raw USBL baselines."""

from __future__ import annotations

import numpy as np
import pytest

from navd.evaluation.baselines import usbl_fixes
from navd.evaluation.navfile import read_nav, read_truth
from navd.evaluation.report import evaluate
from tests.evaluation.helpers import solutions, straight_truth, write_nav, write_truth


def test_dead_reckoning_and_usbl_baselines(tmp_path):
    truth = read_truth(str(write_truth(tmp_path / "truth.csv", straight_truth())))
    t = np.arange(0.0, 100.0 + 1e-9, 0.1)
    drift = 0.02 * t  # DR drifts east by 2 % of distance
    # USBL fix every 100 epochs (10 s), valid 1 s before the epoch, 6-8 m off.
    usbl = {i: (t[i] - 1.0, (t[i] - 1.0) + 6.0, 8.0) for i in range(10, t.size, 100)}
    usbl.update({i + 1: usbl[i] for i in list(usbl)})  # repeated in the next epoch too
    sols = solutions(t, t, np.zeros(t.size), dr=(t, drift), usbl=usbl)
    nav = read_nav(str(write_nav(tmp_path / "n.csv", sols)))
    ev = evaluate(nav, truth)
    d = ev.dead_reckoning
    assert d.final_position_error_m == pytest.approx(2.0, abs=1e-3)
    assert d.final_error_ratio == pytest.approx(0.02, abs=1e-5)
    assert d.mean_position_error_m == pytest.approx(1.0, abs=1e-3)
    u = ev.usbl_raw
    assert u.n_samples == 10  # duplicates dropped
    assert u.mean_position_error_m == pytest.approx(10.0, abs=1e-3)
    assert u.max_position_error_m == pytest.approx(10.0, abs=1e-3)
    assert u.distance_m == pytest.approx(100.0, abs=1e-3)  # the solution's span
    assert ev.solution.position.mean_position_error_m == pytest.approx(0.0, abs=1e-4)


def test_no_usbl_fixes_gives_nan(tmp_path):
    truth = read_truth(str(write_truth(tmp_path / "truth.csv", straight_truth())))
    t = np.arange(0.0, 10.0, 0.1)
    nav = read_nav(str(write_nav(tmp_path / "n.csv", solutions(t, t, np.zeros(t.size)))))
    assert usbl_fixes(nav).t.size == 0
    ev = evaluate(nav, truth)
    assert ev.usbl_raw.n_samples == 0
    assert ev.as_dict()["baselines"]["usbl_raw"]["mean_position_error_m"] is None
