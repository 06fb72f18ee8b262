"""The daemon end to end: configured devices, output rates, accuracy, raw log, SIGTERM, gpsd."""

from __future__ import annotations

import math
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from navd import rawlog
from navd.bench import BenchRun
from navd.geodesy import LocalFrame
from tests.system.conftest import HAVE_GPSD, RUN_S

pytestmark = pytest.mark.timeout(120)

STREAMS = {"imu": 0, "dvl": 1, "usbl": 2}


def _records(run: BenchRun) -> tuple[list[rawlog.Record], list[rawlog.RawLogReader]]:
    files = sorted(run.recorder_dir.iterdir())
    assert files, "the recorder wrote no file"
    recs: list[rawlog.Record] = []
    readers = []
    for f in files:
        r, reader = rawlog.read_file(str(f))
        recs += r
        readers.append(reader)
    return recs, readers


def test_daemon_configures_each_device(relay_run: tuple[BenchRun, Any]) -> None:
    run, _ = relay_run
    imu, dvl, usbl = (run.devices[n] for n in ("imu", "dvl", "usbl"))
    for msg in ("GoToConfig", "SetOutputConfiguration", "GoToMeasurement"):
        assert imu.seen[msg] >= 1, imu.seen
    assert imu.samples_sent > 0.9 * RUN_S * 100
    assert dvl.seen["get_config"] >= 1, dvl.seen
    assert dvl.seen["set_config"] >= 1, dvl.seen
    assert dvl.sim.config["speed_of_sound"] == run.sim.scenario.environment.sound_speed_m_s
    assert usbl.seen["SysInfoCmd"] >= 1, usbl.seen
    assert usbl.seen["StatusCfgSetCmd"] >= 1, usbl.seen
    assert usbl.fixes_sent >= 0.7 * RUN_S * run.sim.scenario.usbl.rate_hz
    for dev in (imu, dvl, usbl):
        assert dev.port.stats.connects == 1  # no reconnects in a clean run


def test_json_epochs_at_the_configured_rate(relay_run: tuple[BenchRun, Any]) -> None:
    r = relay_run[0].report
    assert r["rates"]["json_grid_hz"] == pytest.approx(r["json_rate_hz"], rel=0.2)
    # on_aiding: an extra epoch for (nearly) every DVL report the daemon fused
    aiding_hz = r["rates"]["json_hz"] - r["rates"]["json_grid_hz"]
    assert aiding_hz > 0.5 * relay_run[0].sim.scenario.dvl.rate_hz


def test_nmea_parses_at_10_hz(relay_run: tuple[BenchRun, Any]) -> None:
    r = relay_run[0].report
    assert r["nmea_parse_failures"] == 0, relay_run[0].listener.nmea.failure_examples
    rates = r["rates"]["nmea_hz"]
    assert set(rates) == {"GGA", "RMC", "VTG", "HDT", "GST", "ZDA"}
    for kind, hz in rates.items():
        assert hz == pytest.approx(10.0, rel=0.2), kind


def test_gga_positions_near_truth(relay_run: tuple[BenchRun, Any]) -> None:
    run = relay_run[0]
    o = run.sim.scenario.origin
    frame = LocalFrame(o.lat_deg, o.lon_deg, o.alt_m)
    truth, clock = run.sim.truth, run.clock
    gga = [g for g in run.listener.nmea.gga if 0 <= clock.sim_time(g[0]) <= truth.t[-1]]
    # enhanced mode sends no fix until the start-up consensus and alignment (~7 s of the run)
    assert len(gga) > 3 * RUN_S
    errors = []
    for t, lat, lon in gga:
        n, e, _ = frame.from_geodetic(lat, lon, o.alt_m)
        s = clock.sim_time(t)
        errors.append(math.hypot(n - np.interp(s, truth.t, truth.north_m),
                                 e - np.interp(s, truth.t, truth.east_m)))
    assert max(errors) < 10.0  # GGA has 1e-4 arc-minute resolution (~0.2 m); filter error


