"""What the beacon sends (``$`` frames): replies, status output and acoustic events.

A reply carries the CID of the command it answers (DG-p.25/26). Replies that
carry only a CST_E byte are ``...Resp(status)``; send acknowledgements and the
unsolicited ``*_ERROR`` messages are ``(status, beacon_id)``. Newer-firmware
tails (LOCAL_FLAG, BOARD_REV) are ``None`` when absent, and bytes beyond the
known layout are ignored — "parse leniently" (notes §7.7).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any, ClassVar, Self

from drivers.seatrac._wire import Conv, Message, Reader, Record, pack_packet
from drivers.seatrac.acofix import AcoFix
from drivers.seatrac.cids import Cid
from drivers.seatrac.enums import AppSection, Bid, Cst, NavQueryFlags, PartNumber, as_bid
from drivers.seatrac.enums import StatusMode as Mode
from drivers.seatrac.settings import Settings
from drivers.seatrac.status import Attitude


@dataclass(frozen=True, slots=True)
class SysAlive(Message):
    """CID_SYS_ALIVE reply: SECONDS u32 uptime (BYU SysAlive)."""

    CID: ClassVar[int] = Cid.SYS_ALIVE
    FMT: ClassVar[str] = "<I"
    CONV: ClassVar[tuple[Conv, ...]] = (1,)
    uptime_s: int


@dataclass(frozen=True, slots=True)
class StatusCfg(Message):
    """CID_STATUS_CFG_GET reply: STATUS_OUTPUT, STATUS_MODE (BYU)."""

    CID: ClassVar[int] = Cid.STATUS_CFG_GET
    FMT: ClassVar[str] = "<BB"
    CONV: ClassVar[tuple[Conv, ...]] = (1, Mode)
    output: int
    mode: Mode | int


@dataclass(frozen=True, slots=True)
class StatusReply(Message):
    """Base of the replies that carry only a CST_E status byte (BYU; TW V9/V10)."""

    FMT: ClassVar[str] = "<B"
    CONV: ClassVar[tuple[Conv, ...]] = (Cst,)
    status: Cst | int


@dataclass(frozen=True, slots=True)
class SysRebootResp(StatusReply):
    """CID_SYS_REBOOT status."""

    CID: ClassVar[int] = Cid.SYS_REBOOT


@dataclass(frozen=True, slots=True)
class StatusCfgSetResp(StatusReply):
    """CID_STATUS_CFG_SET status (TW V10 ``$12000CA0``)."""

    CID: ClassVar[int] = Cid.STATUS_CFG_SET


@dataclass(frozen=True, slots=True)
class SettingsSetResp(StatusReply):
    """CID_SETTINGS_SET status (TW V9 ``$16000E60``)."""

    CID: ClassVar[int] = Cid.SETTINGS_SET


@dataclass(frozen=True, slots=True)
class SettingsLoadResp(StatusReply):
    """CID_SETTINGS_LOAD status."""

    CID: ClassVar[int] = Cid.SETTINGS_LOAD


@dataclass(frozen=True, slots=True)
class SettingsSaveResp(StatusReply):
    """CID_SETTINGS_SAVE status."""

    CID: ClassVar[int] = Cid.SETTINGS_SAVE


@dataclass(frozen=True, slots=True)
class SettingsResetResp(StatusReply):
    """CID_SETTINGS_RESET status."""

    CID: ClassVar[int] = Cid.SETTINGS_RESET


@dataclass(frozen=True, slots=True)
class XcvrStatusResp(StatusReply):
    """CID_XCVR_STATUS reply: a CST_XCVR_STATE_* code."""

    CID: ClassVar[int] = Cid.XCVR_STATUS


@dataclass(frozen=True, slots=True)
class StatusBeacon(Message):
    """Base of ``STATUS u8, BEACON_ID u8`` messages (DG-p.106, 109, 116)."""

    FMT: ClassVar[str] = "<BB"
    CONV: ClassVar[tuple[Conv, ...]] = (Cst, Bid)
    status: Cst | int
    beacon_id: Bid | int


@dataclass(frozen=True, slots=True)
class PingSendResp(StatusBeacon):
    """CID_PING_SEND acknowledgement (DG-p.106; TW V13)."""

    CID: ClassVar[int] = Cid.PING_SEND


@dataclass(frozen=True, slots=True)
class PingError(StatusBeacon):
    """CID_PING_ERROR: RESP_TIMEOUT / RESP_WRONG / RESP_ERROR (DG-p.109; TW V14)."""

    CID: ClassVar[int] = Cid.PING_ERROR


@dataclass(frozen=True, slots=True)
class NavQuerySendResp(StatusBeacon):
    """CID_NAV_QUERY_SEND acknowledgement (DG-p.123)."""

    CID: ClassVar[int] = Cid.NAV_QUERY_SEND


@dataclass(frozen=True, slots=True)
class NavQueryError(StatusBeacon):
    """CID_NAV_ERROR (0x53): the NAV query failed."""

    CID: ClassVar[int] = Cid.NAV_ERROR


@dataclass(frozen=True, slots=True)
class NavStatusSendResp(StatusBeacon):
    """CID_NAV_STATUS_SEND acknowledgement (fw 2.x)."""

    CID: ClassVar[int] = Cid.NAV_STATUS_SEND


@dataclass(frozen=True, slots=True)
class DatSendResp(StatusBeacon):
    """CID_DAT_SEND acknowledgement (DG-p.116)."""

    CID: ClassVar[int] = Cid.DAT_SEND


@dataclass(frozen=True, slots=True)
class DatError(StatusBeacon):
    """CID_DAT_ERROR: the DAT exchange failed."""

    CID: ClassVar[int] = Cid.DAT_ERROR


@dataclass(frozen=True, slots=True)
class Hardware(Record):
    """HARDWARE_T (11 B): 795 = X150, 843 = X110, 977 = X010 (SDK; BYU)."""

    FMT: ClassVar[str] = "<HBIHH"
    CONV: ClassVar[tuple[Conv, ...]] = (PartNumber, 1, 1, 1, 1)
    part_number: PartNumber | int
    part_rev: int
    serial_number: int
    flags_sys: int
    flags_user: int


@dataclass(frozen=True, slots=True)
class Firmware(Record):
    """FIRMWARE_T (11 B); boot part 912, main part 913 (DG-p.19)."""

    FMT: ClassVar[str] = "<BHBBHI"
    CONV: ClassVar[tuple[Conv, ...]] = (1, PartNumber, 1, 1, 1, 1)
    valid: int
    part_number: PartNumber | int
    version_major: int
    version_minor: int
    version_build: int
    checksum: int


@dataclass(frozen=True, slots=True)
class SysInfo(Message):
    """CID_SYS_INFO reply (DG-p.19; BYU SysInfo.h); BOARD_REV on newer fw."""

    CID: ClassVar[int] = Cid.SYS_INFO
    _HEAD: ClassVar[struct.Struct] = struct.Struct("<IB")
    uptime_s: int
    section: AppSection | int
    hardware: Hardware
    boot_firmware: Firmware
    main_firmware: Firmware
    board_rev: int | None = None

    @property
    def is_x150(self) -> bool:
        """Only the X150 has the USBL array: gate angles on part 795 (notes §5; DUNE)."""
        return self.hardware.part_number == PartNumber.X150

    @classmethod
    def read(cls, r: Reader) -> Self:
        """UPTIME, SECTION, HARDWARE, BOOT, MAIN [, BOARD_REV]."""
        up, sec = r.take(cls._HEAD)
        hw, boot, main = Hardware.read(r), Firmware.read(r), Firmware.read(r)
        section = AppSection(sec) if sec <= 1 else sec
        return cls(up, section, hw, boot, main, r.optional_u8())

    def pack(self) -> bytes:
        """Wire payload."""
        out = self._HEAD.pack(self.uptime_s, int(self.section)) + self.hardware.pack()
        out += self.boot_firmware.pack() + self.main_firmware.pack()
        return out if self.board_rev is None else out + bytes((self.board_rev,))


@dataclass(frozen=True, slots=True)
class SettingsGetResp(Message):
    """CID_SETTINGS_GET reply: one SETTINGS_T (notes §2b)."""

    CID: ClassVar[int] = Cid.SETTINGS_GET
    settings: Settings

    @classmethod
    def read(cls, r: Reader) -> Self:
        """Payload is one SETTINGS_T."""
        return cls(Settings.read(r))

    def pack(self) -> bytes:
        """Wire payload."""
        return self.settings.pack()


@dataclass(frozen=True, slots=True)
class FixOnly(Message):
    """Base of the messages whose payload is just an ACOFIX_T."""

    fix: AcoFix

    @classmethod
    def read(cls, r: Reader) -> Self:
        """Payload is one ACOFIX_T."""
        return cls(AcoFix.read(r))

    def pack(self) -> bytes:
        """Wire payload."""
        return self.fix.pack()


@dataclass(frozen=True, slots=True)
class PingReq(FixOnly):
    """CID_PING_REQ at the pinged beacon (no range/position) (DG-p.108)."""

    CID: ClassVar[int] = Cid.PING_REQ


@dataclass(frozen=True, slots=True)
class PingResp(FixOnly):
    """CID_PING_RESP at the sender: range, USBL and position (DG-p.108)."""

    CID: ClassVar[int] = Cid.PING_RESP


@dataclass(frozen=True, slots=True)
class XcvrFix(FixOnly):
    """CID_XCVR_FIX: an ACOFIX_T per response when XCVR_FIX_MSGS is set."""

    CID: ClassVar[int] = Cid.XCVR_FIX


_I32, _U16, _I16 = struct.Struct("<i"), struct.Struct("<H"), struct.Struct("<h")
#: (flag, field, layout, divisor) of the optional NAV_QUERY_RESP scalars (DG-p.126).
NAV_QUERY_FIELDS: tuple[tuple[NavQueryFlags, str, struct.Struct, int], ...] = (
    (NavQueryFlags.QRY_DEPTH, "remote_depth_m", _I32, 10),
    (NavQueryFlags.QRY_SUPPLY, "remote_supply_mv", _U16, 1),
    (NavQueryFlags.QRY_TEMP, "remote_temp_c", _I16, 10),
)
_QRY_BITS = 0x8F


@dataclass(frozen=True, slots=True)
class NavQueryResp(Message):
    """CID_NAV_QUERY_RESP (DG-p.126; BYU NavQueryResp.h).

    After ACOFIX and QUERY_FLAGS come, each only if its flag is set: depth i32 dm,
    supply u16 mV, temperature i16 0.1 °C, attitude 3 x i16 0.1°, packet; then
    LOCAL_FLAG. On encode the QUERY_FLAGS bits follow the fields present.
    """

    CID: ClassVar[int] = Cid.NAV_QUERY_RESP
    fix: AcoFix
    query_flags: int
    remote_depth_m: float | None = None
    remote_supply_mv: int | None = None
    remote_temp_c: float | None = None
    remote_attitude: Attitude | None = None
    packet_data: bytes | None = None
    local_flag: int | None = None

    @classmethod
    def read(cls, r: Reader) -> Self:
        """Fields in DG-p.126 order, each gated by QUERY_FLAGS."""
        fix, q = AcoFix.read(r), r.u8()
        args: list[Any] = [fix, q]
        for bit, _, st, div in NAV_QUERY_FIELDS:
            v = r.take(st)[0] if q & bit else None
            args.append(v if v is None or div == 1 else v / div)
        args.append(Attitude.read(r) if q & NavQueryFlags.QRY_ATTITUDE else None)
        args.append(r.packet() if q & NavQueryFlags.QRY_DATA else None)
        args.append(r.optional_u8())
        return cls(*args)

    def pack(self) -> bytes:
        """Wire payload."""
        q = self.query_flags & ~_QRY_BITS & 0xFF
        tail = b""
        for bit, name, st, div in NAV_QUERY_FIELDS:
            v = getattr(self, name)
            if v is not None:
                q |= bit
                tail += st.pack(round(v * div))
        if self.remote_attitude is not None:
            q |= NavQueryFlags.QRY_ATTITUDE
            tail += self.remote_attitude.pack()
        if self.packet_data is not None:
            q |= NavQueryFlags.QRY_DATA
            tail += pack_packet(self.packet_data)
        out = self.fix.pack() + bytes((q,)) + tail
        return out if self.local_flag is None else out + bytes((self.local_flag,))


@dataclass(frozen=True, slots=True)
class NavQueryReq(Message):
    """CID_NAV_QUERY_REQ at the queried beacon: fix, flags, packet, LOCAL_FLAG (BYU)."""

    CID: ClassVar[int] = Cid.NAV_QUERY_REQ
    fix: AcoFix
    query_flags: int
    packet_data: bytes = b""
    local_flag: int | None = None

    @classmethod
    def read(cls, r: Reader) -> Self:
        """ACOFIX, QUERY_FLAGS, PACKET_LEN, PACKET_DATA [, LOCAL_FLAG]."""
        return cls(AcoFix.read(r), r.u8(), r.packet(), r.optional_u8())

    def pack(self) -> bytes:
        """Wire payload."""
        out = self.fix.pack() + bytes((self.query_flags,)) + pack_packet(self.packet_data)
        return out if self.local_flag is None else out + bytes((self.local_flag,))


@dataclass(frozen=True, slots=True)
class NavStatusReceive(Message):
    """CID_NAV_STATUS_RECEIVE (fw 2.x): fix, BEACON_ID, packet, LOCAL_FLAG (PYSTUB)."""

    CID: ClassVar[int] = Cid.NAV_STATUS_RECEIVE
    fix: AcoFix
    beacon_id: Bid | int
    packet_data: bytes = b""
    local_flag: int | None = None

    @classmethod
    def read(cls, r: Reader) -> Self:
        """ACOFIX, BEACON_ID, PACKET_LEN, PACKET_DATA [, LOCAL_FLAG]."""
        return cls(AcoFix.read(r), as_bid(r.u8()), r.packet(), r.optional_u8())

    def pack(self) -> bytes:
        """Wire payload."""
        out = self.fix.pack() + bytes((int(self.beacon_id),)) + pack_packet(self.packet_data)
        return out if self.local_flag is None else out + bytes((self.local_flag,))


@dataclass(frozen=True, slots=True)
class DatReceive(Message):
    """CID_DAT_RECEIVE: fix, ACK_FLAG, packet, LOCAL_FLAG (newer fw) (BYU DataReceive.h).

    LOCAL_FLAG = "DEST_ID == local id or BEACON_ALL"; absent on fw 1.x (DUNE).
    """

    CID: ClassVar[int] = Cid.DAT_RECEIVE
    fix: AcoFix
    ack_flag: int
    packet_data: bytes = b""
    local_flag: int | None = None

    @classmethod
    def read(cls, r: Reader) -> Self:
        """ACOFIX, ACK_FLAG, PACKET_LEN, PACKET_DATA [, LOCAL_FLAG]."""
        return cls(AcoFix.read(r), r.u8(), r.packet(), r.optional_u8())

    def pack(self) -> bytes:
        """Wire payload."""
        out = self.fix.pack() + bytes((self.ack_flag,)) + pack_packet(self.packet_data)
        return out if self.local_flag is None else out + bytes((self.local_flag,))
