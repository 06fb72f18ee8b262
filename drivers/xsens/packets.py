"""MTData2 data packets: one frozen, slotted dataclass per data identifier (XDI).

Field names follow what MT Manager shows, with the unit in the name; values are in
the units the device sent (no change of frame). Every packet keeps its full XDI, so
the precision (``xdi & 0x3``) and coordinate-system bits (``xdi & 0xC``) survive
decoding (notes §3.1, LLCP p.31, Table 17 p.34). The constructor order is the wire
order of the values, then ``xdi`` (default: Float32, ENU), so ``Quaternion(1, 0, 0, 0)``
is a valid packet. Class attributes drive the codec in :mod:`drivers.xsens.mtdata2`:
``BASE`` (XDI with the format nibble cleared), ``REAL`` (number of real-valued
elements, 0 if not real) or ``FMT`` (struct format of an integer packet).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from drivers.xsens.packet_base import Packet, StatusBits


@dataclass(frozen=True, slots=True)
class Temperature(Packet):
    """0x0810 internal temperature, °C."""

    temperature_degc: float
    xdi: int = 0x0810
    BASE: ClassVar[int] = 0x0810
    REAL: ClassVar[int] = 1


@dataclass(frozen=True, slots=True)
class UtcTime(Packet):
    """0x1010 UTC time; flags 0x01 valid ToW, 0x02 valid WN, 0x04 valid UTC (LLCP Table 35 p.63)."""

    ns: int
    year: int
    month: int
    day: int
    hour: int
    minute: int
    second: int
    flags: int
    xdi: int = 0x1010
    BASE: ClassVar[int] = 0x1010
    FMT: ClassVar[str] = "IHBBBBBB"


@dataclass(frozen=True, slots=True)
class PacketCounter(Packet):
    """0x1020 +1 per MTData2 message, wraps at 65536 (notes §3.2)."""

    counter: int
    xdi: int = 0x1020
    BASE: ClassVar[int] = 0x1020
    FMT: ClassVar[str] = "H"


@dataclass(frozen=True, slots=True)
class ITOW(Packet):
    """0x1030 GPS time of week, ms (removed from LLCP rev X3)."""

    itow_ms: int
    xdi: int = 0x1030
    BASE: ClassVar[int] = 0x1030
    FMT: ClassVar[str] = "I"


@dataclass(frozen=True, slots=True)
class SampleTimeFine(Packet):
    """0x1060 sample time in 10 kHz ticks (LLCP p.47); see :mod:`drivers.xsens.timing`."""

    ticks: int
    xdi: int = 0x1060
    BASE: ClassVar[int] = 0x1060
    FMT: ClassVar[str] = "I"


@dataclass(frozen=True, slots=True)
class SampleTimeCoarse(Packet):
    """0x1070 sample time in whole seconds (LLCP p.48)."""

    seconds: int
    xdi: int = 0x1070
    BASE: ClassVar[int] = 0x1070
    FMT: ClassVar[str] = "I"


@dataclass(frozen=True, slots=True)
class Quaternion(Packet):
    """0x2010 orientation q0 (w), q1, q2, q3: rotates sensor -> local frame (notes §5)."""

    q0: float
    q1: float
    q2: float
    q3: float
    xdi: int = 0x2010
    BASE: ClassVar[int] = 0x2010
    REAL: ClassVar[int] = 4


@dataclass(frozen=True, slots=True)
class RotationMatrix(Packet):
    """0x2020 DCM a..i, column-major: R = [[a,d,g],[b,e,h],[c,f,i]] (notes §3.2)."""

    a: float
    b: float
    c: float
    d: float
    e: float
    f: float
    g: float
    h: float
    i: float
    xdi: int = 0x2020
    BASE: ClassVar[int] = 0x2020
    REAL: ClassVar[int] = 9


@dataclass(frozen=True, slots=True)
class EulerAngles(Packet):
    """0x2030 roll, pitch, yaw in degrees, Z-Y'-X'' (FRM p.18)."""

    roll_deg: float
    pitch_deg: float
    yaw_deg: float
    xdi: int = 0x2030
    BASE: ClassVar[int] = 0x2030
    REAL: ClassVar[int] = 3


