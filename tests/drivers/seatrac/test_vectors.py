"""Golden tests: every test vector of the notes' §8, field by field."""

from __future__ import annotations

import pytest

import drivers.seatrac as s
from drivers._core.crc import crc16_arc
from drivers.seatrac.framing import frame_line
from tests.drivers.harness import assert_split_invariant, decode_all

NOTES_V2 = (b"$0234000000011B0301690E000000000000FF900301006901B7FAC5BFFF910301007A07750463"
            b"A973BA")
NOTES_V4 = b"$10078D48100000000000B930C2000800000000000000480DE3FD0DFD320303FF2B0400005EF273"


def one(line: bytes, role: s.Role) -> s.Message:
    """Decode exactly one message from ``line`` + CRLF (fed whole and split)."""
    msgs = assert_split_invariant(lambda: s.Decoder(role), line + b"\r\n")
    assert len(msgs) == 1
    return msgs[0]


def test_v1_sys_info_request() -> None:
    """V1 ``#0281C1`` (DG-p.19) is a SYS_INFO request; the encoder makes the same bytes."""
    assert one(b"#0281C1", "beacon") == s.SysInfoCmd()
    assert s.encode(s.SysInfoCmd()) == b"#0281C1\r\n"


def test_v2_sys_info_reply() -> None:
    """V2 (DG-p.19): an X150 running main firmware 1.0.1914."""
    m = one(NOTES_V2, "host")
    assert isinstance(m, s.SysInfo)
    assert m.uptime_s == 52
    assert m.section is s.AppSection.MAIN
    hw = m.hardware
    assert (hw.part_number, hw.part_rev, hw.serial_number) == (795, 1, 3689)
    assert hw.part_number is s.PartNumber.X150
    assert m.is_x150
    assert (hw.flags_sys, hw.flags_user) == (0, 0)
    boot, main = m.boot_firmware, m.main_firmware
    assert (boot.valid, boot.part_number, boot.version_major, boot.version_minor,
            boot.version_build, boot.checksum) == (0xFF, 912, 1, 0, 361, 0xBFC5FAB7)
    assert (main.valid, main.part_number, main.version_major, main.version_minor,
            main.version_build, main.checksum) == (0xFF, 913, 1, 0, 1914, 0xA9630475)
    assert m.board_rev is None  # 38-byte payload: no BOARD_REV on this firmware
    assert s.encode(m) == NOTES_V2 + b"\r\n"


def test_v2b_sys_info_derived_crc() -> None:
    """V2b (BYU checksum_test msg6): uptime 13186 s, CRC value 0xDE5D, sent ``5DDE``.

    The notes give "CRC 0x5DDE -> ``...63A9DE5D``": the bytes are swapped there.
    The CRC value is 0xDE5D, so low byte first the line ends ``...63A95DDE``; the
    notes' spelling fails the CRC (checked below) — reported to the lead.
    """
    body = NOTES_V2[:3] + b"8233" + NOTES_V2[7:-4]
    m = one(body + b"5DDE", "host")
    assert isinstance(m, s.SysInfo)
    assert m.uptime_s == 13186
    assert m.hardware.part_number is s.PartNumber.X150
    evs = decode_all(lambda: s.Decoder(), [body + b"DE5D\r\n"])
    assert [type(e).__name__ for e in evs] == ["FrameError"]
    assert evs[0].kind == "checksum"


def test_v3_status_request() -> None:
    """V3 ``#10000DC0`` (DG-p.20): STATUS_OUTPUT 0 = use the configured flags."""
    assert one(b"#10000DC0", "beacon") == s.StatusCmd(0)
    assert s.encode(s.StatusCmd(0)) == b"#10000DC0\r\n"


def test_v4_status() -> None:
    """V4 (DG-p.20): environment, attitude and mag-cal groups, in air."""
    m = one(NOTES_V4, "host")
    assert isinstance(m, s.Status)
    assert m.output == 0x07
    assert m.timestamp_ms == 1067149
    assert m.environment == s.Environment(12473, 19.4, 8, 0.0, 340.0)
    assert m.attitude == s.Attitude(-54.1, -75.5, 81.8)
    assert m.mag_cal == s.MagCal(buf_pct=3, valid=0xFF, age_s=1067, fit_pct=94)
    assert m.acc_cal is m.ahrs_raw is m.ahrs_comp is None
    assert s.encode(m) == NOTES_V4 + b"\r\n"


