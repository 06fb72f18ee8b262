"""Run the daemon against simulated devices and measure it.

Simulates SCENARIO with SEED, serves it through devices that speak the real
protocols (an Xsens MTi and a SeaTrac on ptys, a Water Linked DVL as a TCP server
on 127.0.0.1), starts `navd run` as a separate process against them with a
generated configuration, listens to its NMEA and JSON outputs over UDP, stops it
with SIGTERM, and reports: accuracy against the simulator's truth, output rates,
DVL-to-output latency, the daemon's CPU and memory, and whether each target was
met. Everything runs in a temporary directory (kept with --keep DIR).
Exit code 0 if the run completed and the daemon exited 0 with valid outputs.

With --faults, the devices also misbehave on a schedule (wall seconds after
simulated t=0): one fault every --fault-every seconds, cycling through the
kinds that apply to the USBL mode (or those listed: --faults imu_unplug,dvl_nan),
or as given by --fault-schedule FILE, a YAML list of {kind, at_s, duration_s}.
Kinds: imu_unplug, usbl_unplug (pty closed, re-created after the duration),
dvl_restart (TCP server down and back), dvl_stall (connection open, silent),
imu/usbl/dvl_garbage (random bursts), imu/usbl_corrupt (bit flips in real
frames), dvl_corrupt (lines cut short), imu/dvl/usbl_oversize (2048-byte Xbus
frame, 100 kB JSON line, 5 kB SeaTrac line), dvl_lock_loss, dvl_nan,
dvl_clock_step (+1000 s, kept), usbl_outlier (fixes 20-40 m off), relay:
usbl_foreign, usbl_bad_navfix; reverse: usbl_timeout, usbl_busy,
usbl_wrong_beacon; disk_full (the recorder's directory is a small tmpfs the
bench mounts, filled with a ballast file; skipped if mount is refused). The
same scenario is first run without faults (the accuracy baseline; skip with
--no-baseline), and the report adds a table: each fault, whether it was
survived (daemon alive, output gaps <= 2 periods, reconnect <= 2 s, sensor
valid again within 10 s), reconnect time, longest output gaps, flags raised,
bytes lost per device, and the faulty/baseline mean position error ratio.
Exit code 0 then also requires every fault survived, 0 bytes lost, no gap over
two periods and the error ratio <= 1.5.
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
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="wall time the devices stream, after the daemon configured the IMU "
                        "(default 60; with --faults: until 6 s after the last fault)")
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
                   help="the daemon's JSON feed rate (default 10 Hz, the daemon's own); "
                        "it also sends each epoch that used a DVL report or USBL fix")
    p.add_argument("--set", action="append", type=_override, default=[], metavar="KEY=VALUE",
                   help="override a scenario key, e.g. --set usbl.mode=reverse (repeatable)")
    p.add_argument("--keep", metavar="DIR", default=None,
                   help="work in DIR and keep it (config, daemon log, raw log)")
    g = p.add_argument_group("fault injection")
    g.add_argument("--faults", nargs="?", const="all", default=None, metavar="KIND,...",
                   help="inject faults (all kinds for the USBL mode, or the listed ones)")
    g.add_argument("--fault-every", type=float, default=5.0, metavar="SECONDS",
                   help="wall seconds between faults (default 5; the first at 4 s)")
    g.add_argument("--fault-repeat", type=int, default=1, metavar="N",
                   help="cycle through the kinds N times (default 1)")
    g.add_argument("--fault-schedule", metavar="FILE", default=None,
                   help="YAML list of {kind, at_s, duration_s} instead of --fault-every")
    g.add_argument("--no-baseline", action="store_true",
                   help="skip the no-fault run (no accuracy ratio)")


def run(args: argparse.Namespace) -> int:
    """Run the bench and print the report."""
    import asyncio
    from dataclasses import replace

    from navd.bench.faultreport import fault_table
    from navd.bench.faults import schedule_span
    from navd.bench.report import table
    from navd.bench.run import BenchOptions, run_bench

    if args.duration is not None and not args.duration > 0:
        raise UsageError("--duration must be > 0")
    if not 0.1 <= args.time_scale <= 100:
        raise UsageError("--time-scale must be in [0.1, 100]")
    if args.seed < 0:
        raise UsageError("--seed must be >= 0")
    faults = _faults(args)
    duration = args.duration
    if duration is None:
        duration = schedule_span(faults) + 6.0 if faults else 60.0
    opts = BenchOptions(scenario=args.scenario, duration_s=duration,
                        time_scale=args.time_scale, seed=args.seed, udp=args.udp,
                        mode=args.mode, overrides=dict(args.set),
                        json_hz=BenchOptions.json_hz if args.json_rate is None else args.json_rate,
                        workdir=Path(args.keep) if args.keep else None, faults=faults or None)
    if not args.json:
        print(f"navd bench: {opts.scenario}, {opts.duration_s:g} s at x{opts.time_scale:g}"
              f"{f', {len(faults)} faults' if faults else ''}, starting the daemon...",
              file=sys.stderr, flush=True)

    async def main() -> Any:
        # SIGTERM: unwind like Ctrl-C, so the daemon and the devices are always torn down.
        task = asyncio.current_task()
        assert task is not None
        loop = asyncio.get_running_loop()
        loop.add_signal_handler(signal.SIGTERM, task.cancel)
        try:
            if faults and not args.no_baseline:
                base_opts = replace(opts, faults=None, workdir=(
                    opts.workdir / "baseline" if opts.workdir is not None else None))
                if not args.json:
                    print("navd bench: baseline run without faults first...", file=sys.stderr,
                          flush=True)
                base = await run_bench(base_opts)
                opts.baseline = base.report
                if not args.json:
                    print("navd bench: now the run with faults...", file=sys.stderr, flush=True)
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
        if "faults" in r:
            print()
            print(fault_table(r["faults"]))
    ok = (r["daemon"]["exit_code"] == 0 and r["json_epochs"] > 0
          and r["nmea_parse_failures"] == 0)
    if "faults" in r:
        ok = ok and r["faults"]["summary"]["ok"]
    return 0 if ok else 1


def _faults(args: argparse.Namespace) -> list[Any]:
    """The fault schedule the options ask for (empty: no faults)."""
    from navd.bench.faults import kinds_for, load_schedule, schedule

    if args.fault_schedule:
        try:
            return load_schedule(args.fault_schedule)
        except (OSError, ValueError, yaml.YAMLError) as exc:
            raise UsageError(f"--fault-schedule: {exc}") from exc
    if args.faults is None:
        return []
    if not args.fault_every > 0.5:
        raise UsageError("--fault-every must be > 0.5 s")
    if args.fault_repeat < 1:
        raise UsageError("--fault-repeat must be >= 1")
    mode = dict(args.set).get("usbl.mode", "relay")
    names = None if args.faults == "all" else [k.strip() for k in args.faults.split(",") if k]
    try:
        kinds = kinds_for(str(mode), names)
    except ValueError as exc:
        raise UsageError(f"--faults: {exc}") from exc
    if not kinds:
        raise UsageError(f"--faults: none of those kinds applies to USBL mode {mode}")
    return schedule(kinds, args.fault_every, repeat=args.fault_repeat)


def _plain(x: Any) -> Any:
    return None if isinstance(x, float) else str(x)
