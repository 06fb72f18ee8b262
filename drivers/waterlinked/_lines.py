"""What both Water Linked transports share: pending input, the event queue, counting.

Each decoder subclasses ``LineDecoder`` and supplies ``_step`` (frame one line or
pull more input; False when it cannot progress without more bytes).
"""

from __future__ import annotations

from collections import deque

from drivers._core import DecodeStats, FrameError
from drivers.waterlinked.messages import Message


class LineDecoder:
    """Buffered input and the ``receive_data``/``next_event`` surface of a line codec."""

    def __init__(self) -> None:
        self.stats = DecodeStats()
        self._pending: deque[memoryview] = deque()
        self._out: deque[Message | FrameError] = deque()
        self._eof = False

    def receive_data(self, data: bytes) -> None:
        """Buffer ``data``; ``b""`` marks end of stream."""
        if not data:
            self._eof = True
            return
        if self._eof:
            raise RuntimeError("receive_data() after EOF")
        self.stats.bytes_in += len(data)
        self._pending.append(memoryview(bytes(data)))

    def next_event(self) -> Message | FrameError | None:
        """The next message or frame error, or ``None`` when more data is needed."""
        while not self._out:
            if not self._step():
                return None
        ev = self._out.popleft()
        if isinstance(ev, FrameError):
            self.stats.record_error(ev)
        else:
            self.stats.messages += 1
        return ev

    def _step(self) -> bool:
        raise NotImplementedError
