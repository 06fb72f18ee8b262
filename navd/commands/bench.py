"""Run the daemon against simulated devices and measure it.

Simulates SCENARIO with SEED, serves it through devices that speak the real
protocols (an Xsens MTi and a SeaTrac on ptys, a Water Linked DVL as a TCP server
on 127.0.0.1), starts `navd run` as a separate process against them with a
generated configuration, listens to its NMEA and JSON outputs over UDP, stops it
with SIGTERM, and reports: accuracy against the simulator's truth, output rates,
DVL-to-output latency, the daemon's CPU and memory, and whether each target was
met. Everything runs in a temporary directory (kept with --keep DIR).
Exit code 0 if the run completed and the daemon exited 0 with valid outputs.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path
from typing import Any

import yaml

from navd.errors import UsageError


def _hostport(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    try:
        num = int(port)
    except ValueError:
        num = -1
    if not sep or not host or not 0 < num < 65536:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}")
    return host.strip("[]"), num


def _override(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key.strip(), yaml.safe_load(value)
    except yaml.YAMLError as exc:
        raise argparse.ArgumentTypeError(f"bad value in {text!r}: {exc}") from exc


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Register the bench arguments."""
    p.add_argument("--scenario", default="rectangle", metavar="NAME|FILE",
                   help="built-in scenario (rectangle, lawnmower) or a YAML file "
                        "(default rectangle)")
    p.add_argument("--duration", type=float, default=60.0, metavar="SECONDS",
                   help="wall time the devices stream, after the daemon configured the IMU "
                        "(default 60)")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="K",
                   help="simulated time runs K times faster than the wall clock (default 1; "
                        "accuracy is only meaningful at 1)")
    p.add_argument("--seed", type=int, default=1, help="simulation seed (default 1)")
    p.add_argument("--udp", type=_hostport, default=None, metavar="HOST:PORT",
                   help="also forward the daemon's NMEA datagrams there (gpsd, QGC, BlueOS)")
    p.add_argument("--json", action="store_true", help="print one JSON object, not a table")
    p.add_argument("--mode", choices=("paper", "enhanced"), default="enhanced",
                   help="fusion mode of the daemon (default enhanced)")
    p.add_argument("--json-rate", type=float, default=None, metavar="HZ",
                   help="the daemon's JSON feed rate (default: its loop rate, 50 Hz; the "
                        "latency figure has this resolution)")
    p.add_argument("--set", action="append", type=_override, default=[], metavar="KEY=VALUE",
                   help="override a scenario key, e.g. --set usbl.mode=reverse (repeatable)")
    p.add_argument("--keep", metavar="DIR", default=None,
                   help="work in DIR and keep it (config, daemon log, raw log)")


def run(args: argparse.Namespace) -> int:
    """Run the bench and print the report."""
    import asyncio

    from navd.bench.report import table
    from navd.bench.run import BenchOptions, run_bench

    if not args.duration > 0:
        raise UsageError("--duration must be > 0")
    if not 0.1 <= args.time_scale <= 100:
        raise UsageError("--time-scale must be in [0.1, 100]")
    if args.seed < 0:
        raise UsageError("--seed must be >= 0")
    opts = BenchOptions(scenario=args.scenario, duration_s=args.duration,
                        time_scale=args.time_scale, seed=args.seed, udp=args.udp,
                        mode=args.mode, overrides=dict(args.set), json_hz=args.json_rate,
                        workdir=Path(args.keep) if args.keep else None)
    if not args.json:
        print(f"navd bench: {opts.scenario}, {opts.duration_s:g} s at x{opts.time_scale:g}, "
              "starting the daemon...", file=sys.stderr, flush=True)

    async def main() -> Any:
        # SIGTERM: unwind like Ctrl-C, so the daemon and the devices are always torn down.
        task = asyncio.current_task()
        assert task is not None
        loop = asyncio.get_running_loop()
        loop.add_signal_handler(signal.SIGTERM, task.cancel)
        try:
            return await run_bench(opts)
        finally:
            loop.remove_signal_handler(signal.SIGTERM)

    try:
        result = asyncio.run(main())
    except asyncio.CancelledError:
        print("navd bench: terminated", file=sys.stderr)
        return 143
    r = result.report
    if args.json:
        print(json.dumps(r, default=_plain, allow_nan=False))
    else:
        print(table(r))
    ok = (r["daemon"]["exit_code"] == 0 and r["json_epochs"] > 0
          and r["nmea_parse_failures"] == 0)
    return 0 if ok else 1


def _plain(x: Any) -> Any:
    return None if isinstance(x, float) else str(x)
