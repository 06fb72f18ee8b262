"""The bench's idle-loop floor: an empty asyncio loop ticking at a fixed rate."""

from __future__ import annotations

import asyncio

import pytest

from navd.bench.idleloop import IdleLoop, IdleLoopResult

pytestmark = pytest.mark.timeout(30)


def test_the_idle_loop_ticks_on_its_grid_and_reports_its_cpu_time() -> None:
    async def main() -> IdleLoopResult | None:
        idle = IdleLoop(50.0)
        await idle.start()
        await asyncio.sleep(2.0)
        return await idle.stop()

    r = asyncio.run(main())
    assert r is not None
    # the child's own span (from its first tick to SIGTERM) is most of the 2 s
    assert 0.8 < r.wall_s < 2.5
    assert r.ticks == pytest.approx(50.0 * r.wall_s, abs=3)  # a fixed grid, caught up
    assert 0.0 <= r.cpu_s < r.wall_s
    assert r.cpu_percent == pytest.approx(100.0 * r.cpu_s / r.wall_s)


def test_stopping_an_idle_loop_that_never_started_or_already_stopped_is_harmless() -> None:
    async def main() -> tuple[IdleLoopResult | None, IdleLoopResult | None]:
        idle = IdleLoop(10.0)
        first = await idle.stop()
        await idle.start()
        await asyncio.sleep(0.5)
        await idle.stop()
        return first, await idle.stop()

    assert asyncio.run(main()) == (None, None)
