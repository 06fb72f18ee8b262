"""What the fuzz properties share: one table of codecs, sample frames, hypothesis settings.

Each :class:`Codec` row says how to build a decoder, which intact frames it must
decode, how far a damaged frame in front of them can reach (``reach``: after that
many bytes an intact frame is always decoded again) and how many bytes the
decoder may keep (``bound``). The frames come from the shipped captures
(``tests/data/*/*.cap``) and the drivers' own example messages, re-encoded, so
they are intact by construction.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, settings

import drivers.seatrac as st_
import drivers.waterlinked as wl
import drivers.xsens as xs
from drivers._core import FrameError
from drivers.seatrac.framing import DEFAULT_MAX_BUFFER
from drivers.waterlinked.json_codec import _PULL
from drivers.xsens.codec import MAX_BUFFER as XS_MAX_BUFFER
from drivers.xsens.mids import MAX_EXT_LEN
from tests.drivers.seatrac import examples as st_ex
from tests.drivers.waterlinked import samples as wl_ex

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
EXAMPLE_CONFIG = ROOT / "config" / "navd.example.yaml"

#: Deterministic, database-less, CI-sized: the whole package runs in well under a minute.
#: ``NAVD_FUZZ_EXAMPLES=5000`` (and ``NAVD_FUZZ_RANDOM=1`` for fresh random draws) digs deeper.
_EXAMPLES = int(os.environ.get("NAVD_FUZZ_EXAMPLES", "60"))
FUZZ = settings(max_examples=_EXAMPLES, deadline=None,
                derandomize=not os.environ.get("NAVD_FUZZ_RANDOM"), database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much])
FUZZ_FEW = settings(FUZZ, max_examples=max(1, _EXAMPLES // 3))


@dataclass(frozen=True)
class Codec:
    """One decoder configuration under test."""

    name: str
    factory: Callable[[], Any]
    encode: Callable[[Any], bytes]
    samples: Callable[[], list[Any]]
    bound: int  # bytes the decoder may keep in its parse window
    reach: int  # bytes a damaged frame in front can swallow
    chunk_exact: bool = False  # FrameErrors too (not only messages) are chunking-independent


def retained(dec: Any) -> int:
    """Bytes the decoder holds in its parse window.

    SeaTrac has the public ``buffered()``; the Xsens and Water Linked decoders have
    no accessor yet, so this reads their ``ReceiveBuffer`` (the same one the drivers'
    own property tests read).
    """
    if hasattr(dec, "buffered"):
        return int(dec.buffered())
    return len(dec._buf)


def queued(dec: Any) -> int:
    """Bytes fed but not yet moved into the parse window (the caller's own data)."""
    pending = getattr(dec, "_pending", None)
    if pending is None and hasattr(dec, "_framer"):
        pending = dec._framer._pending
    return sum(len(c) for c in pending or ())


def window_capacity(dec: Any) -> int:
    """Allocated size of the parse window's bytearray (``del buf[:n]`` may not shrink it)."""
    buf = dec._framer._buf if hasattr(dec, "_framer") else dec._buf
    return sys.getsizeof(buf.view())


def _capture_messages(factory: Callable[[], Any], path: Path) -> list[Any]:
    dec = factory()
    dec.receive_data(path.read_bytes())
    dec.receive_data(b"")
    return [e for e in iter(dec.next_event, None) if not isinstance(e, FrameError)]


def _roundtrip(codec_factory: Callable[[], Any], enc: Callable[[Any], bytes],
               msgs: list[Any]) -> list[Any]:
    """Messages that survive encode -> decode unchanged (the ones a resync must find)."""
    out = []
    for m in msgs:
        try:
            frame = enc(m)
        except (ValueError, TypeError):
            continue
        dec = codec_factory()
        dec.receive_data(frame)
        dec.receive_data(b"")
        got = [e for e in iter(dec.next_event, None) if not isinstance(e, FrameError)]
        if got == [m]:
            out.append(m)
    return out


@cache
def xsens_samples() -> list[Any]:
    caps = _capture_messages(xs.Decoder, DATA / "xsens" / "mti_g710_ahrs.cap")
    return _roundtrip(xs.Decoder, xs.encode, caps)


@cache
def wl_json_samples() -> list[Any]:
    caps = _capture_messages(wl.Decoder, DATA / "waterlinked" / "a125_tcp.cap")
    return _roundtrip(wl.Decoder, wl.encode, [*caps, *wl_ex.JSON_MESSAGES])


@cache
def wl_serial_samples() -> list[Any]:
    caps = _capture_messages(wl.SerialDecoder, DATA / "waterlinked" / "serial_a50.cap")
    return _roundtrip(wl.SerialDecoder, wl.encode_serial, [*caps, *wl_ex.SERIAL_MESSAGES])


@cache
def seatrac_host_samples() -> list[Any]:
    caps = _capture_messages(st_.Decoder, DATA / "seatrac" / "x150_usbl.cap")
    return _roundtrip(st_.Decoder, st_.encode, [*caps, *st_ex.responses()])


@cache
def seatrac_beacon_samples() -> list[Any]:
    return _roundtrip(lambda: st_.Decoder("beacon"), st_.encode, st_ex.commands())


@cache
def seatrac_monitor_samples() -> list[Any]:
    return [*seatrac_host_samples(), *seatrac_beacon_samples()]


_LINE = 2  # line protocols: the damaged line may absorb the next one, never two
CODECS: dict[str, Codec] = {c.name: c for c in (
    Codec("xsens", xs.Decoder, xs.encode, xsens_samples, XS_MAX_BUFFER, MAX_EXT_LEN + 7),
    Codec("waterlinked-json", wl.Decoder, wl.encode, wl_json_samples,
          wl.MAX_LINE + _PULL + 1, _LINE),
    Codec("waterlinked-serial", wl.SerialDecoder, wl.encode_serial, wl_serial_samples,
          2 * wl.MAX_SERIAL_LINE + 2, _LINE),
    Codec("seatrac-host", st_.Decoder, st_.encode, seatrac_host_samples, DEFAULT_MAX_BUFFER,
          _LINE, chunk_exact=True),
    Codec("seatrac-beacon", lambda: st_.Decoder("beacon"), st_.encode, seatrac_beacon_samples,
          DEFAULT_MAX_BUFFER, _LINE, chunk_exact=True),
    Codec("seatrac-monitor", lambda: st_.Decoder("monitor"), st_.encode,
          seatrac_monitor_samples, DEFAULT_MAX_BUFFER, _LINE, chunk_exact=True),
)}
CODEC_NAMES = sorted(CODECS)


def copies_past_reach(codec: Codec, frame: bytes) -> int:
    """How many back-to-back copies of ``frame`` put the last one beyond ``codec.reach``."""
    if codec.reach <= _LINE:
        return codec.reach
    return codec.reach // max(1, len(frame)) + 2


def is_subsequence(want: list[Any], got: list[Any]) -> bool:
    """True if ``want`` appears in ``got`` in order (other items may sit between)."""
    it = iter(got)
    return all(any(w == g for g in it) for w in want)
