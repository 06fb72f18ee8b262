"""Xbus frame building and checksum (notes §1; LLCP p.13-14, Table 3).

Standard: ``FA BID MID LEN DATA CS``; extended (DATA 255..2048 bytes):
``FA BID MID FF LENhi LENlo DATA CS``. The checksum makes the sum of every byte
after the preamble, itself included, 0 mod 256 (LLCP p.14).
"""

from __future__ import annotations

from drivers.xsens import mids


def checksum(body: bytes | bytearray) -> int:
    """CS for ``body`` = BID..last DATA byte: ``(-sum(body)) & 0xFF`` (LLCP p.14)."""
    return -sum(body) & 0xFF


def frame_ok(frame: bytes | bytearray) -> bool:
    """True if ``frame`` (preamble included) checks: sum after preamble == 0 mod 256."""
    return len(frame) >= 5 and frame[0] == mids.PREAMBLE and sum(frame[1:]) & 0xFF == 0


def build_frame(mid: int, data: bytes = b"", bid: int = mids.BID_MASTER) -> bytes:
    """A complete frame; extended length when DATA > 254 bytes (LLCP p.13).

    Raises:
        ValueError: DATA longer than 2048 bytes, or BID/MID out of range.
    """
    n = len(data)
    if n > mids.MAX_EXT_LEN:
        raise ValueError(f"Xbus DATA is at most {mids.MAX_EXT_LEN} bytes, got {n}")
    if not (0 <= bid <= 0xFF and 0 <= mid <= 0xFF):
        raise ValueError("BID and MID are single bytes")
    if n <= mids.MAX_STD_LEN:
        body = bytes((bid, mid, n)) + data
    else:
        body = bytes((bid, mid, mids.EXT_LEN, n >> 8, n & 0xFF)) + data
    return b"\xfa" + body + bytes((checksum(body),))
