"""Sans-IO Xbus decoder and encoder (after h11: buffer bytes in, events out).

Framing rules (notes §1, LLCP p.13-14): a candidate is a 0xFA whose BID is accepted;
LEN 0xFF announces a big-endian U2 length that must lie in 255..2048; the checksum
must make the sum of everything after the preamble 0 mod 256. On any failure the
decoder advances ONE byte past the candidate preamble (to the next 0xFA) and never
trusts a claimed length, so a false preamble inside a payload cannot eat a real
frame (notes §1 "Resync strategies"; SDK ``ProtocolHandler::findMessage``).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

from drivers._core import DecodeStats, FrameError, ReceiveBuffer
from drivers.xsens import mids
from drivers.xsens.framing import build_frame
from drivers.xsens.messages import DECODERS, Message, MTData2, Unknown
from drivers.xsens.mtdata2 import unpack_payload

#: Default bound of the receive buffer; feed at most this minus one frame per drain.
MAX_BUFFER = 256 * 1024
_COMPACT_AT = 32 * 1024
# Parsed MTData2 skip __init__ (h11's ``_parsed=True``) and build their packets lazily.
_parsed = MTData2.parsed


class Decoder:
    """Bytes -> :class:`Message` | :class:`FrameError` events, in stream order.

    Args:
        bids: bus ids accepted as frame starts (default 0xFF master and 0x01, the
            stand-alone MT's own id, LLCP p.13-14); ``None`` accepts any BID.
        max_buffer: hard bound of buffered bytes; overflow drops the oldest bytes and
            reports them as a FrameError of kind ``overflow``.
    """

    __slots__ = ("_bids", "_buf", "_overflow", "_pos", "stats")

    def __init__(self, bids: Iterable[int] | None = (mids.BID_MASTER, 0x01),
                 max_buffer: int = MAX_BUFFER) -> None:
        self._bids = frozenset(range(256) if bids is None else bids)
        self._buf = ReceiveBuffer(max_buffer)
        self._pos = 0  # bytes of the buffer already turned into events
        self._overflow = 0
        self.stats = DecodeStats()

    def receive_data(self, data: bytes) -> None:
        """Buffer ``data``; ``b""`` marks end of stream (a partial frame is then truncated)."""
        self.stats.bytes_in += len(data)
        self._compact()
        self._overflow += self._buf.feed(data)

    def events(self) -> Iterator[Message | FrameError]:
        """Every event available now."""
        while (ev := self.next_event()) is not None:
            yield ev

    def _compact(self) -> None:
        if self._pos:
            self._buf.discard(self._pos)
            self._pos = 0

    def _error(self, kind: str, skipped: int, detail: str = "") -> FrameError:
        err = FrameError(kind, skipped, detail)
        self.stats.record_error(err)
        return err

    def _skip(self, buf: bytearray, pos: int, kind: str, detail: str) -> FrameError:
        """Resync: drop the candidate preamble and everything up to the next 0xFA."""
        nxt = buf.find(mids.PREAMBLE, pos + 1)
        end = len(buf) if nxt < 0 else nxt
        self._pos = end
        return self._error(kind, end - pos, detail)

    def next_event(self) -> Message | FrameError | None:
        """The next event, or None when more data is needed (or the stream is done)."""
        if self._overflow:
            n, self._overflow = self._overflow, 0
            return self._error("overflow", n, "receive buffer bound reached")
        buf = self._buf.view()
        pos, n = self._pos, len(buf)
        if pos >= n:
            self._compact()
            return None
        if pos > _COMPACT_AT:
            self._compact()
            buf, pos = self._buf.view(), 0
            n = len(buf)
        if buf[pos] != mids.PREAMBLE:
            nxt = buf.find(mids.PREAMBLE, pos)
            end = n if nxt < 0 else nxt
            self._pos = end
            return self._error("garbage", end - pos, "bytes outside any frame")
        avail = n - pos
        if avail >= 2 and buf[pos + 1] not in self._bids:
            return self._skip(buf, pos, "garbage", "false preamble (BID)")
        if avail < 4:
            return self._incomplete(buf, pos)
        length = buf[pos + 3]
        head = 4
        if length == mids.EXT_LEN:  # extended length, big-endian U2 (LLCP p.13)
            if avail < 6:
                return self._incomplete(buf, pos)
            length = (buf[pos + 4] << 8) | buf[pos + 5]
            head = 6
            if length > mids.MAX_EXT_LEN:  # >2048 is a false preamble (notes §1)
                return self._skip(buf, pos, "oversize", f"extended length {length}")
            if length <= mids.MAX_STD_LEN:  # extended form only for 255..2048 (LLCP p.13)
                return self._skip(buf, pos, "garbage", f"extended length {length}")
        end = pos + head + length + 1
        if end > n:
            return self._incomplete(buf, pos)
        if sum(buf[pos + 1 : end]) & 0xFF:  # sum after preamble incl. CS == 0 (LLCP p.14)
            return self._skip(buf, pos, "checksum", "checksum mismatch")
        self._pos = end
        bid, mid = buf[pos + 1], buf[pos + 2]
        if mid == mids.MTDATA2:
            got = unpack_payload(buf, pos + head, length)
            if got is None:
                return self._error("malformed", end - pos, "MTData2 packet overruns payload")
            self.stats.messages += 1
            return _parsed(bid, got[0], got[1])
        data = bytes(buf[pos + head : end - 1])
        dec = DECODERS.get(mid)
        msg = Unknown(mid, bid, data) if dec is None else dec(bid, data)
        if msg is None:
            return self._error("malformed", end - pos, f"bad payload for MID 0x{mid:02X}")
        self.stats.messages += 1
        return msg

    def _incomplete(self, buf: bytearray, pos: int) -> FrameError | None:
        if not self._buf.eof:
            return None
        return self._skip(buf, pos, "truncated", "stream ended inside a frame")


def encode(msg: Message) -> bytes:
    """The complete frame for ``msg``, checksum included (BID from ``msg.bid``, default 0xFF).

    Raises:
        ValueError: the message cannot be represented (DATA > 2048 bytes, a value out of
            its fixed-point range, a packet whose class does not match its XDI).
    """
    mid = msg.mid if isinstance(msg, Unknown) else msg.MID
    return build_frame(mid, msg.payload(), msg.bid)
