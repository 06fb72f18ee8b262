"""The fusion loop's schedule (``navd.io.ticker``), on a real event loop with a
manual clock that each tick moves on as far as the test says."""

from __future__ import annotations

import asyncio
from collections.abc import Callable

import pytest

from navd.clock import ManualClock, MonotonicClock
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


def _run_lazy(n_ticks: int, next_wake: Callable[[int], int],
              on_tick: Callable[[Ticker, int, float], None] | None = None,
              before: Callable[[Ticker, float], None] | None = None,
              ) -> tuple[list[float], list[float], list[list[int]], int]:
    """Tick on the real monotonic clock until ``n_ticks`` ran, waking as ``next_wake``
    says. Returns the tick times and the times they ran (both from t0), the ticks each
    wake-up ran (``after`` closes a wake-up's list), and the wake-ups the ticker
    counted. The assertions allow for the machine's stalls (up to ~0.15 s here), which
    merge wake-ups: a stalled one runs every tick then due."""
    ticks: list[float] = []
    ran: list[float] = []
    batches: list[list[int]] = [[]]

    async def main() -> int:
        loop = asyncio.get_running_loop()
        clock = MonotonicClock()
        t0 = clock.now()
        done = loop.create_future()
        ticker: Ticker

        def tick(t_k: float) -> None:
            k = round((t_k - t0) / PERIOD)
            ticks.append(t_k - t0)
            ran.append(clock.now() - t0)
            batches[-1].append(k)
            if on_tick is not None:
                on_tick(ticker, k, t_k)
            if len(ticks) == n_ticks and not done.done():
                done.set_result(None)

        def after() -> None:
            batches.append([])

        ticker = Ticker(loop, clock, t0, PERIOD, tick, lambda k, late, n: k,
                        next_wake=next_wake, after=after)
        failed = ticker.start()
        if before is not None:
            before(ticker, t0)
        await asyncio.wait([failed, done], timeout=10, return_when=asyncio.FIRST_COMPLETED)
        ticker.stop()
        assert not failed.done(), failed.exception()
        return ticker.wakes

    wakes = asyncio.run(main())
    return ticks, ran, [b for b in batches if b], wakes


def test_a_wake_up_steps_every_tick_due_since_the_last_in_order() -> None:
    ticks, ran, batches, wakes = _run_lazy(13, lambda k: k + 3)
    assert ticks == pytest.approx([k * PERIOD for k in range(1, 14)])  # none left out
    # woken for ticks 1, 4, 7, 10, 13 (or fewer, later, on a stalled machine): each
    # wake-up ran the ticks due since the one before, oldest first, none before its time
    assert [k for b in batches for k in b] == list(range(1, 14))
    assert wakes <= 5
    assert all(len(b) >= 3 for b in batches[1:])
    assert all(r >= t - 1e-6 for r, t in zip(ran, ticks, strict=True))


# Without the wake_by under test, tick 2 would wait for tick 101 (1 s): a stall of the
# machine delays it by far less.
LATE = 50 * PERIOD


def test_wake_by_brings_the_next_wake_up_forward_to_the_tick_at_or_after_it() -> None:
    def before(ticker: Ticker, t0: float) -> None:  # armed for tick 1: neither delays it
        ticker.wake_by(t0 + 3.5 * PERIOD)
        ticker.wake_by(t0 + 200 * PERIOD)

    def on_tick(ticker: Ticker, k: int, t_k: float) -> None:
        if k == 1:  # after tick 1 the wake-up is armed for tick 101: this asks for tick 4
            asyncio.get_running_loop().call_soon(ticker.wake_by, t_k + 2.5 * PERIOD)

    ticks, ran, batches, wakes = _run_lazy(4, lambda k: k + 100, on_tick, before)
    assert ticks == pytest.approx([k * PERIOD for k in range(1, 5)])
    assert ran[0] < LATE
    assert ran[3] < LATE
    assert wakes <= 2
    assert batches[0][0] == 1


def test_wake_by_from_inside_a_tick_is_taken_when_the_next_wake_up_is_armed() -> None:
    def on_tick(ticker: Ticker, k: int, t_k: float) -> None:
        if k == 2:
            ticker.wake_by(t_k + 0.1 * PERIOD)  # the next tick, not tick 102

    ticks, ran, _, _ = _run_lazy(3, lambda k: k + 100 if k >= 2 else k + 1, on_tick)
    assert ticks == pytest.approx([k * PERIOD for k in range(1, 4)])
    assert ran[2] < LATE
