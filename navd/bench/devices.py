"""Simulated devices on real transports: the sans-IO sims behind a pty or a TCP server.

Each device answers the daemon through its protocol sim (``drivers.*.sim``) and
plays the scenario simulator's samples (``navd.sim``) when their simulated
arrival time ``t_rx`` comes on the bench's ``SimClock`` (the simulator's link
model already holds the device and serial latency; the pty or loopback adds
about 0.1 ms). Like the real units:

* ``ImuDevice`` (Xsens MTi on a pty): WakeUp at power-on, the configuration
  sequence through ``SimulatedMTi``, MTData2 with the configured outputs only
  after ``GoToMeasurement``, and silence again after ``GoToConfig``.
* ``DvlDevice`` (Water Linked A125, TCP server): JSON commands answered by
  ``SimDvl``; every velocity report goes to every connected client.
* ``UsblDevice`` (SeaTrac on a pty): setup commands answered by ``SimBeacon``;
  the depth ``CID_STATUS`` stream; in ``relay`` mode the navfix ``DAT_RECEIVE``s at
  their simulated times, unsolicited; in ``reverse`` mode each ``PING_SEND`` is
  acknowledged and answered by a ``PING_RESP`` built from the simulated fix nearest
  in time (moved by the truth's displacement to the actual reply time), or by a
  ``PING_ERROR`` for a missed fix.

Every device keeps a ``Counter`` of the host messages it saw (``seen``) and its
port's byte log. ``start``/``stop``/``restart`` may be called any number of times.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from drivers import seatrac, waterlinked, xsens
from drivers._core import FrameError
from drivers.seatrac.sim import SimBeacon
from drivers.waterlinked.sim import SimDvl
from drivers.xsens.sim import SimulatedMTi
from navd.bench.clock import SimClock, play
from navd.bench.ports import PtyPort, TcpServerPort
from navd.sim import SimResult
from navd.sim.devices import PING_TIMEOUT_S, _acofix, dvl_frames, usbl_frames

Now = Callable[[], float]


def scaled_result(res: SimResult, k: float) -> SimResult:
    """``res`` with every device clock and interval made to run on wall time at scale ``k``.

    At ``k == 1`` this is ``res``. Otherwise the device time stamps (DVL time of
    validity/transmission and report interval, SeaTrac STATUS TIMESTAMP, navfix
    AGE_MS) advance ``1/k`` s per simulated second, so the daemon's clock filters see
    a device clock ticking with its own. The physics cannot be rescaled (the IMU
    still measures g and rad/s of simulated time), so accuracy is only meaningful
    at ``k == 1``.
    """
    if k == 1.0:
        return res
    dev = res.devices

    def rescale(a: np.ndarray, unit: float, offset_s: float) -> np.ndarray:
        base = offset_s * unit
        return np.round(base + (a.astype(np.float64) - base) / k).astype(a.dtype)

    sc = res.scenario
    dvl = replace(dev.dvl,
                  time_of_validity_us=rescale(dev.dvl.time_of_validity_us, 1e6,
                                              sc.dvl.clock_offset_s),
                  time_of_transmission_us=rescale(dev.dvl.time_of_transmission_us, 1e6,
                                                  sc.dvl.clock_offset_s),
                  time_ms=dev.dvl.time_ms / k)
    depth = replace(dev.depth, timestamp_ms=rescale(dev.depth.timestamp_ms, 1e3,
                                                    sc.usbl.clock_offset_s))
    wire = replace(dev.usbl_wire, age_ms=np.round(dev.usbl_wire.age_ms / k).astype(
        dev.usbl_wire.age_ms.dtype))
    return replace(res, devices=replace(dev, dvl=dvl, depth=depth, usbl_wire=wire))


# --------------------------------------------------------------------------- IMU

class ImuDevice:
    """An Xsens MTi on a pty, streaming the simulated IMU after GoToMeasurement."""

    name = "imu"

    def __init__(self, path: str | Path, clock: SimClock, res: SimResult,
                 now: Now = time.monotonic) -> None:
        self.clock = clock
        self.port = PtyPort(path, self._on_host, now=now)
        self.port.on_disconnect = self._on_disconnect
        self.mti = SimulatedMTi()
        self.seen: Counter[str] = Counter()
        self.measuring = False
        self.samples_sent = 0
        self.samples_skipped = 0
        self.on_measurement: Callable[[], None] | None = None  # first GoToMeasurement
        self._imu = res.devices.imu
        self._offset_s = res.scenario.imu.clock_offset_s
        self._now = now
        self._boot = now()
        self._decoder = xsens.Decoder(bids=None)
        #: fault injection (``navd.bench.faults``): frame -> frame (or None: not sent)
        self.transform: Callable[[bytes], bytes | None] | None = None

    def inject(self, data: bytes) -> bool:
        """Write bench-made bytes (garbage) between frames; counted as injected."""
        return self.port.write(data, injected=True)

    def device_time(self, w: float) -> float:
        """The MTi's own clock (SampleTimeFine seconds) at host time ``w``."""
        return w - self._boot + self._offset_s

    async def start(self) -> None:
        """Power on: a new pty, WakeUp (lost: nobody listens yet, as at a real power-on)."""
        await self.port.start()
        self._boot = self._now()
        self.mti = SimulatedMTi()
        self.measuring = False
        self.port.write(self.mti.power_on(self.device_time(self._boot)))

    async def stop(self) -> None:
        """Power off."""
        self.measuring = False
        await self.port.stop()

    async def restart(self) -> None:
        """Power cycle on a new pty behind the same path."""
        await self.stop()
        await self.start()

    def _on_disconnect(self) -> None:
        self.measuring = False  # a reconnecting host reconfigures first

    def _on_host(self, data: bytes, t: float) -> None:
        self._decoder.receive_data(data)
        for ev in self._decoder.events():
            if isinstance(ev, FrameError):
                self.seen["FrameError"] += 1
                continue
            self.seen[type(ev).__name__] += 1
            if isinstance(ev, xsens.GoToConfig | xsens.Reset):
                self.measuring = False
            elif isinstance(ev, xsens.GoToMeasurement):
                self.measuring = True
                if self.on_measurement is not None:
                    self.on_measurement()
        self.port.write(self.mti.receive(data, self.device_time(t)))
        self.measuring = self.measuring and self.mti.state == "measurement"

    def _emit(self, s: float, i: int) -> None:
        if not (self.measuring and self.port.connected):
            self.samples_skipped += 1
            return
        d = self._imu
        w = self.clock.wall_time(float(d.t[i]))
        frame = self.mti.measurement(
            self.device_time(w), quaternion=d.quaternion[i].tolist(), acc=d.acc[i].tolist(),
            gyr=d.gyr[i].tolist(), mag=d.mag[i].tolist(), status_word=int(d.status_word[i]))
        if self.transform is not None and (frame := self.transform(frame)) is None:
            self.samples_skipped += 1
            return
        if self.port.write(frame):
            self.samples_sent += 1

    async def run(self, until_s: float = math.inf) -> int:
        """Play the IMU samples until simulated time ``until_s``."""
        events = zip(self._imu.t_rx.tolist(), range(len(self._imu.t_rx)), strict=True)
        return await play(self.clock, events, self._emit, until_s)

    def summary(self) -> dict[str, Any]:
        """Counters for the report."""
        return {**self.port.stats.summary(), "seen": dict(self.seen),
                "samples_sent": self.samples_sent, "samples_skipped": self.samples_skipped}


