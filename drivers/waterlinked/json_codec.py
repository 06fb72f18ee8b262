"""Sans-IO codec for the DVL's TCP JSON API (port 16171; DOCS-JSON, notes §1, §11).

Framing: one JSON object per line, "delimited by newline" (DOCS-JSON); real
captures end lines with CRLF (MRDVL), so ``\\r`` and blank lines are ignored.
Firmware before 2.2.1 could send a config response with no line ending, stuck to
the next object (CHG 2.2.1), and hosts send commands with no terminator at all
(WLDVL, SUNFISH), so a line may hold several objects (``}{``) and a complete
object is taken without waiting for its newline. Multi-line (pretty-printed)
objects are not supported: the device never sends them.

Damage never raises: invalid JSON, a non-object value or a known key of the wrong
type is a ``FrameError("malformed")``, bytes between objects are ``"garbage"``,
a line over ``max_line`` bytes is ``"oversize"`` and skipped to its newline, and
an unfinished object at EOF is ``"truncated"``. The stream continues at the next
object (resync to the next ``{`` that is not nested, §11).
"""

from __future__ import annotations

import json
from typing import Final

from drivers._core import FrameError, ReceiveBuffer
from drivers.waterlinked._json_fields import Invalid, from_object, to_object
from drivers.waterlinked._lines import LineDecoder
from drivers.waterlinked.messages import Command, Message

#: Longest JSON line accepted, bytes. Real reports are 0.6-1 kB (MRDVL, §1).
MAX_LINE: Final = 64 * 1024
_PULL: Final = 64 * 1024  # bytes moved from pending input into the buffer per step
_WS: Final = " \t\r\n"
_NESTED_BEFORE: Final = ",:["  # a "{" after one of these is inside another value
_RAW = json.JSONDecoder()  # accepts NaN / Infinity / -Infinity literals


def _nbytes(text: str) -> int:
    return len(text.encode("utf-8", "surrogateescape"))


def _next_start(text: str, pos: int) -> int:
    """Index of the next ``{`` at or after ``pos`` that can start a top-level object."""
    while True:
        i = text.find("{", pos)
        if i < 0:
            return -1
        j = i - 1
        while j >= 0 and text[j] in _WS:
            j -= 1
        if j < 0 or text[j] not in _NESTED_BEFORE:
            return i
        pos = i + 1


