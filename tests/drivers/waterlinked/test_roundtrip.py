"""Encoder -> decoder round trips for every message type on both transports."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers._core import to_jsonable
from drivers.waterlinked import (
    Command,
    Decoder,
    Response,
    SerialDecoder,
    SerialReply,
    VelocityReport,
    encode,
    encode_serial,
)
from tests.drivers.harness import assert_split_invariant, decode_all
from tests.drivers.waterlinked import samples as s


@pytest.mark.parametrize("msg", s.JSON_MESSAGES, ids=lambda m: type(m).__name__)
def test_json_round_trip(msg: object) -> None:
    line = encode(msg)  # type: ignore[arg-type]
    assert line.endswith(b"\n")
    assert line.count(b"\n") == 1
    assert decode_all(Decoder, [line]) == [msg]


@pytest.mark.parametrize("msg", s.SERIAL_MESSAGES, ids=lambda m: type(m).__name__)
def test_serial_round_trip(msg: object) -> None:
    line = encode_serial(msg)  # type: ignore[arg-type]
    assert line.endswith(b"\n")
    assert b"*" in line
    assert decode_all(SerialDecoder, [line]) == [msg]


def test_whole_streams_split_invariant() -> None:
    data = b"".join(encode(m) for m in s.JSON_MESSAGES)
    assert assert_split_invariant(Decoder, data) == list(s.JSON_MESSAGES)
    data = b"".join(encode_serial(m) for m in s.SERIAL_MESSAGES)
    assert assert_split_invariant(SerialDecoder, data) == list(s.SERIAL_MESSAGES)


def test_encode_serial_matches_doc_crcs() -> None:
    assert encode_serial(Command("set_config", {"dark_mode_enabled": True})) == b"wcs,,,,y,,*35\n"
    assert encode_serial(Command("set_serial_protocol", {"protocol": 3})) == b"wcp,3*74\n"
    assert encode_serial(Command("get_protocol_version")) == b"wcv*fe\n"
    assert encode_serial(SerialReply("a")) == b"wra*d9\n"


def test_json_command_is_compact() -> None:
    assert encode(Command("get_config")) == b'{"command":"get_config"}\n'


def test_velocity_without_transducers_drops_type_for_v1() -> None:
    assert b'"type"' not in encode(s.VEL_V1)
    assert b'"type": "velocity_water"' in encode(s.VEL_WATER)


@pytest.mark.parametrize("msg", [Response("get_config", True), s.UNKNOWN])
def test_json_only_types_have_no_serial_form(msg: object) -> None:
    with pytest.raises(ValueError, match="no serial form"):
        encode_serial(msg)  # type: ignore[arg-type]


@pytest.mark.parametrize("msg", [s.S_WRT, s.S_BEAM, s.S_UNKNOWN, SerialReply("a")])
def test_serial_only_types_have_no_json_form(msg: object) -> None:
    with pytest.raises(ValueError, match="no JSON form"):
        encode(msg)  # type: ignore[arg-type]


def test_serial_misuse_raises() -> None:
    with pytest.raises(ValueError, match="no serial form"):
        encode_serial(Command("get_version_info"))
    with pytest.raises(ValueError, match="no parameter"):
        encode_serial(Command("set_config", {"bogus": 1}))
    with pytest.raises(ValueError, match="may not contain"):
        encode_serial(Command("set_time_ntp", {"ntp_address": "a,b"}))


floats = st.floats(allow_nan=True, allow_infinity=True)


@settings(max_examples=150, deadline=None)
@given(vx=floats, vy=floats, vz=floats, fom=floats, alt=floats, valid=st.booleans(),
       tov=st.integers(0, 2**62), water=st.booleans(), cov=st.lists(floats, min_size=9,
                                                                     max_size=9))
def test_velocity_round_trip_property(vx: float, vy: float, vz: float, fom: float, alt: float,
                                      valid: bool, tov: int, water: bool,
                                      cov: list[float]) -> None:
    msg = VelocityReport(vx=vx, vy=vy, vz=vz, velocity_valid=valid, time=100.0, fom=fom,
                         covariance=(tuple(cov[0:3]), tuple(cov[3:6]), tuple(cov[6:9])),
                         altitude=None if water else alt, status=0, time_of_validity=tov,
                         time_of_transmission=tov + 1, water=water)  # type: ignore[arg-type]
    want = to_jsonable(msg)  # NaN != NaN: compare the JSON views ("NaN" strings)
    for dec, enc in ((Decoder, encode), (SerialDecoder, encode_serial)):
        got = decode_all(dec, [enc(msg)])
        assert [to_jsonable(g) for g in got] == [want]
    if math.isnan(vx):
        assert math.isnan(decode_all(Decoder, [encode(msg)])[0].vx)
