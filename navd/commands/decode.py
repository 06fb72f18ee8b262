"""Decode bytes captured from a device's wire into one JSON object per line.

Values are in the protocol's physical units as the device sent them (no change
of frame). Corrupt and partial frames are skipped and counted; a one-line summary
goes to stderr. Reads a file, or standard input when FILE is ``-`` or absent.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from typing import Any, BinaryIO

from drivers._core import FrameError, to_jsonable
from navd.errors import UsageError

#: protocol name -> module exporting ``Decoder``
DECODERS: dict[str, str] = {
    "xsens": "drivers.xsens",
    "dvl": "drivers.waterlinked",
    "seatrac": "drivers.seatrac",
}
CHUNK = 64 * 1024


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Register the decode arguments."""
    p.add_argument("protocol", choices=sorted(DECODERS), help="which device's wire protocol")
    p.add_argument("file", nargs="?", default="-", help="capture file, or - for stdin")
    p.add_argument("--errors", action="store_true",
                   help="also print a JSON line for each skipped/corrupt frame")
    p.add_argument("--serial", action="store_true",
                   help="dvl only: the capture is the serial protocol, not TCP JSON")


def take_extra(args: argparse.Namespace, extra: list[str]) -> bool:
    """Accept a FILE given after the options."""
    if len(extra) == 1 and args.file == "-" and not extra[0].startswith("-"):
        args.file = extra[0]
        return True
    return False


def make_decoder(protocol: str, serial: bool = False) -> Any:
    """A fresh decoder for ``protocol``."""
    mod = importlib.import_module(DECODERS[protocol])
    if protocol == "dvl" and serial:
        return mod.SerialDecoder()
    return mod.Decoder()


def _open(path: str) -> BinaryIO:
    if path == "-":
        return sys.stdin.buffer
    try:
        return open(path, "rb")
    except OSError as exc:
        raise UsageError(f"cannot read {path}: {exc.strerror or exc}") from exc


def _emit(decoder: Any, out: Any, show_errors: bool) -> None:
    while (ev := decoder.next_event()) is not None:
        if isinstance(ev, FrameError) and not show_errors:
            continue
        out.write(json.dumps(to_jsonable(ev), allow_nan=False) + "\n")


def run(args: argparse.Namespace) -> int:
    """Decode the whole input, print JSON lines, print the summary to stderr."""
    if args.serial and args.protocol != "dvl":
        raise UsageError("--serial applies only to the dvl protocol")
    decoder = make_decoder(args.protocol, args.serial)
    src = _open(args.file)
    out = sys.stdout
    try:
        while True:
            try:
                data = src.read(CHUNK)
            except OSError as exc:
                raise UsageError(f"read error on {args.file}: {exc}") from exc
            decoder.receive_data(data)
            _emit(decoder, out, args.errors)
            if not data:
                break
    finally:
        if src is not sys.stdin.buffer:
            src.close()
    out.flush()
    s = decoder.stats
    print(f"navd decode {args.protocol}: {s.messages} messages, {s.bytes_in} bytes in, "
          f"{s.bytes_skipped} bytes skipped, {s.checksum_errors} checksum errors, "
          f"{s.malformed} malformed, {s.truncated} truncated", file=sys.stderr)
    return 0
