"""Scenario loading: validation errors name the key; built-ins match the paper."""

from __future__ import annotations

from pathlib import Path

import pytest

from navd.errors import ConfigError, UsageError
from navd.sim import load_scenario
from navd.sim.noise import streams
from navd.sim.scenario import dump_yaml
from navd.sim.truth import make_truth


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


@pytest.mark.parametrize(("text", "key"), [
    ("imu:\n  ratehz: 5\n", "imu.ratehz"),
    ("imu:\n  rate_hz: fast\n", "imu.rate_hz"),
    ("imu:\n  link:\n    baud: 1.5\n", "imu.link.baud"),
    ("dvl:\n  dropout_prob: 2\n", "dvl.dropout_prob"),
    ("usbl:\n  mode: sideways\n", "usbl.mode"),
    ("lever_arms:\n  dvl_m: [0, 0]\n", "lever_arms.dvl_m"),
    ("trajectory: [[0, 0], [1, 2, 3, 4]]\n", "trajectory.waypoints[1]"),
    ("trajectory:\n  pattern: rectangle\n  legs: 3\n", "trajectory.legs"),
    ("depth:\n  profile: [[0, 1, 2]]\n", "depth.profile[0]"),
    ("colour: red\n", "colour"),
    ("duration_s: -4\n", "duration_s"),
    ("motion: 3\n", "motion"),
])
def test_errors_name_the_dotted_key(tmp_path: Path, text: str, key: str) -> None:
    with pytest.raises(ConfigError) as exc:
        load_scenario(_write(tmp_path, "extends: rectangle\n" + text))
    assert exc.value.key == key


def test_override_errors_name_the_key() -> None:
    with pytest.raises(ConfigError) as exc:
        load_scenario("rectangle", {"usbl.rate": 2})
    assert exc.value.key == "usbl.rate"


def test_missing_file_is_a_usage_error(tmp_path: Path) -> None:
    with pytest.raises(UsageError):
        load_scenario(tmp_path / "nope.yaml")
    with pytest.raises(UsageError):
        load_scenario(_write(tmp_path, "a: [1,\n"))


def test_extends_and_overrides_merge(tmp_path: Path) -> None:
    sc = load_scenario(_write(tmp_path, "extends: lawnmower\nname: mine\nusbl:\n  rate_hz: 2\n"),
                       {"usbl.mode": "reverse", "dvl": {"noise_m_s": 0.02}})
    assert sc.name == "mine"
    assert sc.usbl.rate_hz == 2.0
    assert sc.usbl.mode == "reverse"
    assert sc.dvl.noise_m_s == 0.02
    assert sc.trajectory.pattern == "lawnmower"
    assert sc.usbl.range_std_m == 0.1  # untouched default


def test_standalone_waypoints(tmp_path: Path) -> None:
    sc = load_scenario(_write(tmp_path, "trajectory: [[0, 0], [100, 0], [100, 50, 0.5]]\n"))
    assert sc.trajectory.pattern == "waypoints"
    truth = make_truth(sc, streams(0))
    assert truth.path_length_m == pytest.approx(150.0, rel=0.05)


def test_resolved_yaml_reloads(tmp_path: Path) -> None:
    for name in ("rectangle", "lawnmower"):
        sc = load_scenario(name, {"usbl.mode": "reverse"})
        p = tmp_path / f"{name}.yaml"
        p.write_text(dump_yaml(sc))
        assert load_scenario(p) == sc


@pytest.mark.parametrize(("name", "length_m", "duration_s"), [
    ("rectangle", 3200.0, 2848.0),  # paper section 4, Fig. 7
    ("lawnmower", 5300.0, 4983.0),  # paper section 4, Fig. 8
])
def test_builtins_match_the_paper(name: str, length_m: float, duration_s: float) -> None:
    truth = make_truth(load_scenario(name), streams(0))
    assert truth.path_length_m == pytest.approx(length_m, rel=0.02)
    assert truth.t[-1] == pytest.approx(duration_s, rel=0.02)
    assert truth.t[1] - truth.t[0] == pytest.approx(0.01)
