"""The fusion loop's schedule (``navd.io.ticker``), on a real event loop with a
manual clock that each tick moves on as far as the test says."""

from __future__ import annotations

import asyncio
from collections.abc import Callable

import pytest

from navd.clock import ManualClock
from navd.io.ticker import Ticker

pytestmark = pytest.mark.timeout(20)
PERIOD = 0.01


def _run(n_ticks: int, lateness: Callable[[int], float],
         behind: Callable[[int, float, int], int] | None = None,
         fail_at: int | None = None) -> tuple[list[float], list[tuple[int, float, int]],
                                               list[str], BaseException | None]:
    """Tick until ``n_ticks`` ran; after tick ``k`` the clock stands ``lateness(k)``
    past ``t_k``. Returns the tick times, the ``behind`` calls, the order of ticks and
    event-loop passes, and what ``start()`` raised."""
    ticks: list[float] = []
    calls: list[tuple[int, float, int]] = []
    order: list[str] = []

    async def main() -> BaseException | None:
        loop = asyncio.get_running_loop()
        clock = ManualClock(0.0)
        done = loop.create_future()

        def tick(t_k: float) -> None:
            k = round(t_k / PERIOD)
            if k == fail_at:
                raise RuntimeError("a tick's bug")
            ticks.append(t_k)
            order.append(f"tick{k}")
            loop.call_soon(order.append, f"pass after tick{k}")
            clock.set(max(clock.now(), t_k + lateness(k)))
            if len(ticks) == n_ticks and not done.done():
                done.set_result(None)

        def on_behind(k: int, late_s: float, n: int) -> int:
            calls.append((k, late_s, n))
            return behind(k, late_s, n) if behind is not None else k

        ticker = Ticker(loop, clock, 0.0, PERIOD, tick, on_behind)
        failed = ticker.start()
        await asyncio.wait([failed, done], timeout=10, return_when=asyncio.FIRST_COMPLETED)
        ticker.stop()
        n = len(ticks)
        await asyncio.sleep(5 * PERIOD)
        assert len(ticks) == n, "no tick after stop()"
        return failed.exception() if failed.done() else None

    err = asyncio.run(main())
    return ticks, calls, order, err


def test_ticks_fall_on_the_grid_one_event_loop_pass_each() -> None:
    ticks, calls, order, err = _run(5, lambda k: 0.001)
    assert ticks == pytest.approx([k * PERIOD for k in range(1, 6)])
    assert calls == []
    assert err is None
    # each tick ran in its own pass of the event loop (the one after it came between)
    assert order[:4] == ["tick1", "pass after tick1", "tick2", "pass after tick2"]


def test_ticks_found_due_run_back_to_back_at_their_own_times() -> None:
    # tick 3 ends 3.5 periods late: ticks 4, 5, 6 are due, run at once (not an overrun)
    ticks, calls, order, err = _run(8, lambda k: 0.035 if k == 3 else 0.0)
    assert ticks == pytest.approx([k * PERIOD for k in range(1, 9)])
    assert calls == []
    assert err is None
    i = order.index("tick3")
    assert order[i:i + 5] == ["tick3", "tick4", "tick5", "tick6", "pass after tick3"]


def test_an_overrun_is_reported_and_caught_up_or_skipped_as_the_owner_says() -> None:
    late = lambda k: 0.1 if k == 2 else 0.0  # noqa: E731 - tick 2 ends 10 periods late
    ticks, calls, _, err = _run(14, late)  # catch up: every tick, none missing
    assert ticks == pytest.approx([k * PERIOD for k in range(1, 15)])
    assert len(calls) == 1  # one stall, reported once (not again while catching up)
    assert err is None
    k, late_s, n = calls[0]
    assert (k, n) == (3, 9)
    assert late_s == pytest.approx(0.09)

    ticks, calls, _, err = _run(6, late, behind=lambda k, late_s, n: k + n)  # skip
    assert ticks == pytest.approx([PERIOD * k for k in (1, 2, 12, 13, 14, 15)])
    assert [c[0] for c in calls] == [3]
    assert err is None


def test_what_a_tick_raises_ends_the_schedule_through_the_start_future() -> None:
    ticks, _, _, err = _run(5, lambda k: 0.0, fail_at=3)
    assert ticks == pytest.approx([PERIOD, 2 * PERIOD])
    assert isinstance(err, RuntimeError)
    assert "bug" in str(err)
