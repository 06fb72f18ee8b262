"""Coverage-guided fuzz targets (atheris/libFuzzer) for navd's input surfaces.

Usage: ``python tools/fuzz/targets.py TARGET [libFuzzer args...]`` -- normally run
through ``tools/fuzz/run.py``. Each target asserts the same invariants as the
hypothesis properties in ``tests/fuzz`` (see ``docs/fuzzing.md``); any other
exception, or a failed assertion, is a crash that libFuzzer saves as an artifact.

atheris is not a project dependency: ``.venv/bin/pip install atheris``.
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

try:
    import atheris
except ImportError:  # run.py prints the install hint; importing for the table still works
    atheris = None


def _import_instrumented() -> None:
    """Import the code under test with coverage instrumentation (when atheris is here)."""
    global xs, wl, sea, FrameError, rawlog, config, ConfigError
    if atheris is not None:
        ctx = atheris.instrument_imports(include=["drivers", "navd"])
    else:
        import contextlib
        ctx = contextlib.nullcontext()
    with ctx:
        import drivers.seatrac as sea
        import drivers.waterlinked as wl
        import drivers.xsens as xs
        import navd.config as config
        import navd.rawlog as rawlog
        from drivers._core import FrameError
        from navd.errors import ConfigError


_import_instrumented()
from drivers.seatrac.framing import DEFAULT_MAX_BUFFER  # noqa: E402
from drivers.waterlinked.json_codec import _PULL  # noqa: E402
from drivers.xsens.codec import MAX_BUFFER as XS_MAX_BUFFER  # noqa: E402
from drivers.xsens.mids import MAX_EXT_LEN  # noqa: E402

# --------------------------------------------------------------------------- decoders


def _retained(dec: Any) -> int:
    return int(dec.buffered()) if hasattr(dec, "buffered") else len(dec._buf)


def _queued(dec: Any) -> int:
    pending = dec._framer._pending if hasattr(dec, "_framer") else dec._pending \
        if hasattr(dec, "_pending") else ()
    return sum(len(c) for c in pending)


def _drain(dec: Any, out: list[Any]) -> None:
    while (ev := dec.next_event()) is not None:
        assert isinstance(ev, FrameError) or type(ev).__module__.startswith("drivers."), ev
        out.append(ev)


def _messages(events: list[Any]) -> list[Any]:
    return [e for e in events if not isinstance(e, FrameError)]


def _chunks(data: bytes, size: int) -> list[bytes]:
    return [data[i : i + size] for i in range(0, len(data), size)]


class DecoderTarget:
    """Invariants for one decoder configuration (see docs/fuzzing.md)."""

    def __init__(self, factory: Callable[[], Any], bound: int, reach: int,
                 sample: bytes) -> None:
        self.factory, self.bound = factory, bound
        self.sample = sample  # an intact frame: resync check
        self.copies = 2 if reach <= 2 else reach // len(sample) + 2

    def run(self, dec: Any, chunks: list[bytes]) -> list[Any]:
        events: list[Any] = []
        fed = 0
        for chunk in [*chunks, b""]:
            dec.receive_data(chunk)
            fed += len(chunk)
            _drain(dec, events)
            assert _retained(dec) <= self.bound, "parse window over its bound"
            assert _queued(dec) == 0, "drained decoder still holds fed bytes"
            assert dec.stats.bytes_in == fed, "bytes_in != bytes fed"
        assert _retained(dec) == 0, "bytes stuck after EOF"
        errors = [e for e in events if isinstance(e, FrameError)]
        assert dec.stats.bytes_skipped == sum(e.skipped for e in errors)
        assert dec.stats.messages == len(events) - len(errors)
        return events

    def __call__(self, data: bytes) -> None:
        size = 1 + (data[0] if data else 0)
        body = data[1:]
        whole = self.run(self.factory(), [body] if body else [])
        split = self.run(self.factory(), _chunks(body, size))
        assert _messages(whole) == _messages(split), "chunking changed the messages"
        sample_msgs = _messages(self.run(self.factory(), [self.sample]))
        tail = self.run(self.factory(), [body + self.sample * self.copies])
        assert _messages(tail)[-1:] == sample_msgs[-1:], "no resync onto an intact frame"


def _first_frame(factory: Callable[[], Any], encode: Callable[[Any], bytes], cap: Path) -> bytes:
    dec = factory()
    dec.receive_data(cap.read_bytes())
    dec.receive_data(b"")
    msg = next(e for e in iter(dec.next_event, None) if not isinstance(e, FrameError))
    return encode(msg)


DATA = ROOT / "tests" / "data"


def _seatrac_factory(data_role: list[str]) -> Callable[[], Any]:
    return lambda: sea.Decoder(data_role[0])  # type: ignore[arg-type]


def seatrac_target() -> Callable[[bytes], None]:
    """SeaTrac: the first byte picks the role (host, beacon, monitor), the rest is a case."""
    role = ["host"]
    sample = _first_frame(sea.Decoder, sea.encode, DATA / "seatrac" / "x150_usbl.cap")
    host = DecoderTarget(_seatrac_factory(role), DEFAULT_MAX_BUFFER, 2, sample)
    beacon_sample = sea.encode(sea.SysInfoCmd())

    def one(data: bytes) -> None:
        role[0] = ("host", "beacon", "monitor")[data[0] % 3] if data else "host"
        host.sample = beacon_sample if role[0] == "beacon" else sample
        host(data[1:])

    return one


def decoder_targets() -> dict[str, Callable[[], Callable[[bytes], None]]]:
    return {
        "xsens": lambda: DecoderTarget(
            xs.Decoder, XS_MAX_BUFFER, MAX_EXT_LEN + 7,
            _first_frame(xs.Decoder, xs.encode, DATA / "xsens" / "mti_g710_ahrs.cap")),
        "waterlinked-json": lambda: DecoderTarget(
            wl.Decoder, wl.MAX_LINE + _PULL + 1, 2,
            _first_frame(wl.Decoder, wl.encode, DATA / "waterlinked" / "a125_tcp.cap")),
        "waterlinked-serial": lambda: DecoderTarget(
            wl.SerialDecoder, 2 * wl.MAX_SERIAL_LINE + 2, 2,
            _first_frame(wl.SerialDecoder, wl.encode_serial,
                         DATA / "waterlinked" / "serial_a50.cap")),
        "seatrac": seatrac_target,
    }


# --------------------------------------------------------------------------- raw log + config

def rawlog_target() -> Callable[[bytes], None]:
    """Any bytes, chunked by the first byte: records or nothing, bounded, all counted."""
    bound = rawlog.MAX_PAYLOAD + 22

    def one(data: bytes) -> None:
        size = 1 + 16 * (data[0] if data else 0)
        body = data[1:]
        results = []
        for chunks in ([body], _chunks(body, size)):
            r = rawlog.RawLogReader()
            recs = []
            for c in chunks:
                recs.extend(r.feed(c))
                assert len(r._buf) <= bound + len(c)
            r.close()
            assert r.stats.records == len(recs)
            assert isinstance(r.header, dict), "header is not a JSON object"
            results.append((recs, r.stats))
        assert results[0] == results[1], "chunking changed the records"

    return one


def config_target() -> Callable[[bytes], None]:
    """YAML text in: a Config, or a ConfigError with exit code 2. Nothing else."""
    path = Path(tempfile.mkdtemp(prefix="navd-fuzz-cfg-")) / "navd.yaml"

    def one(data: bytes) -> None:
        path.write_bytes(data)
        error: ConfigError | None = None
        try:
            cfg = config.load_config(path)
        except ConfigError as exc:
            error = exc
        if error is None:
            assert isinstance(cfg, config.Config)
        else:
            assert error.exit_code == 2
            assert isinstance(error.key, str)  # may be "" when the document's key is ""

    return one


TARGETS: dict[str, Callable[[], Callable[[bytes], None]]] = {
    **decoder_targets(), "rawlog": rawlog_target, "config": config_target}


def main() -> None:
    if len(sys.argv) < 2 or sys.argv[1] not in TARGETS:
        sys.exit(f"usage: targets.py {{{','.join(TARGETS)}}} [libFuzzer args]")
    if atheris is None:
        sys.exit("atheris is not installed: .venv/bin/pip install atheris")
    name = sys.argv.pop(1)
    one = TARGETS[name]()
    atheris.Setup(sys.argv, one)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
