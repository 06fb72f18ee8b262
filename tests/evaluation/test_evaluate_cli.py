"""``navd evaluate``: table, --json keys, --plot, usage errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from navd.cli import main
from tests.evaluation.helpers import solutions, straight_truth, write_nav, write_truth

KEYS = {"mean_position_error_m", "max_position_error_m", "mean_velocity_error_mps",
        "mean_yaw_error_deg", "final_position_error_m", "distance_m", "final_error_ratio",
        "first_position_s", "position_coverage", "baselines"}


@pytest.fixture
def files(tmp_path):
    truth = write_truth(tmp_path / "truth.csv", straight_truth())
    t = np.arange(0.0, 100.0, 0.1)
    usbl = {i: (t[i], t[i] + 1.0, 0.0) for i in range(5, t.size, 50)}
    nav = write_nav(tmp_path / "x.nav.csv",
                    solutions(t, t + 3.0, np.full(t.size, 4.0), dr=(t, 0.01 * t), usbl=usbl))
    return nav, truth


def test_json(files, capsys):
    nav, truth = files
    assert main(["evaluate", str(nav), str(truth), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc.keys() >= KEYS
    assert set(doc["baselines"]) == {"dvl_dead_reckoning", "usbl_raw"}
    assert doc["mean_position_error_m"] == pytest.approx(5.0, abs=1e-3)
    assert doc["baselines"]["usbl_raw"]["mean_position_error_m"] == pytest.approx(1.0, abs=1e-3)
    assert doc["mode"] == "paper"
    assert doc["first_position_s"] == 0.0  # a position from the first epoch on
    assert doc["position_coverage"] == 1.0


def test_table(files, capsys):
    nav, truth = files
    assert main(["evaluate", str(nav), str(truth)]) == 0
    out = capsys.readouterr().out
    assert "mean position error (m)" in out
    assert "5.00" in out
    assert "DVL-only DR" in out
    assert "raw USBL" in out


def test_plots_written(files, tmp_path, capsys):
    nav, truth = files
    out_dir = tmp_path / "plots"
    assert main(["evaluate", str(nav), str(truth), "--plot", str(out_dir), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["plots"]) == 4
    for name in ("trajectory", "position_error", "velocity_error", "yaw_error"):
        png = out_dir / f"{name}.png"
        assert png.stat().st_size > 1000
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_missing_file_is_usage_error(files, tmp_path, capsys):
    nav, _ = files
    assert main(["evaluate", str(nav), str(tmp_path / "none.csv")]) == 2
    err = capsys.readouterr().err
    assert "no such file" in err
    assert "Traceback" not in err


def test_garbage_file_is_usage_error(files, tmp_path, capsys):
    _nav, truth = files
    bad = tmp_path / "bad.csv"
    bad.write_bytes(b"\xff\xfe\x00garbage")
    assert main(["evaluate", str(bad), str(truth)]) == 2
    assert main(["evaluate", str(truth), str(truth)]) == 2  # truth is not a NAV file
    assert "missing column" in capsys.readouterr().err
