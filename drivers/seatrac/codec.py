"""The SeaTrac sans-IO codec: ``Decoder`` (bytes -> events) and ``encode``.

``Decoder(role="host")`` (the default) decodes what the beacon sends (``$``
frames); ``role="beacon"`` decodes host commands (``#`` frames), which the
simulated beacon needs; ``role="monitor"`` decodes both, e.g. a tap on both wires
of the link. The sync char picks the CID table (DG-p.25/26). Garbage is an event,
never an exception: ``next_event`` returns a message, a ``FrameError``, or
``None`` when it needs more data (after h11).
"""

from __future__ import annotations

from typing import Final, Literal

from drivers._core import DecodeStats, FrameError
from drivers.seatrac._wire import Message, Reader, Short
from drivers.seatrac.framing import COMMAND, DEFAULT_MAX_BUFFER, RESPONSE, LineFramer, frame_line
from drivers.seatrac.messages import TABLES, Unknown

Role = Literal["host", "beacon", "monitor"]
#: role -> the sync chars whose frames it decodes.
ROLE_SYNCS: Final[dict[str, bytes]] = {
    "host": RESPONSE,
    "beacon": COMMAND,
    "monitor": COMMAND + RESPONSE,
}


class Decoder:
    """Incremental, bounded SeaTrac decoder (``role`` picks the direction)."""

    __slots__ = ("_framer", "role", "stats")

    def __init__(self, role: Role = "host", max_buffer: int = DEFAULT_MAX_BUFFER) -> None:
        if role not in ROLE_SYNCS:
            raise ValueError(f"role must be one of {sorted(ROLE_SYNCS)}, not {role!r}")
        self.role = role
        self._framer = LineFramer(ROLE_SYNCS[role], max_buffer)
        self.stats = DecodeStats()

    def receive_data(self, data: bytes) -> None:
        """Buffer wire bytes; ``b""`` marks end of stream. Never parses."""
        self.stats.bytes_in += len(data)
        self._framer.feed(data)

    def next_event(self) -> Message | FrameError | None:
        """The next message or ``FrameError``; ``None`` = need more data."""
        item = self._framer.next_frame()
        if item is None:
            return None
        if isinstance(item, FrameError):
            self.stats.record_error(item)
            return item
        sync, body, nbytes = item
        cid = body[0]
        cls = TABLES[sync].get(cid)
        if cls is None:
            msg: Message = Unknown(cid, body[1:], sync == 0x23)
        else:
            try:
                msg = cls.read(Reader(body[1:]))
            except Short as exc:  # shorter than its own flags/lengths claim
                err = FrameError("malformed", nbytes, f"{cls.__name__}: {exc}")
                self.stats.record_error(err)
                return err
        self.stats.messages += 1
        return msg

    def buffered(self) -> int:
        """Bytes in the parse window: never above ``max_buffer`` (the wire's bound).

        Chunks fed but not yet reached wait in a queue in front of the window:
        that is the caller's own data, held only until it drains the decoder.
        """
        return self._framer.window()


def encode(msg: Message) -> bytes:
    """One complete frame for ``msg``: sync, hex, CRC-16/ARC (LE), CR LF (notes §1).

    Raises:
        ValueError: a field cannot be represented (e.g. a 32-byte DAT packet).
        struct.error: a value is out of range for its wire type.
    """
    if isinstance(msg, Unknown):
        sync = COMMAND if msg.command else RESPONSE
        return frame_line(sync, bytes((msg.cid,)) + msg.payload)
    return frame_line(msg.SYNC, bytes((msg.CID,)) + msg.pack())
