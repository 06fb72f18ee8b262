"""Sans-IO simulated SeaTrac beacon (X150 or X110) for tests and the bench.

It parses host commands (``#`` frames) and answers as the real beacon does
(notes §2): SYS_INFO with the model's part number (795 X150, 843 X110),
automatic and requested STATUS, settings GET/SET/SAVE, and acoustic requests
acknowledged at once with CST_E and answered after the acoustic round trip.
Time is passed in: ``feed(data, now)`` returns the immediate replies, and
``poll(now)`` returns whatever fell due (status ticks, PING_RESP, errors).

Geometry is the caller's: each :class:`Remote` sits at east/north/depth from
this beacon in its magnetic-north axes. The sim's own conventions, which no
source pins down (notes §5), are: azimuth = atan2(east, north) in 0-360°,
elevation = atan2(local depth - remote depth, horizontal range) (negative when
the remote is deeper), RANGE_TIME = one-way time, RANGE_COUNT = that time in
16 kHz ticks. Only an X150 fills the USBL and position blocks (notes §5).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from drivers.seatrac._wire import Message
from drivers.seatrac.acofix import AcoFix, AcoPosition, AcoRange, AcoUsbl
from drivers.seatrac.codec import Decoder, encode
from drivers.seatrac.commands import (
    DatSendCmd,
    NavQuerySendCmd,
    PingSendCmd,
    SettingsGetCmd,
    SettingsSaveCmd,
    SettingsSetCmd,
    StatusCfgGetCmd,
    StatusCfgSetCmd,
    StatusCmd,
    SysAliveCmd,
    SysInfoCmd,
    XcvrStatusCmd,
)
from drivers.seatrac.enums import (
    AcoFixFlags,
    AmsgType,
    AppSection,
    Cst,
    NavQueryFlags,
    PartNumber,
    StatusMode,
)
from drivers.seatrac.responses import (
    DatReceive,
    DatSendResp,
    Firmware,
    Hardware,
    NavQueryError,
    NavQueryResp,
    NavQuerySendResp,
    PingError,
    PingResp,
    PingSendResp,
    SettingsGetResp,
    SettingsSaveResp,
    SettingsSetResp,
    StatusCfg,
    StatusCfgSetResp,
    SysAlive,
    SysInfo,
    XcvrStatusResp,
)
from drivers.seatrac.settings import AhrsCal, Settings
from drivers.seatrac.status import (
    STATUS_GROUPS,
    AccCal,
    AhrsComp,
    AhrsRaw,
    Attitude,
    Environment,
    MagCal,
    Status,
)

#: STATUS_MODE_E -> period in seconds (notes §2a).
STATUS_PERIOD_S = {StatusMode.HZ1: 1.0, StatusMode.HZ2_5: 0.4, StatusMode.HZ5: 0.2,
                   StatusMode.HZ10: 0.1, StatusMode.HZ25: 0.04}
_REPLY_TYPES = {AmsgType.MSG_REQ: AmsgType.MSG_RESP, AmsgType.MSG_REQU: AmsgType.MSG_RESPU,
                AmsgType.MSG_REQX: AmsgType.MSG_RESPX}


_LEVEL = Attitude(0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class Remote:
    """A remote beacon: position relative to the simulated one, and behaviour."""

    beacon_id: int
    east_m: float
    north_m: float
    depth_m: float
    responds: bool = True  # False: PING_ERROR XCVR_RESP_TIMEOUT
    delay_s: float | None = None  # override the computed round-trip time
    supply_mv: int = 12000
    temp_c: float = 10.0
    attitude: Attitude = _LEVEL


def default_settings(beacon_id: int) -> Settings:
    """Factory-like SETTINGS_T (values are the sim's, not Blueprint's defaults)."""
    cal = AhrsCal(-270, -270, -270, 270, 270, 270, 0, *(0.0,) * 6, 1.0, 0.0, 0, 0, 0)
    return Settings(1, 0x03, 0x0D, 0x0D, bytes(6), 0, 0, 0, 0, 8100, 0x01, 0, 0.0, 1500.0, 0x01,
                    cal, 0.0, 0.0, 0.0, 0x01, beacon_id, 1000, 10, 0.0, 0.0, 0.0, 3, 10, 60)


class SimBeacon:
    """The beacon model (see the module docstring)."""

    def __init__(self, part: PartNumber = PartNumber.X150, beacon_id: int = 15,
                 serial_number: int = 3689, start: float = 0.0) -> None:
        self.part = part
        self.settings = default_settings(beacon_id)
        self.remotes: dict[int, Remote] = {}
        self.yaw_deg = self.pitch_deg = self.roll_deg = 0.0
        self.depth_m, self.supply_mv, self.temp_c = 0.5, 12400, 15.0
        self._serial, self._start = serial_number, start
        self._decoder = Decoder(role="beacon")
        self._queue: list[tuple[float, int, Message]] = []
        self._seq = 0
        self._busy_until = -math.inf
        self._inject_busy = 0
        self._next_status = math.inf
        self.received: list[Message] = []

    @property
    def beacon_id(self) -> int:
        """XCVR_BEACON_ID from the current settings."""
        return int(self.settings.xcvr_beacon_id)

    @property
    def vos_mps(self) -> float:
        """Speed of sound used for ranging (settings ENV_VOS)."""
        return self.settings.env_vos_mps or 1500.0

    def inject_busy(self, count: int = 1) -> None:
        """Answer the next ``count`` acoustic sends with CST_XCVR_BUSY."""
        self._inject_busy += count

    def next_deadline(self) -> float:
        """When ``poll`` next has something to emit (``inf`` = nothing pending)."""
        return min(self._queue[0][0] if self._queue else math.inf, self._next_status)

    # --- I/O-free interface -----------------------------------------------------------

    def feed(self, data: bytes, now: float) -> bytes:
        """Parse host bytes; return the immediate replies, encoded (``b""``: no-op)."""
        if not data:
            return b""
        self._decoder.receive_data(data)
        out = b""
        while (ev := self._decoder.next_event()) is not None:
            if isinstance(ev, Message):
                self.received.append(ev)
                handler = _HANDLERS.get(type(ev))
                for reply in handler(self, ev, now) if handler else ():
                    out += encode(reply)
        return out

    def poll(self, now: float) -> bytes:
        """Everything that fell due at ``now``, encoded in time order."""
        out = b""
        while self._queue and self._queue[0][0] <= now:
            out += encode(heapq.heappop(self._queue)[2])
        while self._next_status <= now:
            out += encode(self.status(0, self._next_status))
            self._next_status += STATUS_PERIOD_S[StatusMode(self.settings.status_flags & 7)]
        return out

    def deliver_dat(self, src_id: int, payload: bytes, now: float,
                    msg_type: AmsgType = AmsgType.MSG_OWAY) -> None:
        """A remote's DAT packet arrives at ``now``: emit a DAT_RECEIVE (mode (b))."""
        remote = self.remotes.get(src_id, Remote(src_id, 0.0, 0.0, self.depth_m))
        fix = self._fix(remote, msg_type, ranged=False)
        self._schedule(now, DatReceive(fix, 0, bytes(payload), 1))

    # --- model ------------------------------------------------------------------------

    def status(self, output: int, now: float) -> Status:
        """A STATUS with ``output`` groups (0 = the configured ones, DG-p.20)."""
        out = output or self.settings.status_output
        env = Environment(self.supply_mv, self.temp_c, round(1013 + 100.5 * self.depth_m),
                          self.depth_m, self.vos_mps)
        have = {
            "environment": env,
            "attitude": Attitude(self.yaw_deg, self.pitch_deg, self.roll_deg),
            "mag_cal": MagCal(100, 1, 60, 98),
            "acc_cal": AccCal(-270, -270, -270, 270, 270, 270),
            "ahrs_raw": AhrsRaw(0, 0, 250, 100, 0, -300, 0, 0, 0),
            "ahrs_comp": AhrsComp(0.0, 0.0, 1.0, 0.25, 0.0, -0.5, 0.0, 0.0, 0.0),
        }
        groups = {name: have[name] for bit, name, _ in STATUS_GROUPS if out & bit}
        return Status(out, round((now - self._start) * 1000), **groups)  # type: ignore[arg-type]

    def _schedule(self, at: float, msg: Message) -> None:
        self._seq += 1
        heapq.heappush(self._queue, (at, self._seq, msg))

    def _fix(self, r: Remote, mt: AmsgType, ranged: bool = True) -> AcoFix:
        dz = r.depth_m - self.depth_m
        horiz = math.hypot(r.east_m, r.north_m)
        rng = math.hypot(horiz, dz)
        t = rng / self.vos_mps
        reply = _REPLY_TYPES.get(mt, mt)
        usbl = pos = None
        flags = 0
        if self.part == PartNumber.X150 and mt in (AmsgType.MSG_REQU, AmsgType.MSG_REQX,
                                                    AmsgType.MSG_OWAYU):
            az = math.degrees(math.atan2(r.east_m, r.north_m)) % 360
            el = math.degrees(math.atan2(-dz, horiz))
            usbl = AcoUsbl((-60.0, -60.5, -61.0, -60.2), round(az, 1) % 360, round(el, 1), 0.1)
            if ranged:
                pos = AcoPosition(round(r.east_m, 1), round(r.north_m, 1), round(r.depth_m, 1))
                flags |= AcoFixFlags.POSITION_ENHANCED if mt == AmsgType.MSG_REQX else 0
        arange = AcoRange(round(t * 16000), round(t * 1e7) / 1e7, round(rng, 1)) if ranged else None
        return AcoFix(self.beacon_id, r.beacon_id, flags, reply, self.yaw_deg, self.pitch_deg,
                      self.roll_deg, round(self.depth_m, 1), round(self.vos_mps, 1), -58.0,
                      arange, usbl, pos)

    def _transaction(self, dest: int, now: float) -> tuple[Cst, Remote | None, float]:
        """Acknowledge an acoustic send: status, remote, and when the outcome is due."""
        if self._inject_busy or now < self._busy_until:
            self._inject_busy = max(0, self._inject_busy - 1)
            return Cst.XCVR_BUSY, None, now
        remote = self.remotes.get(dest)
        tmo = 2 * self.settings.xcvr_range_tmo_m / self.vos_mps
        if remote is None or not remote.responds:
            self._busy_until = now + tmo
            return Cst.OK, None, now + tmo
        rng = math.hypot(remote.east_m, remote.north_m, remote.depth_m - self.depth_m)
        delay = remote.delay_s
        if delay is None:
            delay = 2 * rng / self.vos_mps + self.settings.xcvr_resp_time_ms / 1000
        self._busy_until = now + delay
        return Cst.OK, remote, now + delay


