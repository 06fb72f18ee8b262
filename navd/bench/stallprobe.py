"""A real-time probe of the machine's own stalls, to tell them from the daemon's.

A virtual machine can be paused by its host: every process in it, whatever its
priority, stops for tens of milliseconds (this project's 2-core VM was measured
stopping for up to ~100 ms several times a minute, even for a ``SCHED_FIFO``
process that only sleeps). An output gap that spans such a stall is the
machine's, not navd's. The probe is a tiny child process, ``SCHED_FIFO`` when
allowed (then CPU contention inside the machine cannot delay it), that sleeps
``period_s`` at a time and records every wake-up later than ``threshold_s`` as a
stall ``(start, duration)`` on ``CLOCK_MONOTONIC``, the clock the bench and the
daemon stamp outputs with. Without real-time priority (not root) its stalls also
include CPU contention, and ``realtime`` says so.
"""

from __future__ import annotations

import asyncio
import contextlib
import sys
from dataclasses import dataclass, field

import numpy as np

from navd.bench.process import pin_to, stop_for_json

_PROBE = """\
import json, os, signal, sys, time
period, threshold, limit = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
try:
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(sys.argv[4])))
    realtime = True
except (OSError, AttributeError):
    realtime = False
fd = -1
if len(sys.argv) > 5:  # a process whose CPU time the stalls may have been charged to
    try:
        fd = os.open("/proc/%d/schedstat" % int(sys.argv[5]), os.O_RDONLY)
    except OSError:
        fd = -1
def runtime():
    try:
        return int(os.pread(fd, 64, 0).split()[0]) / 1e9
    except (OSError, ValueError, IndexError):
        return None
stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
print("ready", flush=True)
stalls, wakes, prev = [], 0, time.monotonic()
rt_prev = runtime() if fd >= 0 else None
while not stop:
    time.sleep(period)
    now = time.monotonic()
    rt = runtime() if fd >= 0 else None
    late = now - prev - period
    if late > threshold and len(stalls) < limit:
        charged = 0.0
        if rt is not None and rt_prev is not None:  # at most what it ran beyond one period
            charged = min(late, max(0.0, rt - rt_prev - period))
        stalls.append((prev + period, late, charged))
    prev, wakes, rt_prev = now, wakes + 1, rt
print(json.dumps({"realtime": realtime, "wakes": wakes, "stalls": stalls}), flush=True)
"""


@dataclass
class Stalls:
    """What the probe saw: stall starts and durations (s), sorted by start."""

    start: np.ndarray = field(default_factory=lambda: np.zeros(0))
    duration: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: of each stall, the CPU time the watched process was charged for it (s): the
    #: guest counts a stopped virtual CPU's time to whatever was running on it
    charged: np.ndarray = field(default_factory=lambda: np.zeros(0))
    realtime: bool = False
    wakes: int = 0
    ran: bool = False

    def overlap(self, a: float, b: float) -> float:
        """Seconds of stall inside ``[a, b]``."""
        if b <= a or not self.start.size:
            return 0.0
        lo = np.maximum(self.start, a)
        hi = np.minimum(self.start + self.duration, b)
        return float(np.clip(hi - lo, 0.0, None).sum())

    def longest(self, a: float = -np.inf, b: float = np.inf) -> float:
        """The longest stall overlapping ``[a, b]`` (s), 0 if none."""
        if not self.start.size:
            return 0.0
        sel = (self.start + self.duration >= a) & (self.start <= b)
        return float(self.duration[sel].max()) if sel.any() else 0.0

    def charged_within(self, a: float, b: float) -> float:
        """CPU seconds the watched process was charged for stalls that began in [a, b]."""
        if not self.charged.size:
            return 0.0
        sel = (self.start >= a) & (self.start <= b)
        return float(self.charged[sel].sum())

    def count(self, at_least_s: float) -> int:
        """How many stalls lasted ``at_least_s`` or more."""
        return int((self.duration >= at_least_s).sum())

    def summary(self) -> dict[str, object]:
        """JSON-able figures for the report."""
        return {"probe_ran": self.ran, "realtime": self.realtime, "wakes": self.wakes,
                "stalls_over_10ms": self.count(0.010), "stalls_over_40ms": self.count(0.040),
                "longest_ms": round(self.longest() * 1e3, 1)}


class StallProbe:
    """Run the probe child alongside a bench run (``start``, then ``stop`` -> ``Stalls``)."""

    def __init__(self, period_s: float = 0.002, threshold_s: float = 0.002,
                 limit: int = 100_000, priority: int = 10, cpus: set[int] | None = None,
                 watch_pid: int | None = None) -> None:
        self._args = [str(period_s), str(threshold_s), str(limit), str(priority)]
        if watch_pid is not None:
            self._args.append(str(watch_pid))
        self._proc: asyncio.subprocess.Process | None = None
        self.cpus = cpus  #: the CPUs to watch (a virtual CPU can stall on its own)

    def _preexec(self) -> None:
        pin_to(self.cpus)

    async def start(self) -> None:
        """Spawn the probe and wait until it runs."""
        self._proc = await asyncio.create_subprocess_exec(
            sys.executable, "-c", _PROBE, *self._args, stdin=asyncio.subprocess.DEVNULL,
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.DEVNULL,
            preexec_fn=self._preexec)
        assert self._proc.stdout is not None
        async with asyncio.timeout(10):
            await self._proc.stdout.readline()

    async def stop(self) -> Stalls:
        """End the probe; what it measured (empty if it failed)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return Stalls()
        doc = await stop_for_json(proc)
        if doc is None:
            return Stalls()
        rows = np.asarray(doc["stalls"], dtype=float).reshape(-1, 3)
        return Stalls(rows[:, 0], rows[:, 1], rows[:, 2], bool(doc["realtime"]),
                      int(doc["wakes"]), True)

    async def abort(self) -> None:
        """Error paths: end the probe at once, and reap it and its pipe."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        if proc.returncode is None:
            with contextlib.suppress(ProcessLookupError):
                proc.kill()
        # Read the pipe to its end: an open pipe left behind when the event loop
        # closes raises later, from the garbage collector, in unrelated code.
        with contextlib.suppress(TimeoutError, OSError):
            async with asyncio.timeout(5):
                await proc.communicate()
