"""Pieces shared by every codec: bounded buffer, error events, CRCs, JSON view."""

from drivers._core.buffer import ReceiveBuffer
from drivers._core.events import DecodeStats, FrameError
from drivers._core.jsonable import to_jsonable

__all__ = ["DecodeStats", "FrameError", "ReceiveBuffer", "to_jsonable"]
