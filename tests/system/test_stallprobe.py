"""The machine-stall probe and the fault report's gaps net of machine stalls."""

from __future__ import annotations

import asyncio
import time
from types import SimpleNamespace

import numpy as np
import pytest

from navd.bench.faultreport import gaps
from navd.bench.stallprobe import StallProbe, Stalls

pytestmark = pytest.mark.timeout(30)


def test_overlap_counts_only_the_stall_time_inside_the_interval() -> None:
    s = Stalls(np.array([1.0, 2.0, 5.0]), np.array([0.5, 0.1, 1.0]), realtime=True, ran=True)
    assert s.overlap(0.0, 10.0) == pytest.approx(1.6)
    assert s.overlap(1.25, 2.05) == pytest.approx(0.25 + 0.05)
    assert s.overlap(3.0, 4.0) == 0.0
    assert s.overlap(4.0, 3.0) == 0.0
    assert s.longest(1.9, 2.2) == pytest.approx(0.1)
    assert s.longest() == pytest.approx(1.0)
    assert s.count(0.5) == 2


def _run(t_emit: list[float], stalls: Stalls) -> SimpleNamespace:
    n = len(t_emit)
    json = SimpleNamespace(t_emit=t_emit, t=t_emit, seq=list(range(n)), t_recv=t_emit)
    nmea = SimpleNamespace(t_recv=[], kinds=[])
    return SimpleNamespace(listener=SimpleNamespace(json=json, nmea=nmea), stalls=stalls)


def test_a_gap_spanning_a_machine_stall_is_judged_net_of_it() -> None:
    t = [k * 0.02 for k in range(100)]
    t = t[:50] + [x + 0.1 for x in t[50:]]  # one 120 ms interval at t = 0.98
    stall = Stalls(np.array([1.0]), np.array([0.09]), realtime=True, ran=True)
    g = gaps(_run(t, stall), 0.0, 10.0)
    assert g["json_s"] == pytest.approx(0.12)
    assert g["json_net_s"] == pytest.approx(0.03)
    # the daemon's own gap is not hidden by a stall elsewhere
    elsewhere = Stalls(np.array([0.2]), np.array([0.09]), realtime=True, ran=True)
    assert gaps(_run(t, elsewhere), 0.0, 10.0)["json_net_s"] == pytest.approx(0.12)
    # a probe without real-time priority measured contention too: raw gaps are judged
    soft = Stalls(np.array([1.0]), np.array([0.09]), realtime=False, ran=True)
    assert gaps(_run(t, soft), 0.0, 10.0)["json_net_s"] == pytest.approx(0.12)


def test_the_probe_runs_and_sees_a_stopped_process() -> None:
    """A stall is a late wake-up: stopping the probe itself with SIGSTOP must show."""
    import os
    import signal

    async def main() -> Stalls:
        probe = StallProbe()
        await probe.start()
        assert probe._proc is not None
        await asyncio.sleep(0.2)
        t0 = time.monotonic()
        os.kill(probe._proc.pid, signal.SIGSTOP)
        await asyncio.sleep(0.3)
        os.kill(probe._proc.pid, signal.SIGCONT)
        await asyncio.sleep(0.2)
        s = await probe.stop()
        assert s.ran
        assert s.wakes > 50
        assert s.longest(t0, t0 + 0.35) >= 0.25
        return s

    s = asyncio.run(main())
    assert s.summary()["stalls_over_40ms"] >= 1


def test_latency_net_of_stalls_uses_the_send_time_and_subtracts_the_stall() -> None:
    from navd.bench.report import latencies_ms

    # DVL written at 1.000 s and 2.000 s; the epochs that first used them were sent at
    # 1.015 s and 2.110 s (a 100 ms machine stall at 2.005 s), received 1 ms later
    class E(SimpleNamespace):
        def __len__(self) -> int:
            return len(self.t_emit)

    e = E(dvl_last_rx=[0.5, 1.001, 2.002], t_emit=[0.9, 1.015, 2.110],
          t_recv=[0.901, 1.016, 2.111])
    stall = Stalls(np.array([2.005]), np.array([0.1]), realtime=True, ran=True)
    arrival = latencies_ms([1.0, 2.0], e, (0.0, 10.0))
    assert arrival == pytest.approx([16.0, 111.0])
    net = latencies_ms([1.0, 2.0], e, (0.0, 10.0), sent=True, stalls=stall)
    assert net == pytest.approx([15.0, 10.0])


def test_abort_reaps_the_probe_and_reads_its_pipe_to_the_end() -> None:
    """An error path must not leave the probe's pipe open when the event loop closes."""

    async def main() -> asyncio.subprocess.Process:
        probe = StallProbe()
        await probe.start()
        proc = probe._proc
        assert proc is not None
        await probe.abort()
        await probe.abort()  # twice is harmless
        return proc

    proc = asyncio.run(main())
    assert proc.returncode is not None
    assert proc.stdout is not None
    assert proc.stdout.at_eof()
