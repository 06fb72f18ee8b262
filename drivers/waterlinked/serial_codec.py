"""Sans-IO codec for the DVL's serial protocol (DOCS-SER, notes §6).

A packet is ``w`` + direction (``c`` to the DVL, ``r`` from it) + a command
character + ``,field``... + optional ``*xx`` + ``\\n``, ``\\r\\n`` or ``\\r``
(DOCS-SER). ``xx`` is CRC-8 (poly 0x07, init 0, no reflection) over every byte
before ``*``, including the leading ``w``, as two lowercase hex digits.

Policy for damage (never an exception): a CRC mismatch is
``FrameError("checksum")``; a known tag with the wrong field count or an
unparsable field is ``"malformed"``; bytes before the ``w[rc]`` start of a line
are ``"garbage"``; a line over ``max_line`` bytes is ``"oversize"``; an
unterminated line at EOF is ``"truncated"``. A line with no ``*xx`` is accepted:
DOCS-SER makes the CRC optional on commands, and the docs' own time-status
examples (``wrs,1776409079,0,,``) carry none although "the DVL always adds one";
pass ``require_crc=True`` to reject DVL (``wr``) lines without one. A line that
starts ``w[rc]`` but has an unknown tag is kept as :class:`UnknownLine` (PYDVL's
``wrbogous`` vector).
"""

from __future__ import annotations

import re
from typing import Final

from drivers._core import FrameError, ReceiveBuffer
from drivers._core.crc import crc8_07
from drivers.waterlinked import _serial_fields as sf
from drivers.waterlinked._lines import LineDecoder
from drivers.waterlinked.messages import Message

#: Longest serial line accepted, bytes (the longest documented line, wrz, is ~90).
MAX_SERIAL_LINE: Final = 512
_TERM: Final = re.compile(rb"[\r\n]")
_START: Final = re.compile(rb"w[rc]")
_HEX2: Final = re.compile(rb"[0-9a-fA-F]{2}")

SERIAL_COMMANDS = sf.SERIAL_COMMANDS
config_from_reply = sf.config_from_reply


def add_crc(body: str) -> bytes:
    """``body`` + ``*xx`` CRC-8 + ``\\n`` (DOCS-SER: lowercase hex, covers the ``w``)."""
    raw = body.encode("ascii")
    return raw + b"*%02x\n" % crc8_07(raw)


class SerialDecoder(LineDecoder):
    """Serial lines from a DVL (``wr*``) or a host (``wc*``) -> messages."""

    def __init__(self, max_line: int = MAX_SERIAL_LINE, require_crc: bool = False) -> None:
        super().__init__()
        self._max = max_line
        self._require_crc = require_crc
        self._buf = ReceiveBuffer(2 * max_line + 2)  # never reached: we pull max_line at a time
        self._skipping = 0

    def _step(self) -> bool:
        buf = self._buf
        m = _TERM.search(buf.view())
        if m is not None:
            end = m.start()
            line = buf.consume(end + 1)[:-1]
            if self._skipping or end > self._max:
                self._oversize(len(line) + 1)
            elif line.strip(b" \t"):
                self._line(line.strip(b" \t"), len(line) + 1)
            return True
        if len(buf) > self._max:
            self._skipping += len(buf.clear())
            return True
        if self._pending:
            chunk = self._pending.popleft()
            if len(chunk) > self._max:
                self._pending.appendleft(chunk[self._max:])
                chunk = chunk[: self._max]
            buf.feed(bytes(chunk))
            return True
        if self._eof and (self._skipping or len(buf)):
            if self._skipping:
                self._oversize(len(buf.clear()))
            else:
                rest = buf.clear()
                if rest.strip(b" \t"):
                    self._out.append(FrameError("truncated", len(rest), "no line terminator"))
            return True
        return False

    def _oversize(self, more: int) -> None:
        self._out.append(FrameError("oversize", self._skipping + more,
                                    f"line longer than {self._max} bytes"))
        self._skipping = 0

    def _line(self, line: bytes, size: int) -> None:
        m = _START.search(line)
        if m is None:
            self._out.append(FrameError("garbage", size, "no w[rc] packet start"))
            return
        if m.start():
            self._out.append(FrameError("garbage", m.start(), "bytes before packet start"))
            size -= m.start()
            line = line[m.start():]
        self._out.append(self._packet(line, size))

    def _packet(self, line: bytes, size: int) -> Message | FrameError:
        star = line.rfind(b"*")
        if star >= 0:
            given = line[star + 1:]
            if not _HEX2.fullmatch(given):
                return FrameError("malformed", size, "bad checksum field")
            body = line[:star]
            if int(given, 16) != crc8_07(body):  # DOCS-SER: CRC-8 poly 0x07 over bytes before *
                return FrameError("checksum", size, f"crc {given.decode()} != "
                                  f"{crc8_07(body):02x}")
        else:
            body = line
            if self._require_crc and body[1:2] == b"r":
                return FrameError("checksum", size, "missing CRC")
        try:
            return sf.parse(body.decode("ascii"))
        except (ValueError, IndexError) as exc:  # sf.Invalid and float()/int() errors
            return FrameError("malformed", size, str(exc)[:80])


def encode_serial(msg: Message) -> bytes:
    """The serial line for ``msg`` with its CRC-8 and ``\\n``, as device or host sends it.

    A :class:`VelocityReport` becomes ``wrs`` when ``water``, ``wrx`` when it has no
    covariance or time_of_validity (json_v1/v2, deprecated form), else ``wrz``; its
    transducers are separate ``wru`` lines (encode each :class:`Transducer`).
    Raises ``ValueError`` for JSON-only messages or missing fields.
    """
    return add_crc(sf.format_body(msg))


__all__ = ["MAX_SERIAL_LINE", "SERIAL_COMMANDS", "SerialDecoder", "add_crc",
           "config_from_reply", "encode_serial"]
