"""The live daemon: device runners, the fixed-rate fusion loop, outputs, recorder.

Wiring (the only module besides ``cli`` that imports everything)::

    DeviceRunner(imu) ─┐                        ┌─> NMEA/UDP sinks
    DeviceRunner(dvl) ─┼─> MeasurementQueue ─> FusionLoop ─> JSON/UDP sinks
    DeviceRunner(usbl)─┘        (bounded)      (Navigator)  └─> sd_notify watchdog
           └──────────── every byte ──> Recorder (raw log)

The loop runs on a fixed grid ``t_k = t0 + k / rate``: at ``t_k`` it steps the
navigator with every measurement received at or before ``t_k``. The grid's
``t0`` and rate go into the raw log, so ``navd replay`` steps the same grid
and reproduces the live solution. The watchdog is fed from the loop only, so a
stalled loop gets the service restarted.
"""

from __future__ import annotations

import asyncio
import contextlib
import signal
from typing import Any

import structlog

from navd import __version__
from navd.clock import Clock, MonotonicClock
from navd.config import Config
from navd.devices import DvlAdapter, ImuAdapter, UsblAdapter
from navd.fusion.config import FusionConfig
from navd.fusion.estimator import Navigator
from navd.geodesy import LocalFrame
from navd.io.links import Backoff, serial_opener, tcp_opener
from navd.io.runner import DeviceRunner, MeasurementQueue
from navd.rawlog import StreamInfo
from navd.sinks.base import build_sinks
from navd.systemd import Notifier

log = structlog.get_logger("navd")

#: raw-log stream ids (the same as the simulator's logs)
STREAM_IDS = {"imu": 0, "dvl": 1, "usbl": 2}


