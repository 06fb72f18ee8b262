"""A bounded receive buffer (after h11's ReceiveBuffer).

Codecs append wire bytes and consume from the front. The buffer never grows past
``max_size``: when it would, the oldest bytes are dropped and reported so that the
codec can count them as skipped. Memory stays bounded whatever the peer sends.
"""

from __future__ import annotations


class ReceiveBuffer:
    """Append-at-end, consume-at-front byte buffer with a hard size limit."""

    __slots__ = ("_buf", "eof", "max_size")

    def __init__(self, max_size: int) -> None:
        if max_size <= 0:
            raise ValueError("max_size must be positive")
        self._buf = bytearray()
        self.max_size = max_size
        self.eof = False

    def feed(self, data: bytes) -> int:
        """Append ``data``; return how many old bytes were dropped to stay bounded.

        An empty ``data`` marks end of stream.
        """
        if not data:
            self.eof = True
            return 0
        self._buf += data
        overflow = len(self._buf) - self.max_size
        if overflow > 0:
            del self._buf[:overflow]
            return overflow
        return 0

    def __len__(self) -> int:
        return len(self._buf)

    def __bytes__(self) -> bytes:
        return bytes(self._buf)

    def view(self) -> bytearray:
        """The buffered bytes (do not keep a reference across ``consume``)."""
        return self._buf

    def consume(self, n: int) -> bytes:
        """Remove and return the first ``n`` bytes."""
        out = bytes(self._buf[:n])
        del self._buf[:n]
        return out

    def discard(self, n: int) -> None:
        """Remove the first ``n`` bytes (``consume`` without the copy)."""
        del self._buf[:n]

    def find(self, sub: bytes | int, start: int = 0) -> int:
        """Index of ``sub`` at or after ``start``, or -1."""
        return self._buf.find(sub, start)

    def clear(self) -> bytes:
        """Drop everything; return what was dropped."""
        out = bytes(self._buf)
        self._buf.clear()
        return out
