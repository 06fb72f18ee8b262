"""The live daemon: device runners, the fixed-rate fusion loop, outputs, recorder.

Wiring (the only module besides ``cli`` that imports everything)::

    DeviceRunner(imu) ─┐                        ┌─> NMEA/UDP sinks
    DeviceRunner(dvl) ─┼─> MeasurementQueue ─> FusionLoop ─> JSON/UDP sinks
    DeviceRunner(usbl)─┘        (bounded)      (Navigator)  └─> sd_notify watchdog
           └──────────── every byte ──> Recorder (raw log)

The loop runs on a fixed grid ``t_k = t0 + k / rate``: tick ``t_k`` steps the
navigator with every measurement received at or before ``t_k``. The grid's
``t0`` and rate go into the raw log, so ``navd replay`` steps the same grid
and reproduces the live solution. Every tick is stepped, but the loop wakes only
for the ticks whose result is needed (``_next_wake``): an output epoch, the tick
before it (its serial reads feed the epoch), the tick after a DVL report or USBL
fix, and every ``WAKE_GAP_S`` at least; a wake-up steps the ticks in between
first, in order. The watchdog is fed from the loop only, so a stalled loop gets
the service restarted.
"""

from __future__ import annotations

import asyncio
import contextlib
import gc
import math
import signal
import time
from typing import Any

import structlog

from navd import __version__
from navd.clock import Clock, MonotonicClock
from navd.config import Config
from navd.devices import DvlAdapter, ImuAdapter, UsblAdapter, frame_errors, rejected
from navd.fusion.config import FusionConfig
from navd.fusion.estimator import Navigator
from navd.geodesy import LocalFrame
from navd.io.links import Backoff, ReadGate, serial_opener, tcp_opener
from navd.io.runner import DeviceRunner, MeasurementQueue
from navd.io.ticker import Ticker, first_tick_at
from navd.rawlog import StreamInfo
from navd.sinks.base import build_sinks
from navd.systemd import Notifier

log = structlog.get_logger("navd")

#: raw-log stream ids (the same as the simulator's logs)
#: missed loop ticks stepped after a stall (10 s at 50 Hz); beyond that, skip ahead
MAX_CATCHUP_TICKS = 500
STREAM_IDS = {"imu": 0, "dvl": 1, "usbl": 2}
#: a DVL reports several times a second, locked or not: this long silent, the TCP
#: connection is taken as dead (half-open after a DVL reboot) and reopened
DVL_IDLE_RECONNECT_S = 5.0
#: while the recorder is stopped (disk full), try a new file this often
RECORDER_RETRY_S = 2.0
#: health counters are checked this often; each kind of warning at most once per
#: ``WARN_EVERY_S`` per device (with the counts since the last one)
HEALTH_EVERY_S = 1.0
WARN_EVERY_S = 10.0
#: the loop wakes at least this often (serial reads, watchdog, health checks)
WAKE_GAP_S = 0.1


