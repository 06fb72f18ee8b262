"""What this machine costs a periodic, mostly idle process like navd, measured.

Prints three figures that the bench's CPU, latency and gap figures depend on:

* **stalls**: a ``SCHED_FIFO`` probe (``navd.bench.stallprobe``, root needed for the
  priority) sleeps 2 ms at a time for ``--seconds``; every wake-up later than 2 ms is
  a stall of the whole (virtual) CPU, which no process on it can avoid;
* **sleep-and-wake CPU**: the CPU time one ``time.sleep(0.02)`` costs the sleeper
  (a bare-metal Linux machine: a few microseconds);
* **periodic work**: a fixed piece of Python work done once every 20 ms (as the fusion
  loop does) against the same work done back to back.

    .venv/bin/python tools/machine.py [--seconds 20]
"""

from __future__ import annotations

import argparse
import asyncio
import time

from navd.bench.stallprobe import StallProbe


def _work(n: int) -> int:
    x = 0
    for i in range(n):
        x += i * i
    return x


def periodic_cost(n: int, period_s: float = 0.02, cycles: int = 200) -> tuple[float, float]:
    """(CPU µs of ``_work(n)`` back to back, CPU µs per cycle when done every ``period_s``)."""
    t = time.process_time()
    for _ in range(cycles):
        _work(n)
    hot = (time.process_time() - t) / cycles
    t = time.process_time()
    for _ in range(cycles):
        _work(n)
        time.sleep(period_s)
    return hot * 1e6, (time.process_time() - t) / cycles * 1e6


async def _stalls(seconds: float) -> dict[str, object]:
    probe = StallProbe()
    await probe.start()
    await asyncio.sleep(seconds)
    s = await probe.stop()
    return {**s.summary(), "seconds": seconds,
            "stalled_s": round(float(s.duration.sum()), 3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="probe duration (default 20)")
    args = ap.parse_args()
    st = asyncio.run(_stalls(args.seconds))
    kind = "real-time" if st["realtime"] else "normal-priority (not root)"
    print(f"stalls ({kind} probe, {args.seconds:g} s): {st['stalls_over_10ms']} over 10 ms, "
          f"{st['stalls_over_40ms']} over 40 ms, longest {st['longest_ms']} ms, "
          f"{st['stalled_s']} s stopped in all")
    idle_hot, idle = periodic_cost(0)
    print(f"sleep-and-wake: {idle - idle_hot:.0f} µs of CPU per 20 ms sleep")
    for n in (2000, 8000):
        hot, per = periodic_cost(n)
        print(f"periodic work: {hot:.0f} µs back to back, {per:.0f} µs per cycle every 20 ms "
              f"({per / hot:.1f}x)")


if __name__ == "__main__":
    main()
