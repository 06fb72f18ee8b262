"""simulate -> replay (both modes) -> evaluate, on a 300 s rectangle."""

from __future__ import annotations

import importlib.util
import json

import pytest

from navd.cli import main

DURATION_S = 300.0


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A short simulated trial: truth.csv, scenario.yaml, raw.navdlog."""
    out = tmp_path_factory.mktemp("rect300")
    if importlib.util.find_spec("navd.commands.simulate") is None:  # not built yet
        from navd.sim import load_scenario, simulate
        from navd.sim.output import write_run

        write_run(simulate(load_scenario("rectangle", {"duration_s": DURATION_S}), seed=3), out)
    else:
        assert main(["simulate", "--scenario", "rectangle", "--seed", "3", "--duration",
                     str(DURATION_S), "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def navs(run_dir):
    """Both modes replayed (the enhanced one twice, for determinism)."""
    paths = {}
    for name, mode, extra in (("paper", "paper", []), ("enhanced", "enhanced", []),
                              ("again", "enhanced", []),
                              ("every", "enhanced", ["--output-rate", "0"]),
                              ("piped", "enhanced", ["--jobs", "2"])):
        paths[name] = run_dir / f"{name}.nav.csv"
        assert main(["replay", str(run_dir / "raw.navdlog"), "--mode", mode, "--out",
                     str(paths[name]), "--quiet", *extra]) == 0
    return paths


def _evaluate(nav, truth, capsys):
    capsys.readouterr()
    assert main(["evaluate", str(nav), str(truth), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_replay_is_deterministic(navs):
    assert navs["enhanced"].read_bytes() == navs["again"].read_bytes()


def test_two_process_replay_gives_identical_output(navs):
    # --jobs 2 decodes the IMU/DVL streams in a child process; not a byte may differ.
    assert navs["piped"].read_bytes() == navs["enhanced"].read_bytes()


def test_nav_file_covers_the_run(navs):
    from navd.evaluation.navfile import read_nav

    nav = read_nav(str(navs["paper"]))
    assert nav.meta["mode"] == "paper"
    assert nav.meta["rate_hz"] == "50"
    assert len(nav) == pytest.approx(DURATION_S * 10, rel=0.01)  # --output-rate 10
    assert (nav["usbl_t"] == nav["usbl_t"]).sum() > 0.5 * DURATION_S  # ~1 Hz fixes, 5 % missed


def test_output_rate_thins_rows_without_changing_the_filter(navs):
    # The filter steps at 50 Hz either way: the 10 Hz rows are every 5th full row.
    every = navs["every"].read_text().splitlines()
    thin = navs["enhanced"].read_text().splitlines()
    body = [x for x in every if not x.startswith("#")]
    rows = [x for x in thin if not x.startswith("#")]
    header, body = body[0], body[1:]
    assert rows[0] == header
    assert len(body) == pytest.approx(DURATION_S * 50, rel=0.01)
    full = {r.split(",")[0]: r for r in body}
    thinned = [r for r in rows[1:] if not r.split(",")[-1]]  # rows without a USBL fix
    assert len(thinned) > 0.8 * len(rows[1:])
    for r in thinned:
        assert full[r.split(",")[0]] == r


def test_paper_mode_accuracy(navs, run_dir, capsys):
    doc = _evaluate(navs["paper"], run_dir / "truth.csv", capsys)
    assert doc["mode"] == "paper"
    assert doc["mean_position_error_m"] < 20.0
    assert doc["max_position_error_m"] < 40.0
    assert doc["mean_velocity_error_mps"] < 0.1
    assert doc["mean_yaw_error_deg"] < 5.0
    assert 250.0 < doc["distance_m"] < 400.0


def test_enhanced_beats_dead_reckoning(navs, run_dir, capsys):
    doc = _evaluate(navs["enhanced"], run_dir / "truth.csv", capsys)
    dr = doc["baselines"]["dvl_dead_reckoning"]
    usbl = doc["baselines"]["usbl_raw"]
    assert doc["final_position_error_m"] < dr["final_position_error_m"]
    assert doc["mean_position_error_m"] < usbl["mean_position_error_m"]
    assert doc["mean_position_error_m"] < 10.0
    assert usbl["n_samples"] > 0.5 * DURATION_S


def test_replay_usage_errors(tmp_path, capsys):
    assert main(["replay", str(tmp_path / "missing.navdlog")]) == 2
    bad = tmp_path / "x.navdlog"
    bad.write_bytes(b"not a log")
    assert main(["replay", str(bad), "--origin", "31,121"]) == 2
    err = capsys.readouterr().err
    assert "no such file" in err
    assert "no device data" in err
    assert "Traceback" not in err


def test_default_out_path(run_dir, tmp_path):
    import shutil

    log = tmp_path / "copy.navdlog"
    shutil.copy(run_dir / "raw.navdlog", log)
    shutil.copy(run_dir / "scenario.yaml", tmp_path / "scenario.yaml")
    assert main(["replay", str(log), "--quiet", "--rate", "10"]) == 0
    assert (tmp_path / "copy.nav.csv").stat().st_size > 0


def test_no_origin_is_usage_error(run_dir, tmp_path, capsys):
    import shutil

    log = tmp_path / "lonely.navdlog"
    shutil.copy(run_dir / "raw.navdlog", log)
    assert main(["replay", str(log), "--out", str(tmp_path / "o.csv")]) == 2
    assert "--origin" in capsys.readouterr().err


def test_reverse_usbl_mode(tmp_path, capsys):
    out = tmp_path / "rev"
    assert main(["simulate", "--scenario", "rectangle", "--seed", "4", "--duration", "150",
                 "--set", "usbl.mode=reverse", "--out", str(out), "--quiet"]) == 0
    nav = out / "rev.nav.csv"
    assert main(["replay", str(out / "raw.navdlog"), "--mode", "enhanced", "--out", str(nav),
                 "--quiet"]) == 0
    doc = _evaluate(nav, out / "truth.csv", capsys)
    assert doc["baselines"]["usbl_raw"]["n_samples"] > 100
    assert doc["mean_position_error_m"] < 20.0
    # Without scenario.yaml the mode still comes from the log header, and the
    # surveyed beacon is then missing.
    alone = tmp_path / "alone"
    alone.mkdir()
    (alone / "raw.navdlog").write_bytes((out / "raw.navdlog").read_bytes())
    assert main(["replay", str(alone / "raw.navdlog"), "--origin", "31.0268,120.939"]) == 2
    assert "beacon" in capsys.readouterr().err


def test_config_file_sets_mode_rate_and_usbl(run_dir, tmp_path):
    from navd.evaluation.navfile import read_nav

    cfg = tmp_path / "navd.yaml"
    cfg.write_text("devices:\n  imu:\n    port: /dev/null\n  usbl:\n    mode: relay\n"
                   "origin:\n  lat_deg: 10.0\n  lon_deg: 20.0\nloop:\n  rate_hz: 25\n"
                   "fusion:\n  mode: paper\n  usbl_std_m: 3.0\n")
    nav = tmp_path / "cfg.nav.csv"
    assert main(["replay", str(run_dir / "raw.navdlog"), "--config", str(cfg), "--out",
                 str(nav), "--quiet"]) == 0
    table = read_nav(str(nav))
    assert table.meta["mode"] == "paper"
    assert table.meta["rate_hz"] == "25"
    assert table.meta["usbl_mode"] == "relay"
    assert not table.meta["origin"].startswith("10.0")  # scenario.yaml beside the log wins
    assert len(table) == pytest.approx(DURATION_S * 25 / 2, rel=0.01)  # every 2nd tick


def test_bad_config_is_usage_error(run_dir, tmp_path, capsys):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("devices:\n  imu:\n    port: /dev/null\nloop:\n  rate_hz: fast\n")
    assert main(["replay", str(run_dir / "raw.navdlog"), "--config", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "config error" in err
    assert "Traceback" not in err


def test_progress_bar_on_stderr(run_dir, capsys):
    from navd.replay import replay_file
    from navd.sources import Sources

    class Null:
        def add(self, m):
            pass

        def step(self, t):
            return None

    stats = replay_file(str(run_dir / "raw.navdlog"), Sources(), lambda r: Null(),
                        lambda s: None, progress=True)
    assert stats.data_records > 0
    assert stats.log_duration_s == pytest.approx(DURATION_S, abs=1.0)
    assert "replay" in capsys.readouterr().err  # tqdm's description


def test_the_replay_pipe_holds_whole_batches() -> None:
    """The child's batches (about 460 kB) must fit in the pipe: through the default
    64 KiB one, the two processes took turns to sleep and wake (the full lawnmower
    took 13-14 s; with this pipe 10-12 s, and the parent's waits 1.7 s -> 0.5 s)."""
    import fcntl

    from navd.rawlog import RawLogReader
    from navd.replay_pipeline import PIPE_BYTES, Pipeline

    pipe = Pipeline("/nonexistent.navdlog", RawLogReader())
    try:
        assert fcntl.fcntl(pipe._conn.fileno(), fcntl.F_GETPIPE_SZ) >= PIPE_BYTES
    finally:
        pipe.close()


def test_imu_samples_cross_the_pipe_bit_for_bit() -> None:
    """Packed and unpacked, every sample comes back equal, partial ones included."""
    import math

    from navd.measurements import ImuSample
    from navd.replay_pipeline import _ImuPacker, _unpack_imu

    full = ImuSample(1.25, 1.2501, (0.1, -0.2, 1e-300), (0.0, -9.81, 3.0), (0.4, 0.5, -0.6),
                     0.01, -0.02, 2 * math.pi - 1e-12)
    records = [(10, [full]), (20, [full._replace(accel_body_m_s2=None), full]),
               (30, [full._replace(mag_body=None, roll_rad=None, pitch_rad=None, yaw_rad=None)]),
               (40, [])]
    packer = _ImuPacker()
    for t_ns, ms in records:
        packer.add(t_ns, ms)
    assert list(_unpack_imu(packer.state())) == records
