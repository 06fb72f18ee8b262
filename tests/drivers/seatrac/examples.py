"""Hand-built example messages (every modelled type) and hypothesis strategies.

Physical values are built as ``raw / scale`` so that they survive the wire's
quantisation exactly, which lets round-trip tests compare with ``==``.
"""

from __future__ import annotations

import struct
from itertools import product

from hypothesis import strategies as st

import drivers.seatrac as s


def f32(x: float) -> float:
    """``x`` rounded to float32, as the wire stores it."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def fix(flags_extra: int = 0, rng: bool = True, usbl: int | None = 4, pos: bool = True,
        src: int = 2) -> s.AcoFix:
    """An ACOFIX_T with the chosen blocks; ``usbl`` = channel count or None."""
    blocks = (
        s.AcoRange(12345, 6789012 / 1e7, 512 / 10) if rng else None,
        s.AcoUsbl(tuple((-700 - i) / 10 for i in range(usbl)), 1234 / 10, -321 / 10, 12 / 100)
        if usbl is not None else None,
        s.AcoPosition(-123 / 10, 456 / 10, 789 / 10) if pos else None,
    )
    bits = (1 if rng else 0) | (2 if usbl is not None else 0) | (4 if pos else 0)
    return s.AcoFix(s.Bid.BEACON_ID_1, s.Bid(src), bits | flags_extra, s.AmsgType.MSG_RESPU,
                    -541 / 10, 12 / 10, -7 / 10, 25 / 10, 15003 / 10, -655 / 10, *blocks)


def all_fixes() -> list[s.AcoFix]:
    """Every block combination x USBL channel counts x extra flag bits."""
    out = []
    for rng, usbl, pos, extra in product((False, True), (None, 0, 1, 3, 4), (False, True),
                                         (0, 0x08, 0x10, 0x80, 0xF8)):
        out.append(fix(extra, rng, usbl, pos))
    return out


def groups() -> dict[str, object]:
    """One instance of each STATUS output group."""
    return {
        "environment": s.Environment(12473, 194 / 10, 8, -15 / 10, 3400 / 10),
        "attitude": s.Attitude(-541 / 10, -755 / 10, 818 / 10),
        "mag_cal": s.MagCal(3, 255, 1067, 94),
        "acc_cal": s.AccCal(-1, -2, -3, 4, 5, 6),
        "ahrs_raw": s.AhrsRaw(*range(-4, 5)),
        "ahrs_comp": s.AhrsComp(*(f32(v * 0.37) for v in range(9))),
    }


def all_statuses() -> list[s.Status]:
    """A STATUS for every one of the 64 group combinations (+ reserved bits once)."""
    g = groups()
    names = list(g)
    out = []
    for mask in range(64):
        kw = {n: g[n] for i, n in enumerate(names) if mask >> i & 1}
        out.append(s.Status(mask, 1067149 + mask, **kw))  # type: ignore[arg-type]
    out.append(s.Status(0xFF, 5, **g))  # type: ignore[arg-type]
    return out


def settings(fw1: bool = False) -> s.Settings:
    """A plausible SETTINGS_T (fw 2.x, or fw 1.x without the POSFLT bytes)."""
    cal = s.AhrsCal(-10, -20, -30, 10, 20, 30, 1, *(f32(v / 8) for v in range(8)), 1, 2, 3)
    tail = () if fw1 else (2, 3, 4)
    return s.Settings(
        0x01, 0x03, s.Baudrate.BAUD_115200, s.Baudrate.BAUD_9600, bytes.fromhex("0011223344AA"),
        0xC0A8010A, 0xFFFFFF00, 0xC0A80101, 0x08080808, 8100, 0x03, -12, 350 / 10, 15000 / 10,
        0x01, cal, 5 / 10, 3590 / 10, 0, 0x41, s.Bid.BEACON_ID_15, 1000, 10, 0, 0, 0, *tail,
    )


def sys_info(part: int = s.PartNumber.X150, board_rev: int | None = None) -> s.SysInfo:
    """A SYS_INFO reply for the given hardware part number."""
    hw = s.Hardware(s.PartNumber(part), 1, 3689, 0, 0)
    boot = s.Firmware(255, s.PartNumber.BOOT_FIRMWARE, 1, 0, 361, 0xBFC5FAB7)
    main = s.Firmware(255, s.PartNumber.MAIN_FIRMWARE, 2, 4, 1914, 0xA9630475)
    return s.SysInfo(52, s.AppSection.MAIN, hw, boot, main, board_rev)


def commands() -> list[s.Message]:
    """At least one of every host command."""
    b = s.Bid.BEACON_ID_2
    return [
        s.SysAliveCmd(), s.SysInfoCmd(), s.SysRebootCmd(), s.StatusCmd(0), s.StatusCmd(0x3F),
        s.StatusCfgGetCmd(), s.StatusCfgSetCmd(0x03, s.StatusMode.HZ2_5),
        s.SettingsGetCmd(), s.SettingsSetCmd(settings()), s.SettingsSetCmd(settings(fw1=True)),
        s.SettingsLoadCmd(), s.SettingsSaveCmd(), s.SettingsResetCmd(), s.XcvrStatusCmd(),
        s.PingSendCmd(b, s.AmsgType.MSG_REQX), s.PingSendCmd(b),
        s.NavQuerySendCmd(b, s.NavQueryFlags.QRY_DEPTH | s.NavQueryFlags.QRY_DATA, b"hi"),
        s.NavQuerySendCmd(b, 0x0F, None),
        s.NavStatusSendCmd(s.Bid.BEACON_ID_1, b"TEST"),
        s.DatSendCmd(s.Bid.BEACON_ALL, s.AmsgType.MSG_OWAY, bytes(range(31))),
        s.DatSendCmd(b, s.AmsgType.MSG_REQU, b""),
        s.Unknown(0x20, b"\x05", command=True),
    ]


def responses() -> list[s.Message]:
    """At least one of every beacon-to-host message."""
    b, f = s.Bid.BEACON_ID_2, fix()
    att = s.Attitude(10 / 10, -20 / 10, 30 / 10)
    return [
        s.SysAlive(52), sys_info(), sys_info(s.PartNumber.X110, 16), *all_statuses()[:3],
        s.StatusCfg(0x03, s.StatusMode.HZ1), s.SettingsGetResp(settings()),
        s.SettingsGetResp(settings(fw1=True)),
        *(cls(s.Cst.OK) for cls in (s.SysRebootResp, s.StatusCfgSetResp, s.SettingsSetResp,
                                     s.SettingsLoadResp, s.SettingsSaveResp, s.SettingsResetResp)),
        s.XcvrStatusResp(s.Cst.XCVR_STATE_IDLE), s.XcvrFix(f),
        *(cls(s.Cst.XCVR_BUSY, b) for cls in (s.PingSendResp, s.NavQuerySendResp,
                                               s.NavStatusSendResp, s.DatSendResp)),
        s.PingSendResp(s.Cst.OK, b), s.PingReq(fix(rng=False, usbl=None, pos=False)),
        s.PingResp(f), s.PingError(s.Cst.XCVR_RESP_TIMEOUT, b),
        s.NavQueryReq(f, 0x81, b"q", 1), s.NavQueryReq(f, 0x00, b"", None),
        s.NavQueryResp(f, 0x8F, 123 / 10, 12000, 215 / 10, att, b"data", 1),
        s.NavQueryResp(f, 0x00), s.NavQueryResp(f, 0x01, remote_depth_m=-5 / 10),
        s.NavQueryError(s.Cst.XCVR_RESP_WRONG, b),
        s.NavStatusReceive(f, s.Bid.BEACON_ID_1, b"TEST", 0),
        s.DatReceive(f, 1, b"hello", 1), s.DatReceive(f, 0, b"", None),
        s.DatError(s.Cst.XCVR_RESP_TIMEOUT, b), s.Unknown(0x38, bytes(range(40))),
    ]


# --- hypothesis strategies --------------------------------------------------------------

def _deci(lo: int, hi: int, scale: int = 10) -> st.SearchStrategy[float]:
    return st.integers(lo, hi).map(lambda v: v / scale)


I16 = (-32768, 32767)
U16 = (0, 65535)

acofixes = st.builds(
    s.AcoFix,
    st.integers(0, 15).map(s.Bid), st.integers(0, 15).map(s.Bid),
    st.integers(0, 255).map(lambda v: v & ~0x07), st.sampled_from(list(s.AmsgType)),
    _deci(*I16), _deci(*I16), _deci(*I16), _deci(*U16), _deci(*U16), _deci(*I16),
    st.none() | st.builds(s.AcoRange, st.integers(0, 2**32 - 1),
                          st.integers(-(2**31), 2**31 - 1).map(lambda v: v / 1e7), _deci(*U16)),
    st.none() | st.builds(s.AcoUsbl, st.lists(_deci(*I16), max_size=4).map(tuple),
                          _deci(*I16), _deci(*I16), _deci(*I16, scale=100)),
    st.none() | st.builds(s.AcoPosition, _deci(*I16), _deci(*I16), _deci(*I16)),
)
