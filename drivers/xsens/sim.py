"""A sans-IO simulated MTi-G-710: host bytes in, the bytes a real MTi would answer out.

Behaviour modelled from the notes (§2, §2.2; LLCP p.10-30): WakeUp at power-on, Config
if WakeUpAck arrives within 500 ms, else Measurement; GoToConfig valid in both states;
requests answered with the MID + 1 reply, with the BID they were addressed with
(LLCP p.13-14); SetOutputConfiguration echoed with the rates applied (0xFFFF for the
timestamp and status groups, LLCP p.30); Error 4 for an unknown message or one not
valid in the current state, 33 for a bad parameter, 32 for a bad baud code.
``measurement(now, ...)`` encodes one MTData2 with the configured XDIs from values.
Time is passed in; nothing here reads a clock.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

from drivers._core import FrameError
from drivers.xsens import mids
from drivers.xsens.codec import Decoder, encode
from drivers.xsens.messages import (
    Baudrate,
    DeviceID,
    Error,
    FirmwareRev,
    GoToConfig,
    GoToConfigAck,
    GoToMeasurement,
    GoToMeasurementAck,
    Message,
    MTData2,
    OutputConfiguration,
    ProductCode,
    ReqBaudrate,
    ReqDID,
    ReqFWRev,
    ReqOutputConfiguration,
    ReqProductCode,
    Reset,
    ResetAck,
    SetBaudrate,
    SetBaudrateAck,
    SetOutputConfiguration,
    WakeUp,
    WakeUpAck,
)
from drivers.xsens.mtdata2 import packet_class
from drivers.xsens.packet_base import Packet
from drivers.xsens.packets import (
    Acceleration,
    EulerAngles,
    FreeAcceleration,
    MagneticField,
    PacketCounter,
    Quaternion,
    RateOfTurn,
    SampleTimeFine,
    StatusWord,
)
from drivers.xsens.timing import TICKS_PER_SECOND, WRAP_MTI_100

#: MTi-G-710 factory default output (LLCP Table 2 p.11), all at 100 Hz.
DEFAULT_OUTPUT: tuple[tuple[int, int], ...] = (
    (0x1020, 0xFFFF), (0x1060, 0xFFFF), (0x2010, 100), (0xE020, 0xFFFF), (0x5022, 100),
    (0x5042, 100), (0xD012, 100))
_WAKEUP_WINDOW_S = 0.5  # LLCP p.10
_RATELESS_GROUPS = frozenset({0x1000, 0xE000})
#: packet class -> keyword of ``measurement`` supplying its values
_VALUE_KEYS: dict[type[Packet], str] = {
    Quaternion: "quaternion", EulerAngles: "euler_deg", Acceleration: "acc",
    FreeAcceleration: "free_acc", RateOfTurn: "gyr", MagneticField: "mag",
}


class SimulatedMTi:
    """Device model. ``power_on(now)`` -> WakeUp; ``receive(data, now)`` -> reply bytes."""

    def __init__(self, *, device_id: int = 0x077010E6, product_code: str = "MTi-G-710",
                 firmware: tuple[int, int, int, int, int] = (1, 8, 2, 37, 70964),
                 baud_code: int = 0x02,
                 output: Iterable[tuple[int, int]] = DEFAULT_OUTPUT) -> None:
        self.device_id, self.product_code, self.firmware = device_id, product_code, firmware
        self.baud_code = baud_code
        self.pending_baud: int | None = None  # applies after Reset (LLCP p.11, p.21)
        self.output = tuple(output)
        self.state = "off"  # off | wakeup | config | measurement
        self.counter = 0
        self._wakeup_deadline: float | None = None
        self._decoder = Decoder(bids=None)
        self.errors: list[FrameError] = []  # damaged host bytes, as the device saw them
        self._handlers: dict[type[Message], Callable[[Any], Message | list[Message] | None]]
        self._handlers = {
            WakeUpAck: self._wakeup_ack, GoToConfig: self._go_config,
            GoToMeasurement: self._go_measurement, Reset: self._reset,
            ReqDID: lambda m: DeviceID(self.device_id, bid=m.bid),
            ReqProductCode: lambda m: ProductCode(self.product_code, bid=m.bid),
            ReqFWRev: lambda m: FirmwareRev(*self.firmware, bid=m.bid),
            ReqBaudrate: lambda m: Baudrate(self.baud_code, bid=m.bid),
            SetBaudrate: self._set_baud,
            ReqOutputConfiguration: lambda m: OutputConfiguration(self.output, bid=m.bid),
            SetOutputConfiguration: self._set_output,
        }

    def power_on(self, now: float = 0.0) -> bytes:
        """Boot: send WakeUp and wait 500 ms for WakeUpAck (LLCP p.10)."""
        self.state = "wakeup"
        self._wakeup_deadline = now + _WAKEUP_WINDOW_S
        return encode(WakeUp())

    def next_deadline(self) -> float | None:
        """When ``poll`` must run (end of the WakeUp window), or None."""
        return self._wakeup_deadline

    def poll(self, now: float) -> bytes:
        """No WakeUpAck in time: enter Measurement (LLCP p.10)."""
        if self._wakeup_deadline is not None and now >= self._wakeup_deadline:
            self._wakeup_deadline = None
            self.state = "measurement"
        return b""

    def receive(self, data: bytes, now: float = 0.0) -> bytes:
        """Feed host bytes; returns every reply frame, concatenated."""
        self.poll(now)
        self._decoder.receive_data(data)
        out: list[bytes] = []
        for ev in self._decoder.events():
            if isinstance(ev, FrameError):
                self.errors.append(ev)
                continue
            if self.state == "off":
                continue
            reply = self._reply(ev)
            replies = reply if isinstance(reply, list) else [] if reply is None else [reply]
            out += [encode(r) for r in replies]
        return b"".join(out)

    def _reply(self, msg: Message) -> Message | list[Message] | None:
        handler = self._handlers.get(type(msg))
        if handler is None:
            return Error(mids.ERR_INVALID_MESSAGE, bid=msg.bid)
        in_config = type(msg) in (WakeUpAck, GoToConfig, Reset) or self.state == "config"
        if not in_config:
            return Error(mids.ERR_INVALID_MESSAGE, bid=msg.bid)  # not valid in Measurement
        return handler(msg)

    def _wakeup_ack(self, msg: Message) -> None:
        if self.state == "wakeup":
            self.state, self._wakeup_deadline = "config", None

    def _go_config(self, msg: Message) -> Message:
        self.state, self._wakeup_deadline = "config", None
        return GoToConfigAck(bid=msg.bid)

    def _go_measurement(self, msg: Message) -> Message:
        self.state = "measurement"
        return GoToMeasurementAck(bid=msg.bid)

    def _reset(self, msg: Message) -> list[Message]:
        if self.pending_baud is not None:
            self.baud_code, self.pending_baud = self.pending_baud, None
        self.state = "wakeup"  # the caller should call poll() for the 500 ms window
        return [ResetAck(bid=msg.bid), WakeUp()]

    def _set_baud(self, msg: SetBaudrate) -> Message:
        if msg.code not in mids.BAUD_CODES:
            return Error(32, bid=msg.bid)  # baud rate out of range (LLCP Table 5 p.20)
        self.pending_baud = msg.code
        return SetBaudrateAck(bid=msg.bid)

    def _set_output(self, msg: SetOutputConfiguration) -> Message:
        if len(msg.entries) > 32 or any(packet_class(x) is None for x, _ in msg.entries):
            return Error(mids.ERR_INVALID_PARAMETER, bid=msg.bid)
        self.output = tuple((x, 0xFFFF if (x & 0xF800) in _RATELESS_GROUPS or r == 0 else r)
                            for x, r in msg.entries)
        return OutputConfiguration(self.output, bid=msg.bid)

    def measurement(self, now: float, *, status_word: int = 0x00000007,
                    **values: Sequence[float]) -> bytes:
        """One MTData2 frame with the configured XDIs, or b"" outside Measurement.

        ``values`` keys: quaternion, euler_deg, acc, free_acc, gyr, mag. PacketCounter
        counts up; SampleTimeFine is ``now`` in 10 kHz ticks, wrapped like a G-710
        (LLCP p.47). Configured XDIs without a value are left out. The caller paces
        the calls; configured rates are not enforced.
        """
        self.poll(now)
        if self.state != "measurement":
            return b""
        packets: list[Packet] = []
        for xdi, _ in self.output:
            cls = packet_class(xdi)
            if cls is PacketCounter:
                packets.append(PacketCounter(self.counter & 0xFFFF, xdi))
            elif cls is SampleTimeFine:
                packets.append(SampleTimeFine(round(now * TICKS_PER_SECOND) % WRAP_MTI_100))
            elif cls is StatusWord:
                packets.append(StatusWord(status_word & 0xFFFFFFFF))
            elif cls in _VALUE_KEYS and _VALUE_KEYS[cls] in values:
                vals = [float(v) for v in values[_VALUE_KEYS[cls]]]
                packets.append(cls(*vals, xdi))  # type: ignore[call-arg]
        self.counter += 1
        return encode(MTData2(tuple(packets)))
