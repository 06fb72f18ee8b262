"""The sans-IO side of each device: codec + start-up/query session + conversion.

An adapter turns a chunk of bytes into (replies, measurements) and runs the
device's timers; ``navd.io.runner.DeviceRunner`` does the I/O around it. The
decoders and converters are the ones ``navd replay`` uses (``navd.sources``),
so a recorded log replays through the same code as the live run.

``REGISTRY`` maps a device section of the config to its adapter factory and
transport (after python-can's ``BACKENDS`` and gpsd's driver table).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from typing import Any

from drivers._core import FrameError
from drivers.seatrac import Decoder as SeatracDecoder
from drivers.seatrac.session import HostSession, SessionConfig
from drivers.seatrac.session import State as SeatracState
from drivers.waterlinked import Decoder as DvlDecoder
from drivers.waterlinked.session import Session as DvlSession
from drivers.waterlinked.session import State as DvlState
from drivers.xsens import Decoder as XsensDecoder
from drivers.xsens.messages import MTData2
from drivers.xsens.mtdata2 import make_xdi
from drivers.xsens.packets import (
    Acceleration,
    MagneticField,
    Quaternion,
    RateOfTurn,
    SampleTimeFine,
    StatusWord,
)
from drivers.xsens.session import StartupSession
from navd.measurements import Measurement
from navd.screening import screen
from navd.sources import DvlSource, SeatracSource, XsensSource

Vec3 = tuple[float, float, float]
_isfinite = math.isfinite


def _drain(decoder: Any, on_msg: Callable[[Any], None]) -> None:
    while (ev := decoder.next_event()) is not None:
        if not isinstance(ev, FrameError):
            on_msg(ev)


class ImuAdapter:
    """Xsens MTi: GoToConfig, SetOutputConfiguration, GoToMeasurement, then MTData2."""

    name = "imu"
    protocol = "xsens"

    def __init__(self, rates: Any) -> None:
        entries = [(make_xdi(Quaternion), rates.orientation),
                   (make_xdi(Acceleration), rates.acceleration),
                   (make_xdi(RateOfTurn), rates.rate_of_turn),
                   (make_xdi(MagneticField), rates.magnetic_field),
                   (make_xdi(SampleTimeFine), rates.sample_time_fine),
                   (make_xdi(StatusWord), rates.status_word)]
        self._entries = [(x, r) for x, r in entries if r > 0]
        self.decoder = XsensDecoder()
        self.source = XsensSource()
        self.session = StartupSession(self._entries)
        self.rejected: Counter[str] = Counter()
        self.frame_errors = 0  # over every connection (each one gets a fresh decoder)

    def connected(self, now: float) -> list[bytes]:
        """Restart the configuration sequence on every (re)connect."""
        self.frame_errors += _errors(self.decoder)
        self.decoder = XsensDecoder()
        self.session = StartupSession(self._entries)
        return [self.session.start(now)]

    def feed(self, t_rx: float, data: bytes) -> tuple[list[bytes], list[Measurement]]:
        """Decode; messages go to the session (data too until it runs: a reply may be
        due), data to the converter. Two frames a tick at 100 Hz: the loop is flat."""
        out: list[bytes] = []
        meas: list[Measurement] = []
        session, convert, rejected = self.session, self.source.convert, self.rejected
        decoder = self.decoder
        decoder.receive_data(data)
        next_event = decoder.next_event
        while (msg := next_event()) is not None:
            if type(msg) is MTData2:
                if not session.done:
                    out.extend(session.handle(msg, t_rx))
            elif isinstance(msg, FrameError):
                continue
            else:  # a reply, a WakeUp (the device rebooted: the sequence restarts)...
                out.extend(session.handle(msg, t_rx))
            m = convert(msg, t_rx)
            if m is not None and (m := screen(m, rejected)) is not None:
                meas.append(m)
        return out, meas

    def poll(self, now: float) -> list[bytes]:
        """Session retries and timeouts."""
        return self.session.poll(now)

    def next_deadline(self) -> float | None:
        """The session's next timeout."""
        return self.session.next_deadline()

    def disconnected(self) -> None:
        """Nothing to keep: the next connect restarts the sequence."""

    def failure(self) -> str | None:
        """Why configuration failed (the runner reconnects and retries)."""
        return f"IMU configuration failed: {self.session.reason}" if self.session.failed else None


