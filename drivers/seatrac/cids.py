"""SeaTrac command identifiers (CID_E, uint8).

Values agree across Blueprint's SDK ``seatrac_types.h``, BYU ``SeatracEnums.h``,
DUNE ``DataTypes.hpp`` and AH ``enums.rs`` (notes §2). Member names are the SDK
names without the ``CID_`` prefix. There is no code 0x62 (notes §2).
"""

from __future__ import annotations

from enum import IntEnum


class Cid(IntEnum):
    """CID_E: the first byte of every frame (notes §2)."""

    SYS_ALIVE = 0x01
    SYS_INFO = 0x02
    SYS_REBOOT = 0x03
    SYS_ENGINEERING = 0x04
    PROG_INIT = 0x0D
    PROG_BLOCK = 0x0E
    PROG_UPDATE = 0x0F
    STATUS = 0x10
    STATUS_CFG_GET = 0x11
    STATUS_CFG_SET = 0x12
    SETTINGS_GET = 0x15
    SETTINGS_SET = 0x16
    SETTINGS_LOAD = 0x17
    SETTINGS_SAVE = 0x18
    SETTINGS_RESET = 0x19
    CONFIG_GET = 0x1A
    CAL_ACTION = 0x20
    AHRS_CAL_GET = 0x21
    AHRS_CAL_SET = 0x22
    XCVR_ANALYSE = 0x30
    XCVR_TX_MSG = 0x31
    XCVR_RX_ERR = 0x32
    XCVR_RX_MSG = 0x33
    XCVR_RX_REQ = 0x34
    XCVR_RX_RESP = 0x35
    XCVR_RX_UNHANDLED = 0x37
    XCVR_USBL = 0x38
    XCVR_FIX = 0x39
    XCVR_STATUS = 0x3A
    XCVR_TX_MSGCTRL_SET = 0x3B
    XCVR_USBL_TIME = 0x3C
    XCVR_BASELINE = 0x3D
    PING_SEND = 0x40
    PING_REQ = 0x41
    PING_RESP = 0x42
    PING_ERROR = 0x43
    ECHO_SEND = 0x48
    ECHO_REQ = 0x49
    ECHO_RESP = 0x4A
    ECHO_ERROR = 0x4B
    NAV_QUERY_SEND = 0x50
    NAV_QUERY_REQ = 0x51
    NAV_QUERY_RESP = 0x52
    NAV_ERROR = 0x53
    NAV_QUERY_ERROR = 0x53  # alias: the brief's name for CID_NAV_ERROR
    NAV_REF_POS_SEND = 0x54  # fw 1.x only (DUNE; DG-p.132-134)
    NAV_REF_POS_UPDATE = 0x55
    NAV_BEACON_POS_SEND = 0x56
    NAV_BEACON_POS_UPDATE = 0x57
    NAV_QUEUE_SET = 0x58
    NAV_QUEUE_CLR = 0x59
    NAV_QUEUE_STATUS = 0x5A
    NAV_STATUS_SEND = 0x5B
    NAV_STATUS_RECEIVE = 0x5C
    NAV_QUEUE_GET = 0x5D
    DAT_SEND = 0x60
    DAT_RECEIVE = 0x61
    DAT_ERROR = 0x63
    DAT_QUEUE_SET = 0x64
    DAT_QUEUE_CLR = 0x65
    DAT_QUEUE_STATUS = 0x66
    DAT_QUEUE_GET = 0x67
    CFG_BEACON_GET = 0x80
    CFG_BEACON_SET = 0x81
    CFG_BEACON_RESP = 0x82
