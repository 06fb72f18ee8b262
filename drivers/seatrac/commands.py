"""Host commands (``#`` frames), one frozen slotted dataclass per CID.

Layouts per notes §2 (BYU ``messages/*.h``; DG pages cited per class). Names end
in ``Cmd``; the beacon's reply to each travels under the same CID (DG-p.25/26)
and lives in :mod:`drivers.seatrac.responses`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Self

from drivers.seatrac._wire import Conv, Message, Reader, pack_packet
from drivers.seatrac.cids import Cid
from drivers.seatrac.enums import AmsgType, Bid, as_bid, as_msg_type
from drivers.seatrac.enums import StatusMode as Mode
from drivers.seatrac.settings import Settings

#: DG-p.116: PACKET_LEN 0-31 for DAT_SEND (and the NAV packets, notes §2).
MAX_DAT_PACKET = 31
_CMD = b"#"


# --- commands with fixed layouts (host -> beacon) -------------------------------------


@dataclass(frozen=True, slots=True)
class SysAliveCmd(Message):
    """CID_SYS_ALIVE request, no payload."""

    CID: ClassVar[int] = Cid.SYS_ALIVE
    SYNC: ClassVar[bytes] = _CMD


@dataclass(frozen=True, slots=True)
class SysInfoCmd(Message):
    """CID_SYS_INFO request, no payload (DG-p.19, V1 ``#0281C1``)."""

    CID: ClassVar[int] = Cid.SYS_INFO
    SYNC: ClassVar[bytes] = _CMD


@dataclass(frozen=True, slots=True)
class SysRebootCmd(Message):
    """CID_SYS_REBOOT with its safety word CHECK = 0x6A95 (BYU SysReboot.h)."""

    CID: ClassVar[int] = Cid.SYS_REBOOT
    SYNC: ClassVar[bytes] = _CMD
    FMT: ClassVar[str] = "<H"
    CONV: ClassVar[tuple[Conv, ...]] = (1,)
    check: int = 0x6A95


@dataclass(frozen=True, slots=True)
class StatusCmd(Message):
    """CID_STATUS request; ``output`` 0 = use the configured flags (DG-p.20)."""

    CID: ClassVar[int] = Cid.STATUS
    SYNC: ClassVar[bytes] = _CMD
    FMT: ClassVar[str] = "<B"
    CONV: ClassVar[tuple[Conv, ...]] = (1,)
    output: int = 0


@dataclass(frozen=True, slots=True)
class StatusCfgGetCmd(Message):
    """CID_STATUS_CFG_GET request, no payload."""

    CID: ClassVar[int] = Cid.STATUS_CFG_GET
    SYNC: ClassVar[bytes] = _CMD


@dataclass(frozen=True, slots=True)
class StatusCfgSetCmd(Message):
    """CID_STATUS_CFG_SET: STATUS_OUTPUT bits and STATUS_MODE (BYU; TW V10)."""

    CID: ClassVar[int] = Cid.STATUS_CFG_SET
    SYNC: ClassVar[bytes] = _CMD
    FMT: ClassVar[str] = "<BB"
    CONV: ClassVar[tuple[Conv, ...]] = (1, Mode)
    output: int
    mode: Mode | int


@dataclass(frozen=True, slots=True)
class SettingsGetCmd(Message):
    """CID_SETTINGS_GET request, no payload (TW V6)."""

    CID: ClassVar[int] = Cid.SETTINGS_GET
    SYNC: ClassVar[bytes] = _CMD


@dataclass(frozen=True, slots=True)
class SettingsSetCmd(Message):
    """CID_SETTINGS_SET: a whole SETTINGS_T; not persistent until SAVE (notes §2)."""

    CID: ClassVar[int] = Cid.SETTINGS_SET
    SYNC: ClassVar[bytes] = _CMD
    settings: Settings

    @classmethod
    def read(cls, r: Reader) -> Self:
        """Payload is one SETTINGS_T."""
        return cls(Settings.read(r))

    def pack(self) -> bytes:
        """Wire payload."""
        return self.settings.pack()


@dataclass(frozen=True, slots=True)
class SettingsLoadCmd(Message):
    """CID_SETTINGS_LOAD: reload the saved settings."""

    CID: ClassVar[int] = Cid.SETTINGS_LOAD
    SYNC: ClassVar[bytes] = _CMD


@dataclass(frozen=True, slots=True)
class SettingsSaveCmd(Message):
    """CID_SETTINGS_SAVE: make the current settings persistent."""

    CID: ClassVar[int] = Cid.SETTINGS_SAVE
    SYNC: ClassVar[bytes] = _CMD


@dataclass(frozen=True, slots=True)
class SettingsResetCmd(Message):
    """CID_SETTINGS_RESET: factory defaults."""

    CID: ClassVar[int] = Cid.SETTINGS_RESET
    SYNC: ClassVar[bytes] = _CMD


@dataclass(frozen=True, slots=True)
class XcvrStatusCmd(Message):
    """CID_XCVR_STATUS request, no payload."""

    CID: ClassVar[int] = Cid.XCVR_STATUS
    SYNC: ClassVar[bytes] = _CMD


@dataclass(frozen=True, slots=True)
class PingSendCmd(Message):
    """CID_PING_SEND: DEST_ID 1-15, MSG_TYPE REQ/REQU/REQX only (DG-p.106)."""

    CID: ClassVar[int] = Cid.PING_SEND
    SYNC: ClassVar[bytes] = _CMD
    FMT: ClassVar[str] = "<BB"
    CONV: ClassVar[tuple[Conv, ...]] = (Bid, AmsgType)
    dest_id: Bid | int
    msg_type: AmsgType | int = AmsgType.MSG_REQU


# --- commands with variable layouts ---------------------------------------------------


@dataclass(frozen=True, slots=True)
class NavQuerySendCmd(Message):
    """CID_NAV_QUERY_SEND (DG-p.123; BYU NavQuerySend.h).

    ``packet_data`` None = fw 1.x layout without PACKET_LEN (DUNE).
    """

    CID: ClassVar[int] = Cid.NAV_QUERY_SEND
    SYNC: ClassVar[bytes] = _CMD
    dest_id: Bid | int
    query_flags: int
    packet_data: bytes | None = b""

    @classmethod
    def read(cls, r: Reader) -> Self:
        """DEST_ID, QUERY_FLAGS [, PACKET_LEN, PACKET_DATA]."""
        dest, flags = r.u8(), r.u8()
        data = r.packet() if r.remaining() else None
        return cls(as_bid(dest), flags, data)

    def pack(self) -> bytes:
        """Wire payload."""
        head = bytes((int(self.dest_id), self.query_flags))
        if self.packet_data is None:
            return head
        return head + pack_packet(self.packet_data, MAX_DAT_PACKET)


@dataclass(frozen=True, slots=True)
class NavStatusSendCmd(Message):
    """CID_NAV_STATUS_SEND (fw 2.x): BEACON_ID, PACKET_LEN, PACKET_DATA (PAN V16)."""

    CID: ClassVar[int] = Cid.NAV_STATUS_SEND
    SYNC: ClassVar[bytes] = _CMD
    beacon_id: Bid | int
    packet_data: bytes = b""

    @classmethod
    def read(cls, r: Reader) -> Self:
        """BEACON_ID, PACKET_LEN, PACKET_DATA."""
        return cls(as_bid(r.u8()), r.packet())

    def pack(self) -> bytes:
        """Wire payload."""
        return bytes((int(self.beacon_id),)) + pack_packet(self.packet_data, MAX_DAT_PACKET)


@dataclass(frozen=True, slots=True)
class DatSendCmd(Message):
    """CID_DAT_SEND: DEST_ID (0 only with OWAY/OWAYU), MSG_TYPE, 0-31 bytes (DG-p.116)."""

    CID: ClassVar[int] = Cid.DAT_SEND
    SYNC: ClassVar[bytes] = _CMD
    dest_id: Bid | int
    msg_type: AmsgType | int
    packet_data: bytes = b""

    @classmethod
    def read(cls, r: Reader) -> Self:
        """DEST_ID, MSG_TYPE, PACKET_LEN, PACKET_DATA."""
        dest, mt = r.u8(), r.u8()
        return cls(as_bid(dest), as_msg_type(mt), r.packet())

    def pack(self) -> bytes:
        """Wire payload; more than 31 data bytes is a ``ValueError`` (DG-p.116)."""
        head = bytes((int(self.dest_id), int(self.msg_type)))
        return head + pack_packet(self.packet_data, MAX_DAT_PACKET)


