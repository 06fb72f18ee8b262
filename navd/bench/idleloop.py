"""The machine's floor for a fixed-rate asyncio loop: what an empty one costs.

The bench runs ``python -m navd.bench.idleloop --hz 50`` on the daemon's CPU
alongside the daemon, over the same span. It sleeps to each tick of a fixed grid
(as the daemon's fusion loop does) and does nothing else; on SIGTERM it prints one
JSON line ``{"cpu_s", "wall_s", "ticks"}`` and exits 0. Its CPU share is what any
Python process waking at that rate pays on this machine before it does any work:
on a virtual machine a sleep-and-wake is charged 0.2-0.5 ms, so the daemon's CPU
figure is read against it (``IdleLoop.result``).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import signal
import sys
import time
from dataclasses import dataclass

from navd.bench.process import child_preexec, stop_for_json


@dataclass(frozen=True, slots=True)
class IdleLoopResult:
    """The empty loop's CPU time over its wall time."""

    cpu_s: float
    wall_s: float
    ticks: int

    @property
    def cpu_percent(self) -> float:
        """CPU % of one core."""
        return 100.0 * self.cpu_s / self.wall_s if self.wall_s > 0 else float("nan")


async def _tick_until_stopped(hz: float) -> IdleLoopResult:
    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    loop.add_signal_handler(signal.SIGTERM, stop.set)
    period = 1.0 / hz
    t0, c0 = time.monotonic(), time.process_time()
    k = 0
    while not stop.is_set():
        k += 1
        delay = t0 + k * period - time.monotonic()
        if delay > 0:
            await asyncio.sleep(delay)  # SIGTERM is seen within a tick
    return IdleLoopResult(time.process_time() - c0, time.monotonic() - t0, k)


def main(argv: list[str] | None = None) -> int:
    """Tick at ``--hz`` until SIGTERM; print the result as one JSON line."""
    p = argparse.ArgumentParser(prog="python -m navd.bench.idleloop")
    p.add_argument("--hz", type=float, default=50.0)
    args = p.parse_args(argv)
    r = asyncio.run(_tick_until_stopped(args.hz))
    print(json.dumps({"cpu_s": r.cpu_s, "wall_s": r.wall_s, "ticks": r.ticks}), flush=True)
    return 0


class IdleLoop:
    """The idle loop as a child process on ``cpus`` (``start``, then ``stop``)."""

    def __init__(self, hz: float, cpus: set[int] | None = None) -> None:
        self.hz = hz
        self.cpus = cpus
        self.proc: asyncio.subprocess.Process | None = None

    async def start(self) -> None:
        """Start ticking."""
        self.proc = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "navd.bench.idleloop", "--hz", str(self.hz),
            stdin=asyncio.subprocess.DEVNULL, stdout=asyncio.subprocess.PIPE,
            stderr=asyncio.subprocess.DEVNULL, preexec_fn=child_preexec(self.cpus))

    async def stop(self, timeout_s: float = 5.0) -> IdleLoopResult | None:
        """SIGTERM it and read its figures (None if it failed); always reaped."""
        proc, self.proc = self.proc, None
        if proc is None:
            return None
        doc = await stop_for_json(proc, timeout_s)
        try:
            return IdleLoopResult(float(doc["cpu_s"]), float(doc["wall_s"]), int(doc["ticks"]))
        except (KeyError, TypeError, ValueError):  # no answer (None) or not its fields
            return None


if __name__ == "__main__":
    raise SystemExit(main())
