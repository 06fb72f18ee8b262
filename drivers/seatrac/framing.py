"""SeaTrac line framing: ``#``/``$`` + hex(CID, payload, CRC) + CR LF.

Wire rules (notes §1):

* A command starts with ``#`` and a response/status with ``$`` (DG-p.25/26);
  both are "guaranteed never to appear except at the start of a message", so a
  sync char in the middle of a line ends the damaged frame and may start the next
  one (DG-p.26).
* Each byte is two hex chars, high nibble first; upper case is specified, lower
  case is accepted because LABUST sends it (DG-p.26; LABUST).
* The CRC-16/ARC of the binary CID+payload is appended low byte first (DG-p.27).
* Lines that do not start with an accepted sync (the boot banner, DG-p.18/19)
  are skipped as ``garbage``.

:class:`LineFramer` only splits the stream; it knows nothing about CIDs. Each
call returns one ``(sync, body, nbytes)`` frame (body = CID + payload, CRC
checked and removed), one :class:`FrameError`, or ``None`` (need more data).
Skips are reported per line, so the events do not depend on how the stream was
chunked.
"""

from __future__ import annotations

import re
from collections import deque
from typing import Final

from drivers._core import FrameError, ReceiveBuffer
from drivers._core.crc import crc16_arc

COMMAND: Final = b"#"
RESPONSE: Final = b"$"
#: SDK ``ST_MSG_LEN``: 2048 bytes of binary payload (notes §1).
MAX_PAYLOAD: Final = 2048
#: sync + hex(CID + payload + CRC) + CR LF.
MAX_LINE: Final = 1 + 2 * (1 + MAX_PAYLOAD + 2) + 2
#: Parse window: many lines per refill, still a small fixed bound (~64 KiB).
DEFAULT_MAX_BUFFER: Final = 16 * MAX_LINE

_LF: Final = 0x0A
_CR: Final = 0x0D
#: Anything that ends the frame being read: LF or either sync char (DG-p.26).
_FRAME_END: Final = re.compile(rb"[\n#$]")

Frame = tuple[int, bytes, int]


def frame_line(sync: bytes, body: bytes) -> bytes:
    """``sync`` + upper-case hex of ``body`` and its CRC (LE) + CR LF (DG-p.25-27)."""
    crc = crc16_arc(body)
    return sync + (body + bytes((crc & 0xFF, crc >> 8))).hex().upper().encode() + b"\r\n"