def test_position_error_is_bounded(relay_run: tuple[BenchRun, Any]) -> None:
    r = relay_run[0].report
    a = r["accuracy"]
    # enhanced mode has no position until three USBL fixes agree and the filter has
    # aligned (its position 1-sigma below 1 m: ~7 s into a relay run)
    assert a["n_epochs"] > 0.25 * RUN_S * r["json_rate_hz"]
    assert a["mean_position_error_m"] < 3.0
    assert a["max_position_error_m"] < 10.0
    assert a["mean_velocity_error_mps"] < 0.2
    assert a["mean_yaw_error_deg"] < 5.0


def test_dvl_latency_measured(relay_run: tuple[BenchRun, Any]) -> None:
    r = relay_run[0].report
    lat = r["latency_ms"]
    assert lat["n"] > 0.8 * RUN_S * 8
    assert lat["p50"] <= 1e3 / r["loop_hz"] + 5.0  # half the epochs wait < one period


def test_sigterm_exits_zero_promptly(relay_run: tuple[BenchRun, Any]) -> None:
    d = relay_run[0].report["daemon"]
    assert d["exit_code"] == 0
    assert d["stop_s"] is not None
    assert d["stop_s"] < 5.0


def test_the_loop_steps_every_tick_and_wakes_for_fewer(relay_run: tuple[BenchRun, Any]) -> None:
    run = relay_run[0]
    c = run.listener.json.last["counters"]
    hz = run.report["loop_hz"]
    assert c["steps"] > 0.8 * RUN_S * hz  # the 50 Hz grid, every tick stepped
    # woken for each 10 Hz output epoch and the tick before it, and the tick after each
    # DVL report (8 Hz) or USBL fix: about 34 of the 50 ticks a second, never all
    assert 0.3 * c["steps"] < c["wakes"] < 0.8 * c["steps"]


def test_report_names_the_interpreter(relay_run: tuple[BenchRun, Any]) -> None:
    version, path = relay_run[0].report["daemon"]["python"].split(" ", 1)
    assert version == platform.python_version()
    assert os.path.samefile(path, sys.executable)  # the venv's python is a link to it


def test_raw_log_holds_every_byte(relay_run: tuple[BenchRun, Any]) -> None:
    run = relay_run[0]
    recs, readers = _records(run)
    for reader in readers:
        assert reader.stats.corrupt_records == 0
        assert reader.stats.bytes_skipped == 0
    for name, sid in STREAMS.items():
        port = run.devices[name].port
        rx = sum(len(r.payload) for r in recs
                 if r.kind == rawlog.RecordKind.DATA and r.stream == sid and not r.tx)
        tx = sum(len(r.payload) for r in recs
                 if r.kind == rawlog.RecordKind.DATA and r.stream == sid and r.tx)
        assert rx == port.stats.bytes_written, name  # nothing the device wrote was lost
        assert tx == port.stats.bytes_rx, name  # every command the daemon sent arrived


