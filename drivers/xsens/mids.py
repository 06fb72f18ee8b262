"""Message ids, baud codes and error codes (notes §2; LLCP §5.3 p.16-75)."""

from __future__ import annotations

from typing import Final

PREAMBLE: Final = 0xFA  # LLCP p.13
BID_MASTER: Final = 0xFF  # "master device"; MT-generated messages carry it (LLCP p.13-14)
EXT_LEN: Final = 0xFF  # LEN byte announcing a 2-byte big-endian length (LLCP p.13)
MAX_STD_LEN: Final = 254
MAX_EXT_LEN: Final = 2048  # LLCP p.13: DATA 255..2048 in extended form

REQ_DID: Final = 0x00
DEVICE_ID: Final = 0x01
GO_TO_MEASUREMENT: Final = 0x10
GO_TO_MEASUREMENT_ACK: Final = 0x11
REQ_FW_REV: Final = 0x12
FIRMWARE_REV: Final = 0x13
BAUDRATE: Final = 0x18  # Req (LEN 0) and Set (LEN 1) share the MID (LLCP p.15)
BAUDRATE_ACK: Final = 0x19
REQ_PRODUCT_CODE: Final = 0x1C
PRODUCT_CODE: Final = 0x1D
GO_TO_CONFIG: Final = 0x30
GO_TO_CONFIG_ACK: Final = 0x31
MTDATA2: Final = 0x36
WAKE_UP: Final = 0x3E
WAKE_UP_ACK: Final = 0x3F
RESET: Final = 0x40
RESET_ACK: Final = 0x41
ERROR: Final = 0x42
OUTPUT_CONFIGURATION: Final = 0xC0
OUTPUT_CONFIGURATION_ACK: Final = 0xC1

#: Baud code -> bits/s (LLCP Table 7 p.22). 0x80 and 0x0A both mean 921k6.
BAUD_CODES: Final[dict[int, int]] = {
    0x0D: 4_000_000, 0x0E: 3_686_400, 0x0C: 2_000_000, 0x80: 921_600, 0x0A: 921_600,
    0x00: 460_800, 0x01: 230_400, 0x02: 115_200, 0x03: 76_800, 0x04: 57_600,
    0x05: 38_400, 0x06: 28_800, 0x07: 19_200, 0x08: 14_400, 0x09: 9_600, 0x0B: 4_800,
}
#: bits/s -> code; 921k6 -> 0x80 as the SDK sends (notes §2).
BAUD_FOR_BPS: Final[dict[int, int]] = {
    bps: code for code, bps in BAUD_CODES.items() if code != 0x0A
}

#: Error code -> name (LLCP Table 5 p.20; SDK xsresultvalue.h).
ERROR_CODES: Final[dict[int, str]] = {
    3: "InvalidPeriod", 4: "InvalidMessage", 30: "TimerOverflow", 32: "BaudrateOutOfRange",
    33: "InvalidParameter", 40: "DeviceError", 41: "DataOverflow", 42: "BufferOverflow",
    43: "ExternalTriggerError", 44: "SampleStreamError", 45: "PowerDip",
    46: "PowerOvercurrent", 47: "OverTemperature", 48: "BatteryLow",
    49: "InvalidFilterProfile", 50: "InvalidStoredSettings", 51: "AccessDenied",
    52: "FileError", 53: "OutputConfigError", 54: "FileSystemCorrupt",
}
ERR_INVALID_MESSAGE: Final = 4
ERR_INVALID_PARAMETER: Final = 33