class LineFramer:
    """Bounded, resynchronising splitter for SeaTrac lines.

    ``feed`` queues the caller's chunks; ``next_frame`` moves them into a parse
    window of at most ``max_buffer`` bytes as it goes. The window is the bound on
    what the wire can make us hold (a line over ``MAX_LINE`` is skipped as
    ``oversize``); the queue holds only what the caller handed over and has not
    drained yet, so feeding a whole capture at once loses nothing.
    """

    __slots__ = ("_buf", "_eof", "_line_end", "_max", "_pending", "_skip_kind", "_skip_re",
                 "_skipped", "_syncs")

    def __init__(self, syncs: bytes, max_buffer: int = DEFAULT_MAX_BUFFER) -> None:
        if not syncs or not set(syncs) <= {0x23, 0x24}:
            raise ValueError("syncs must be made of b'#' and/or b'$'")
        if max_buffer < MAX_LINE + 1:
            raise ValueError(f"max_buffer must exceed one maximal line ({MAX_LINE})")
        self._buf = ReceiveBuffer(max_buffer)
        self._max = max_buffer
        self._pending: deque[memoryview] = deque()
        self._eof = False
        self._syncs = frozenset(syncs)
        #: Garbage ends at LF (inclusive) or at a sync char we accept (exclusive).
        self._line_end = re.compile(b"[\n" + re.escape(syncs) + b"]")
        self._skip_kind: str | None = None
        self._skip_re = self._line_end
        self._skipped = 0

    def __len__(self) -> int:
        return len(self._buf) + sum(len(c) for c in self._pending)

    def window(self) -> int:
        """Bytes in the parse window (never above ``max_buffer``)."""
        return len(self._buf)

    def feed(self, data: bytes) -> None:
        """Queue ``data``; ``b""`` marks end of stream."""
        if self._eof and data:
            raise ValueError("receive_data() after end of stream")
        if data:
            self._pending.append(memoryview(bytes(data)))
        else:
            self._eof = True

    def _fill(self) -> bool:
        """Top the window up from the queue; False if nothing could be added."""
        room = self._max - len(self._buf)
        moved = False
        while self._pending and room > 0:
            chunk = self._pending[0]
            take = chunk[:room]
            self._buf.feed(bytes(take))
            room -= len(take)
            moved = True
            if len(take) == len(chunk):
                self._pending.popleft()
            else:
                self._pending[0] = chunk[len(take) :]
        if self._eof and not self._pending and not self._buf.eof:
            self._buf.feed(b"")
            moved = True
        return moved

    def next_frame(self) -> Frame | FrameError | None:
        """The next frame, skip report, or None when more data is needed."""
        while True:
            ev = self._step()
            if ev is not None or not self._fill():
                return ev

    def _step(self) -> Frame | FrameError | None:
        if self._skip_kind is not None:
            return self._continue_skip()
        buf = self._buf.view()
        if not buf:
            return None
        if buf[0] in self._syncs:
            return self._read_frame(buf)
        m = self._line_end.search(buf)
        if m is None:
            self._start_skip("garbage", self._line_end)
            return self._continue_skip()
        n = m.end() if buf[m.start()] == _LF else m.start()
        self._buf.consume(n)
        return FrameError("garbage", n, "text outside any frame")

    def _start_skip(self, kind: str, until: re.Pattern[bytes]) -> None:
        self._skip_kind, self._skip_re = kind, until
        self._skipped = len(self._buf.clear())

    def _continue_skip(self) -> FrameError | None:
        buf = self._buf.view()
        m = self._skip_re.search(buf)
        if m is None:
            self._skipped += len(self._buf.clear())
            if not self._buf.eof:
                return None
        else:
            n = m.end() if buf[m.start()] == _LF else m.start()
            self._skipped += n
            self._buf.consume(n)
        kind, self._skip_kind = self._skip_kind or "garbage", None
        detail = "text outside any frame" if kind == "garbage" else f"line over {MAX_LINE} bytes"
        return FrameError(kind, self._skipped, detail)

    def _read_frame(self, buf: bytearray) -> Frame | FrameError | None:
        m = _FRAME_END.search(buf, 1)
        if m is None:
            if len(buf) > MAX_LINE:  # bounded: never wait on an endless line
                self._start_skip("oversize", _FRAME_END)
                return self._continue_skip()
            if self._buf.eof:
                return FrameError("truncated", len(self._buf.clear()), "stream ended in a frame")
            return None
        i = m.start()
        is_lf = buf[i] == _LF
        n = i + 1 if is_lf else i
        if n > MAX_LINE:
            self._buf.consume(n)
            return FrameError("oversize", n, f"line over {MAX_LINE} bytes")
        line = self._buf.consume(n)
        if not is_lf:  # DG-p.26: a sync char only ever starts a message
            return FrameError("truncated", n, "frame cut short by a new sync char")
        return _parse_line(line)


def _parse_line(line: bytes) -> Frame | FrameError:
    """Check hex and CRC of one complete line (sync .. LF)."""
    n = len(line)
    end = n - 2 if n >= 2 and line[n - 2] == _CR else n - 1
    text = line[1:end]
    try:
        raw = bytes.fromhex(text.decode("ascii"))
    except ValueError:  # odd length, non-hex, non-ASCII (UnicodeDecodeError)
        return FrameError("malformed", n, "invalid hex")
    if 2 * len(raw) != len(text):  # fromhex skips whitespace; the wire has none
        return FrameError("malformed", n, "invalid hex")
    if len(raw) < 3:
        return FrameError("malformed", n, "shorter than CID + CRC")
    body = raw[:-2]
    if crc16_arc(body) != raw[-2] | raw[-1] << 8:  # DG-p.27, CRC low byte first
        return FrameError("checksum", n, f"CRC mismatch for CID 0x{raw[0]:02X}")
    return line[0], body, n
