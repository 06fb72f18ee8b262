"""Device messages -> measurements: the one place that knows both sides.

Each device stream gets its codec's ``Decoder``; every decoded message goes
through a converter that turns the device's units, frames and clocks into the
SI, body-FRD / local-NED, host-clock ``navd.measurements`` the fusion core
sees. ``Sources.feed(stream, t_rx, data)`` is the whole interface, and the live
daemon and ``navd replay`` both call it (the daemon with ``t_rx`` from its
monotonic clock, replay with each record's time), so a replay runs exactly the
code that ran at sea.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from drivers._core import FrameError
from drivers.seatrac import NAVFIX_LEN, DatReceive, NavQueryResp, PingResp, Status, decode_navfix
from drivers.seatrac import Decoder as SeatracDecoder
from drivers.waterlinked import Decoder as DvlDecoder
from drivers.waterlinked import Deduplicator, VelocityReport
from drivers.xsens import Decoder as XsensDecoder
from drivers.xsens.messages import MTData2
from drivers.xsens.packet_base import Coord
from drivers.xsens.packets import (
    Acceleration,
    EulerAngles,
    MagneticField,
    Quaternion,
    RateOfTurn,
    SampleTimeFine,
)
from drivers.xsens.timing import TICKS_PER_SECOND, TickUnwrapper
from navd.fusion.frames import T_FLU_FRD, euler_enu_to_ned, euler_from_dcm, quat_to_dcm
from navd.measurements import DepthSample, DvlVelocity, ImuSample, Measurement, UsblFix
from navd.screening import screen

Vec3 = tuple[float, float, float]
_TWO_PI = 2.0 * math.pi
_DEG = math.pi / 180.0
#: DAT air time, about 80 ms per packet byte (SeaTrac DG-p.116, drivers/seatrac/navfix.py)
DAT_AIR_S_PER_BYTE = 0.08
DEFAULT_VOS_M_S = 1500.0
#: reverse fixes carry no accuracy: paper Table 3, range ±0.1 m and angle ~±1°
REVERSE_RANGE_STD_M = 0.1
REVERSE_ANGLE_STD_RAD = math.radians(1.0)


@dataclass(slots=True)
class ClockOffsetFilter:
    """Tracks ``offset = host_time - device_time`` of a device clock (seconds).

    Each message stamped by the device at ``device_t`` and received at ``t_rx``
    gives ``t_rx - device_t = offset + latency`` with latency >= 0 and jittery,
    so the least such value is the best estimate (min-filtering). To follow a
    slow drift between the clocks, the estimate may rise by at most ``slew``
    seconds per second of host time between samples; it falls at once to any
    lower sample. A sample further than ``step_s`` from the estimate is an
    outlier: it is not used (``update`` returns ``None``) unless ``confirm``
    consecutive outliers agree with each other within ``step_s``, which means the
    device clock stepped (set by NTP, reboot): the filter then re-converges on
    the new offset at once.

    Attributes:
        offset_s: the current estimate, ``None`` before the first sample.
        steps: how many clock steps were accepted.
        outliers: how many samples were rejected.
    """

    slew: float = 2e-4
    step_s: float = 0.5
    confirm: int = 3
    offset_s: float | None = None
    steps: int = 0
    outliers: int = 0
    _last_rx: float = 0.0
    _pending: list[float] | None = None

    def update(self, device_t: float, t_rx: float) -> float | None:
        """Take one ``(device time, host receive time)`` pair; returns the offset or None.

        ``None`` means the sample was an outlier (not yet a confirmed step): do
        not trust ``device_t`` for this message.
        """
        obs = t_rx - device_t
        est = self.offset_s
        if est is None:
            self.offset_s, self._last_rx = obs, t_rx
            return obs
        dt = t_rx - self._last_rx
        self._last_rx = t_rx
        if abs(obs - est) > self.step_s:
            return self._outlier(obs)
        self._pending = None
        ceiling = est + self.slew * dt if dt > 0 else est
        self.offset_s = obs if obs < ceiling else ceiling
        return self.offset_s

    def _outlier(self, obs: float) -> float | None:
        pending = self._pending if self._pending is not None else []
        pending.append(obs)
        del pending[: -self.confirm]
        self._pending = pending
        if len(pending) == self.confirm and max(pending) - min(pending) <= self.step_s:
            self.offset_s = min(pending)
            self.steps += 1
            self._pending = None
            return self.offset_s
        self.outliers += 1
        return None

    def to_host(self, device_t: float) -> float:
        """``device_t`` on the host clock (requires at least one sample)."""
        if self.offset_s is None:
            raise ValueError("ClockOffsetFilter.to_host before any update")
        return device_t + self.offset_s


# --------------------------------------------------------------------------- Xsens MTi

def quat_enu_flu_to_rpy(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """Xsens quaternion (FLU sensor -> ENU) to NED/FRD (roll, pitch, yaw) rad, yaw in [0, 2π).

    The hot-path form of ``navd.fusion.frames.quat_enu_flu_to_euler_ned_frd``
    (tested equal): with ``R`` the quaternion's matrix, ``C_b^n = T R D`` only
    needs five entries of ``R`` (rows swapped/negated by ``T``, columns by ``D``).
    """
    n2 = w * w + x * x + y * y + z * z
    s = 2.0 / n2 if n2 > 0.0 else 0.0
    c00 = s * (x * y + w * z)  # R[1][0]
    c10 = 1.0 - s * (y * y + z * z)  # R[0][0]
    c20 = -s * (x * z - w * y)  # -R[2][0]
    c21 = s * (y * z + w * x)  # R[2][1]
    c22 = 1.0 - s * (x * x + y * y)  # R[2][2]
    c20 = -1.0 if c20 < -1.0 else (1.0 if c20 > 1.0 else c20)
    return (math.atan2(c21, c22), -math.asin(c20), math.atan2(c10, c00) % _TWO_PI)


class XsensSource:
    """MTData2 -> ``ImuSample`` (body FRD, NED attitude, host-clock time).

    The MTi reports in its FLU sensor frame relative to ENU (coordinate bits ENU,
    the default): vectors become FRD by ``(x, -y, -z)``, the quaternion (or, if
    absent, the Euler angles) becomes NED roll/pitch/yaw, yaw clockwise from
    north. With NED coordinate bits the orientation is taken as FRD-to-NED
    already. The time of validity is the unwrapped SampleTimeFine mapped onto the
    host clock by a ``ClockOffsetFilter``; without it, ``t = t_rx``.
    """

    def __init__(self) -> None:
        self.clock = ClockOffsetFilter()
        self._ticks = TickUnwrapper()
        self.dropped = 0

    def convert(self, msg: Any, t_rx: float) -> Measurement | None:
        """One decoded message -> ``ImuSample`` or None (not data, or no gyro)."""
        if type(msg) is not MTData2:
            return None
        # the hot path of a replay: the fields' values, no packet objects
        gyr, acc, quat, mag, stf, euler = msg.pick(_IMU_PACKETS)
        if gyr is None:
            self.dropped += 1
            return None
        g = gyr[0]
        gyr = (g[0], -g[1], -g[2])
        if acc is not None:
            a = acc[0]
            acc = (a[0], -a[1], -a[2])
        if mag is not None:
            b = mag[0]
            mag = (b[0], -b[1], -b[2])
        t = t_rx
        if stf is not None:
            device_t = self._ticks.update(stf[0][0]) / TICKS_PER_SECOND
            if self.clock.update(device_t, t_rx) is not None:
                t = device_t + self.clock.offset_s  # type: ignore[operator]
                if t > t_rx:
                    t = t_rx
        if quat is not None:
            q, xdi = quat
            if xdi & 0xC:
                r, p_, y = _quat_rpy(q, xdi)
            else:
                r, p_, y = quat_enu_flu_to_rpy(q[0], q[1], q[2], q[3])
        elif euler is not None:
            r, p_, y = _euler_rpy(*euler)
        else:
            return ImuSample(t, t_rx, gyr, acc, mag)
        return ImuSample(t, t_rx, gyr, acc, mag, r, p_, y)


#: what ``XsensSource.convert`` takes from an MTData2, in its unpacking order
_IMU_PACKETS = (RateOfTurn, Acceleration, Quaternion, MagneticField, SampleTimeFine, EulerAngles)


def _quat_rpy(q: tuple[float, ...], xdi: int) -> tuple[float, float, float]:
    """Orientation with NED or NWU coordinate bits (not navd's default; numpy path).

    NED: the quaternion is taken as FRD -> NED already. NWU (sensor FLU):
    ``C_b^n = D R D`` with ``D = diag(1, -1, -1)`` (NWU -> NED and FLU -> FRD).
    """
    R = quat_to_dcm(q)
    return euler_from_dcm(R if (xdi & 0xC) == Coord.NED else T_FLU_FRD @ R @ T_FLU_FRD)


def _euler_rpy(e: tuple[float, ...], xdi: int) -> tuple[float, float, float]:
    """EulerAngles (roll, pitch, yaw in degrees, wire order) -> NED/FRD radians."""
    r, p, y = e[0] * _DEG, e[1] * _DEG, e[2] * _DEG
    if (xdi & 0xC) == Coord.NED:
        return r, p, y % _TWO_PI
    return euler_enu_to_ned(r, p, y)


# --------------------------------------------------------------------------- Water Linked DVL

class DvlSource:
    """Bottom-track ``VelocityReport`` -> ``DvlVelocity`` (body FRD, host-clock time).

    The DVL reports x forward, y right, z down, which is body FRD (mounting
    rotation is the DVL's own ``mounting_rotation_offset``). The report's
    ``velocity_valid`` becomes ``valid``: an invalid report (no bottom lock; its
    vx/vy/vz are often non-zero garbage) is still passed on, flagged, so the
    core can report the DVL's state, and the core never fuses it (counted here
    in ``invalid``). Water-track reports are ignored. ``time_of_validity`` (Unix
    µs, the ping centre) goes onto the host clock through a
    ``ClockOffsetFilter`` fed with ``time_of_transmission`` (closest to the
    receive time, so the latency the filter minimises is only the network's)
    when the report has it. Repeated reports (same time of validity) and
    reports whose mapped time does not move forward are dropped (``duplicates``).
    """

    def __init__(self) -> None:
        self.clock = ClockOffsetFilter()
        self.dedupe = Deduplicator()
        self.invalid = 0
        self.duplicates = 0
        self._last_t = -math.inf

    def convert(self, msg: Any, t_rx: float) -> Measurement | None:
        """One decoded message -> ``DvlVelocity`` or None."""
        if type(msg) is not VelocityReport or msg.water:
            return None
        if self.dedupe.is_duplicate(msg):
            self.duplicates += 1
            return None
        valid = bool(msg.velocity_valid)
        if not valid:
            self.invalid += 1
        t = self._time(msg, t_rx)
        if t <= self._last_t:
            self.duplicates += 1
            return None
        self._last_t = t
        alt = msg.altitude if msg.altitude is not None and msg.altitude >= 0.0 else None
        return DvlVelocity(t, t_rx, (msg.vx, msg.vy, msg.vz), valid, msg.fom, alt)

    def _time(self, msg: VelocityReport, t_rx: float) -> float:
        tov = msg.time_of_validity
        if tov is None:
            return t_rx
        tot = msg.time_of_transmission
        sync_t = (tot if tot is not None and tot >= tov else tov) * 1e-6
        if self.clock.update(sync_t, t_rx) is None:
            return t_rx  # device clock glitch, not yet a confirmed step
        return min(tov * 1e-6 + self.clock.offset_s, t_rx)  # type: ignore[operator]


# --------------------------------------------------------------------------- SeaTrac USBL

class SeatracSource:
    """SeaTrac messages -> ``UsblFix`` and ``DepthSample``.

    ``mode='relay'``: a surface station fixes the vehicle and sends navd's compact
    fix (``drivers.seatrac.navfix``) down in a ``CID_DAT_RECEIVE``; the fix is
    valid ``age`` seconds before it was received. ``mode='reverse'``: the vehicle
    pings a surveyed beacon; the ACOFIX position block of ``PING_RESP`` or
    ``NAV_QUERY_RESP`` is the beacon relative to the vehicle's X150 (northing,
    easting in local axes), so the vehicle's USBL head is at
    ``beacon_ned - relative`` horizontally, at the X150's own depth. A reverse
    fix carries the beacon position and the ACOFIX header's yaw (the heading
    the X150 resolved it with) in ``UsblFix.beacon_ned_m``/``heading_used_rad``.
    ``CID_STATUS`` with the environment group gives the depth, its TIMESTAMP
    (ms) mapped onto the host clock by a ``ClockOffsetFilter``.

    Args:
        mode: ``'relay'`` or ``'reverse'``.
        station_ned: local NED (m) of the other end: the surveyed beacon
            (required for ``reverse``), or the surface station (``relay``: only
            used for the acoustic travel time when the message has no range).
            Reverse fixes are rejected (counted) while it is unknown.
        origin: (lat, lon, h) of the local frame, to place geodetic relay fixes.
    """

    def __init__(self, mode: str = "relay", station_ned: Vec3 | None = None,
                 origin: Vec3 | None = None, beacon_id: int | None = None) -> None:
        if mode not in ("relay", "reverse"):
            raise ValueError(f"USBL mode must be 'relay' or 'reverse', not {mode!r}")
        self.mode = mode
        self.station_ned = station_ned
        self.origin = origin
        #: the beacon (reverse) or station (relay) whose fixes are ours; None = any
        self.beacon_id = beacon_id
        self.clock = ClockOffsetFilter()
        self.rejected = 0
        self._last_fix_t = -math.inf
        self._last_key: tuple[int, int] | None = None

    def foreign(self, msg: Any) -> bool:
        """A fix that is not from our beacon (reverse) or station (relay).

        Another beacon's ``PING_RESP``/``NAV_QUERY_RESP`` would be placed as if it
        came from the surveyed one, and a DAT relayed from another source (or a
        navfix naming one) is someone else's fix: tens to hundreds of metres off.
        """
        if self.beacon_id is None:
            return False
        tp = type(msg)
        if tp is PingResp or tp is NavQueryResp:
            return int(msg.fix.src_id) != self.beacon_id
        if tp is DatReceive and self.mode == "relay":
            if int(msg.fix.src_id) != self.beacon_id:
                return True
            fix = decode_navfix(bytes(msg.packet_data))
            return fix is not None and fix.source_id != self.beacon_id
        return False

    def convert(self, msg: Any, t_rx: float) -> Measurement | None:
        """One decoded message -> ``UsblFix``, ``DepthSample`` or None."""
        tp = type(msg)
        if tp is Status:
            return self._depth(msg, t_rx)
        if self.beacon_id is not None and self.foreign(msg):
            self.rejected += 1
            return None
        if self.mode == "relay":
            return self._relay(msg, t_rx) if tp is DatReceive else None
        if tp is PingResp or tp is NavQueryResp:
            return self._reverse(msg, t_rx)
        return None

    def _depth(self, msg: Status, t_rx: float) -> Measurement | None:
        env = msg.environment
        if env is None:
            return None
        t = t_rx
        if self.clock.update(msg.timestamp_ms * 1e-3, t_rx) is not None:
            t = min(msg.timestamp_ms * 1e-3 + self.clock.offset_s, t_rx)  # type: ignore[operator]
        return DepthSample(t, t_rx, env.depth_m)

    def _relay(self, msg: DatReceive, t_rx: float) -> Measurement | None:
        fix = decode_navfix(bytes(msg.packet_data))
        if fix is None:
            self.rejected += 1
            return None
        if fix.is_local:
            north, east = float(fix.north_m), float(fix.east_m)  # type: ignore[arg-type]
        elif self.origin is not None:
            import pymap3d  # geodetic fixes only: rare, so imported lazily

            n, e, _ = pymap3d.geodetic2ned(fix.lat_deg, fix.lon_deg, self.origin[2], *self.origin)
            north, east = float(n), float(e)
        else:
            self.rejected += 1  # geodetic fix and no origin to place it
            return None
        # navfix.py: valid at t_rx - air_time - range/VOS - AGE_MS.
        aco = msg.fix
        vos = aco.vos_mps if aco.vos_mps > 0 else DEFAULT_VOS_M_S
        if aco.range is not None:
            rng: float | None = aco.range.range_dist_m
        elif self.station_ned is not None:
            sn, se, sd = self.station_ned
            dz = (fix.depth_m - sd) if fix.depth_m is not None else 0.0
            rng = math.sqrt((north - sn) ** 2 + (east - se) ** 2 + dz * dz)
        else:
            rng = None
        t = t_rx - NAVFIX_LEN * DAT_AIR_S_PER_BYTE - (rng or 0.0) / vos - fix.age_ms * 1e-3
        key = (fix.source_id, fix.seq)
        if t <= self._last_fix_t or (key == self._last_key and t - self._last_fix_t < 60.0):
            self.rejected += 1  # out of order, or the same fix relayed twice
            return None
        self._last_fix_t, self._last_key = t, key
        down = fix.depth_m if fix.depth_m is not None else math.nan
        return UsblFix(t, t_rx, (north, east, down), fix.sigma_h_m, rng)

    def _reverse(self, msg: Any, t_rx: float) -> Measurement | None:
        aco = msg.fix
        pos = aco.position
        if pos is None or self.station_ned is None:
            self.rejected += 1
            return None
        bn, be, _ = self.station_ned
        # Down: the X150's own depth sensor. (The position block's depth is the
        # remote's depth per DG-p.49 but relative per DUNE; it is not needed.)
        rng = aco.range.range_dist_m if aco.range is not None else None
        std = math.hypot(REVERSE_RANGE_STD_M, rng * REVERSE_ANGLE_STD_RAD) if rng else None
        # The X150 resolved the position block with its own AHRS attitude, whose
        # yaw the ACOFIX header reports (DG-p.46): passed on so the core can
        # re-resolve the fix with its own heading.
        return UsblFix(t_rx, t_rx, (bn - pos.northing_m, be - pos.easting_m, aco.depth_local_m),
                       std, rng, self.station_ned, aco.yaw_deg * _DEG)


# --------------------------------------------------------------------------- the stream set

#: a converter: (decoded message, t_rx) -> measurement or None
Converter = Callable[[Any, float], Measurement | None]


@dataclass(slots=True)
class StreamStats:
    """Per-stream counters (``bytes_in``/``messages`` are the decoder's own)."""

    protocol: str
    bytes_in: int = 0
    messages: int = 0
    measurements: int = 0
    decode_errors: int = 0
    errors_by_kind: dict[str, int] = field(default_factory=dict)
    #: measurements ``navd.screening`` refused (non-finite values), by reason
    screened_out: Counter[str] = field(default_factory=Counter)


class _Stream:
    """One stream's decoder and converter, with their bound methods (hot path)."""

    __slots__ = ("convert", "decoder", "next_event", "receive", "screened", "source", "stats")

    def __init__(self, decoder: Any, source: Any, protocol: str) -> None:
        self.decoder, self.source = decoder, source
        self.receive = decoder.receive_data
        self.next_event = decoder.next_event
        self.convert: Converter = source.convert
        self.stats = StreamStats(protocol)
        self.screened = self.stats.screened_out

    def error(self, ev: FrameError) -> None:
        self.stats.decode_errors += 1
        self.stats.errors_by_kind[ev.kind] = self.stats.errors_by_kind.get(ev.kind, 0) + 1


class Sources:
    """One decoder and converter per device stream; bytes in, measurements out.

    The same object serves the daemon (``t_rx`` from its monotonic clock) and
    ``navd replay`` (``t_rx`` = the record time), so both run one code path.

    Args:
        usbl_mode: ``'relay'`` or ``'reverse'``; ``station_ned`` and ``origin``:
            see ``SeatracSource``.
    """

    def __init__(self, usbl_mode: str = "relay", station_ned: Vec3 | None = None,
                 origin: Vec3 | None = None, beacon_id: int | None = None) -> None:
        self.usbl_mode = usbl_mode
        self.station_ned = station_ned
        self.origin = origin
        self.beacon_id = beacon_id
        self._streams: dict[str, _Stream] = {}

    def add_stream(self, name: str, protocol: str) -> None:
        """Declare stream ``name`` carrying ``protocol`` (``xsens``, ``waterlinked``, ``seatrac``).

        Raises:
            ValueError: unknown protocol.
        """
        if protocol == "xsens":
            decoder: Any = XsensDecoder()
            source: Any = XsensSource()
        elif protocol in ("waterlinked", "dvl"):
            decoder, source = DvlDecoder(), DvlSource()
        elif protocol == "seatrac":
            decoder = SeatracDecoder()
            source = SeatracSource(self.usbl_mode, self.station_ned, self.origin, self.beacon_id)
        else:
            raise ValueError(f"stream {name!r}: unknown protocol {protocol!r}")
        self._streams[name] = _Stream(decoder, source, protocol)

    @property
    def streams(self) -> dict[str, StreamStats]:
        """Stream name -> its counters (brought up to date)."""
        for s in self._streams.values():
            s.stats.bytes_in = s.decoder.stats.bytes_in
            s.stats.messages = s.decoder.stats.messages
        return {name: s.stats for name, s in self._streams.items()}

    def source(self, name: str) -> Any:
        """The converter object of stream ``name`` (its clock filter, drop counters)."""
        return self._streams[name].source

    def feed(self, name: str, t_rx: float, data: bytes) -> list[Measurement]:
        """Decode ``data`` received on stream ``name`` at ``t_rx``; the new measurements.

        Raises:
            KeyError: ``name`` was never declared with ``add_stream``.
        """
        st = self._streams[name]
        st.receive(data)
        nxt = st.next_event
        ev = nxt()
        out: list[Measurement] = []
        if ev is None:  # a read that ends inside a message
            return out
        convert, screened = st.convert, st.screened
        while ev is not None:
            if type(ev) is FrameError:
                st.error(ev)
            elif (m := convert(ev, t_rx)) is not None and (
                    m := screen(m, screened)) is not None:
                out.append(m)
            ev = nxt()
        st.stats.measurements += len(out)
        return out
