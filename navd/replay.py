"""Replay a raw log through the navigation core, exactly as the daemon runs it.

The daemon's core loop is: bytes arrive on a stream at ``t_rx`` ->
``Sources.feed`` -> measurements queued into the ``Navigator`` -> the navigator
is stepped at a fixed rate (``FixedRateLoop``). A replay runs the same loop on
the log's time base: each record's time is its ``t_rx``, and every tick that
falls strictly before a record is stepped before that record is fed, so tick
``T`` sees exactly the data received at or before ``T``. The same log therefore
always gives the same solution, byte for byte.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from navd.rawlog import FLAG_TX, RawLogReader, Record, RecordKind, iter_records
from navd.replay_pipeline import Pipeline, Predecoded
from navd.sources import Sources

CHUNK = 1 << 20
Origin = tuple[float, float, float]


class FixedRateLoop:
    """Tick schedule of the fusion loop on an integer-nanosecond time base.

    Ticks fall on the grid ``phase_ns + k * period_ns``. By default the phase is
    0 (multiples of the period); ``align(t0_ns)`` puts the grid where the live
    daemon's was (it steps at ``t0 + k / rate``, k >= 1, and records ``t0`` in a
    ``loop`` NOTE of the raw log). Integer arithmetic keeps tick times exact and
    deterministic.

    Args:
        rate_hz: loop rate (Hz).
        max_catchup: most ticks ``due`` returns at once (a live loop that fell
            behind skips older ticks, counted in ``skipped``). ``None`` = never
            skip (replay).
    """

    __slots__ = ("max_catchup", "next_ns", "period_ns", "phase_ns", "skipped")

    def __init__(self, rate_hz: float = 50.0, max_catchup: int | None = None) -> None:
        self.period_ns = _period_ns(rate_hz)
        self.phase_ns = 0
        self.next_ns: int | None = None
        self.max_catchup = max_catchup
        self.skipped = 0

    def _ceil(self, t_ns: int) -> int:
        """First grid tick at or after ``t_ns``."""
        p, ph = self.period_ns, self.phase_ns
        return ph + -(-(t_ns - ph) // p) * p

    def start(self, t_ns: int) -> None:
        """First tick at the first grid point at or after ``t_ns``."""
        self.next_ns = self._ceil(t_ns)

    def align(self, t0_ns: int, rate_hz: float | None = None) -> None:
        """Move the grid to ``t0_ns + k * period`` (optionally a new rate), k >= 1.

        Ticks already stepped stay stepped: the next tick is the first new grid
        point after both ``t0_ns`` and the last tick returned.
        """
        if rate_hz is not None:
            self.period_ns = _period_ns(rate_hz)
        self.phase_ns = t0_ns % self.period_ns
        after = t0_ns + 1 if self.next_ns is None else max(t0_ns + 1, self.next_ns)
        self.next_ns = self._ceil(after)

    def next_deadline(self) -> float | None:
        """Time (s) of the next tick, None before ``start``."""
        return None if self.next_ns is None else self.next_ns / 1e9

    def due(self, t_ns: int, inclusive: bool = True) -> list[float]:
        """Tick times (s) up to ``t_ns`` (``<=`` if ``inclusive`` else ``<``), in order.

        Starts the loop at ``t_ns`` if it was not started.
        """
        if self.next_ns is None:
            self.start(t_ns)
        nxt, period, ph = self.next_ns, self.period_ns, self.phase_ns
        assert nxt is not None
        last = t_ns if inclusive else t_ns - 1
        if last < nxt:
            return []
        if last < nxt + period and self.max_catchup != 0:  # one tick: the usual case
            self.next_ns = nxt + period
            return [nxt / 1e9]
        k0, k1 = (nxt - ph) // period, (last - ph) // period
        if self.max_catchup is not None and k1 - k0 + 1 > self.max_catchup:
            self.skipped += k1 - k0 + 1 - self.max_catchup
            k0 = k1 - self.max_catchup + 1
        self.next_ns = ph + (k1 + 1) * period
        return [(ph + k * period) / 1e9 for k in range(k0, k1 + 1)]


def _period_ns(rate_hz: float) -> int:
    if not rate_hz > 0:
        raise ValueError(f"loop rate must be positive, got {rate_hz!r}")
    return round(1e9 / rate_hz)


@dataclass(slots=True)
class ReplayStats:
    """What a replay did."""

    records: int = 0
    data_records: int = 0
    unknown_stream_records: int = 0
    measurements: int = 0
    epochs: int = 0
    first_t: float | None = None
    last_t: float | None = None
    wall_s: float = 0.0
    streams: dict[str, Any] = field(default_factory=dict)
    log: dict[str, Any] = field(default_factory=dict)
    read: Any = None  #: the log reader's ``ReadStats`` (corrupt records, skipped bytes)

    @property
    def log_duration_s(self) -> float:
        """Span of the log's data (s)."""
        if self.first_t is None or self.last_t is None:
            return 0.0
        return self.last_t - self.first_t