# --------------------------------------------------------------------------- DVL

class DvlDevice:
    """A Water Linked A125 as a TCP server on 127.0.0.1 (ephemeral port by default)."""

    name = "dvl"

    def __init__(self, clock: SimClock, res: SimResult, host: str = "127.0.0.1", port: int = 0,
                 now: Now = time.monotonic, unix_now: Now = time.time) -> None:
        self.clock = clock
        self.server = TcpServerPort(self._on_client, host=host, port=port, now=now)
        self.server.on_connect = self._on_connect
        self.sim = SimDvl(fmt="json_v3.3")
        self.seen: Counter[str] = Counter()
        self.report_writes: list[float] = []  # host time each report went out (latency)
        self.reports_skipped = 0
        self.reports_stalled = 0
        #: fault injection: stalled (connection open, nothing sent), frame transform
        self.stalled = False
        self.transform: Callable[[bytes], bytes | None] | None = None
        self.clock_step_us = 0  # added to time_of_validity/transmission from now on
        fr = dvl_frames(res.devices.dvl)
        self._reports = list(zip(fr.t_rx.tolist(), fr.frames, strict=True))
        self._now = now
        self._unix_now = unix_now

    @property
    def port(self) -> TcpServerPort:
        """The transport (same name as the pty devices')."""
        return self.server

    async def start(self) -> None:
        """Listen."""
        await self.server.start()

    async def stop(self) -> None:
        """Close the server and every connection."""
        await self.server.stop()

    async def restart(self) -> None:
        """Drop the clients and listen again on the same port."""
        await self.server.restart()

    def _on_connect(self, client: Any) -> None:
        client.state = waterlinked.Decoder()

    def _on_client(self, client: Any, data: bytes, t: float) -> bytes:
        dec = client.state
        dec.receive_data(data)
        out: list[bytes] = []
        while (ev := dec.next_event()) is not None:
            if isinstance(ev, waterlinked.Command):
                self.seen[ev.command] += 1
                out.append(waterlinked.encode(self.sim.respond(ev, self._unix_now())))
            else:
                self.seen[type(ev).__name__] += 1
        return b"".join(out)

    def inject(self, data: bytes) -> bool:
        """Write bench-made bytes to every client; counted as injected."""
        return self.server.broadcast(data, injected=True) > 0

    def _emit(self, s: float, line: bytes) -> None:
        if self.stalled:
            self.reports_stalled += 1
            return
        if self.clock_step_us:
            line = edit_report(line, lambda d: _step_clock(d, self.clock_step_us))
        if self.transform is not None and (line := self.transform(line)) is None:  # type: ignore[assignment]
            self.reports_skipped += 1
            return
        t = self._now()  # before the write: the daemon may stamp its read before we return
        if self.server.broadcast(line):
            self.report_writes.append(t)
        else:
            self.reports_skipped += 1

    async def run(self, until_s: float = math.inf) -> int:
        """Stream the velocity reports until simulated time ``until_s``."""
        return await play(self.clock, self._reports, self._emit, until_s)

    def summary(self) -> dict[str, Any]:
        """Counters for the report."""
        return {**self.server.stats.summary(), "seen": dict(self.seen),
                "reports_sent": len(self.report_writes), "reports_skipped": self.reports_skipped,
                "reports_stalled": self.reports_stalled, "port": self.server.port}