class _Epoch:
    """A solution plus the daemon's own counters, as the sinks see it."""

    __slots__ = ("_sol", "counters")

    def __init__(self, sol: Any, counters: dict[str, Any]) -> None:
        self._sol = sol
        self.counters = counters

    def __getattr__(self, name: str) -> Any:
        return getattr(self._sol, name)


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
        self.runners: dict[str, DeviceRunner] = {}
        self.recorder: Any = None
        self.notifier = Notifier()
        self._stop = asyncio.Event()
        self._last_rx: dict[str, float] = {}
        self._epoch_counters: dict[str, Any] = {}
        self.steps = 0
        self.overruns = 0
        self.sinks = build_sinks(cfg.outputs, predict=self._predict,
                                 origin_height_m=o.height_m)
        self._streams = self._stream_infos()
        if cfg.recorder.enabled:
            from navd.recorder import Recorder

            self.recorder = Recorder.from_config(
                cfg.recorder, self._streams, clock=self.clock.now,
                meta={"navd_version": __version__, "origin": list(self.origin),
                      "fusion_mode": cfg.fusion_mode, "loop_rate_hz": cfg.loop.rate_hz})
        self._build_runners()

    # ----------------------------------------------------------------- wiring

    def _stream_infos(self) -> list[StreamInfo]:
        d = self.cfg.devices
        out = [StreamInfo(0, "imu", "xsens", f"serial:{d.imu.port}")]
        if d.dvl is not None:
            out.append(StreamInfo(1, "dvl", "waterlinked", f"tcp:{d.dvl.host}:{d.dvl.port}"))
        if d.usbl is not None:
            extra: dict[str, Any] = {"mode": d.usbl.mode, "origin": list(self.origin)}
            if self._station_ned() is not None:
                extra["station_ned"] = list(self._station_ned() or ())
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

        def add(adapter: Any, opener: Any, backoff: Backoff | None = None) -> None:
            name = adapter.name
            self.runners[name] = DeviceRunner(
                adapter, opener, self.clock, self.queue, STREAM_IDS[name], rec, backoff,
                on_measurement=lambda m, n=name: self._last_rx.__setitem__(n, m.t_rx))

        add(ImuAdapter(d.imu.rates), serial_opener(d.imu.port, d.imu.baudrate))
        if d.dvl is not None:
            wanted = {k: getattr(d.dvl, k) for k in (
                "speed_of_sound", "range_mode", "mounting_rotation_offset", "acoustic_enabled",
                "dark_mode_enabled", "periodic_cycling_enabled") if getattr(d.dvl, k) is not None}
            add(DvlAdapter(wanted), tcp_opener(d.dvl.host, d.dvl.port),
                Backoff(d.dvl.reconnect_min_s, d.dvl.reconnect_max_s))
        if d.usbl is not None:
            u = d.usbl
            add(UsblAdapter(u.mode, u.beacon_id, u.interval_s, u.timeout_s, self._station_ned(),
                            self.origin), serial_opener(u.port, u.baudrate))

    def _predict(self, t: float) -> Any:
        return _Epoch(self.navigator.predict(t), self._epoch_counters)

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
        tasks = [asyncio.create_task(r.run(), name=f"device-{n}") for n, r in self.runners.items()]
        tasks.append(asyncio.create_task(self._loop(), name="fusion-loop"))
        self.notifier.ready("navigating")
        try:
            stop = asyncio.create_task(self._stop.wait())
            done, _ = await asyncio.wait([stop, *tasks], return_when=asyncio.FIRST_COMPLETED)
            for t in done:
                if t is not stop and t.exception() is not None:
                    log.error("task_died", task=t.get_name(), error=repr(t.exception()))
        finally:
            self.notifier.stopping("stopping")
            for t in tasks:
                t.cancel()
            for t in tasks:
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await t
            self.close()
        log.info("navd_stop", steps=self.steps, overruns=self.overruns)
        return 0

    async def _loop(self) -> None:
        clock = self.clock
        period = 1.0 / self.cfg.loop.rate_hz
        t0 = clock.now()
        if self.recorder is not None:
            self.recorder.note({"event": "loop", "t0_ns": int(t0 * 1e9),
                                "rate_hz": self.cfg.loop.rate_hz})
        k = 0
        nav, queue, sinks = self.navigator, self.queue, self.sinks
        while True:
            k += 1
            t_k = t0 + k * period
            delay = t_k - clock.now()
            if delay > 0:
                await asyncio.sleep(delay)
            elif delay < -5 * period:  # far behind (suspended, overloaded): skip ahead
                skip = int(-delay / period)
                self.overruns += 1
                log.warning("loop_overrun", behind_s=round(-delay, 3), skipped=skip)
                k += skip
                t_k = t0 + k * period
            for m in queue.drain():
                nav.add(m)
            sol = nav.step(t_k)
            self.steps += 1
            self._epoch_counters = self._counters()
            sinks.emit(_Epoch(sol, self._epoch_counters), clock.now())
            self.notifier.ping_if_due()

    def _counters(self) -> dict[str, Any]:
        c: dict[str, Any] = {"steps": self.steps, "overruns": self.overruns,
                             "queue_dropped": self.queue.dropped}
        for name, r in self.runners.items():
            s = r.stats
            c[f"{name}_connected"] = s.connected
            c[f"{name}_connects"] = s.connects
            c[f"{name}_bytes_rx"] = s.bytes_rx
            c[f"{name}_last_rx"] = self._last_rx.get(name)
            dec = getattr(r.adapter, "decoder", None)
            if dec is not None:
                c[f"{name}_checksum_errors"] = dec.stats.checksum_errors
                c[f"{name}_bytes_skipped"] = dec.stats.bytes_skipped
        if self.recorder is not None:
            c["recorder_state"] = getattr(self.recorder.status, "state", "")
        return c

    def close(self) -> None:
        """Flush and close outputs and the recorder (idempotent)."""
        with contextlib.suppress(Exception):
            self.sinks.close()
        if self.recorder is not None:
            with contextlib.suppress(Exception):
                self.recorder.close()
        self.notifier.close()
