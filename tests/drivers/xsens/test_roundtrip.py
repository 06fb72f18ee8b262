"""encode -> decode round trips for every message type, packet type and precision."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest

from drivers._core import to_jsonable
from drivers.xsens import (
    PACKET_TYPES,
    Acceleration,
    Baudrate,
    Coord,
    Decoder,
    DeviceID,
    DeviceId,
    Error,
    EulerAngles,
    FirmwareRev,
    GnssPvtData,
    GnssSat,
    GnssSatInfo,
    GoToConfig,
    GoToConfigAck,
    GoToMeasurement,
    GoToMeasurementAck,
    LatLon,
    Message,
    MTData2,
    OutputConfiguration,
    Packet,
    Precision,
    ProductCode,
    Quaternion,
    RateOfTurn,
    RawPacket,
    ReqBaudrate,
    ReqDID,
    ReqFWRev,
    ReqOutputConfiguration,
    ReqProductCode,
    Reset,
    ResetAck,
    SampleTimeFine,
    SetBaudrate,
    SetBaudrateAck,
    SetOutputConfiguration,
    StatusWord,
    Unknown,
    VelocityXYZ,
    WakeUp,
    WakeUpAck,
    encode,
    make_xdi,
)
from drivers.xsens.packet_base import value_names
from tests.drivers.harness import assert_split_invariant, decode_all

MESSAGES: list[Message] = [
    WakeUp(), WakeUpAck(), GoToConfig(), GoToConfigAck(), GoToMeasurement(),
    GoToMeasurementAck(), Reset(), ResetAck(), ReqDID(), DeviceID(0x077010E6),
    DeviceID(0x1234_5678_9ABC, wide=True), ReqProductCode(), ProductCode("MTi-G-710-2A5G4"),
    ReqFWRev(), FirmwareRev(1, 8, 2, 37, 70964), FirmwareRev(1, 2, 3), ReqBaudrate(),
    SetBaudrate(0x02), SetBaudrateAck(), Baudrate(0x80), ReqOutputConfiguration(),
    SetOutputConfiguration([(0x2010, 100), (0xE020, 0xFFFF)]),
    OutputConfiguration([(0x2010, 100), (0xE020, 0xFFFF)]), Error(4), Error(0x28, b"\x01" * 5),
    Unknown(0x62, 0xFF, b""), Unknown(0xA0, 0x01, bytes(300)), GoToConfig(bid=0x01),
    MTData2(()), MTData2.from_values(packet_counter=1, quaternion=(1, 0, 0, 0)),
]


@pytest.mark.parametrize("msg", MESSAGES, ids=lambda m: type(m).__name__)
def test_message_round_trip(msg: Message) -> None:
    frame = encode(msg)
    assert decode_all(Decoder, [frame]) == [msg]
    json.dumps(to_jsonable(msg), allow_nan=False)


def _sample(cls: type[Packet], prec: Precision) -> Packet:
    """A packet whose values survive ``prec`` exactly (multiples of 2^-8, small)."""
    if cls is GnssPvtData:
        vals: list[Any] = [123456, 2024, 5, 6, 7, 8, 9, 7, 50, -12, 3, 1, 11, 5.1234567,
                           52.1234567, 45.678, 44.5, 1.5, 2.5, 0.125, -0.25, 0.5, 0.6,
                           123.45678, 0.2, 1.5, 90.0, 1.23, 1.5, 0.99, 2.0, 1.1, 0.5, 0.7]
        return GnssPvtData(*vals)
    if cls is GnssSatInfo:
        return GnssSatInfo(1000, (GnssSat(0, 5, 40, 0x0B), GnssSat(6, 12, 33, 0x1F)))
    if cls is DeviceId:
        return DeviceId(0x077010E6)
    names = value_names(cls)
    if cls.REAL:
        vals = [(k + 1) * 0.375 * (-1) ** k for k in range(len(names))]
        coord = Coord.NED if cls in (Quaternion, EulerAngles, VelocityXYZ) else Coord.ENU
        return cls(*vals, make_xdi(cls, prec, coord))  # type: ignore[call-arg]
    return cls(*range(1, len(names) + 1))  # type: ignore[call-arg]


@pytest.mark.parametrize("prec", list(Precision), ids=lambda p: p.name)
def test_every_packet_type_in_every_precision(prec: Precision) -> None:
    packets = tuple(_sample(cls, prec) for cls in PACKET_TYPES)
    msg = MTData2(packets)
    frame = encode(msg)
    assert len(frame) > 259  # needs the extended length form
    (got,) = assert_split_invariant(Decoder, frame)
    assert got == msg
    for p in got.packets:
        if p.REAL:
            assert p.precision is prec
    assert got.get(Quaternion).coord is Coord.NED  # type: ignore[union-attr]
    line = json.dumps(to_jsonable(got), allow_nan=False)
    assert '"coord": "NED"' in line
    assert f'"precision": "{prec.name}"' in line


@pytest.mark.parametrize("prec", list(Precision), ids=lambda p: p.name)
def test_from_values_round_trip_close(prec: Precision) -> None:
    q = (0.9238795325, 0.0, 0.0, 0.3826834324)
    msg = MTData2.from_values(packet_counter=70000, sample_time_fine=2**32 + 5, quaternion=q,
                              euler_deg=(1.5, -2.25, 45.0), acc=(0.01, -0.02, 9.81),
                              gyr=(0.001, 0.002, -0.003), mag=(0.3, -1.4, 0.58),
                              free_acc=(0.0, 0.1, -0.1), status_word=0x1_0000_0003,
                              precision=prec, coord=Coord.NWU)
    (got,) = decode_all(Decoder, [encode(msg)])
    assert isinstance(got, MTData2)
    assert [type(p) for p in got.packets] == [type(p) for p in msg.packets]
    tol = {Precision.Float32: 1e-6, Precision.FP1220: 1e-6, Precision.FP1632: 1e-9,
           Precision.Float64: 0.0}[prec]
    for a, b in zip(got.packets, msg.packets, strict=True):
        assert a.xdi == b.xdi
        for name in value_names(type(a)):
            va, vb = getattr(a, name), getattr(b, name)
            assert math.isclose(va, vb, rel_tol=tol, abs_tol=tol), (type(a).__name__, name)
    assert got.get(StatusWord) == StatusWord(3)
    assert got.packets[0].counter == 70000 & 0xFFFF  # type: ignore[attr-defined]
    assert encode(got) == encode(msg)


def test_fixed_point_range_is_checked_on_encode() -> None:
    big = LatLon(3000.0, 0.0, make_xdi(LatLon, Precision.FP1220))
    with pytest.raises(ValueError, match=r"FP12\.20"):
        encode(MTData2((big,)))
    ok = LatLon(3000.0, -32768.0, make_xdi(LatLon, Precision.FP1632))
    assert decode_all(Decoder, [encode(MTData2((ok,)))]) == [MTData2((ok,))]


def test_packet_class_must_match_xdi() -> None:
    with pytest.raises(ValueError, match="cannot carry"):
        encode(MTData2((Quaternion(1, 0, 0, 0, xdi=0x4020),)))


def test_raw_packet_round_trip_and_json() -> None:
    msg = MTData2((RawPacket(0x7770, b"\x01\x02"), RawPacket(0x2010, b"\x00")))
    (got,) = decode_all(Decoder, [encode(msg)])
    assert got == msg
    js = to_jsonable(got)
    assert js["packets"][0] == {"name": "Unknown", "xdi": "0x7770", "data": "0102"}
    assert js["packets"][1]["name"] == "Quaternion"
    assert "note" in js["packets"][1]


def test_nan_survives_and_json_is_strict() -> None:
    msg = MTData2((Quaternion(math.nan, math.inf, -math.inf, 0.0),))
    (got,) = decode_all(Decoder, [encode(msg)])
    assert math.isnan(got.packets[0].q0)  # type: ignore[attr-defined]
    line = json.dumps(to_jsonable(got), allow_nan=False)
    assert '"NaN"' in line
    assert '"Infinity"' in line


def test_mtdata2_json_shape() -> None:
    msg = MTData2.from_values(quaternion=(1, 0, 0, 0), status_word=0x00481401)
    js = to_jsonable(msg)
    assert js["type"] == "MTData2"
    assert js["packets"][0] == {"name": "Quaternion", "xdi": "0x2010", "precision": "Float32",
                                "coord": "ENU", "q0": 1.0, "q1": 0.0, "q2": 0.0, "q3": 0.0}
    sw = js["packets"][1]
    assert sw["status_hex"] == "0x00481401"
    assert sw["flags"] == {"selftest": 1, "clip_acc_z": 1, "clip_gyr_y": 1, "clipping": 1,
                           "sync_out": 1}


def test_error_and_outputconfig_json() -> None:
    assert to_jsonable(Error(0x29))["name"] == "DataOverflow"
    js = to_jsonable(SetOutputConfiguration([(0x2010, 100)]))
    assert js["entries"] == [{"xdi": "0x2010", "name": "Quaternion", "rate_hz": 100}]
    assert SetBaudrate(0x80).bps == 921_600
    assert Baudrate(0x99).bps is None


@pytest.mark.parametrize("prec", list(Precision), ids=lambda p: p.name)
def test_pick_gives_the_packets_values_without_building_them(prec: Precision) -> None:
    """A decoded MTData2 builds its packets only when asked; ``pick`` reads the same
    values (fixed point converted, like the packets) and ``None`` for absent ones."""
    msg = MTData2.from_values(packet_counter=7, sample_time_fine=123456, quaternion=(
        0.9238795325, 0.0, 0.0, 0.3826834324), acc=(0.01, -0.02, 9.81),
        gyr=(0.001, 0.002, -0.003), precision=prec, coord=Coord.NED)
    (got,) = decode_all(Decoder, [encode(msg)])
    want = (Quaternion, SampleTimeFine, RateOfTurn, EulerAngles, Acceleration)
    picked = got.pick(want)
    assert got._packets is None or prec in (Precision.FP1220, Precision.FP1632)
    for cls, item in zip(want, picked, strict=True):
        p = got.get(cls)
        if p is None:
            assert item is None
            continue
        assert item == (tuple(getattr(p, n) for n in value_names(cls)), p.xdi)
    assert got.pick(want) == MTData2(got.packets).pick(want)  # a built one agrees


def test_a_decoded_mtdata2_is_frozen_hashable_and_pickles() -> None:
    import pickle
    from dataclasses import FrozenInstanceError

    msg = MTData2.from_values(packet_counter=3, gyr=(0.1, 0.2, 0.3), bid=0x01)
    (got,) = decode_all(Decoder, [encode(msg)])
    with pytest.raises(FrozenInstanceError):
        got.bid = 2  # type: ignore[misc]
    with pytest.raises(FrozenInstanceError):
        got._packets = ()  # type: ignore[misc]
    assert pickle.loads(pickle.dumps(got)) == got
    assert hash(got) == hash(MTData2(got.packets, bid=0x01))
    assert got != MTData2(got.packets)  # another bid
    assert repr(got).startswith("MTData2(bid=1, packets=(PacketCounter(")
