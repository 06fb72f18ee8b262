"""Soak test: the daemon against faulty devices for a long time; do its resources stay flat?

Runs ``navd bench`` (the daemon as a child process, simulated devices on ptys and
TCP) for ``--minutes`` of wall time at ``--time-scale`` (default 10x), with one
fault every ``--fault-every`` seconds of **wall** time, cycling through every
fault kind of the USBL mode (``navd.bench.faults``). Every ``--sample-every``
seconds it samples the daemon's RSS (/proc/PID/status VmRSS), its open file
descriptors (/proc/PID/fd) and its asyncio task count (the ``tasks`` counter of
its JSON feed). At the end it prints whether:

* RSS stayed flat: the median of the last fifth of the samples is within 10 %
  of the median of the first fifth after the warm-up (``--warmup``, default
  60 s, while caches and the allocator settle);
* the fd and task counts stayed flat: the most common value of the last fifth
  equals that of the first fifth (a count may dip while a device is unplugged);
* the daemon never crashed (running at every sample, exit code 0 on SIGTERM).

Exit code 0 if all three hold. ``python tools/soak.py --minutes 5`` for a quick check.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import statistics
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

from navd.bench import BenchOptions, BenchRun, run_bench
from navd.bench.faults import kinds_for, schedule

RSS_TOLERANCE = 0.10


def _rss_kb(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def _sample(run: BenchRun, t0: float) -> dict[str, Any]:
    pid = run.daemon.pid
    counters = (run.listener.json.last or {}).get("counters") or {}
    try:
        rss, fds = _rss_kb(pid), len(os.listdir(f"/proc/{pid}/fd"))
    except (FileNotFoundError, ProcessLookupError):
        rss, fds = 0, 0
    return {"t_s": round(time.monotonic() - t0, 1), "rss_kb": rss, "fds": fds,
            "tasks": counters.get("tasks"), "running": run.daemon.running}


def _mode(values: list[Any]) -> Any:
    return Counter(values).most_common(1)[0][0] if values else None


def verdict(samples: list[dict[str, Any]], warmup_s: float, exit_code: int | None
            ) -> dict[str, Any]:
    """Flatness of RSS, fds and tasks over ``samples``; no crash."""
    kept = [s for s in samples if s["t_s"] >= warmup_s and s["running"]]
    n = max(1, len(kept) // 5)
    first, last = kept[:n], kept[-n:]
    out: dict[str, Any] = {"samples": len(samples), "samples_after_warmup": len(kept)}
    if len(kept) < 4:
        out["error"] = "too few samples after the warm-up"
        out["ok"] = False
        return out
    rss0 = statistics.median(s["rss_kb"] for s in first)
    rss1 = statistics.median(s["rss_kb"] for s in last)
    out["rss_mb_start"], out["rss_mb_end"] = rss0 / 1024, rss1 / 1024
    out["rss_mb_max"] = max(s["rss_kb"] for s in kept) / 1024
    out["rss_change"] = (rss1 - rss0) / rss0 if rss0 else math.nan
    out["rss_flat"] = bool(abs(out["rss_change"]) <= RSS_TOLERANCE)
    for key in ("fds", "tasks"):
        a, b = _mode([s[key] for s in first]), _mode([s[key] for s in last])
        out[f"{key}_start"], out[f"{key}_end"] = a, b
        out[f"{key}_range"] = [min(s[key] for s in kept if s[key] is not None),
                               max(s[key] for s in kept if s[key] is not None)]
        out[f"{key}_flat"] = a is not None and a == b
    out["no_crash"] = bool(all(s["running"] for s in samples) and exit_code == 0)
    out["ok"] = bool(out["rss_flat"] and out["fds_flat"] and out["tasks_flat"]
                     and out["no_crash"])
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the soak and print the verdict."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, default=30.0, help="wall minutes (default 30)")
    p.add_argument("--time-scale", type=float, default=10.0, help="default 10")
    p.add_argument("--fault-every", type=float, default=30.0,
                   help="wall seconds between faults (default 30)")
    p.add_argument("--sample-every", type=float, default=5.0, help="default 5 s")
    p.add_argument("--warmup", type=float, default=60.0, help="wall s ignored at the start")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--scenario", default="lawnmower")
    p.add_argument("--usbl-mode", choices=("relay", "reverse"), default="relay")
    p.add_argument("--keep", default=None, help="work in this directory and keep it")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    args = p.parse_args(argv)

    duration = args.minutes * 60.0
    kinds = kinds_for(args.usbl_mode)
    repeat = max(1, math.ceil((duration - 10.0) / args.fault_every / len(kinds)))
    faults = [f for f in schedule(kinds, args.fault_every, first_s=10.0, repeat=repeat)
              if f.at_s + f.duration_s < duration - 5.0]
    samples: list[dict[str, Any]] = []
    sim_end = duration * args.time_scale

    async def sampler(run: BenchRun) -> None:
        t0 = time.monotonic()
        while run.clock.sim_now() < sim_end - args.sample_every * args.time_scale:
            samples.append(_sample(run, t0))
            if not args.json and len(samples) % 12 == 1:
                s = samples[-1]
                print(f"  t={s['t_s']:7.1f} s  RSS {s['rss_kb'] / 1024:6.1f} MB  fds {s['fds']}"
                      f"  tasks {s['tasks']}", file=sys.stderr, flush=True)
            await asyncio.sleep(args.sample_every)

    opts = BenchOptions(scenario=args.scenario, duration_s=duration,
                        time_scale=args.time_scale, seed=args.seed, faults=faults,
                        overrides={"usbl.mode": args.usbl_mode}, during=sampler,
                        workdir=Path(args.keep) if args.keep else None, disk_mb=2048)
    if not args.json:
        print(f"soak: {args.minutes:g} min at x{args.time_scale:g}, {len(faults)} faults "
              f"(one every {args.fault_every:g} s wall), sampling every "
              f"{args.sample_every:g} s", file=sys.stderr, flush=True)
    run = asyncio.run(run_bench(opts))
    v = verdict(samples, args.warmup, run.daemon.exit_code)
    f = run.report.get("faults", {}).get("summary", {})
    v["faults"] = {k: f.get(k) for k in ("faults", "survived", "bytes_lost", "max_gap_json_ms",
                                         "max_gap_nmea_ms")}
    v["faults"]["not_survived"] = [
        {"kind": r["kind"], "at_s": r["at_s"], "why": r.get("why")}
        for r in run.report.get("faults", {}).get("rows", []) if not r.get("survived")]
    if args.json:
        print(json.dumps({"verdict": v, "samples": samples}, default=str))
    else:
        print(f"soak: {len(samples)} samples over {args.minutes:g} min "
              f"({args.time_scale:g}x, faults every {args.fault_every:g} s wall)")
        print(f"  RSS     {v.get('rss_mb_start', 0):.1f} -> {v.get('rss_mb_end', 0):.1f} MB "
              f"({100 * v.get('rss_change', math.nan):+.1f} %, max {v.get('rss_mb_max', 0):.1f})"
              f"  flat within 10 %: {v.get('rss_flat')}")
        print(f"  fds     {v.get('fds_start')} -> {v.get('fds_end')} (range "
              f"{v.get('fds_range')})  flat: {v.get('fds_flat')}")
        print(f"  tasks   {v.get('tasks_start')} -> {v.get('tasks_end')} (range "
              f"{v.get('tasks_range')})  flat: {v.get('tasks_flat')}")
        print(f"  crash   none: {v.get('no_crash')} (exit code {run.daemon.exit_code})")
        print(f"  faults  {f.get('survived')}/{f.get('faults')} survived, bytes lost "
              f"{f.get('bytes_lost')}, longest gap JSON {f.get('max_gap_json_ms')} ms, "
              f"NMEA {f.get('max_gap_nmea_ms')} ms")
        for r in v["faults"]["not_survived"]:
            print(f"    not survived: {r['kind']} at {r['at_s']:.0f} s: "
                  + "; ".join(r["why"] or ["?"]))
        print(f"  overall {'OK' if v['ok'] else 'FAILED'}")
    return 0 if v["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
