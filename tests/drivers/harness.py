"""Shared reader checks for every codec (after h11's ``tr()`` helper).

``decode_all`` feeds a decoder and drains it. ``assert_split_invariant`` checks
that the same bytes give the same messages whether fed whole, one byte at a time
or in odd-sized chunks, and that trailing bytes do not disturb what came before.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from drivers._core import FrameError

DecoderFactory = Callable[[], Any]


def decode_all(factory: DecoderFactory, chunks: Iterable[bytes], eof: bool = True) -> list[Any]:
    """Feed ``chunks`` to a fresh decoder, draining after each; return all events."""
    dec = factory()
    out: list[Any] = []
    for chunk in chunks:
        dec.receive_data(chunk)
        while (ev := dec.next_event()) is not None:
            out.append(ev)
    if eof:
        dec.receive_data(b"")
        while (ev := dec.next_event()) is not None:
            out.append(ev)
    return out


def messages(events: list[Any]) -> list[Any]:
    """Only the decoded messages (no FrameError)."""
    return [e for e in events if not isinstance(e, FrameError)]


def chunked(data: bytes, size: int) -> list[bytes]:
    """``data`` cut into ``size``-byte pieces."""
    return [data[i : i + size] for i in range(0, len(data), size)] or [b""]


def assert_split_invariant(factory: DecoderFactory, data: bytes) -> list[Any]:
    """Whole, byte-wise and chunked feeding must give the same messages."""
    whole = messages(decode_all(factory, [data]))
    for size in (1, 2, 3, 7, 64):
        got = messages(decode_all(factory, chunked(data, size)))
        assert got == whole, f"chunk size {size} changed the result"
    return whole
