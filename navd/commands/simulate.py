"""Simulate a lake trial (Liu et al. 2024, section 4): truth and the devices' raw bytes.

Writes DIR/truth.csv (true kinematics at the IMU rate), DIR/scenario.yaml (the
resolved scenario) and DIR/raw.navdlog (the IMU, DVL and USBL byte streams with
receive times). SCENARIO is a built-in name (rectangle, lawnmower) or a YAML
file; see docs/scenarios.md. The same scenario and seed give identical files.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import yaml

from navd.errors import UsageError


def _override(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key.strip(), yaml.safe_load(value)
    except yaml.YAMLError as exc:
        raise argparse.ArgumentTypeError(f"bad value in {text!r}: {exc}") from exc


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Register the simulate arguments."""
    p.add_argument("--scenario", required=True, metavar="NAME|FILE",
                   help="built-in scenario name (rectangle, lawnmower) or a YAML file")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="override duration_s (shorten the run)")
    p.add_argument("--set", action="append", type=_override, default=[], metavar="KEY=VALUE",
                   help="override a scenario key, e.g. --set usbl.mode=reverse (repeatable)")
    p.add_argument("--quiet", action="store_true", help="no summary on stderr")


def run(args: argparse.Namespace) -> int:
    """Simulate and write the run; a one-line summary goes to stderr."""
    from navd.sim import load_scenario, simulate
    from navd.sim.output import write_run

    if args.seed < 0:
        raise UsageError("--seed must be >= 0")
    overrides: dict[str, Any] = dict(args.set)
    if args.duration is not None:
        overrides["duration_s"] = args.duration
    t0 = time.perf_counter()
    sc = load_scenario(args.scenario, overrides or None)
    res = simulate(sc, args.seed)
    try:
        files = write_run(res, args.out)
    except OSError as exc:
        raise UsageError(f"cannot write to {args.out}: {exc.strerror or exc}") from exc
    if not args.quiet:
        n = len(res.truth.t)
        dur = float(res.truth.t[-1]) if n else 0.0
        recs = ", ".join(f"{k} {v}" for k, v in files.records.items())
        print(f"navd simulate: {sc.name} seed {args.seed}: {dur:.0f} s, "
              f"{res.truth.path_length_m / 1000:.2f} km, {len(res.measurements)} measurements; "
              f"records: {recs}; {time.perf_counter() - t0:.1f} s -> {args.out}",
              file=sys.stderr)
    return 0
