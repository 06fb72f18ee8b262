"""``navd simulate`` end to end for both built-ins (shortened runs)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from navd.cli import main
from navd.sim import TRUTH_COLUMNS, load_scenario, simulate
from tests.sim.test_bytes import check_roundtrip


@pytest.mark.parametrize("name", ["rectangle", "lawnmower"])
def test_simulate_command(name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / name
    rc = main(["simulate", "--scenario", name, "--seed", "3", "--out", str(out),
               "--duration", "120"])
    assert rc == 0
    assert "navd simulate" in capsys.readouterr().err
    lines = (out / "truth.csv").read_text().splitlines()
    header = [ln for ln in lines if ln.startswith("#")]
    assert any(f"scenario={name}" in ln and "seed=3" in ln for ln in header)
    assert any("origin lat_deg=" in ln for ln in header)
    table = [ln for ln in lines if not ln.startswith("#")]
    assert table[0] == ",".join(TRUTH_COLUMNS)
    values = np.loadtxt(table[1:], delimiter=",")
    assert values.shape == (12001, 15)
    assert np.all((values[:, -1] >= 0) & (values[:, -1] < 360))
    sc = load_scenario(out / "scenario.yaml")
    assert sc.name == name
    assert sc.duration_s == 120
    res = simulate(sc, 3)
    check_roundtrip(res, (out / "raw.navdlog").read_bytes())


def test_simulate_reverse_with_set(tmp_path: Path) -> None:
    rc = main(["simulate", "--scenario", "rectangle", "--out", str(tmp_path), "--quiet",
               "--duration", "60", "--set", "usbl.mode=reverse", "--set", "dvl.rate_hz=4"])
    assert rc == 0
    sc = load_scenario(tmp_path / "scenario.yaml")
    assert (sc.usbl.mode, sc.dvl.rate_hz) == ("reverse", 4.0)


@pytest.mark.parametrize(("args", "message"), [
    (["--scenario", "nope"], "no scenario"),
    (["--scenario", "rectangle", "--set", "imu.rate_hz=fast"], "imu.rate_hz"),
    (["--scenario", "rectangle", "--set", "usbl.colour=1"], "usbl.colour"),
    (["--scenario", "rectangle", "--seed", "-1"], "--seed"),
])
def test_user_errors_exit_2_without_traceback(args: list[str], message: str, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["simulate", *args, "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert rc == 2
    assert message in err
    assert "Traceback" not in err