class Daemon:
    """One navd process. ``run()`` until SIGTERM/SIGINT, then flush and return."""

    def __init__(self, cfg: Config, clock: Clock | None = None) -> None:
        self.cfg = cfg
        self.clock = clock or MonotonicClock()
        o = cfg.origin
        self.origin = (o.lat_deg, o.lon_deg, o.height_m)
        fusion = cfg.fusion if isinstance(cfg.fusion, FusionConfig) else FusionConfig()
        self.navigator = Navigator(fusion, cfg.fusion_mode, self.origin)
        self.queue = MeasurementQueue()
        self.read_gate = ReadGate() if cfg.loop.batch_serial_reads else None
        self._ticker: Ticker | None = None
        self._wakes = 0  # the loop's wake-ups, once it has ended
        self._lazy = not cfg.loop.wake_every_tick
        self._t0 = 0.0
        self._period = 1.0 / cfg.loop.rate_hz
        self._wake_gap = max(1, int(WAKE_GAP_S / self._period + 1e-9))  # in ticks
        self.runners: dict[str, DeviceRunner] = {}
        self.recorder: Any = None
        self.notifier = Notifier()
        self._stop = asyncio.Event()
        self.steps = 0
        self.overruns = 0
        self.loop_errors = 0
        self.task_restarts = 0
        self._tasks_n = 0
        self._next_health = 0.0
        self._health_prev: dict[str, int] = {}
        self._health_warned: dict[str, tuple[float, int]] = {}
        self.gc_max_pause_ms = 0.0
        self.gc_slow = 0  # collections that took longer than half a loop period
        self._gc_t0 = 0.0
        self.sinks = build_sinks(cfg.outputs, predict=self.navigator.predict,
                                 origin_height_m=o.height_m)
        for sink in self.sinks.sinks:  # the JSON feed carries the daemon's counters
            if hasattr(sink, "counters_source"):
                sink.counters_source = self._emit_counters
        self._streams = self._stream_infos()
        if cfg.recorder.enabled:
            from navd.recorder import Recorder

            self.recorder = Recorder.from_config(
                cfg.recorder, self._streams, clock=self.clock.now, retry_s=RECORDER_RETRY_S,
                meta={"navd_version": __version__, "origin": list(self.origin),
                      "fusion_mode": cfg.fusion_mode, "loop_rate_hz": cfg.loop.rate_hz})
        self._build_runners()
        self._counter_keys = [
            (r, tuple(f"{name}_{k}" for k in (
                "connected", "connects", "bytes_rx", "bytes_unrecorded", "last_rx",
                "frame_errors", "rejected", "checksum_errors", "bytes_skipped")))
            for name, r in self.runners.items()]

    # ----------------------------------------------------------------- wiring

    def _stream_infos(self) -> list[StreamInfo]:
        d = self.cfg.devices
        out = [StreamInfo(0, "imu", "xsens", f"serial:{d.imu.port}")]
        if d.dvl is not None:
            out.append(StreamInfo(1, "dvl", "waterlinked", f"tcp:{d.dvl.host}:{d.dvl.port}"))
        if d.usbl is not None:
            extra: dict[str, Any] = {"mode": d.usbl.mode, "origin": list(self.origin),
                                     "beacon_id": d.usbl.beacon_id}
            station = self._station_ned()
            if station is not None:
                extra["station_ned"] = list(station)
            out.append(StreamInfo(2, "usbl", "seatrac", f"serial:{d.usbl.port}", extra))
        return out

    def _station_ned(self) -> tuple[float, float, float] | None:
        usbl = self.cfg.devices.usbl
        if usbl is None or usbl.beacon is None:
            return None
        b = usbl.beacon
        n, e, _ = LocalFrame(*self.origin).from_geodetic(b.lat_deg, b.lon_deg, self.origin[2])
        return (n, e, b.depth_m)

    def _build_runners(self) -> None:
        d = self.cfg.devices
        rec = self.recorder

        def add(adapter: Any, opener: Any, backoff: Backoff | None = None,
                idle_timeout_s: float | None = None, aiding: Any = None) -> None:
            name = adapter.name
            self.runners[name] = DeviceRunner(
                adapter, opener, self.clock, self.queue, STREAM_IDS[name], rec, backoff,
                idle_timeout_s=idle_timeout_s, on_measurements=aiding)

        add(ImuAdapter(d.imu.rates), serial_opener(d.imu.port, d.imu.baudrate, self.read_gate))
        if d.dvl is not None:
            wanted = {k: getattr(d.dvl, k) for k in (
                "speed_of_sound", "range_mode", "mounting_rotation_offset", "acoustic_enabled",
                "dark_mode_enabled", "periodic_cycling_enabled") if getattr(d.dvl, k) is not None}
            add(DvlAdapter(wanted), tcp_opener(d.dvl.host, d.dvl.port),
                Backoff(d.dvl.reconnect_min_s, d.dvl.reconnect_max_s), DVL_IDLE_RECONNECT_S,
                aiding=self._dvl_arrived)
        if d.usbl is not None:
            u = d.usbl
            add(UsblAdapter(u.mode, u.beacon_id, u.interval_s, u.timeout_s, self._station_ned(),
                            self.origin), serial_opener(u.port, u.baudrate, self.read_gate),
                aiding=self._wake_by)

    # ----------------------------------------------------------------- running

    def stop(self) -> None:
        """Ask ``run`` to finish (signal-safe)."""
        self._stop.set()

    def reopen(self) -> None:
        """SIGHUP: reopen the recorder file (log rotation by an outside tool)."""
        log.info("sighup_reopen")
        if self.recorder is not None:
            self.recorder.reopen()

    async def run(self) -> int:
        """Serve until stopped; returns the exit code (0 after a clean stop)."""
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGTERM, signal.SIGINT):
            loop.add_signal_handler(sig, self.stop)
        loop.add_signal_handler(signal.SIGHUP, self.reopen)
        log.info("navd_start", version=__version__, mode=self.cfg.fusion_mode,
                 loop_hz=self.cfg.loop.rate_hz, devices=sorted(self.runners))
        self._tame_gc()
        tasks = {n: asyncio.create_task(r.run(), name=f"device-{n}")
                 for n, r in self.runners.items()}
        tasks["fusion"] = asyncio.create_task(self._loop(), name="fusion-loop")
        self.notifier.ready("navigating")
        stop = asyncio.create_task(self._stop.wait(), name="stop")
        code = 0
        try:
            code = await self._supervise(stop, tasks)
        finally:
            stop.cancel()
            self.notifier.stopping("stopping")
            if self.read_gate is not None:  # what the held serial links have waiting:
                self.read_gate.release()  # read and recorded before the links close
                with contextlib.suppress(asyncio.CancelledError):
                    await asyncio.sleep(0.02)
            for t in tasks.values():
                t.cancel()
            for t in tasks.values():
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await t
            self.close()
            with contextlib.suppress(ValueError):
                gc.callbacks.remove(self._gc_timer)
        log.info("navd_stop", steps=self.steps, wakes=self._wakes, overruns=self.overruns,
                 gc_max_pause_ms=round(self.gc_max_pause_ms, 2), gc_slow=self.gc_slow,
                 devices={name: {"bytes_rx": r.stats.bytes_rx,
                                 "bytes_unrecorded": r.stats.bytes_unrecorded}
                          for name, r in self.runners.items()})  # the final figures
        return code

    def _tame_gc(self) -> None:
        """Keep the cyclic GC from stalling the loop: everything built at start-up is
        frozen out of the collector's view (``gc.freeze``), and every collection is
        timed (``gc_max_pause_ms`` in the JSON counters, a warning when one is slow)."""
        gc.collect()
        gc.freeze()
        if self._gc_timer not in gc.callbacks:
            gc.callbacks.append(self._gc_timer)

    def _gc_timer(self, phase: str, info: dict[str, Any]) -> None:
        if phase == "start":
            self._gc_t0 = time.perf_counter()
            return
        ms = (time.perf_counter() - self._gc_t0) * 1e3
        if ms > self.gc_max_pause_ms:
            self.gc_max_pause_ms = ms
        if ms > 500.0 / self.cfg.loop.rate_hz:
            self.gc_slow += 1

    async def _supervise(self, stop: asyncio.Task[Any], tasks: dict[str, asyncio.Task[Any]]
                         ) -> int:
        """Until ``stop``: a device task that ends (a bug: runners never return) is
        restarted; the fusion loop ending is fatal (exit 1: systemd restarts us)."""
        while True:
            done, _ = await asyncio.wait([stop, *tasks.values()],
                                         return_when=asyncio.FIRST_COMPLETED)
            if stop in done:
                return 0
            for name, t in list(tasks.items()):
                if t not in done:
                    continue
                err = None if t.cancelled() else t.exception()
                log.error("task_died", task=t.get_name(), error=repr(err))
                if name == "fusion":
                    return 1
                self.task_restarts += 1
                await asyncio.sleep(0.1)  # a task that dies at once must not spin
                tasks[name] = asyncio.create_task(self.runners[name].run(), name=t.get_name())

    async def _loop(self) -> None:
        """The fusion loop: ``_tick`` at each ``t_k``, run by the event loop as a timer
        callback (no task to wake and no future per tick: one pass of the event loop
        per wake-up, which steps every tick due since the last; ``_next_wake``).
        Returns only by raising: what the tick itself could not contain."""
        loop = asyncio.get_running_loop()
        clock = self.clock
        t0 = clock.now()
        if self.recorder is not None:
            self.recorder.note({"event": "loop", "t0_ns": int(t0 * 1e9),
                                "rate_hz": self.cfg.loop.rate_hz})
        self._t0 = t0
        ticker = Ticker(loop, clock, t0, self._period, self._tick,
                         self._behind, self._next_wake if self._lazy else None,
                         self._after_wake)
        self._ticker = ticker
        try:
            await ticker.start()
        finally:
            ticker.stop()
            self._wakes = ticker.wakes
            self._ticker = None

    def _next_wake(self, k: int) -> int:
        """The tick to wake at after tick ``k``: the one before the next output epoch
        (its serial reads then feed that epoch), or ``k`` + the wake gap if sooner."""
        due = self.sinks.next_due()
        if due is None or due == -math.inf:  # an output that may want any epoch
            return k + 1
        j = k + self._wake_gap
        if due < math.inf:
            j = min(j, first_tick_at(self._t0, self._period, due) - 1)
        return max(k + 1, j)

    def _wake_by(self, t_rx: float) -> None:
        """A USBL fix (or DVL report) received at ``t_rx``: step and output it at the
        first tick at or after it."""
        if self._ticker is not None:
            self._ticker.wake_by(t_rx)

    def _dvl_arrived(self, t_rx: float) -> None:
        """A DVL report: the serial ports are read now, as the tick after a wake-up
        would have (the epoch that fuses the report has the IMU data up to it)."""
        if self._lazy and self.read_gate is not None and self._ticker is not None:
            try:
                self.read_gate.release()
            except Exception as exc:  # the loop's next wake-up reads them
                log.error("read_error", error=repr(exc))
        self._wake_by(t_rx)

    def _after_wake(self) -> None:
        """After a wake-up's ticks: read the held serial links, feed the watchdog."""
        if self.read_gate is not None:
            self.read_gate.release()  # the serial devices' bytes since the last wake-up
        self.notifier.ping_if_due()

    def _behind(self, k: int, late_s: float, behind: int) -> int:
        """The loop is ``late_s`` behind tick ``k`` (a stall, an overload, a suspend):
        the tick to go on from."""
        self.overruns += 1
        if behind <= MAX_CATCHUP_TICKS:
            # Step every missed tick (a few ms of work): the solution stays the one a
            # replay of the recording computes, and no epoch is missing.
            log.warning("loop_overrun", behind_s=round(late_s, 3), caught_up=behind)
            return k
        log.warning("loop_overrun", behind_s=round(late_s, 3), skipped=behind)
        if self.recorder is not None:  # suspended for long: jump, and say so in the log
            self.recorder.note({"event": "loop_skip", "from_k": k, "ticks": behind})
        return k + behind

    def _tick(self, t_k: float) -> None:
        """One epoch at ``t_k``: step the navigator, emit."""
        nav, sinks = self.navigator, self.sinks
        try:
            for m in self.queue.drain():
                nav.add(m)
            nav.step(t_k, solution=False)
            self.steps += 1
            # the solution is built only for an epoch some output sends (about one
            # tick in three at the default rates)
            if sinks.wants(t_k, nav.aiding_taken()):
                sinks.emit(nav.solution(), self.clock.now())
        except Exception as exc:  # one bad epoch must not end navigation
            self.loop_errors += 1
            if self.loop_errors <= 10 or self.loop_errors % 1000 == 0:
                log.error("loop_error", error=repr(exc), count=self.loop_errors)
        if t_k >= self._next_health:
            self._next_health = t_k + HEALTH_EVERY_S
            self._health(t_k)

    def _emit_counters(self) -> dict[str, Any]:
        """The counters for a JSON datagram being sent now (built only when one is due)."""
        c = self._counters()
        c["t_emit"] = self.clock.now()  # when this epoch went out (gap checks)
        return c

    def _counters(self) -> dict[str, Any]:
        ticker = self._ticker
        c: dict[str, Any] = {"steps": self.steps, "wakes": ticker.wakes if ticker else 0,
                             "overruns": self.overruns,
                             "queue_dropped": self.queue.dropped,
                             "loop_errors": self.loop_errors, "tasks": self._tasks_n,
                             "task_restarts": self.task_restarts,
                             "gc_max_pause_ms": round(self.gc_max_pause_ms, 2),
                             "gc_slow": self.gc_slow}
        prev = self._health_prev
        for r, k in self._counter_keys:  # 50 times a second: no key formatting
            s = r.stats
            c[k[0]] = s.connected
            c[k[1]] = s.connects
            c[k[2]] = s.bytes_rx
            c[k[3]] = s.bytes_unrecorded
            c[k[4]] = s.last_measurement_rx
            c[k[5]] = prev.get(k[5], 0)
            c[k[6]] = prev.get(k[6], 0)
            dec = getattr(r.adapter, "decoder", None)
            if dec is not None:
                c[k[7]] = dec.stats.checksum_errors
                c[k[8]] = dec.stats.bytes_skipped
        if self.recorder is not None:
            st = self.recorder.status
            c["recorder_state"] = getattr(st, "state", "")
            c["recorder_records_dropped"] = getattr(st, "records_dropped", 0)
            c["recorder_bytes_dropped"] = getattr(st, "bytes_dropped", 0)
        return c

    def _health(self, now: float) -> None:
        """Once a second: refresh the slow counters (task count, frame errors, rejected
        measurements) and log a warning when one grew, at most once per ``WARN_EVERY_S``
        per counter, with the growth since the last warning."""
        self._tasks_n = len(asyncio.all_tasks())
        cur: dict[str, int] = {}
        for name, r in self.runners.items():
            cur[f"{name}_frame_errors"] = frame_errors(r.adapter)
            cur[f"{name}_rejected"] = rejected(r.adapter)
            cur[f"{name}_adapter_errors"] = r.stats.adapter_errors
        for key, value in cur.items():
            t_warn, at_warn = self._health_warned.get(key, (-float("inf"), 0))
            if value > at_warn and now - t_warn >= WARN_EVERY_S:
                device, _, what = key.partition("_")
                log.warning(f"{what}_seen", device=device, count=value - at_warn, total=value,
                            reasons=dict(getattr(self.runners[device].adapter, "rejected", {}))
                            if what == "rejected" else None)
                self._health_warned[key] = (now, value)
            elif key not in self._health_warned:
                self._health_warned[key] = (-float("inf"), value)
        self._health_prev = cur

    def close(self) -> None:
        """Flush and close outputs and the recorder (idempotent)."""
        with contextlib.suppress(Exception):
            self.sinks.close()
        if self.recorder is not None:
            with contextlib.suppress(Exception):
                self.recorder.close()
        self.notifier.close()
