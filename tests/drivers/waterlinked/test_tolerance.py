"""Tolerance tables: what real streams do to the decoders (notes §1, §6, §11)."""

from __future__ import annotations

import math

import pytest

from drivers._core import FrameError, to_jsonable
from drivers.waterlinked import (
    MAX_LINE,
    Command,
    Decoder,
    PositionLocal,
    SerialDecoder,
    UnknownReport,
    VelocityReport,
)
from tests.drivers.harness import assert_split_invariant, decode_all
from tests.drivers.waterlinked import vectors as v

GOOD = b'{"type":"velocity","vx":0.1,"vy":0.2,"vz":0.3,"velocity_valid":true}'
POS = v.POSITION


def kinds(events: list[object]) -> list[str]:
    """Class names for messages, ``!kind`` for frame errors."""
    return [f"!{e.kind}" if isinstance(e, FrameError) else type(e).__name__ for e in events]


JSON_CASES = [
    ("crlf", GOOD + b"\r\n" + POS + b"\r\n", ["VelocityReport", "PositionLocal"]),
    ("lf", GOOD + b"\n" + POS + b"\n", ["VelocityReport", "PositionLocal"]),
    ("blank lines", b"\r\n\n  \n" + GOOD + b"\n\r\n\n", ["VelocityReport"]),
    ("concatenated }{", GOOD + POS + GOOD + b"\n", ["VelocityReport", "PositionLocal",
                                                    "VelocityReport"]),
    ("space-separated objects", GOOD + b" " + POS + b"\n", ["VelocityReport", "PositionLocal"]),
    ("garbage before", b"\x00\xffxx" + GOOD + b"\n", ["!garbage", "VelocityReport"]),
    ("garbage between", GOOD + b"zz" + POS + b"\n",
     ["VelocityReport", "!garbage", "PositionLocal"]),
    ("garbage line", b"hello there\n" + GOOD + b"\n", ["!malformed", "VelocityReport"]),
    ("invalid then good line", b'{"vx": 1,,}\n' + GOOD + b"\n", ["!malformed", "VelocityReport"]),
    ("invalid then good same line", b'{"vx": }' + GOOD + b"\n", ["!malformed", "VelocityReport"]),
    ("damaged inner objects not resynced", b'{"a":[{"id":1},{"id":2}],}\n' + GOOD + b"\n",
     ["!malformed", "VelocityReport"]),
    ("array line", b"[1, 2, 3]\n" + GOOD + b"\n", ["!malformed", "VelocityReport"]),
    ("number line", b"42\n", ["!malformed"]),
    ("string line", b'"velocity"\n', ["!malformed"]),
    ("null line", b"null\n", ["!malformed"]),
    ("wrong type for known key", b'{"type":"velocity","vx":"fast","vy":0,"vz":0}\n' + GOOD + b"\n",
     ["!malformed", "VelocityReport"]),
    ("bool is not a number", b'{"type":"velocity","vx":true,"vy":0,"vz":0}\n', ["!malformed"]),
    ("bad covariance shape", b'{"type":"velocity","vx":0,"vy":0,"vz":0,"covariance":[[1]]}\n',
     ["!malformed"]),
    ("missing required key", b'{"type":"position_local","x":1}\n', ["!malformed"]),
    ("non-string type", b'{"type": 5}\n', ["!malformed"]),
    ("unknown type kept", b'{"type":"imu","gx":1}\n', ["UnknownReport"]),
    ("no type, unknown keys kept", b'{"hello":1}\n', ["UnknownReport"]),
    ("truncated at eof", GOOD + b"\n" + GOOD[:30], ["VelocityReport", "!truncated"]),
    ("garbage at eof", GOOD + b"\nxyz", ["VelocityReport", "!malformed"]),
    ("deep nesting", b"[" * 50_000 + b"\n" + b'{"a":' * 5000 + b"\n" + GOOD + b"\n",
     ["!malformed", "!malformed", "VelocityReport"]),
    ("invalid utf-8 in a string", b'{"type":"imu","s":"\xff\xfe"}\n' + GOOD + b"\n",
     ["!malformed", "VelocityReport"]),
    ("huge int", b'{"type":"velocity","vx":' + b"1" * 5000 + b',"vy":0,"vz":0}\n',
     ["!malformed"]),
    ("oversize line", b'{"pad":"' + b"x" * (MAX_LINE + 10) + b'"}\n' + GOOD + b"\n",
     ["!oversize", "VelocityReport"]),
    ("oversize at eof", b"x" * (MAX_LINE + 10), ["!oversize"]),
]


