"""Blueprint SeaTrac X010/X110/X150 serial "CID" protocol, sans-IO.

Facts and sources: ``/work/shared/protocols/seatrac.md`` (the notes). Public API:
:class:`Decoder`, :func:`encode`, the message classes, the enumerations, and the
navd compact fix payload (:mod:`drivers.seatrac.navfix`).
"""

from drivers.seatrac._wire import Message
from drivers.seatrac.acofix import MAX_USBL_CHANNELS, AcoFix, AcoPosition, AcoRange, AcoUsbl
from drivers.seatrac.cids import Cid
from drivers.seatrac.codec import Decoder, Role, encode
from drivers.seatrac.commands import (
    MAX_DAT_PACKET,
    DatSendCmd,
    NavQuerySendCmd,
    NavStatusSendCmd,
    PingSendCmd,
    SettingsGetCmd,
    SettingsLoadCmd,
    SettingsResetCmd,
    SettingsSaveCmd,
    SettingsSetCmd,
    StatusCfgGetCmd,
    StatusCfgSetCmd,
    StatusCmd,
    SysAliveCmd,
    SysInfoCmd,
    SysRebootCmd,
    XcvrStatusCmd,
)
from drivers.seatrac.enums import (
    AcoFixFlags,
    AmsgType,
    APayload,
    AppSection,
    Baudrate,
    Bid,
    CalAction,
    Cst,
    NavQueryFlags,
    PartNumber,
    StatusMode,
    StatusOutput,
    XcvrFlags,
)
from drivers.seatrac.framing import MAX_LINE, MAX_PAYLOAD
from drivers.seatrac.messages import COMMANDS, RESPONSES, Unknown
from drivers.seatrac.navfix import NAVFIX_LEN, NavFix, decode_navfix, encode_navfix
from drivers.seatrac.responses import (
    DatError,
    DatReceive,
    DatSendResp,
    Firmware,
    Hardware,
    NavQueryError,
    NavQueryReq,
    NavQueryResp,
    NavQuerySendResp,
    NavStatusReceive,
    NavStatusSendResp,
    PingError,
    PingReq,
    PingResp,
    PingSendResp,
    SettingsGetResp,
    SettingsLoadResp,
    SettingsResetResp,
    SettingsSaveResp,
    SettingsSetResp,
    StatusBeacon,
    StatusCfg,
    StatusCfgSetResp,
    StatusReply,
    SysAlive,
    SysInfo,
    SysRebootResp,
    XcvrFix,
    XcvrStatusResp,
)
from drivers.seatrac.settings import AhrsCal, Settings
from drivers.seatrac.status import (
    AccCal,
    AhrsComp,
    AhrsRaw,
    Attitude,
    Environment,
    MagCal,
    Status,
)

__all__ = [
    "COMMANDS", "MAX_DAT_PACKET", "MAX_LINE", "MAX_PAYLOAD", "MAX_USBL_CHANNELS", "NAVFIX_LEN",
    "RESPONSES", "APayload", "AccCal", "AcoFix", "AcoFixFlags", "AcoPosition", "AcoRange",
    "AcoUsbl", "AhrsCal", "AhrsComp", "AhrsRaw", "AmsgType", "AppSection", "Attitude",
    "Baudrate", "Bid", "CalAction", "Cid", "Cst", "DatError", "DatReceive", "DatSendCmd",
    "DatSendResp", "Decoder", "Environment", "Firmware", "Hardware", "MagCal", "Message",
    "NavFix", "NavQueryError", "NavQueryFlags", "NavQueryReq", "NavQueryResp",
    "NavQuerySendCmd", "NavQuerySendResp", "NavStatusReceive", "NavStatusSendCmd",
    "NavStatusSendResp", "PartNumber", "PingError", "PingReq", "PingResp", "PingSendCmd",
    "PingSendResp", "Role", "Settings", "SettingsGetCmd", "SettingsGetResp", "SettingsLoadCmd",
    "SettingsLoadResp", "SettingsResetCmd", "SettingsResetResp", "SettingsSaveCmd",
    "SettingsSaveResp", "SettingsSetCmd", "SettingsSetResp", "Status", "StatusBeacon",
    "StatusCfg", "StatusCfgGetCmd", "StatusCfgSetCmd", "StatusCfgSetResp", "StatusCmd",
    "StatusMode", "StatusOutput", "StatusReply", "SysAlive", "SysAliveCmd", "SysInfo",
    "SysInfoCmd", "SysRebootCmd", "SysRebootResp", "Unknown", "XcvrFix", "XcvrFlags",
    "XcvrStatusCmd", "XcvrStatusResp", "decode_navfix", "encode", "encode_navfix",
]
