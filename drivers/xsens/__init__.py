"""Sans-IO codec for the Xsens MTi "MT Low-Level Communication Protocol" (Xbus).

Facts and page numbers: ``/work/shared/protocols/xsens.md`` (LLCP = Xsens MT0101P
rev 2020.A). No I/O, no clocks: bytes in, frozen dataclasses out, and back.

Decoding::

    dec = Decoder()
    dec.receive_data(chunk)              # b"" marks end of stream
    while (ev := dec.next_event()) is not None:
        ...                              # a Message, or a FrameError (never raises)

Encoding: ``encode(msg) -> bytes`` gives the whole frame with checksum (BID 0xFF
unless ``msg.bid`` says otherwise), e.g. ``encode(GoToConfig()) == bytes.fromhex(
"faff3000d1")``.

Measurement frames from values (a simulator at 100 Hz)::

    msg = MTData2.from_values(packet_counter=n, sample_time_fine=ticks,
                              quaternion=(q0, q1, q2, q3), euler_deg=(roll, pitch, yaw),
                              acc=(ax, ay, az), gyr=(gx, gy, gz), mag=(mx, my, mz),
                              status_word=0x3, precision=Precision.Float32, coord=Coord.ENU)
    frame = encode(msg)

or from packets: ``MTData2((PacketCounter(1), Quaternion(1, 0, 0, 0, xdi=make_xdi(
Quaternion, Precision.FP1632, Coord.NED))))``. Decoded values are in the units the
device sent (quaternion q0..q3, Euler degrees, acc m/s², gyr rad/s, mag a.u.), with
the full XDI kept so precision and coordinate bits survive; ``to_json()`` gives the
flat view ``navd decode`` prints. SampleTimeFine helpers live in
:mod:`drivers.xsens.timing`; the host start-up state machine in
:mod:`drivers.xsens.session` and a simulated MTi in :mod:`drivers.xsens.sim`.
"""

from drivers.xsens.build import ahrs_packets
from drivers.xsens.codec import Decoder, encode
from drivers.xsens.framing import build_frame, checksum
from drivers.xsens.gnss import GnssPvtData, GnssSat, GnssSatInfo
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
    Unknown,
    WakeUp,
    WakeUpAck,
)
from drivers.xsens.mids import BAUD_CODES, BAUD_FOR_BPS, ERROR_CODES
from drivers.xsens.mtdata2 import PACKET_TYPES, XDI_TABLE, make_xdi, packet_class
from drivers.xsens.packet_base import Coord, Packet, Precision, StatusBits
from drivers.xsens.packets import (
    ITOW,
    Acceleration,
    AccelerationHR,
    AltitudeEllipsoid,
    BaroPressure,
    DeltaQ,
    DeltaV,
    DeviceId,
    EulerAngles,
    FreeAcceleration,
    GnssPvtPulse,
    LatLon,
    LocationId,
    MagneticField,
    PacketCounter,
    PositionEcef,
    Quaternion,
    RateOfTurn,
    RateOfTurnHR,
    RawAccGyrMagTemp,
    RawGyroTemp,
    RawPacket,
    RotationMatrix,
    SampleTimeCoarse,
    SampleTimeFine,
    StatusByte,
    StatusWord,
    Temperature,
    UtcTime,
    VelocityXYZ,
)
from drivers.xsens.session import StartupSession, State
from drivers.xsens.sim import SimulatedMTi
from drivers.xsens.timing import (
    TICKS_PER_SECOND,
    WRAP_MTI_100,
    WRAP_UINT32,
    TickUnwrapper,
    tick_delta,
    tick_diff,
)

__all__ = [
    "BAUD_CODES", "BAUD_FOR_BPS", "ERROR_CODES", "ITOW", "PACKET_TYPES", "TICKS_PER_SECOND",
    "WRAP_MTI_100", "WRAP_UINT32", "XDI_TABLE", "Acceleration", "AccelerationHR",
    "AltitudeEllipsoid", "BaroPressure", "Baudrate", "Coord", "Decoder", "DeltaQ", "DeltaV",
    "DeviceID", "DeviceId", "Error", "EulerAngles", "FirmwareRev", "FreeAcceleration",
    "GnssPvtData", "GnssPvtPulse", "GnssSat", "GnssSatInfo", "GoToConfig", "GoToConfigAck",
    "GoToMeasurement", "GoToMeasurementAck", "LatLon", "LocationId", "MTData2",
    "MagneticField", "Message", "OutputConfiguration", "Packet", "PacketCounter",
    "PositionEcef", "Precision", "ProductCode", "Quaternion", "RateOfTurn", "RateOfTurnHR",
    "RawAccGyrMagTemp", "RawGyroTemp", "RawPacket", "ReqBaudrate", "ReqDID", "ReqFWRev",
    "ReqOutputConfiguration", "ReqProductCode", "Reset", "ResetAck", "RotationMatrix",
    "SampleTimeCoarse", "SampleTimeFine", "SetBaudrate", "SetBaudrateAck",
    "SetOutputConfiguration",
    "SimulatedMTi",
    "StartupSession",
    "State", "StatusBits", "StatusByte", "StatusWord", "Temperature",
    "TickUnwrapper", "Unknown", "UtcTime", "VelocityXYZ", "WakeUp", "WakeUpAck",
    "ahrs_packets", "build_frame", "checksum", "encode", "make_xdi", "packet_class",
    "tick_delta", "tick_diff",
]
