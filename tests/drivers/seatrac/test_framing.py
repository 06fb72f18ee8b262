"""Framing table: boot banner, resync, CRC, hex case, truncation, oversize (notes §1)."""

from __future__ import annotations

import pytest

import drivers.seatrac as s
from drivers._core import FrameError
from tests.drivers.harness import assert_split_invariant, decode_all, messages

PING = s.encode(s.PingSendResp(s.Cst.OK, s.Bid.BEACON_ID_1))  # V13
ERR = s.encode(s.PingError(s.Cst.XCVR_RESP_TIMEOUT, s.Bid.BEACON_ID_2))  # V14
BANNER = b"SEATRAC X-SERIES BEACON\r\nFirmware V2.4\r\nReady...\r\n"
BAD_CRC = PING.replace(b"C014", b"C015")
LONG = b"$" + b"AB" * (s.MAX_LINE // 2 + 10) + b"\r\n"


def kinds(events: list[object]) -> list[str]:
    """Event names, with a FrameError shown as ``!kind``."""
    return [f"!{e.kind}" if isinstance(e, FrameError) else type(e).__name__ for e in events]


# (legend, stream, expected events) after gpsd's test_packet table.
CASES = [
    ("boot banner then frame", BANNER + PING, ["!garbage"] * 3 + ["PingSendResp"]),
    ("resync on $ mid-line", PING[:7] + ERR, ["!truncated", "PingError"]),
    ("garbage prefix on a line", b"xx" + PING, ["!garbage", "PingSendResp"]),
    ("bad CRC then good", BAD_CRC + ERR, ["!checksum", "PingError"]),
    ("lower-case hex accepted", PING.lower(), ["PingSendResp"]),
    ("LF without CR accepted", PING[:-2] + b"\n", ["PingSendResp"]),
    ("odd hex length", b"$4000001C014\r\n", ["!malformed"]),
    ("non-hex char", b"$4000G1C014\r\n", ["!malformed"]),
    ("embedded space", b"$40 0001C014\r\n", ["!malformed"]),
    ("non-ASCII byte", b"$40\xff0001C014\r\n", ["!malformed"]),
    ("too short for CRC", b"$4000\r\n", ["!malformed"]),
    ("truncated at EOF", PING + ERR[:6], ["PingSendResp", "!truncated"]),
    ("oversize line skipped", LONG + PING, ["!oversize", "PingSendResp"]),
    ("oversize line cut by $", LONG[:-2] + PING, ["!oversize", "PingSendResp"]),
    ("command line is garbage to a host", s.encode(s.SysInfoCmd()) + PING,
     ["!garbage", "PingSendResp"]),
    ("# mid-frame ends it", PING[:6] + b"#0281C1\r\n" + PING,
     ["!truncated", "!garbage", "PingSendResp"]),
    ("blank lines", b"\r\n\r\n" + PING, ["!garbage", "!garbage", "PingSendResp"]),
    ("payload short for flags", s.encode(s.Unknown(0x42, bytes([1, 2, 7]) + bytes(13))),
     ["!malformed"]),
    ("USBL_CHANNELS > 4", s.encode(s.Unknown(0x42, bytes([1, 2, 2]) + bytes(13) + b"\x05")),
     ["!malformed"]),
    ("text at EOF without LF", PING + b"Ready", ["PingSendResp", "!garbage"]),
]


@pytest.mark.parametrize(("legend", "data", "expected"), CASES, ids=[c[0] for c in CASES])
def test_framing_table(legend: str, data: bytes, expected: list[str]) -> None:
    """Each stream gives exactly the listed events, however it is chunked."""
    for size in (len(data), 1, 5):
        chunks = [data[i : i + size] for i in range(0, len(data), size)]
        assert kinds(decode_all(lambda: s.Decoder(), chunks)) == expected, (legend, size)
    assert_split_invariant(lambda: s.Decoder(), data)


def test_stats_account_for_every_byte() -> None:
    """messages + skipped bytes + frame bytes == bytes in; errors are counted by kind."""
    data = BANNER + BAD_CRC + PING + LONG + ERR[:5]
    dec = s.Decoder()
    dec.receive_data(data)
    dec.receive_data(b"")
    evs = []
    while (ev := dec.next_event()) is not None:
        evs.append(ev)
    st = dec.stats
    assert st.bytes_in == len(data)
    assert st.messages == 1
    assert st.bytes_skipped == len(data) - len(PING)
    assert (st.checksum_errors, st.oversize, st.truncated) == (1, 1, 1)


def test_need_data_returns_none() -> None:
    """A partial frame gives None until its LF arrives."""
    dec = s.Decoder()
    dec.receive_data(PING[:-1])
    assert dec.next_event() is None
    dec.receive_data(PING[-1:])
    assert dec.next_event() == s.PingSendResp(s.Cst.OK, s.Bid.BEACON_ID_1)
    assert dec.next_event() is None


def test_window_is_bounded_and_nothing_is_lost() -> None:
    """A 1 MB chunk fed at once decodes fully; the parse window stays bounded."""
    n = 1_000_000 // len(PING) + 1
    dec = s.Decoder(max_buffer=2 * s.MAX_LINE)
    dec.receive_data(b"junk" * 5000 + PING * n)
    got = 0
    while (ev := dec.next_event()) is not None:
        assert dec.buffered() <= 2 * s.MAX_LINE
        got += not isinstance(ev, FrameError)
    assert got == n


def test_endless_line_is_bounded() -> None:
    """A sync char followed by endless hex never grows the window past its bound."""
    dec = s.Decoder(max_buffer=2 * s.MAX_LINE)
    dec.receive_data(b"$")
    for _ in range(50):
        dec.receive_data(b"A" * 1000)
        while dec.next_event() is not None:
            pass
        assert dec.buffered() <= 2 * s.MAX_LINE
    dec.receive_data(b"\r\n" + PING)
    dec.receive_data(b"")
    evs = list(iter(dec.next_event, None))
    assert kinds(evs)[-1] == "PingSendResp"
    assert kinds(evs) == ["!oversize", "PingSendResp"]
    assert dec.stats.oversize == 1


def test_misuse_raises() -> None:
    """Data after EOF and an unknown role are caller errors, not wire errors."""
    dec = s.Decoder()
    dec.receive_data(b"")
    with pytest.raises(ValueError, match="after end of stream"):
        dec.receive_data(PING)
    with pytest.raises(ValueError, match="role"):
        s.Decoder("sniffer")  # type: ignore[arg-type]


def test_unknown_cid_kept() -> None:
    """A CID the codec does not model decodes to Unknown with its payload."""
    line = s.encode(s.Unknown(0x38, b"\x01\x02"))
    assert messages(decode_all(lambda: s.Decoder(), [line])) == [s.Unknown(0x38, b"\x01\x02")]
