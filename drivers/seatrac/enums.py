"""SeaTrac enumerations (notes §1, §2a, §2b, §4).

Member names are the SDK names without the enum's own prefix (``CST_``); other
SDK names (``MSG_REQX``, ``BEACON_ALL``) are kept verbatim. A wire value that no
member names is kept as a plain ``int`` by the decoder (see :func:`enum_or_int`).
"""

from __future__ import annotations

from enum import IntEnum, IntFlag
from typing import TypeVar

from drivers._core import json_as_int

E = TypeVar("E", bound=IntEnum)


class Cst(IntEnum):
    """CST_E command status codes (BYU; SDK; AH fw 3.7) — notes §4."""

    OK = 0x00
    FAIL = 0x01
    EEPROM_ERROR = 0x03
    CMD_PARAM_MISSING = 0x04
    CMD_PARAM_INVALID = 0x05
    PROG_FLASH_ERROR = 0x0A
    PROG_FIRMWARE_ERROR = 0x0B
    PROG_SECTION_ERROR = 0x0C
    PROG_LENGTH_ERROR = 0x0D
    PROG_DATA_ERROR = 0x0E
    PROG_CHECKSUM_ERROR = 0x0F
    XCVR_BUSY = 0x30
    XCVR_ID_REJECTED = 0x31
    XCVR_CSUM_ERROR = 0x32
    XCVR_LENGTH_ERROR = 0x33
    XCVR_RESP_TIMEOUT = 0x34
    XCVR_RESP_ERROR = 0x35
    XCVR_RESP_WRONG = 0x36
    XCVR_PLOAD_ERROR = 0x37
    XCVR_STATE_STOPPED = 0x3A
    XCVR_STATE_IDLE = 0x3B
    XCVR_STATE_TX = 0x3C
    XCVR_STATE_REQ = 0x3D
    XCVR_STATE_RX = 0x3E
    XCVR_STATE_RESP = 0x3F
    CFG_RESP_NOT_ALLOWED = 0x80
    CFG_ALREADY_LOCKED = 0x81
    CFG_NOT_LOCKED = 0x82
    INTERRUPT_LOCKED = 0xB0


@json_as_int
class Bid(IntEnum):
    """BID_E beacon ids: 0 = all (as a source: unknown), 1-15 (notes §4)."""

    BEACON_ALL = 0
    BEACON_ID_1 = 1
    BEACON_ID_2 = 2
    BEACON_ID_3 = 3
    BEACON_ID_4 = 4
    BEACON_ID_5 = 5
    BEACON_ID_6 = 6
    BEACON_ID_7 = 7
    BEACON_ID_8 = 8
    BEACON_ID_9 = 9
    BEACON_ID_10 = 10
    BEACON_ID_11 = 11
    BEACON_ID_12 = 12
    BEACON_ID_13 = 13
    BEACON_ID_14 = 14
    BEACON_ID_15 = 15


class AmsgType(IntEnum):
    """AMSGTYPE_E acoustic message types (BYU; SDK; DUNE) — notes §4."""

    MSG_OWAY = 0
    MSG_OWAYU = 1
    MSG_REQ = 2
    MSG_RESP = 3
    MSG_REQU = 4
    MSG_RESPU = 5
    MSG_REQX = 6
    MSG_RESPX = 7
    MSG_UNKNOWN = 0xFF


class StatusMode(IntEnum):
    """STATUS_MODE_E: automatic STATUS rate (BYU; AH) — notes §2a."""

    MANUAL = 0
    HZ1 = 1
    HZ2_5 = 2
    HZ5 = 3
    HZ10 = 4
    HZ25 = 5  # "may stall" slow links (notes §2a)


class StatusOutput(IntFlag):
    """STATUS_OUTPUT bits: which groups a STATUS carries (DG-p.76/77)."""

    ENVIRONMENT = 0x01
    ATTITUDE = 0x02
    MAG_CAL = 0x04
    ACC_CAL = 0x08
    AHRS_RAW_DATA = 0x10
    AHRS_COMP_DATA = 0x20


class AcoFixFlags(IntFlag):
    """ACOFIX_T FLAGS bits; b7:5 reserved but seen set live (DG-p.46; notes §3)."""

    RANGE_VALID = 0x01
    USBL_VALID = 0x02
    POSITION_VALID = 0x04
    POSITION_ENHANCED = 0x08
    POSITION_FLT_ERROR = 0x10


class NavQueryFlags(IntFlag):
    """NAV_QUERY_T bits (DG-p.56; BYU; SDK)."""

    QRY_DEPTH = 0x01
    QRY_SUPPLY = 0x02
    QRY_TEMP = 0x04
    QRY_ATTITUDE = 0x08
    QRY_DATA = 0x80


class XcvrFlags(IntFlag):
    """SETTINGS_T XCVR_FLAGS bits (SDK; AH; BYU) — notes §2b; b4:3 is TX_MSGCTRL."""

    USBL_USE_AHRS = 0x01
    XCVR_POSFLT_ENABLE = 0x02
    XCVR_BASELINES_MSGS = 0x04
    XCVR_USBL_MSGS = 0x20
    XCVR_FIX_MSGS = 0x40
    XCVR_DIAG_MSGS = 0x80


class Baudrate(IntEnum):
    """BAUDRATE_E codes (BYU; SDK) — notes §1; out-of-range means 115200."""

    BAUD_4800 = 0x07
    BAUD_9600 = 0x08
    BAUD_14400 = 0x09
    BAUD_19200 = 0x0A
    BAUD_38400 = 0x0B
    BAUD_57600 = 0x0C
    BAUD_115200 = 0x0D


class PartNumber(IntEnum):
    """HARDWARE_T.PART_NUMBER values (SDK; BYU; DG-p.19) — notes §4."""

    X150 = 795
    X110 = 843
    X010 = 977
    BOOT_FIRMWARE = 912
    MAIN_FIRMWARE = 913


class AppSection(IntEnum):
    """SYS_INFO SECTION: which firmware is running (BYU SysInfo.h)."""

    BOOT = 0
    MAIN = 1


class CalAction(IntEnum):
    """CAL_ACTION_E (notes §2, CID 0x20)."""

    ACC_DEFAULTS = 0
    ACC_RESET = 1
    ACC_CALC = 2
    MAG_DEFAULTS = 3
    MAG_RESET = 4
    MAG_CALC = 5
    PRES_OFFSET_RESET = 6
    PRES_OFFSET_CALC = 7


class APayload(IntEnum):
    """APAYLOAD_E acoustic payload kinds (notes §4)."""

    PING = 0
    ECHO = 1
    NAV = 2
    DAT = 3
    DEX = 4


def enum_or_int(cls: type[E], raw: int) -> E | int:
    """``cls(raw)`` if a member has that value, else ``raw`` (never raises)."""
    try:
        return cls(raw)
    except ValueError:
        return raw


_BIDS = {b.value: b for b in Bid}
_MSG_TYPES = {m.value: m for m in AmsgType}


def as_bid(raw: int) -> Bid | int:
    """A beacon id as ``Bid`` (0-15), else the raw int (dict lookup: hot path)."""
    return _BIDS.get(raw, raw)


def as_msg_type(raw: int) -> AmsgType | int:
    """An ``AmsgType``, else the raw int."""
    return _MSG_TYPES.get(raw, raw)
