"""Decoding each capture in tests/data/waterlinked/ must equal its golden .jsonl."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from drivers._core import FrameError, to_jsonable
from drivers.waterlinked import Decoder, Deduplicator, SerialDecoder, VelocityReport
from tests.drivers.harness import assert_split_invariant, decode_all

DATA = Path(__file__).resolve().parents[2] / "data" / "waterlinked"
CAPS = sorted(DATA.glob("*.cap"))


def factory(cap: Path) -> type[Decoder] | type[SerialDecoder]:
    return SerialDecoder if cap.name.startswith("serial_") else Decoder


def test_captures_present() -> None:
    assert {c.name for c in CAPS} >= {"a125_tcp.cap", "serial_a50.cap"}
    for cap in CAPS:
        assert cap.with_suffix(".cap.txt").exists(), f"{cap.name} needs a provenance note"


@pytest.mark.parametrize("cap", CAPS, ids=lambda c: c.name)
def test_capture_matches_golden(cap: Path) -> None:
    events = decode_all(factory(cap), [cap.read_bytes()])
    got = [json.dumps(to_jsonable(e), allow_nan=False) for e in events
           if not isinstance(e, FrameError)]
    assert got == cap.with_suffix(".cap.jsonl").read_text().splitlines()
    assert_split_invariant(factory(cap), cap.read_bytes())


def test_tcp_capture_errors_and_duplicates() -> None:
    events = decode_all(Decoder, [(DATA / "a125_tcp.cap").read_bytes()])
    assert [e.kind for e in events if isinstance(e, FrameError)] == [
        "malformed", "garbage", "truncated"]
    dedupe = Deduplicator()
    flags = [dedupe.is_duplicate(e) for e in events if isinstance(e, VelocityReport)]
    assert flags.count(True) == 2  # the repeated report and the one behind the config line
    assert dedupe.duplicates == 2


def test_serial_capture_checksum_errors() -> None:
    events = decode_all(SerialDecoder, [(DATA / "serial_a50.cap").read_bytes()])
    assert [e.kind for e in events if isinstance(e, FrameError)] == ["checksum", "checksum"]