NavigatorFactory = Callable[[RawLogReader], Any]
"""Builds the navigator once the log's header and stream declarations are known."""


def run_loop(records: Iterator[Record], reader: RawLogReader, sources: Sources,
             make_navigator: NavigatorFactory, loop: FixedRateLoop,
             emit: Callable[[Any], None], follow_grid: bool = True,
             output_every: int = 1) -> ReplayStats:
    """The daemon's loop over recorded data: feed, queue, step at the fixed rate.

    Args:
        records: the log's records in file order.
        reader: the reader producing them (its ``streams`` map ids to names).
        sources: decoders/converters; streams are declared on it as they appear.
        make_navigator: called once, at the first data record (or ``loop`` NOTE).
        loop: the tick schedule (started at the first data record).
        emit: receives each ``NavSolution`` (``None`` results are skipped).
        follow_grid: on a ``loop`` NOTE (``{"event": "loop", "t0_ns", "rate_hz"}``,
            written by the daemon when its loop starts), step on the daemon's
            grid and at its rate, from its first tick on.
        output_every: emit the solution of every n-th tick (every tick is stepped).

    Returns:
        counters; ``stats.streams`` holds the per-stream decode statistics.
    """
    run = _Run(reader, sources, make_navigator, loop, emit, max(1, output_every))
    names = run.names
    feed = sources.feed
    stats = run.stats
    next_ns = last_ns = n_rec = n_data = n_meas = 0
    data_kind = RecordKind.DATA
    predecoded = Predecoded
    add: Any = None
    for rec in records:
        n_rec += 1
        if rec.kind is not data_kind:
            if rec.kind is RecordKind.NOTE:
                if follow_grid and run.note(rec) and add is not None:
                    next_ns = loop.next_ns or 0
            else:
                _declare(rec, reader, sources, names)
            continue
        if rec.flags & FLAG_TX:  # what the host sent the device
            continue
        name = names.get(rec.stream)
        if name is None:  # undeclared, or a protocol navd does not fuse
            stats.unknown_stream_records += 1
            continue
        t_ns = rec.t_ns
        if add is None:
            add = run.begin(t_ns)
            next_ns = loop.next_ns or 0
        if t_ns > next_ns:  # ticks strictly before this record come first
            run.step_until(t_ns, inclusive=False)
            next_ns = loop.next_ns or 0
        n_data += 1
        last_ns = t_ns
        ms = rec.payload if type(rec) is predecoded else feed(name, t_ns / 1e9, rec.payload)
        if ms:
            n_meas += len(ms)
            for m in ms:
                add(m)
    if add is not None:
        stats.last_t = last_ns / 1e9
        run.step_until(last_ns, inclusive=True)
    stats.records, stats.data_records, stats.measurements = n_rec, n_data, n_meas
    stats.streams = dict(sources.streams)
    stats.log = dict(reader.header)
    stats.read = reader.stats
    return stats


