"""Bugs the fuzzers found, one minimal input each (named after the bug).

All fixed; each stays as an ordinary regression test.
"""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from navd.config import Config, load_config
from navd.errors import ConfigError
from navd.rawlog import HEADER_PREFIX, RawLogReader, RecordKind, encode_record, header_line
from tests.fuzz.corpus import EXAMPLE_CONFIG


def load_text(tmp_path: Path, text: str) -> Config:
    path = tmp_path / "navd.yaml"
    path.write_text(text)
    return load_config(path)


def example_with(old: str, new: str) -> str:
    text = EXAMPLE_CONFIG.read_text()
    assert old in text
    return text.replace(old, new, 1)


# --------------------------------------------------------------------------- config

def test_config_unhashable_yaml_key(tmp_path: Path) -> None:
    """navd/config.py _mapping_no_duplicates: ``k in seen`` raises TypeError for a list key."""
    with pytest.raises(ConfigError):
        load_text(tmp_path, "? [a, b]\n: 1\n")


def test_config_int_over_4300_digits(tmp_path: Path) -> None:
    """navd/config.py load_config: PyYAML's int() ValueError (str-digits limit) escapes."""
    with pytest.raises(ConfigError) as exc:
        load_text(tmp_path, example_with("port: 16171", "port: " + "9" * 5000))
    assert exc.value.exit_code == 2


def test_config_deep_nesting(tmp_path: Path) -> None:
    """navd/config.py load_config: PyYAML's composer recursion (RecursionError) escapes."""
    with pytest.raises(ConfigError):
        load_text(tmp_path, "devices: " + "[" * 1000 + "]" * 1000 + "\n")


def test_config_explicit_tag_with_bad_value(tmp_path: Path) -> None:
    """navd/config.py load_config: ``!!float abc`` -> ValueError from the constructor escapes."""
    with pytest.raises(ConfigError):
        load_text(tmp_path, example_with("usbl_std_m: 2.0", "usbl_std_m: !!float abc"))


def test_config_unhashable_output_type(tmp_path: Path) -> None:
    """navd/config.py _outputs: ``kind not in OUTPUT_TYPES`` raises TypeError for a list."""
    with pytest.raises(ConfigError) as exc:
        load_text(tmp_path, example_with("- type: json_udp", "- type: [json_udp]"))
    assert exc.value.key == "outputs[2].type"


def test_config_float_overflow_is_accepted_as_infinity(tmp_path: Path) -> None:
    """navd/config.py _scalar: ``1e999`` (a YAML string: no dot) -> float('inf'), unchecked.

    The numeric path rejects non-finite values; the string path does not, so a
    fusion field without a range (``usbl_std_m``) silently becomes infinite.
    """
    with pytest.raises(ConfigError) as exc:
        load_text(tmp_path, example_with("usbl_std_m: 2.0", "usbl_std_m: 1e999"))
    assert exc.value.key == "fusion.usbl_std_m"


# --------------------------------------------------------------------------- raw log

def _rec(t: int, payload: bytes = b"abc") -> bytes:
    return encode_record(RecordKind.DATA, 0, t, payload)


def _read(raw: bytes) -> tuple[list[int], RawLogReader]:
    r = RawLogReader()
    ts = [x.t_ns for x in r.feed(raw) if x.kind is RecordKind.DATA]
    r.close()
    return ts, r


def test_rawlog_false_length_at_eof_drops_later_records() -> None:
    """navd/rawlog.py RawLogReader.close: intact records after a damaged LEN are lost.

    Record 2's LEN is damaged to 1000; the reader waits for 1000 bytes that never
    come, and ``close()`` counts records 3 and 4 (intact) as the torn tail instead
    of resyncing past the false header.
    """
    damaged = bytearray(_rec(2))
    struct.pack_into("<I", damaged, 14, 1000)  # LEN field of the record header
    ts, _ = _read(header_line() + _rec(1) + bytes(damaged) + _rec(3) + _rec(4))
    assert ts == [1, 3, 4]


def test_rawlog_deeply_nested_header_json() -> None:
    """navd/rawlog.py RawLogReader.feed: json.loads RecursionError on the header escapes."""
    _read(HEADER_PREFIX + b"[" * 100_000 + b"\n" + _rec(1))


def test_rawlog_deeply_nested_stream_record() -> None:
    """navd/rawlog.py RawLogReader._declare: RecursionError is not caught (CRC-valid record)."""
    _read(header_line() + encode_record(RecordKind.STREAM, 0, 0, b"[" * 100_000) + _rec(1))


def test_rawlog_header_that_is_not_an_object() -> None:
    """navd/rawlog.py RawLogReader.feed: a JSON array header becomes ``reader.header``.

    ``header`` is typed ``dict``; ``navd/replay.py`` does ``dict(reader.header)``,
    which raises TypeError for ``[1]``.
    """
    _, r = _read(HEADER_PREFIX + b"[1]\n" + _rec(1))
    assert isinstance(r.header, dict)


def test_rawlog_damaged_header_newline_eats_records() -> None:
    """navd/rawlog.py RawLogReader.feed: the header line runs to the next 0x0A anywhere.

    With the header's newline damaged, the "line" ends at a 0x0A inside record 2's
    payload, and records 1 and 2 (intact) are deleted with it.
    """
    head = header_line()
    raw = head[:-1] + b"X" + _rec(1) + _rec(2, b"a\nb") + _rec(3)
    ts, _ = _read(raw)
    assert ts == [1, 2, 3]
