"""Pieces shared by every codec: bounded buffer, error events, CRCs, JSON view."""

from drivers._core.buffer import ReceiveBuffer
from drivers._core.events import DecodeStats, FrameError
from drivers._core.jsonable import json_as_int, to_jsonable

__all__ = ["DecodeStats", "FrameError", "ReceiveBuffer", "json_as_int", "to_jsonable"]