def edit_report(line: bytes, edit: Callable[[dict[str, Any]], None]) -> bytes:
    """A DVL JSON line with its object changed by ``edit`` (same line ending)."""
    body = line.rstrip(b"\r\n")
    doc = json.loads(body)
    edit(doc)
    return json.dumps(doc, separators=(",", ":")).encode() + line[len(body):]


def _step_clock(doc: dict[str, Any], step_us: int) -> None:
    for key in ("time_of_validity", "time_of_transmission"):
        if isinstance(doc.get(key), int):
            doc[key] += step_us


# --------------------------------------------------------------------------- USBL

def _stream_frames(res: SimResult) -> list[tuple[float, tuple[bytes, bool]]]:
    """The vehicle SeaTrac's unsolicited output: depth STATUS, and relay DAT_RECEIVEs."""
    sc, dev = res.scenario, res.devices
    fr = usbl_frames(sc, dev.usbl, dev.usbl_wire, dev.depth)
    keep = (seatrac.Status, seatrac.DatReceive)
    out = []
    for t, frame in zip(fr.t_rx.tolist(), fr.frames, strict=True):
        dec = seatrac.Decoder()
        dec.receive_data(frame)
        msg = dec.next_event()
        if isinstance(msg, keep):
            out.append((t, (frame, isinstance(msg, seatrac.DatReceive))))
    return out