Handler = Callable[[SimBeacon, Any, float], list[Message]]


def _ping(sim: SimBeacon, cmd: PingSendCmd, now: float) -> list[Message]:
    if cmd.msg_type not in _REPLY_TYPES:  # DG-p.106: REQ/REQU/REQX only
        return [PingSendResp(Cst.CMD_PARAM_INVALID, cmd.dest_id)]
    status, remote, due = sim._transaction(int(cmd.dest_id), now)
    if status == Cst.OK:
        sim._schedule(due, PingResp(sim._fix(remote, AmsgType(cmd.msg_type))) if remote
                      else PingError(Cst.XCVR_RESP_TIMEOUT, cmd.dest_id))
    return [PingSendResp(status, cmd.dest_id)]


def _nav(sim: SimBeacon, cmd: NavQuerySendCmd, now: float) -> list[Message]:
    status, remote, due = sim._transaction(int(cmd.dest_id), now)
    if status == Cst.OK:
        if remote is None:
            sim._schedule(due, NavQueryError(Cst.XCVR_RESP_TIMEOUT, cmd.dest_id))
        else:
            q = cmd.query_flags
            sim._schedule(due, NavQueryResp(
                sim._fix(remote, AmsgType.MSG_REQX), q,
                round(remote.depth_m, 1) if q & NavQueryFlags.QRY_DEPTH else None,
                remote.supply_mv if q & NavQueryFlags.QRY_SUPPLY else None,
                round(remote.temp_c, 1) if q & NavQueryFlags.QRY_TEMP else None,
                remote.attitude if q & NavQueryFlags.QRY_ATTITUDE else None,
                b"" if q & NavQueryFlags.QRY_DATA else None, 1))
    return [NavQuerySendResp(status, cmd.dest_id)]