@pytest.mark.parametrize(("data", "expected"), [c[1:] for c in JSON_CASES],
                         ids=[c[0] for c in JSON_CASES])
def test_json_tolerance(data: bytes, expected: list[str]) -> None:
    events = decode_all(Decoder, [data])
    assert kinds(events) == expected
    dec = Decoder()
    dec.receive_data(data)
    dec.receive_data(b"")
    while dec.next_event() is not None:
        pass
    errors = [e for e in events if isinstance(e, FrameError)]
    assert dec.stats.messages == len(events) - len(errors)
    assert dec.stats.bytes_skipped == sum(e.skipped for e in errors)
    assert dec.stats.bytes_in == len(data)


@pytest.mark.parametrize(("data", "expected"), [c[1:] for c in JSON_CASES
                                                if len(c[1]) < 4096],
                         ids=[c[0] for c in JSON_CASES if len(c[1]) < 4096])
def test_json_tolerance_split_invariant(data: bytes, expected: list[str]) -> None:
    assert kinds(assert_split_invariant(Decoder, data)) == [k for k in expected
                                                             if not k.startswith("!")]


def test_nan_and_infinity_literals() -> None:
    line = (b'{"type":"velocity","vx":NaN,"vy":Infinity,"vz":-Infinity,"fom":NaN,'
            b'"velocity_valid":false}\n')
    (m,) = decode_all(Decoder, [line])
    assert isinstance(m, VelocityReport)
    assert math.isnan(m.vx)
    assert m.vy == math.inf
    assert m.vz == -math.inf
    j = to_jsonable(m)
    assert (j["vx"], j["vy"], j["vz"], j["fom"]) == ("NaN", "Infinity", "-Infinity", "NaN")


def test_ints_where_floats_expected() -> None:
    line = b'{"type":"velocity","vx":0,"vy":1,"vz":-1,"altitude":-1,"time":100,' \
           b'"velocity_valid":false,"transducers":[{"id":0,"velocity":0,"distance":-1,' \
           b'"rssi":-40,"nsd":-95,"beam_valid":false}]}\n'
    (m,) = decode_all(Decoder, [line])
    assert isinstance(m, VelocityReport)
    for x in (m.vx, m.vy, m.vz, m.altitude, m.time, m.transducers[0].velocity,
              m.transducers[0].distance, m.transducers[0].rssi):
        assert type(x) is float
    assert type(m.transducers[0].id) is int


def test_unknown_keys_kept_in_extra() -> None:
    line = b'{"type":"velocity","vx":0.1,"vy":0,"vz":0,"velocity_valid":true,' \
           b'"tracking_mode":"bottom","transducers":[{"id":0,"velocity":0,"distance":1,' \
           b'"gain":3}]}\n'
    (m,) = decode_all(Decoder, [line])
    assert m.extra == {"tracking_mode": "bottom"}  # §1: removed docs field, tolerated
    assert m.transducers[0].extra == {"gain": 3}


def test_v1_report_without_type_by_keys() -> None:
    line = b'{"time": 120.5, "vx": 0.1, "vy": 0.0, "vz": 0.0, "fom": 0.002, "altitude": 1.8, ' \
           b'"velocity_valid": true, "status": 0, "format": "json_v1", "transducers": []}\r\n'
    (m,) = decode_all(Decoder, [line])
    assert isinstance(m, VelocityReport)
    assert m.format == "json_v1"
    assert m.covariance is None


def test_early_v2_position_aliases() -> None:
    line = b'{"ts": 1.0, "x": 1, "y": 2, "z": 3, "pos_std": 0.5, "roll": 0, "pitch": 0, ' \
           b'"jaw": 45, "type": "position_local", "status": 0, "format": "json_v2"}\n'
    (m,) = decode_all(Decoder, [line])
    assert isinstance(m, PositionLocal)
    assert m.std == 0.5
    assert m.yaw == 45.0
    assert m.extra == {}


def test_velocity_water_without_altitude() -> None:
    line = b'{"type":"velocity_water","vx":0.5,"vy":0,"vz":0,"velocity_valid":true}\n'
    (m,) = decode_all(Decoder, [line])
    assert m.water is True
    assert m.altitude is None


def test_command_without_terminator_is_taken_before_eof() -> None:
    dec = Decoder()
    dec.receive_data(b'{"command": "get_config"}')  # WLDVL/SUNFISH send no newline (§1)
    assert dec.next_event() == Command("get_config")
    assert dec.next_event() is None


def test_config_response_stuck_to_next_object() -> None:
    # CHG 2.2.1: "Fix missing line ending in configuration (JSON)"
    data = v.GET_CONFIG + v.VELOCITY + b"\r\n"
    assert kinds(assert_split_invariant(Decoder, data)) == ["Response", "VelocityReport"]