def test_recorded_log_replays(relay_run: tuple[BenchRun, Any], tmp_path: Path) -> None:
    run = relay_run[0]
    log = sorted(run.recorder_dir.iterdir())[0]
    out = tmp_path / "replay.nav.csv"
    proc = subprocess.run([sys.executable, "-m", "navd", "replay", str(log), "--out", str(out),
                           "--config", str(run.config_path), "--quiet"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in out.read_text().splitlines() if ln and not ln.startswith("#")]
    header, rows = lines[0].split(","), [ln.split(",") for ln in lines[1:]]
    assert len(rows) > 0.8 * RUN_S * 10  # at least the NAV file's default 10 rows/s
    col = header.index("north_m")
    north = np.array([float(r[col]) if r[col] else math.nan for r in rows])
    ok = np.isfinite(north)
    first = int(np.argmax(ok))
    assert ok.any()
    assert first < 0.75 * len(rows)  # a position once three fixes agree and it aligned...
    assert ok[first:].all()  # ...and the replayed filter keeps navigating


@pytest.mark.skipif(not HAVE_GPSD, reason="gpsd/gpspipe not installed")
def test_gpsd_reads_the_nmea_feed(relay_run: tuple[BenchRun, Any]) -> None:
    run, seen = relay_run
    assert "tpv" in seen, seen.get("error")
    tpv = seen["tpv"]
    o = run.sim.scenario.origin
    n, e, _ = LocalFrame(o.lat_deg, o.lon_deg, o.alt_m).from_geodetic(tpv["lat"], tpv["lon"],
                                                                       o.alt_m)
    assert math.hypot(n, e) < 1000.0  # on the lake, near the origin
    assert run.listener.forwarded > 0


def test_reverse_mode_pings_and_fixes(reverse_run: BenchRun) -> None:
    usbl = reverse_run.devices["usbl"]
    assert usbl.seen["PingSendCmd"] >= 0.6 * RUN_S * reverse_run.sim.scenario.usbl.rate_hz
    assert usbl.fixes_sent >= 1
    r = reverse_run.report
    assert r["daemon"]["exit_code"] == 0
    assert r["nmea_parse_failures"] == 0
    assert r["accuracy"]["max_position_error_m"] < 10.0


def test_replay_reproduces_the_live_solution(relay_run: tuple[BenchRun, Any],
                                             tmp_path: Path) -> None:
    # The daemon records its loop grid in the raw log; replayed on the same grid with
    # the same configuration, the filter must give the live JSON epochs' solutions.
    run = relay_run[0]
    log = sorted(run.recorder_dir.iterdir())[0]
    out = tmp_path / "every.nav.csv"
    proc = subprocess.run([sys.executable, "-m", "navd", "replay", str(log), "--out", str(out),
                           "--config", str(run.config_path), "--output-rate", "0", "--quiet"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in out.read_text().splitlines() if ln and not ln.startswith("#")]
    header, rows = lines[0].split(","), [ln.split(",") for ln in lines[1:]]
    ti, ni, ei = (header.index(c) for c in ("t", "north_m", "east_m"))
    replay_t = np.array([float(r[ti]) for r in rows])
    live = run.listener.json
    matched = diffs = 0
    worst = 0.0
    first: tuple[float, float] | None = None
    for t, vals in zip(live.t, live.values, strict=True):
        if not math.isfinite(t) or not math.isfinite(vals[0]):
            continue
        j = int(np.searchsorted(replay_t, t))
        for k in (j - 1, j):
            if 0 <= k < len(rows) and abs(replay_t[k] - t) < 1e-4:
                matched += 1
                d = max(abs(float(rows[k][ni]) - vals[0]), abs(float(rows[k][ei]) - vals[1]))
                worst = max(worst, d)
                if d > 0.01:  # 1 cm; see the closing note of issue 4 on a mm-level residual
                    diffs += 1
                    first = first if first is not None else (round(t - live.t[0], 3), d)
                break
    valid = sum(math.isfinite(v[0]) for v in live.values)
    assert valid > 0.4 * len(live.t)
    assert matched > 0.9 * valid, (matched, valid)  # every epoch the log covers
    assert diffs == 0, f"{diffs} of {matched} epochs differ (worst {worst:.4f} m, first {first})"


def test_daemon_has_a_cpu_of_its_own_and_the_machine_is_watched(
        relay_run: tuple[BenchRun, Any]) -> None:
    import os

    from navd.bench.run import cpu_split

    m = relay_run[0].report["machine"]
    assert m["probe_ran"]
    assert m["wakes"] > 1000  # 2 ms sleeps over the whole run
    split = cpu_split()
    if split is None:
        assert m["daemon_cpus"] == []
    else:
        assert set(m["daemon_cpus"]) == split[0]
        assert not split[0] & split[1]
        assert os.sched_getaffinity(0) == split[0] | split[1]  # the bench gave its CPUs back


def test_cpu_net_of_stalls_is_at_most_the_kernels_figure(relay_run: tuple[BenchRun, Any]) -> None:
    d = relay_run[0].report["daemon"]
    if relay_run[0].report["machine"]["realtime"]:
        assert 0.0 <= d["cpu_net_percent"] <= d["cpu_percent"] + 1e-9
    else:
        assert d["cpu_net_percent"] is None