@pytest.mark.parametrize(
    ("line", "role", "expected"),
    [
        (b"#15C1CF", "beacon", s.SettingsGetCmd()),  # V6
        (b"$16000E60", "host", s.SettingsSetResp(s.Cst.OK)),  # V9
        (b"#1203022134", "beacon", s.StatusCfgSetCmd(0x03, s.StatusMode.HZ2_5)),  # V10
        (b"#120000A005", "beacon", s.StatusCfgSetCmd(0x00, s.StatusMode.MANUAL)),  # V10
        (b"$12000CA0", "host", s.StatusCfgSetResp(s.Cst.OK)),  # V10
        (b"#40020680B6", "beacon", s.PingSendCmd(s.Bid.BEACON_ID_2, s.AmsgType.MSG_REQX)),  # V11
        (b"#4001068046", "beacon", s.PingSendCmd(s.Bid.BEACON_ID_1, s.AmsgType.MSG_REQX)),  # V12
        (b"$400001C014", "host", s.PingSendResp(s.Cst.OK, s.Bid.BEACON_ID_1)),  # V13
        (b"$43340266D5", "host", s.PingError(s.Cst.XCVR_RESP_TIMEOUT, s.Bid.BEACON_ID_2)),  # V14
        (b"#5B010454455354263E", "beacon", s.NavStatusSendCmd(s.Bid.BEACON_ID_1, b"TEST")),  # V16
        # Commands the notes derived (not from a source), §8 last paragraph.
        (b"#01C1C0", "beacon", s.SysAliveCmd()),
        (b"#03956A1F7F", "beacon", s.SysRebootCmd(0x6A95)),
        (b"#11C00C", "beacon", s.StatusCfgGetCmd()),
        (b"#18000A", "beacon", s.SettingsSaveCmd()),
        (b"#4001040187", "beacon", s.PingSendCmd(s.Bid.BEACON_ID_1, s.AmsgType.MSG_REQU)),
        (b"#3A8013", "beacon", s.XcvrStatusCmd()),
    ],
)
def test_short_vectors(line: bytes, role: s.Role, expected: s.Message) -> None:
    """Each vector decodes to the typed message the notes give, and re-encodes to itself."""
    m = one(line, role)
    assert m == expected
    assert type(m) is type(expected)
    assert s.encode(expected) == line + b"\r\n"


def test_status_fields_are_enums() -> None:
    """CST_E, BID_E and AMSGTYPE_E values decode to their IntEnum members."""
    m = one(b"$43340266D5", "host")
    assert isinstance(m, s.PingError)
    assert m.status is s.Cst.XCVR_RESP_TIMEOUT
    assert m.beacon_id is s.Bid.BEACON_ID_2
    p = one(b"#40020680B6", "beacon")
    assert isinstance(p, s.PingSendCmd)
    assert p.msg_type is s.AmsgType.MSG_REQX


@pytest.mark.parametrize(
    ("hex_body", "crc", "wire"),
    [("02", 0xC181, "81C1"), ("15", 0xCFC1, "C1CF"), ("1000", 0xC00D, "0DC0"),
     ("4002", 0x01B0, "B001"), ("3102010400000000", 0x0911, "1109")],
)
def test_byu_crc_inputs(hex_body: str, crc: int, wire: str) -> None:
    """The BYU checksum_test inputs (notes §8).

    The notes list ``02->C181, 15->CFC1, 1000->C00D`` as CRC *values* but
    ``4002->B001, 3102...->1109`` in *wire order* (low byte first); both readings
    are pinned here so the inconsistency cannot hide a CRC bug.
    """
    assert crc16_arc(bytes.fromhex(hex_body)) == crc
    assert frame_line(b"#", bytes.fromhex(hex_body)) == f"#{hex_body}{wire}\r\n".encode()