class UsblDevice:
    """The vehicle's SeaTrac on a pty (X110 in relay mode, X150 in reverse mode)."""

    name = "usbl"

    def __init__(self, path: str | Path, clock: SimClock, res: SimResult,
                 now: Now = time.monotonic) -> None:
        sc = res.scenario
        self.clock = clock
        self.mode = sc.usbl.mode
        self.port = PtyPort(path, self._on_host, now=now)
        self.port.on_connect = self._on_connect
        self.seen: Counter[str] = Counter()
        self.fixes_sent = 0
        self.frames_skipped = 0
        self._res = res
        self._frames = _stream_frames(res)
        self._part = seatrac.PartNumber.X150 if self.mode == "reverse" else \
            seatrac.PartNumber.X110
        self._vehicle_id = sc.station.vehicle_beacon_id
        self._now = now
        self._boot = now()
        self.beacon = SimBeacon(self._part, self._vehicle_id)
        self._host_seen = False
        self._decoder = seatrac.Decoder(role="beacon")
        self._pending: asyncio.TimerHandle | None = None
        #: fault injection: frame transform (STATUS and relay DAT frames), ping fault
        #: ("timeout": no answer at all, "busy": CST_XCVR_BUSY, "wrong_beacon")
        self.transform: Callable[[bytes], bytes | None] | None = None
        self.ping_fault: str | None = None
        self.fix_offset_ne: tuple[float, float] | None = None  # reverse-mode outliers

    def inject(self, data: bytes) -> bool:
        """Write bench-made bytes between frames; counted as injected."""
        return self.port.write(data, injected=True)

    async def start(self) -> None:
        """Power on (a new pty)."""
        await self.port.start()
        self._boot = self._now()
        self.beacon = SimBeacon(self._part, self._vehicle_id)
        self.beacon.received = _Bounded()  # type: ignore[assignment]

    async def stop(self) -> None:
        """Power off."""
        if self._pending is not None:
            self._pending.cancel()
            self._pending = None
        await self.port.stop()

    async def restart(self) -> None:
        """Power cycle on a new pty behind the same path."""
        await self.stop()
        await self.start()

    def _on_connect(self) -> None:
        self._host_seen = False
        self._decoder = seatrac.Decoder(role="beacon")

    def _uptime(self, t: float) -> float:
        return t - self._boot

    def _on_host(self, data: bytes, t: float) -> None:
        self._decoder.receive_data(data)
        out = b""
        while (ev := self._decoder.next_event()) is not None:
            if not isinstance(ev, seatrac.Message):
                self.seen[type(ev).__name__] += 1
                continue
            self.seen[type(ev).__name__] += 1
            self._host_seen = True
            if isinstance(ev, seatrac.PingSendCmd):
                out += self._ping(ev, t)
            else:
                out += self.beacon.feed(seatrac.encode(ev), self._uptime(t))
        self.port.write(out)

    def _ping(self, cmd: seatrac.PingSendCmd, t: float) -> bytes:
        """Acknowledge at once; the outcome comes after the simulated round trip."""
        if self.ping_fault == "timeout":
            self.seen["ping_ignored"] += 1
            return b""
        if self._pending is not None or self.ping_fault == "busy":
            return seatrac.encode(seatrac.PingSendResp(seatrac.Cst.XCVR_BUSY, cmd.dest_id))
        reply, is_fix, delay_s = self._ping_outcome(cmd, t)
        loop = asyncio.get_running_loop()
        self._pending = loop.call_later(delay_s, self._deliver_ping, reply, is_fix)
        return seatrac.encode(seatrac.PingSendResp(seatrac.Cst.OK, cmd.dest_id))

    def _ping_outcome(self, cmd: seatrac.PingSendCmd, t: float) -> tuple[bytes, bool, float]:
        res, sc = self._res, self._res.scenario
        u, w = res.devices.usbl, res.devices.usbl_wire
        k = self.clock.k
        timeout = seatrac.encode(seatrac.PingError(seatrac.Cst.XCVR_RESP_TIMEOUT, cmd.dest_id))
        if (self.mode != "reverse" or not self.clock.started or len(u.t_ping) == 0
                or int(cmd.dest_id) != sc.station.beacon_id):
            return timeout, False, PING_TIMEOUT_S / k
        s = self.clock.sim_time(t)
        i = int(np.argmin(np.abs(u.t_ping - s)))
        if not u.ok[i]:
            return timeout, False, PING_TIMEOUT_S / k
        aco = _acofix(sc, w, i, True, sc.station.beacon_id, sc.station.vehicle_beacon_id,
                      seatrac.AmsgType.MSG_RESPU)
        t_fix = s + float(u.t[i] - u.t_ping[i])
        now_ne = self._truth_ne(t_fix)
        then_ne = self._truth_ne(float(u.t[i]))
        if aco.position is not None:  # beacon - head: the head moved on since fix i
            p = aco.position
            dn, de = self.fix_offset_ne or (0.0, 0.0)  # an outlier: the head seems off by it
            aco = replace(aco, position=seatrac.AcoPosition(
                round(p.easting_m - (now_ne[1] - then_ne[1]) - de, 1),
                round(p.northing_m - (now_ne[0] - then_ne[0]) - dn, 1), p.depth_m))
        if self.ping_fault == "wrong_beacon":  # another beacon answers, from elsewhere
            aco = replace(aco, src_id=foreign_id(sc.station.beacon_id, self._vehicle_id))
            if aco.position is not None:
                p = aco.position
                aco = replace(aco, position=seatrac.AcoPosition(
                    round(p.easting_m + 120.0, 1), round(p.northing_m - 80.0, 1), p.depth_m))
        msg = seatrac.encode(seatrac.PingResp(aco))
        return msg, True, float(u.t_rx[i] - u.t_ping[i]) / k

    def _truth_ne(self, s: float) -> tuple[float, float]:
        tr = self._res.truth
        return float(np.interp(s, tr.t, tr.north_m)), float(np.interp(s, tr.t, tr.east_m))

    def _deliver_ping(self, reply: bytes, is_fix: bool) -> None:
        self._pending = None
        if self.port.write(reply) and is_fix:
            self.fixes_sent += 1

    def _emit(self, s: float, item: tuple[bytes, bool]) -> None:
        frame, is_fix = item
        if not (self.port.connected and self._host_seen):
            self.frames_skipped += 1
            return
        if self.transform is not None and (frame := self.transform(frame)) is None:  # type: ignore[assignment]
            self.frames_skipped += 1
            return
        if self.port.write(frame) and is_fix:
            self.fixes_sent += 1

    async def run(self, until_s: float = math.inf) -> int:
        """Play the depth (and relay fix) stream until simulated time ``until_s``."""
        return await play(self.clock, self._frames, self._emit, until_s)

    def summary(self) -> dict[str, Any]:
        """Counters for the report."""
        return {**self.port.stats.summary(), "seen": dict(self.seen), "mode": self.mode,
                "fixes_sent": self.fixes_sent, "frames_skipped": self.frames_skipped}


def foreign_id(*taken: int) -> int:
    """A beacon id (1-15) that is none of ``taken``."""
    return next(i for i in range(15, 0, -1) if i not in taken)


class _Bounded(list[Any]):
    """``SimBeacon.received`` kept short: the bench only needs the ``seen`` counter."""

    def append(self, item: Any) -> None:
        super().append(item)
        if len(self) > 256:
            del self[:128]


async def stop_all(devices: list[Any]) -> None:
    """Stop every device, even if one fails."""
    for d in devices:
        with contextlib.suppress(Exception):
            await d.stop()
