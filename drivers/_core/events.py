"""Events every codec shares: wire garbage is data, never an exception.

``FrameError`` is yielded by a decoder in stream order where it skipped bytes
(garbage, a bad checksum, an oversized or truncated frame, a frame that framed
correctly but whose payload made no sense). ``DecodeStats`` counts them.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Final

#: FrameError kinds. ``checksum``: the frame's checksum/CRC failed; ``garbage``:
#: bytes outside any frame; ``oversize``: a claimed length over the protocol's
#: maximum; ``truncated``: the stream ended inside a frame; ``malformed``: the
#: frame was intact but its payload could not be decoded; ``overflow``: bytes
#: dropped because the receive buffer hit its bound.
KINDS: Final = ("checksum", "garbage", "oversize", "truncated", "malformed", "overflow")


@dataclass(frozen=True, slots=True)
class FrameError:
    """Bytes the decoder skipped, and why."""

    kind: str
    skipped: int
    detail: str = ""


@dataclass(slots=True)
class DecodeStats:
    """Running totals for one decoder."""

    messages: int = 0
    bytes_in: int = 0
    bytes_skipped: int = 0
    checksum_errors: int = 0
    malformed: int = 0
    oversize: int = 0
    truncated: int = 0

    def record_error(self, err: FrameError) -> None:
        """Count ``err`` (called by decoders as they emit it)."""
        self.bytes_skipped += err.skipped
        if err.kind == "checksum":
            self.checksum_errors += 1
        elif err.kind == "malformed":
            self.malformed += 1
        elif err.kind == "oversize":
            self.oversize += 1
        elif err.kind == "truncated":
            self.truncated += 1

    def as_dict(self) -> dict[str, int]:
        """Plain dict view, for logs and JSON output."""
        return asdict(self)
