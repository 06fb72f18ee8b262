"""The message catalogue: every modelled type, ``Unknown``, and the CID tables.

``COMMANDS`` and ``RESPONSES`` map a CID to the class that decodes its payload,
for ``#`` (host -> beacon) and ``$`` (beacon -> host) frames respectively
(DG-p.25/26). A CID missing from a table decodes to :class:`Unknown`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Final

from drivers.seatrac import commands as c
from drivers.seatrac import responses as r
from drivers.seatrac._wire import Message
from drivers.seatrac.status import Status


@dataclass(frozen=True, slots=True)
class Unknown(Message):
    """A frame whose CID (in that direction) this codec does not model."""

    CID: ClassVar[int] = -1
    cid: int
    payload: bytes
    command: bool = False  # True for a ``#`` frame


COMMAND_TYPES: Final[tuple[type[Message], ...]] = (
    c.SysAliveCmd, c.SysInfoCmd, c.SysRebootCmd, c.StatusCmd, c.StatusCfgGetCmd,
    c.StatusCfgSetCmd, c.SettingsGetCmd, c.SettingsSetCmd, c.SettingsLoadCmd,
    c.SettingsSaveCmd, c.SettingsResetCmd, c.XcvrStatusCmd, c.PingSendCmd,
    c.NavQuerySendCmd, c.NavStatusSendCmd, c.DatSendCmd,
)
RESPONSE_TYPES: Final[tuple[type[Message], ...]] = (
    r.SysAlive, r.SysInfo, r.SysRebootResp, Status, r.StatusCfg, r.StatusCfgSetResp,
    r.SettingsGetResp, r.SettingsSetResp, r.SettingsLoadResp, r.SettingsSaveResp,
    r.SettingsResetResp, r.XcvrStatusResp, r.XcvrFix, r.PingSendResp, r.PingReq, r.PingResp,
    r.PingError, r.NavQuerySendResp, r.NavQueryReq, r.NavQueryResp, r.NavQueryError,
    r.NavStatusSendResp, r.NavStatusReceive, r.DatSendResp, r.DatReceive, r.DatError,
)
COMMANDS: Final[dict[int, type[Message]]] = {int(t.CID): t for t in COMMAND_TYPES}
RESPONSES: Final[dict[int, type[Message]]] = {int(t.CID): t for t in RESPONSE_TYPES}
#: sync byte -> CID table (0x23 '#', 0x24 '$').
TABLES: Final[dict[int, dict[int, type[Message]]]] = {0x23: COMMANDS, 0x24: RESPONSES}

assert len(COMMANDS) == len(COMMAND_TYPES)
assert len(RESPONSES) == len(RESPONSE_TYPES)