@dataclass(frozen=True, slots=True)
class BaroPressure(Packet):
    """0x3010 static pressure, Pa."""

    pressure_pa: int
    xdi: int = 0x3010
    BASE: ClassVar[int] = 0x3010
    FMT: ClassVar[str] = "I"


@dataclass(frozen=True, slots=True)
class DeltaV(Packet):
    """0x4010 velocity increment over the output interval, m/s, sensor frame."""

    dv_x_mps: float
    dv_y_mps: float
    dv_z_mps: float
    xdi: int = 0x4010
    BASE: ClassVar[int] = 0x4010
    REAL: ClassVar[int] = 3


@dataclass(frozen=True, slots=True)
class Acceleration(Packet):
    """0x4020 calibrated acceleration, m/s², sensor frame."""

    acc_x_mps2: float
    acc_y_mps2: float
    acc_z_mps2: float
    xdi: int = 0x4020
    BASE: ClassVar[int] = 0x4020
    REAL: ClassVar[int] = 3


@dataclass(frozen=True, slots=True)
class FreeAcceleration(Packet):
    """0x4030 acceleration with gravity removed, m/s², local frame (FRM p.17)."""

    free_acc_x_mps2: float
    free_acc_y_mps2: float
    free_acc_z_mps2: float
    xdi: int = 0x4030
    BASE: ClassVar[int] = 0x4030
    REAL: ClassVar[int] = 3


@dataclass(frozen=True, slots=True)
class AccelerationHR(Packet):
    """0x4040 high-rate acceleration, m/s², sensor frame."""

    acc_hr_x_mps2: float
    acc_hr_y_mps2: float
    acc_hr_z_mps2: float
    xdi: int = 0x4040
    BASE: ClassVar[int] = 0x4040
    REAL: ClassVar[int] = 3


@dataclass(frozen=True, slots=True)
class AltitudeEllipsoid(Packet):
    """0x5020 height above the WGS-84 ellipsoid, m."""

    altitude_m: float
    xdi: int = 0x5020
    BASE: ClassVar[int] = 0x5020
    REAL: ClassVar[int] = 1


@dataclass(frozen=True, slots=True)
class PositionEcef(Packet):
    """0x5030 ECEF position, m."""

    ecef_x_m: float
    ecef_y_m: float
    ecef_z_m: float
    xdi: int = 0x5030
    BASE: ClassVar[int] = 0x5030
    REAL: ClassVar[int] = 3


@dataclass(frozen=True, slots=True)
class LatLon(Packet):
    """0x5040 latitude, longitude, degrees."""

    lat_deg: float
    lon_deg: float
    xdi: int = 0x5040
    BASE: ClassVar[int] = 0x5040
    REAL: ClassVar[int] = 2


@dataclass(frozen=True, slots=True)
class GnssPvtPulse(Packet):
    """0x7030 time of the PVT pulse in 10 kHz ticks (SampleTimeFine clock)."""

    ticks: int
    xdi: int = 0x7030
    BASE: ClassVar[int] = 0x7030
    FMT: ClassVar[str] = "I"


@dataclass(frozen=True, slots=True)
class RateOfTurn(Packet):
    """0x8020 calibrated rate of turn, rad/s, sensor frame."""

    gyr_x_radps: float
    gyr_y_radps: float
    gyr_z_radps: float
    xdi: int = 0x8020
    BASE: ClassVar[int] = 0x8020
    REAL: ClassVar[int] = 3


@dataclass(frozen=True, slots=True)
class DeltaQ(Packet):
    """0x8030 orientation increment quaternion over the output interval."""

    dq0: float
    dq1: float
    dq2: float
    dq3: float
    xdi: int = 0x8030
    BASE: ClassVar[int] = 0x8030
    REAL: ClassVar[int] = 4