def _dat(sim: SimBeacon, cmd: DatSendCmd, now: float) -> list[Message]:
    if cmd.msg_type in (AmsgType.MSG_OWAY, AmsgType.MSG_OWAYU):
        busy = sim._inject_busy or now < sim._busy_until
        if not busy:  # one-way: only the air time, ~80 ms per byte (DG-p.116)
            sim._busy_until = now + 0.08 * (len(cmd.packet_data) + 4)
        sim._inject_busy = max(0, sim._inject_busy - 1)
        return [DatSendResp(Cst.XCVR_BUSY if busy else Cst.OK, cmd.dest_id)]
    status, remote, due = sim._transaction(int(cmd.dest_id), now)
    if status == Cst.OK and remote is not None:
        sim._schedule(due, DatReceive(sim._fix(remote, AmsgType(cmd.msg_type)), 1, b"", 1))
    return [DatSendResp(status, cmd.dest_id)]


def _sys_info(sim: SimBeacon, cmd: Message, now: float) -> list[Message]:
    hw = Hardware(sim.part, 1, sim._serial, 0, 0)
    boot = Firmware(0xFF, PartNumber.BOOT_FIRMWARE, 2, 4, 100, 0)
    main = Firmware(0xFF, PartNumber.MAIN_FIRMWARE, 2, 4, 200, 0)
    return [SysInfo(int(now - sim._start), AppSection.MAIN, hw, boot, main, 16)]