class _Run:
    """State of one replay besides the hot loop's locals."""

    def __init__(self, reader: RawLogReader, sources: Sources, make_navigator: NavigatorFactory,
                 loop: FixedRateLoop, emit: Callable[[Any], None], every: int = 1) -> None:
        self.reader, self.sources, self.make_navigator = reader, sources, make_navigator
        self.loop, self.emit = loop, emit
        self.names: dict[int, str] = {}
        self.nav: Any = None
        self.every = every
        self.ticks = every - 1  # the first tick is emitted
        self.stats = ReplayStats()

    def begin(self, t_ns: int) -> Callable[[Any], None]:
        """First data record: build the navigator if needed, start the loop."""
        if self.nav is None:
            self.nav = self.make_navigator(self.reader)
        if self.loop.next_ns is None:
            self.loop.start(t_ns)
        self.stats.first_t = t_ns / 1e9
        return self.nav.add  # type: ignore[no-any-return]

    def step_until(self, t_ns: int, inclusive: bool) -> None:
        """Step every tick due by ``t_ns``; emit the solution of every ``every``-th."""
        step, emit, every = self.nav.step, self.emit, self.every
        n = 0
        k = self.ticks
        for t in self.loop.due(t_ns, inclusive):
            k += 1
            if k >= every:
                k = 0
                if (sol := step(t)) is not None:
                    emit(sol)
                    n += 1
            else:
                step(t, False)
        self.ticks = k
        self.stats.epochs += n

    def note(self, rec: Record) -> bool:
        """A NOTE record; True if it was the daemon's ``loop`` start (grid applied)."""
        try:
            doc = json.loads(rec.payload)
            t0_ns, rate = int(doc["t0_ns"]), float(doc["rate_hz"])
        except (ValueError, KeyError, TypeError):
            return False
        if doc.get("event") != "loop" or not rate > 0:
            return False
        if self.nav is None:
            self.nav = self.make_navigator(self.reader)
        elif self.loop.next_ns is not None:
            self.step_until(rec.t_ns, inclusive=False)  # ticks of the old grid first
        self.loop.align(t0_ns, rate)
        return True


def _declare(rec: Record, reader: RawLogReader, sources: Sources, names: dict[int, str]) -> None:
    """A STREAM record: declare its stream on ``sources`` (once per name).

    A stream of a protocol ``Sources`` does not know is left undeclared: its
    records are counted and skipped.
    """
    if rec.kind is RecordKind.STREAM and rec.stream in reader.streams:
        info = reader.streams[rec.stream]
        if info.name not in sources.streams:
            try:
                sources.add_stream(info.name, info.protocol)
            except ValueError:
                return
        names[rec.stream] = info.name


def replay_file(path: str, sources: Sources, make_navigator: NavigatorFactory,
                emit: Callable[[Any], None], rate_hz: float = 50.0,
                progress: bool | None = None, follow_grid: bool = True,
                output_every: int = 1, jobs: int | None = None) -> ReplayStats:
    """Replay the raw log at ``path``; see ``run_loop``.

    Args:
        jobs: 2 decodes the IMU stream in a second process (``navd.replay_pipeline``;
            identical output), 1 runs in this process; ``None`` = 2 for logs over
            16 MiB on a machine with two or more cores.
        progress: show a tqdm bar on stderr; ``None`` = only if stderr is a TTY.
        follow_grid: follow a recorded ``loop`` NOTE (see ``run_loop``).
        output_every: emit every n-th tick's solution (see ``run_loop``).

    Raises:
        OSError: the log cannot be read.
    """
    t0 = time.perf_counter()
    reader = RawLogReader()
    size = os.path.getsize(path)
    if jobs is None:
        jobs = 2 if size > 16 * CHUNK and (os.cpu_count() or 1) >= 2 else 1
    pipe = Pipeline(path, reader) if jobs >= 2 else None  # started before any thread
    show = sys.stderr.isatty() if progress is None else progress
    bar = None
    with open(path, "rb") as fh:
        if show and size > 4 * CHUNK:
            try:
                from tqdm import tqdm
            except ImportError:  # tqdm is optional: no bar then
                tqdm = None
            if tqdm is not None:
                bar = tqdm(total=size, unit="B", unit_scale=True, desc="replay", leave=False,
                           file=sys.stderr)
        update = bar.update if bar is not None else None
        try:
            records = (pipe.records(update) if pipe is not None
                       else iter_records(fh, reader, update))
            stats = run_loop(records, reader, sources, make_navigator,
                             FixedRateLoop(rate_hz), emit, follow_grid, output_every)
        finally:
            if bar is not None:
                bar.close()
            if pipe is not None:
                pipe.close()
    if pipe is not None:
        stats.streams.update(pipe.child_streams)  # the IMU's decode counters
        stats.read = reader.stats
    stats.wall_s = time.perf_counter() - t0
    return stats