class Decoder(LineDecoder):
    """Bytes from a DVL (or a host) on the TCP JSON transport -> messages.

    ``receive_data(b"")`` marks EOF. ``next_event()`` returns a :class:`Message`,
    a :class:`FrameError`, or ``None`` when it needs more data. Host commands
    (``{"command": ...}``) decode to :class:`Command`, so a simulator can use it.
    """

    def __init__(self, max_line: int = MAX_LINE) -> None:
        super().__init__()
        self._max = max_line
        self._buf = ReceiveBuffer(max_line + _PULL + 1)  # never reached: see _pull
        self._scan = 0  # bytes of _buf already known to hold no newline
        self._tail_tried = -1  # buffer length at the last failed tail attempt
        self._skipping = 0  # >0: inside an oversize line, bytes dropped so far

    # ------------------------------------------------------------------ framing

    def _step(self) -> bool:
        """Make progress; False when nothing more can be done without input."""
        buf = self._buf
        nl = buf.find(b"\n", self._scan)
        if nl >= 0:
            line = buf.consume(nl + 1)
            self._scan, self._tail_tried = 0, -1
            if self._skipping or nl > self._max:
                self._oversize(len(line))
            else:
                self._line(line, eof=False)
            return True
        self._scan = len(buf)
        if self._skipping and len(buf):
            self._skipping += len(buf.clear())
            self._scan = 0
        elif len(buf) > self._max:
            if not self._tail(force=True):  # §1: cap the line length
                self._skipping = len(buf.clear())
                self._scan = 0
            return True
        elif self._tail(force=False):
            return True
        if self._pending:
            self._pull()
            return True
        if self._eof:
            if self._skipping:
                self._oversize(0)
                return True
            if len(buf):
                self._scan, self._tail_tried = 0, -1
                self._line(buf.clear(), eof=True)
                return True
        return False

    def _pull(self) -> None:
        chunk = self._pending.popleft()
        if len(chunk) > _PULL:
            self._pending.appendleft(chunk[_PULL:])
            chunk = chunk[:_PULL]
        dropped = self._buf.feed(bytes(chunk))
        assert dropped == 0, "buffer sized so that it never drops"

    def _oversize(self, more: int) -> None:
        self._out.append(FrameError("oversize", self._skipping + more,
                                    f"line longer than {self._max} bytes"))
        self._skipping = 0

    def _tail(self, force: bool) -> bool:
        """Take complete objects from an unterminated tail (commands, pre-2.2.1 config).

        Only consumes objects that parse; never reports an error (the rest may
        simply not have arrived yet).
        """
        view = self._buf.view()
        n = len(view)
        if not force:
            if n == 0 or n == self._tail_tried:
                return False
            j = n - 1
            while j >= 0 and view[j] in b" \t\r":
                j -= 1
            if j < 0 or view[j] != 0x7D:  # "}"
                return False
        text = bytes(view).decode("utf-8", "surrogateescape")
        pos, found = 0, []
        while True:
            while pos < len(text) and text[pos] in _WS:
                pos += 1
            if pos >= len(text) or text[pos] != "{":
                break
            try:
                obj, end = _RAW.raw_decode(text, pos)
                size = len(text[pos:end].encode("utf-8"))  # invalid UTF-8: leave to _line
            except (ValueError, RecursionError):
                break
            found.append((obj, size))
            pos = end
        if not found:
            self._tail_tried = n
            return False
        self._buf.consume(_nbytes(text[:pos]))
        self._scan, self._tail_tried = 0, -1
        for obj, size in found:
            self._dispatch(obj, size)
        return True

    def _line(self, line: bytes, eof: bool) -> None:
        stripped = line.strip()
        if not stripped:
            return  # blank line / bare CR (CRLF framing, MRDVL)
        if stripped[:1] == b"{":
            try:
                obj = json.loads(stripped)
            except (ValueError, RecursionError):
                pass
            else:
                self._dispatch(obj, len(line))
                return
        self._slow_line(line.decode("utf-8", "surrogateescape"), eof)

    def _slow_line(self, text: str, eof: bool) -> None:
        """Split a line holding several objects, garbage or damage (§11 raw_decode).

        Consecutive failed candidates are reported as one ``malformed`` span (or
        ``truncated`` when the stream ended inside it).
        """
        pos, bad = 0, -1  # bad: start of the pending malformed span, or -1
        while True:
            start = _next_start(text, pos)
            if start < 0:
                if bad >= 0:
                    self._error("truncated" if eof else "malformed",
                                _nbytes(text[bad:]), "invalid JSON object")
                elif text[pos:].strip(_WS):
                    kind = "malformed" if pos == 0 else "garbage"
                    self._error(kind, _nbytes(text[pos:]), "no JSON object")
                return
            if bad < 0 and text[pos:start].strip(_WS):
                self._error("garbage", _nbytes(text[pos:start]), "bytes between objects")
            try:
                obj, end = _RAW.raw_decode(text, start)
            except (ValueError, RecursionError):
                bad = start if bad < 0 else bad
                nxt = _next_start(text, start + 1)
                pos = nxt if nxt >= 0 else len(text)
                continue
            if bad >= 0:
                self._error("malformed", _nbytes(text[bad:start]), "invalid JSON object")
                bad = -1
            try:
                size = len(text[start:end].encode("utf-8"))  # RFC 8259: JSON text is UTF-8
            except UnicodeEncodeError:
                self._error("malformed", _nbytes(text[start:end]), "invalid UTF-8")
            else:
                self._dispatch(obj, size)
            pos = end

    def _dispatch(self, obj: object, size: int) -> None:
        if type(obj) is not dict:
            self._error("malformed", size, f"JSON {type(obj).__name__}, not an object")
            return
        try:
            self._out.append(from_object(obj))
        except Invalid as exc:
            self._error("malformed", size, str(exc))

    def _error(self, kind: str, skipped: int, detail: str) -> None:
        self._out.append(FrameError(kind, skipped, detail))


def _short(exc: BaseException) -> str:
    return str(exc)[:80] or type(exc).__name__


def encode(msg: Message) -> bytes:
    """One ``\\n``-terminated JSON line for ``msg`` (device report or host command).

    Commands are compact (§11: "send compact JSON"); device messages use the
    docs' ``", "``/``": "`` spacing. NaN/Infinity are written as the literals the
    DVL's own JSON would carry. Raises ``ValueError`` for serial-only messages.
    """
    obj = to_object(msg)
    if isinstance(msg, Command):
        return json.dumps(obj, separators=(",", ":")).encode() + b"\n"
    return json.dumps(obj).encode() + b"\n"