def test_partial_unknown_report_not_emitted_early() -> None:
    dec = Decoder()
    dec.receive_data(b'{"type":"imu","a":{"b":1}')
    assert dec.next_event() is None
    dec.receive_data(b'}\n')
    assert isinstance(dec.next_event(), UnknownReport)


def test_large_single_feed_is_not_dropped() -> None:
    data = (GOOD + b"\r\n") * 5000  # ~370 kB in one receive_data
    assert len(decode_all(Decoder, [data])) == 5000


def test_receive_after_eof_is_misuse() -> None:
    dec = Decoder()
    dec.receive_data(b"")
    with pytest.raises(RuntimeError):
        dec.receive_data(b"x")


WRU = v.WRU[0]
SERIAL_CASES = [
    ("lf", WRU + b"\n" + v.WRZ + b"\n", ["Transducer", "VelocityReport"]),
    ("cr", WRU + b"\r" + v.WRZ + b"\r", ["Transducer", "VelocityReport"]),
    ("crlf and blanks", b"\r\n" + WRU + b"\r\n\r\n" + v.WRZ + b"\r\n",
     ["Transducer", "VelocityReport"]),
    ("leading garbage", b"\x00\xfe#" + WRU + b"\n", ["!garbage", "Transducer"]),
    ("garbage line", b"hello\n" + WRU + b"\n", ["!garbage", "Transducer"]),
    ("uppercase crc", v.WRU[3][:-2] + b"A3\n", ["Transducer"]),
    ("bad crc then good", WRU[:-1] + b"d\n" + WRU + b"\n", ["!checksum", "Transducer"]),
    ("bad crc field", b"wru,0,0.070,1.10,-40,-95*zz\n", ["!malformed"]),
    ("wrong field count", b"wru,0,1\n", ["!malformed"]),
    ("unparsable field", b"wru,0,fast,1.10,-40,-95\n", ["!malformed"]),
    ("bad y/n", b"wrx,1,0,0,0,0,1,maybe,0\n", ["!malformed"]),
    ("bad covariance", b"wrz,0,0,0,y,1,1,1;2,7,14,123,1\n", ["!malformed"]),
    ("no crc accepted", b"wru,0,0.070,1.10,-40,-95\n", ["Transducer"]),
    ("command no crc", b"wcc\r\n", ["Command"]),
    ("wcs too many fields", b"wcs,,,,,,,\n", ["!malformed"]),
    ("params on a no-param command", b"wcr,1\n", ["!malformed"]),
    ("non-ascii body", b"wru,0,\xb50,1,1,1\n", ["!malformed"]),
    ("unknown tag kept", b"wrq,1*00\n".replace(b"*00", b""), ["UnknownLine"]),
    ("oversize", b"w" * 600 + b"\n" + WRU + b"\n", ["!oversize", "Transducer"]),
    ("truncated at eof", WRU + b"\n" + WRU[:10], ["Transducer", "!truncated"]),
]


@pytest.mark.parametrize(("data", "expected"), [c[1:] for c in SERIAL_CASES],
                         ids=[c[0] for c in SERIAL_CASES])
def test_serial_tolerance(data: bytes, expected: list[str]) -> None:
    assert kinds(decode_all(SerialDecoder, [data])) == expected
    assert kinds(assert_split_invariant(SerialDecoder, data)) == [
        k for k in expected if not k.startswith("!")]


@pytest.mark.parametrize("beam", [
    {"id": 1, "velocity": -0.0074, "distance": 12.42, "rssi": -37.0, "nsd": -95.0,
     "beam_valid": True},
    {"id": 0, "velocity": 0, "distance": -1, "rssi": -37.0, "nsd": -95.0, "beam_valid": False},
    {"id": 2, "velocity": 0.1, "distance": 3.0, "beam_valid": True},
    {"id": 3, "velocity": 0.1, "distance": 3.0, "rssi": None, "nsd": -95.0, "beam_valid": True},
    {"id": 3, "velocity": 0.1, "distance": 3.0, "rssi": -1.0, "nsd": -95.0, "other": 1},
], ids=["usual", "ints", "short", "null", "unknown-key"])
def test_the_usual_beam_shortcut_decodes_as_the_table_does(beam: dict[str, object]) -> None:
    from drivers.waterlinked._json_fields import TRANSDUCER, _transducer, build
    from drivers.waterlinked.messages import Transducer

    got = _transducer(dict(beam))
    assert got == build(Transducer, TRANSDUCER, dict(beam))
    assert type(got.velocity) is float
    assert type(got.distance) is float