def _cfg_set(sim: SimBeacon, cmd: StatusCfgSetCmd, now: float) -> list[Message]:
    mode = int(cmd.mode)
    if mode > StatusMode.HZ25:
        return [StatusCfgSetResp(Cst.CMD_PARAM_INVALID)]
    sim.settings = replace(sim.settings, status_output=cmd.output,
                           status_flags=(sim.settings.status_flags & ~7) | mode)
    sim._next_status = math.inf if mode == StatusMode.MANUAL else now + STATUS_PERIOD_S[
        StatusMode(mode)]
    return [StatusCfgSetResp(Cst.OK)]


def _settings_set(sim: SimBeacon, cmd: SettingsSetCmd, now: float) -> list[Message]:
    sim.settings = cmd.settings
    return [SettingsSetResp(Cst.OK)]


_HANDLERS: dict[type, Handler] = {
    SysAliveCmd: lambda sim, cmd, now: [SysAlive(int(now - sim._start))],
    SysInfoCmd: _sys_info,
    StatusCmd: lambda sim, cmd, now: [sim.status(cmd.output, now)],
    StatusCfgGetCmd: lambda sim, cmd, now: [
        StatusCfg(sim.settings.status_output, StatusMode(sim.settings.status_flags & 7))],
    StatusCfgSetCmd: _cfg_set,
    SettingsGetCmd: lambda sim, cmd, now: [SettingsGetResp(sim.settings)],
    SettingsSetCmd: _settings_set,
    SettingsSaveCmd: lambda sim, cmd, now: [SettingsSaveResp(Cst.OK)],
    XcvrStatusCmd: lambda sim, cmd, now: [XcvrStatusResp(
        Cst.XCVR_STATE_IDLE if now >= sim._busy_until else Cst.XCVR_STATE_RX)],
    PingSendCmd: _ping,
    NavQuerySendCmd: _nav,
    DatSendCmd: _dat,
}