class DvlAdapter:
    """Water Linked A125 over TCP: get_config / set_config, then velocity reports."""

    name = "dvl"
    protocol = "waterlinked"

    def __init__(self, wanted: dict[str, Any]) -> None:
        self.decoder = DvlDecoder()
        self.source = DvlSource()
        self.session = DvlSession(wanted=wanted)
        self.rejected: Counter[str] = Counter()
        self.frame_errors = 0

    def connected(self, now: float) -> list[bytes]:
        """Start the configure plan."""
        self.frame_errors += _errors(self.decoder)
        self.decoder = DvlDecoder()
        return self.session.connect(now)

    def feed(self, t_rx: float, data: bytes) -> tuple[list[bytes], list[Measurement]]:
        """Responses go to the session, velocity reports to the converter."""
        out: list[bytes] = []
        meas: list[Measurement] = []

        def on_msg(msg: Any) -> None:
            out.extend(self.session.handle(msg, t_rx))
            m = self.source.convert(msg, t_rx)
            if m is not None and (m := screen(m, self.rejected)) is not None:
                meas.append(m)

        self.decoder.receive_data(data)
        _drain(self.decoder, on_msg)
        return out, meas

    def poll(self, now: float) -> list[bytes]:
        """Response timeouts."""
        return self.session.handle(None, now)

    def next_deadline(self) -> float | None:
        """The in-flight command's deadline."""
        return self.session.next_deadline()

    def disconnected(self) -> None:
        """Forget the in-flight command."""
        self.session.disconnect()

    def failure(self) -> str | None:
        """A refused configuration or a command that timed out."""
        if self.session.state is DvlState.FAILED:
            return f"DVL configuration failed: {self.session.error_message}"
        return None


class UsblAdapter:
    """SeaTrac: SYS_INFO, status output, then pings (reverse) or listening (relay)."""

    name = "usbl"
    protocol = "seatrac"

    def __init__(self, mode: str, beacon_id: int, interval_s: float, timeout_s: float,
                 station_ned: Vec3 | None, origin: Vec3 | None) -> None:
        self.mode = mode
        self.beacon_id = beacon_id
        self.decoder = SeatracDecoder()
        self.source = SeatracSource(mode, station_ned, origin, beacon_id)
        self.rejected: Counter[str] = Counter()
        self.frame_errors = 0
        self._cfg = SessionConfig(beacon_id=beacon_id, mode="ping", period_s=interval_s,
                                  response_timeout_s=max(timeout_s, 0.5))
        self.session = HostSession(self._cfg)

    def connected(self, now: float) -> list[bytes]:
        """Restart the set-up sequence."""
        self.frame_errors += _errors(self.decoder)
        self.decoder = SeatracDecoder()
        self.session = HostSession(self._cfg)
        return self.session.poll(now)

    def _listening(self) -> bool:
        # relay mode: the surface station talks to us; we never ping.
        return self.mode == "relay" and self.session.state is SeatracState.IDLE

    def feed(self, t_rx: float, data: bytes) -> tuple[list[bytes], list[Measurement]]:
        """Session messages and measurements (fixes, depth)."""
        out: list[bytes] = []
        meas: list[Measurement] = []

        def on_msg(msg: Any) -> None:
            if not self._listening():
                out.extend(self.session.handle(msg, t_rx))
            if self.source.foreign(msg):
                self.rejected["foreign"] += 1
                return
            m = self.source.convert(msg, t_rx)
            if m is not None and (m := screen(m, self.rejected)) is not None:
                meas.append(m)

        self.decoder.receive_data(data)
        _drain(self.decoder, on_msg)
        self.session.pop_fixes()
        return out, meas

    def poll(self, now: float) -> list[bytes]:
        """Set-up retries, ping schedule and timeouts."""
        if self._listening():
            return []
        return self.session.poll(now)

    def next_deadline(self) -> float | None:
        """When the session next acts."""
        if self._listening():
            return None
        d = self.session.next_deadline()
        return None if d is None or (math.isinf(d) and d > 0) else d

    def disconnected(self) -> None:
        """The next connect restarts the session."""

    def failure(self) -> str | None:
        """The SeaTrac session has no terminal failure: it keeps retrying."""
        return None


def _errors(decoder: Any) -> int:
    """Frame errors a decoder counted (checksum, malformed, oversize, truncated)."""
    st = getattr(decoder, "stats", None)
    if st is None:
        return 0
    return sum(int(getattr(st, k, 0) or 0) for k in (
        "checksum_errors", "malformed", "oversize", "truncated"))


def frame_errors(adapter: Any) -> int:
    """Frame errors over every connection of ``adapter`` (the live decoder's included)."""
    return int(getattr(adapter, "frame_errors", 0)) + _errors(getattr(adapter, "decoder", None))


def rejected(adapter: Any) -> int:
    """Measurements the adapter and its converter refused (non-finite, foreign, malformed,
    clock outliers, duplicates)."""
    n = sum(getattr(adapter, "rejected", {}).values())
    src = getattr(adapter, "source", None)
    for k in ("rejected", "invalid", "duplicates", "dropped"):
        n += int(getattr(src, k, 0) or 0)
    return n
