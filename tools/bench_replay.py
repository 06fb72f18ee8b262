"""Benchmark ``navd replay`` on a simulated trial (default: the full lawnmower).

Simulates the scenario with ``navd simulate`` into a cache directory if its
``raw.navdlog`` is not there yet, replays it in both fusion modes, and prints
wall-clock seconds and the speed-up over real time. ``--profile`` adds a
cProfile listing of the heaviest functions (paper mode).

    .venv/bin/python tools/bench_replay.py [--scenario lawnmower] [--seed 1]
        [--dir /tmp/navd-bench] [--duration S] [--profile] [--modes paper enhanced]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import time
from pathlib import Path

from navd.cli import main as navd_main


def ensure_log(scenario: str, seed: int, out: Path, duration: float | None) -> Path:
    """The run's raw log, simulating it first if needed."""
    log = out / "raw.navdlog"
    if log.is_file():
        return log
    argv = ["simulate", "--scenario", scenario, "--seed", str(seed), "--out", str(out), "--quiet"]
    if duration:
        argv += ["--duration", str(duration)]
    t0 = time.perf_counter()
    rc = navd_main(argv)
    if rc:
        sys.exit(f"navd simulate failed with exit code {rc}")
    print(f"simulated {scenario} (seed {seed}) in {time.perf_counter() - t0:.1f} s -> {out}")
    return log


def log_span_s(log: Path) -> float:
    """Seconds of data in the log (first to last DATA record)."""
    from navd.rawlog import RawLogReader, RecordKind

    reader = RawLogReader()
    first = last = None
    with open(log, "rb") as fh:
        while data := fh.read(1 << 20):
            for rec in reader.feed(data):
                if rec.kind is RecordKind.DATA:
                    first = rec.t if first is None else first
                    last = rec.t
    return (last or 0.0) - (first or 0.0)


def replay_once(log: Path, mode: str, out: Path) -> float:
    """Wall seconds of one ``navd replay``."""
    t0 = time.perf_counter()
    rc = navd_main(["replay", str(log), "--mode", mode, "--out", str(out), "--quiet"])
    wall = time.perf_counter() - t0
    if rc:
        sys.exit(f"navd replay failed with exit code {rc}")
    return wall


def main() -> int:
    """Run the benchmark."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="lawnmower")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--duration", type=float, default=None, help="cut the scenario (s)")
    ap.add_argument("--dir", default="/tmp/navd-bench", help="cache directory for the run")
    ap.add_argument("--modes", nargs="+", default=["paper", "enhanced"])
    ap.add_argument("--profile", action="store_true", help="cProfile the first mode")
    args = ap.parse_args()
    suffix = f"-{args.duration:g}s" if args.duration else ""
    out = Path(args.dir) / f"{args.scenario}-seed{args.seed}{suffix}"
    log = ensure_log(args.scenario, args.seed, out, args.duration)
    span = log_span_s(log)
    print(f"log {log}: {log.stat().st_size / 1e6:.1f} MB, {span:.1f} s of data")
    for mode in args.modes:
        wall = replay_once(log, mode, out / f"{mode}.nav.csv")
        print(f"replay {mode:8s}: {wall:6.2f} s  ({span / wall:6.0f}x real time)")
    if args.profile:
        prof = cProfile.Profile()
        prof.enable()
        replay_once(log, args.modes[0], out / "profile.nav.csv")
        prof.disable()
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(30)
        print(buf.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
