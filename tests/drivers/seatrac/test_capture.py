"""Decoding the regression capture gives exactly its reviewed golden (gpsd-style)."""

from __future__ import annotations

import json
from pathlib import Path

import drivers.seatrac as s
from drivers.seatrac.navfix import decode_navfix
from tests.drivers.harness import assert_split_invariant, decode_all, messages
from tools.regen_golden import golden_lines

DATA = Path(__file__).resolve().parents[2] / "data" / "seatrac"
CAP = DATA / "x150_usbl.cap"


def test_capture_matches_golden() -> None:
    """``navd decode seatrac`` output equals x150_usbl.cap.jsonl line for line."""
    golden = CAP.with_suffix(".cap.jsonl").read_text().splitlines()
    assert golden_lines("seatrac", CAP.read_bytes()) == golden
    assert all(json.loads(line)["type"] for line in golden)


def test_capture_split_invariant_and_counts() -> None:
    """Chunking does not change the result; the damage is counted as documented."""
    data = CAP.read_bytes()
    msgs = assert_split_invariant(lambda: s.Decoder(), data)
    assert len(msgs) == 12
    dec = s.Decoder()
    evs = decode_all(lambda: dec, [data])
    assert len(messages(evs)) == 12
    assert (dec.stats.checksum_errors, dec.stats.truncated, dec.stats.malformed) == (1, 2, 0)


def test_capture_navfix_payload() -> None:
    """The DAT_RECEIVE in the capture carries a valid navfix."""
    dat = [m for m in assert_split_invariant(lambda: s.Decoder(), CAP.read_bytes())
           if isinstance(m, s.DatReceive)]
    assert len(dat) == 1
    nf = decode_navfix(dat[0].packet_data)
    assert nf is not None
    assert (nf.seq, nf.source_id, nf.vehicle_id, nf.lat_deg) == (7, 2, 15, 43.5923456)
