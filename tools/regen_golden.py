"""Regenerate the golden ``.jsonl`` next to each capture in ``tests/data/<protocol>/``.

Usage: ``python tools/regen_golden.py [PROTOCOL ...]``. Review the diff before
committing: a changed golden is a behaviour change.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from drivers._core import FrameError, to_jsonable
from navd.commands.decode import DECODERS, make_decoder

ROOT = Path(__file__).resolve().parent.parent / "tests" / "data"
DIRS = {"xsens": "xsens", "dvl": "waterlinked", "seatrac": "seatrac"}


def golden_lines(protocol: str, data: bytes, serial: bool = False) -> list[str]:
    """The JSON lines ``navd decode`` prints for ``data``."""
    dec = make_decoder(protocol, serial)
    dec.receive_data(data)
    dec.receive_data(b"")
    lines = []
    while (ev := dec.next_event()) is not None:
        if not isinstance(ev, FrameError):
            lines.append(json.dumps(to_jsonable(ev), allow_nan=False))
    return lines


def main(argv: list[str]) -> int:
    """Rewrite goldens for the named protocols (all by default)."""
    for protocol in argv or sorted(DECODERS):
        for cap in sorted((ROOT / DIRS[protocol]).glob("*.cap")):
            serial = cap.name.startswith("serial_")
            lines = golden_lines(protocol, cap.read_bytes(), serial)
            cap.with_suffix(".cap.jsonl").write_text("".join(x + "\n" for x in lines))
            print(f"{cap}: {len(lines)} messages")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
