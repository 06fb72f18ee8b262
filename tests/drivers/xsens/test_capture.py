"""The shipped capture decodes to its reviewed golden (gpsd-style regression)."""

from __future__ import annotations

import json
import runpy
from pathlib import Path

from drivers._core import FrameError, to_jsonable
from drivers.xsens import Decoder
from tests.drivers.harness import assert_split_invariant

DATA = Path(__file__).resolve().parents[2] / "data" / "xsens"
CAP = DATA / "mti_g710_ahrs.cap"


def test_capture_matches_golden() -> None:
    dec = Decoder()
    dec.receive_data(CAP.read_bytes())
    dec.receive_data(b"")
    lines = [json.dumps(to_jsonable(ev), allow_nan=False) for ev in dec.events()
             if not isinstance(ev, FrameError)]
    golden = (DATA / "mti_g710_ahrs.cap.jsonl").read_text().splitlines()
    assert lines == golden
    s = dec.stats
    assert (s.messages, s.bytes_in, s.bytes_skipped, s.checksum_errors, s.truncated) == (
        50, 4098, 134, 2, 1)


def test_capture_is_reproducible_and_split_invariant() -> None:
    build = runpy.run_path(str(DATA / "make_mti_g710_ahrs.py"))["build"]
    assert build() == CAP.read_bytes()
    assert len(assert_split_invariant(Decoder, CAP.read_bytes())) == 50