@dataclass(frozen=True, slots=True)
class RateOfTurnHR(Packet):
    """0x8040 high-rate rate of turn, rad/s, sensor frame."""

    gyr_hr_x_radps: float
    gyr_hr_y_radps: float
    gyr_hr_z_radps: float
    xdi: int = 0x8040
    BASE: ClassVar[int] = 0x8040
    REAL: ClassVar[int] = 3


@dataclass(frozen=True, slots=True)
class RawAccGyrMagTemp(Packet):
    """0xA010 ADC counts (U2 x 9) and temperature (I2, 1/256 °C, kept raw)."""

    acc_x: int
    acc_y: int
    acc_z: int
    gyr_x: int
    gyr_y: int
    gyr_z: int
    mag_x: int
    mag_y: int
    mag_z: int
    temp_raw: int
    xdi: int = 0xA010
    BASE: ClassVar[int] = 0xA010
    FMT: ClassVar[str] = "9Hh"


@dataclass(frozen=True, slots=True)
class RawGyroTemp(Packet):
    """0xA020 gyroscope temperatures, I2 each in 1/256 °C (kept raw)."""

    temp_x_raw: int
    temp_y_raw: int
    temp_z_raw: int
    xdi: int = 0xA020
    BASE: ClassVar[int] = 0xA020
    FMT: ClassVar[str] = "3h"


@dataclass(frozen=True, slots=True)
class MagneticField(Packet):
    """0xC020 magnetic field, arbitrary units (~1.0 at calibration)."""

    mag_x_au: float
    mag_y_au: float
    mag_z_au: float
    xdi: int = 0xC020
    BASE: ClassVar[int] = 0xC020
    REAL: ClassVar[int] = 3


@dataclass(frozen=True, slots=True)
class VelocityXYZ(Packet):
    """0xD010 velocity in the local frame, m/s (coordinate bits apply)."""

    vel_x_mps: float
    vel_y_mps: float
    vel_z_mps: float
    xdi: int = 0xD010
    BASE: ClassVar[int] = 0xD010
    REAL: ClassVar[int] = 3


@dataclass(frozen=True, slots=True)
class StatusByte(StatusBits, Packet):
    """0xE010 bits 0..7 of the StatusWord."""

    status: int
    xdi: int = 0xE010
    BASE: ClassVar[int] = 0xE010
    FMT: ClassVar[str] = "B"


@dataclass(frozen=True, slots=True)
class StatusWord(StatusBits, Packet):
    """0xE020 status flags (notes §4)."""

    status: int
    xdi: int = 0xE020
    BASE: ClassVar[int] = 0xE020
    FMT: ClassVar[str] = "I"


@dataclass(frozen=True, slots=True)
class LocationId(Packet):
    """0xE090 user-set location id."""

    location_id: int
    xdi: int = 0xE090
    BASE: ClassVar[int] = 0xE090
    FMT: ClassVar[str] = "H"


@dataclass(frozen=True, slots=True)
class RawPacket(Packet):
    """A packet kept as bytes: unknown XDI, or a known XDI whose size was wrong."""

    xdi: int
    data: bytes


@dataclass(frozen=True, slots=True)
class DeviceId(Packet):
    """0xE080 device id: U4 (1/10/100 series) or U8 (600 series) (notes §3.2)."""

    device_id: int
    xdi: int = 0xE080
    wide: bool = False
    BASE: ClassVar[int] = 0xE080

    @classmethod
    def from_bytes(cls, xdi: int, data: bytes) -> Packet:
        """Decode 4 or 8 bytes; any other size is kept raw."""
        if len(data) not in (4, 8):
            return RawPacket(xdi, data)
        return cls(int.from_bytes(data, "big"), xdi, len(data) == 8)

    def to_bytes(self) -> bytes:
        """The packet's data bytes."""
        return self.device_id.to_bytes(8 if self.wide else 4, "big")
