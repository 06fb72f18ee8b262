"""encode -> decode round trips: every message, both directions, every option."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import drivers.seatrac as s
from drivers.seatrac.messages import COMMAND_TYPES, RESPONSE_TYPES
from tests.drivers.harness import assert_split_invariant, decode_all, messages
from tests.drivers.seatrac import examples as ex


def roundtrip(msg: s.Message, role: s.Role) -> s.Message:
    """Encode ``msg``, decode it back with a ``role`` decoder, split-invariantly."""
    got = assert_split_invariant(lambda: s.Decoder(role), s.encode(msg))
    assert len(got) == 1, got
    return got[0]


@pytest.mark.parametrize("msg", ex.commands(), ids=lambda m: type(m).__name__)
def test_commands_round_trip(msg: s.Message) -> None:
    """Host commands survive encode -> beacon-side decode unchanged."""
    assert s.encode(msg).startswith(b"#")
    assert roundtrip(msg, "beacon") == msg


@pytest.mark.parametrize("msg", ex.responses(), ids=lambda m: type(m).__name__)
def test_responses_round_trip(msg: s.Message) -> None:
    """Beacon messages survive encode -> host-side decode unchanged."""
    assert s.encode(msg).startswith(b"$")
    assert roundtrip(msg, "host") == msg


def test_examples_cover_every_type() -> None:
    """The example lists name every class in the CID tables."""
    assert set(COMMAND_TYPES) <= {type(m) for m in ex.commands()}
    assert set(RESPONSE_TYPES) <= {type(m) for m in ex.responses()}


def test_roles_filter_directions() -> None:
    """A host decoder skips ``#`` lines as garbage; a monitor decodes both."""
    data = s.encode(s.SysInfoCmd()) + s.encode(ex.sys_info())
    assert messages(decode_all(lambda: s.Decoder("host"), [data])) == [ex.sys_info()]
    assert messages(decode_all(lambda: s.Decoder("beacon"), [data])) == [s.SysInfoCmd()]
    both = messages(decode_all(lambda: s.Decoder("monitor"), [data]))
    assert both == [s.SysInfoCmd(), ex.sys_info()]


@pytest.mark.parametrize("fix", ex.all_fixes(), ids=lambda f: f"flags{f.flags:02X}")
def test_every_acofix_combination(fix: s.AcoFix) -> None:
    """All 8 block combinations x USBL channel counts x reserved bits (notes §3)."""
    for cls in (s.PingResp, s.XcvrFix):
        assert roundtrip(cls(fix), "host") == cls(fix)
    dat = s.DatReceive(fix, 1, b"abc", 1)
    assert roundtrip(dat, "host") == dat


def test_acofix_reserved_bits_ignored() -> None:
    """FLAGS 0x82 (bit 7 + USBL) parses the USBL block only (notes §3, §7.2)."""
    f = ex.fix(0x80, rng=False, usbl=4, pos=False)
    assert f.flags == 0x82
    got = roundtrip(s.PingResp(f), "host")
    assert isinstance(got, s.PingResp)
    assert got.fix.range is None
    assert got.fix.usbl == f.usbl
    assert got.fix.position is None


def test_acofix_flags_follow_blocks_on_encode() -> None:
    """Encoding recomputes FLAGS bits 0-2 from the blocks; other bits are kept."""
    f = dataclasses.replace(ex.fix(0x18), flags=0x18)
    got = roundtrip(s.PingResp(f), "host")
    assert isinstance(got, s.PingResp)
    assert got.fix.flags == 0x1F
    assert got.fix.position_enhanced
    assert got.fix.position_flt_error


@pytest.mark.parametrize("status", ex.all_statuses(), ids=lambda m: f"out{m.output:02X}")
def test_every_status_group_combination(status: s.Status) -> None:
    """All 64 STATUS output group combinations, plus reserved bits 7:6."""
    assert roundtrip(status, "host") == status


def test_settings_sizes() -> None:
    """SETTINGS_T is 110 bytes on fw 2.x and 107 on fw 1.x (notes §2b)."""
    assert len(ex.settings().pack()) == s.Settings.SIZE
    assert len(ex.settings(fw1=True).pack()) == s.Settings.SIZE_FW1


def test_dat_send_packet_limit() -> None:
    """More than 31 data bytes is a misuse error, raised by encode (DG-p.116)."""
    with pytest.raises(ValueError, match="exceeds 31"):
        s.encode(s.DatSendCmd(s.Bid.BEACON_ID_1, s.AmsgType.MSG_OWAY, bytes(32)))


@st.composite
def consistent_fixes(draw: st.DrawFn) -> s.AcoFix:
    """ACOFIX values whose FLAGS bits 0-2 match the blocks present."""
    f = draw(ex.acofixes)
    bits = (f.range is not None) | (f.usbl is not None) << 1 | (f.position is not None) << 2
    return dataclasses.replace(f, flags=f.flags | bits)


@settings(max_examples=200, deadline=None)
@given(consistent_fixes(), st.binary(max_size=31), st.none() | st.integers(0, 255))
def test_random_fixes_round_trip(fix: s.AcoFix, data: bytes, local: int | None) -> None:
    """Random ACOFIX values round-trip inside a DAT_RECEIVE."""
    msg = s.DatReceive(fix, 0, data, local)
    dec = s.Decoder()
    dec.receive_data(s.encode(msg))
    assert dec.next_event() == msg
