"""Golden tests on every vector in /work/shared/protocols/xsens.md (§1, §3.3, §7)."""

from __future__ import annotations

import pytest

from drivers._core import FrameError
from drivers.xsens import (
    Acceleration,
    BaroPressure,
    Coord,
    Decoder,
    DeltaQ,
    DeltaV,
    Error,
    FirmwareRev,
    FreeAcceleration,
    GoToConfig,
    GoToConfigAck,
    GoToMeasurement,
    MagneticField,
    MTData2,
    OutputConfiguration,
    PacketCounter,
    Precision,
    Quaternion,
    RateOfTurn,
    ReqBaudrate,
    ReqDID,
    ReqFWRev,
    Reset,
    SampleTimeFine,
    SetBaudrate,
    SetBaudrateAck,
    SetOutputConfiguration,
    StatusWord,
    Unknown,
    WakeUp,
    WakeUpAck,
    encode,
)
from drivers.xsens.mtdata2 import decode_payload
from tests.drivers.harness import assert_split_invariant, decode_all

H = bytes.fromhex

#: LLCP §6 p.67 official MTi-G-710 MTData2 example (notes §7 V1).
V1 = H("FA FF 36 31 10 20 02 DF C5 10 60 04 00 45 9D A0 40 20 0C BE DC 9A FA 3F 54 9F 37 41 1C"
       "BB 70 80 20 0C BB AA 5C 80 3B 8C 55 01 BB 81 33 00 E0 20 04 00 00 00 81 45")
#: SCOTT MT-Manager golden payloads (notes §7 V2b), wrapper computed in the notes.
V2B_EX1 = H(
    "faff368b102002a6551060040057472e2010103f7f7dc4bc10107d3ba15770bd7ec656402"
    "00cbda21af8be2a8e96411d27a240100cb94fc800b9da24003cc9288040300c3c02c89c3c"
    "35f6c83cdb0c0080200cbbb17d81bb9632003c01e8418030103f800000b6e33001b6c0400"
    "037264800c0200cbe999c243fb61b563f166aeb301004000186dee02004004000038b")
V2B_EX6 = H("faff3626102002468210600401c4fc3e2010103f71ce6cbea56bcf3c613bd8bd691d25"
            "e020040040000312")
#: LLCP §6 p.66 SetOutputConfiguration for the MTi-G-710 (notes §2.1).
OUTCFG = H("FA FF C0 28 10 20 FF FF 10 60 FF FF 20 10 00 64 40 20 01 90 80 20 01 90 C0 20 00"
           "64 E0 20 FF FF 50 42 00 64 50 22 00 64 D0 12 00 64 73")
OUTCFG_ENTRIES = ((0x1020, 0xFFFF), (0x1060, 0xFFFF), (0x2010, 100), (0x4020, 400),
                  (0x8020, 400), (0xC020, 100), (0xE020, 0xFFFF), (0x5042, 100),
                  (0x5022, 100), (0xD012, 100))


def one(frame: bytes) -> object:
    events = decode_all(Decoder, [frame])
    assert len(events) == 1, events
    return events[0]


# §1: official checksum examples (LLCP p.15-16, §6 p.66-67) and their messages.
@pytest.mark.parametrize(("hexframe", "msg"), [
    ("FA FF 00 00 01", ReqDID()),
    ("FA FF 18 00 E9", ReqBaudrate()),
    ("FA FF 19 00 E8", SetBaudrateAck()),
    ("FA FF 30 00 D1", GoToConfig()),
    ("FA FF 31 00 D0", GoToConfigAck()),
    ("FA FF 10 00 F1", GoToMeasurement()),
    ("FA FF 18 01 80 68", SetBaudrate(0x80)),
    ("FA FF 3E 00 C3", WakeUp()),
    ("FA FF 3F 00 C2", WakeUpAck()),
    ("FA FF 40 00 C1", Reset()),
    ("FA FF 12 00 EF", ReqFWRev()),
    ("FA FF 42 01 04 BA", Error(4)),
    ("FA FF 64 02 00 02 99", Unknown(0x64, 0xFF, b"\x00\x02")),
    ("FA FF 65 00 9C", Unknown(0x65, 0xFF, b"")),
    ("FA FF 8E 02 00 00 71", Unknown(0x8E, 0xFF, b"\x00\x00")),
    ("FA FF 48 08 00 00 00 10 00 00 00 00 A1", Unknown(0x48, 0xFF, H("0000001000000000"))),
    ("FA FF 0E 00 F3", Unknown(0x0E, 0xFF, b"")),
    ("FA FF 0F 00 F2", Unknown(0x0F, 0xFF, b"")),
    ("FA FF 0C 00 F5", Unknown(0x0C, 0xFF, b"")),
])
def test_official_frames_decode_and_reencode(hexframe: str, msg: object) -> None:
    frame = H(hexframe)
    assert one(frame) == msg
    assert encode(msg) == frame  # type: ignore[arg-type]
    assert_split_invariant(Decoder, frame)


def test_setbaudrate_921k6() -> None:
    msg = one(H("FA FF 18 01 80 68"))
    assert isinstance(msg, SetBaudrate)
    assert msg.bps == 921_600
    assert encode(SetBaudrate.from_bps(921_600)) == H("FA FF 18 01 80 68")


def test_v1_llcp_mtdata2_field_by_field() -> None:
    msg = one(V1)
    assert isinstance(msg, MTData2)
    pc, stf, acc, gyr, sw = msg.packets
    assert pc == PacketCounter(57285)
    assert stf == SampleTimeFine(4562336)
    assert isinstance(acc, Acceleration)
    assert (acc.acc_x_mps2, acc.acc_y_mps2, acc.acc_z_mps2) == (
        -0.4308698773384094, 0.8305544257164001, 9.795761108398438)
    assert acc.precision is Precision.Float32
    assert isinstance(gyr, RateOfTurn)
    assert (gyr.gyr_x_radps, gyr.gyr_y_radps, gyr.gyr_z_radps) == (
        -0.005199015140533447, 0.004282594192773104, -0.00394284725189209)
    assert isinstance(sw, StatusWord)
    assert sw.status == 0x81
    assert sw.selftest
    assert not sw.filter_valid
    assert encode(msg) == V1
    assert_split_invariant(Decoder, V1)


def test_v2b_example1_matches_mt_manager() -> None:
    msg = one(V2B_EX1)
    assert isinstance(msg, MTData2)
    approx = pytest.approx
    assert msg.get(PacketCounter) == PacketCounter(42581)
    assert msg.get(SampleTimeFine) == SampleTimeFine(5719854)
    q = msg.get(Quaternion)
    assert q is not None
    assert q.coord is Coord.ENU
    assert (q.q0, q.q1, q.q2, q.q3) == approx((0.99801278, -0.00879299, 0.00492375, -0.06220087))
    a = msg.get(Acceleration)
    assert a is not None
    assert (a.acc_x_mps2, a.acc_y_mps2, a.acc_z_mps2) == approx(
        (-0.07915300, -0.16655955, 9.82217598))
    dv = msg.get(DeltaV)
    assert dv is not None
    assert (dv.dv_x_mps, dv.dv_y_mps, dv.dv_z_mps) == approx(
        (-0.00019816, -0.00041607, 0.02455544), rel=1e-4)
    fa = msg.get(FreeAcceleration)
    assert fa is not None
    assert (fa.free_acc_x_mps2, fa.free_acc_y_mps2, fa.free_acc_z_mps2) == approx(
        (0.00798240, 0.01110620, 0.02673912), rel=1e-5)
    g = msg.get(RateOfTurn)
    assert g is not None
    assert (g.gyr_x_radps, g.gyr_y_radps, g.gyr_z_radps) == approx(
        (-0.00541657, -0.00458360, 0.00792891), rel=1e-5)
    dq = msg.get(DeltaQ)
    assert dq is not None
    assert (dq.dq0, dq.dq1, dq.dq2, dq.dq3) == approx(
        (1.0, -0.00000677, -0.00000573, 0.00000991), rel=1e-2)
    m = msg.get(MagneticField)
    assert m is not None
    assert (m.mag_x_au, m.mag_y_au, m.mag_z_au) == approx((-0.30001938, 1.42270923, 0.58756894))
    assert msg.get(BaroPressure) == BaroPressure(100062)
    sw = msg.get(StatusWord)
    assert sw is not None
    assert sw.status == 0x00400003
    assert sw.selftest
    assert sw.filter_valid
    assert sw.sync_out
    assert not sw.clipping
    assert encode(msg) == V2B_EX1


def test_v2b_example6_minimal() -> None:
    msg = one(V2B_EX6)
    assert isinstance(msg, MTData2)
    assert [type(p) for p in msg.packets] == [PacketCounter, SampleTimeFine, Quaternion,
                                              StatusWord]
    q = msg.get(Quaternion)
    assert q is not None
    assert (q.q0, q.q1, q.q2, q.q3) == pytest.approx((0.94455600, -0.32308814, 0.01374718,
                                                      -0.05691256))
    assert msg.get(PacketCounter) == PacketCounter(18050)
    assert msg.get(SampleTimeFine) == SampleTimeFine(29686846)


def test_v2b_config_phase_replies() -> None:
    assert one(H("FA FF C1 08 10 20 FF FF 10 60 FF FF 9C")) == OutputConfiguration(
        ((0x1020, 0xFFFF), (0x1060, 0xFFFF)))
    assert one(H("FA FF 03 04 03 70 03 F8 8C")) == Unknown(0x03, 0xFF, H("037003F8"))
    fw = one(H("FA FF 13 0B 01 08 02 00 00 00 25 00 01 15 34 69"))
    assert fw == FirmwareRev(1, 8, 2, 37, 70964)
    tx = one(H("FA FF C0 30 10 20 FF FF 10 60 FF FF 20 10 01 90 40 20 01 90 40 10 01 90 40 30"
               "01 90 80 20 01 90 80 30 01 90 C0 20 00 64 08 10 00 0A 30 10 00 32 E0 20 FF FF 99"))
    assert isinstance(tx, SetOutputConfiguration)
    assert tx.entries[2] == (0x2010, 400)
    assert tx.entries[-1] == (0xE020, 0xFFFF)
    assert len(tx.entries) == 12


def test_llcp_output_configuration_and_ack() -> None:
    msg = one(OUTCFG)
    assert msg == SetOutputConfiguration(OUTCFG_ENTRIES)
    assert encode(msg) == OUTCFG  # type: ignore[arg-type]
    ack = OUTCFG[:2] + b"\xc1" + OUTCFG[3:-1] + b"\x72"  # "same bytes with MID C1, CS 72"
    assert one(ack) == OutputConfiguration(OUTCFG_ENTRIES)
    assert encode(OutputConfiguration(OUTCFG_ENTRIES)) == ack


@pytest.mark.parametrize(("data", "value"), [
    ("05 7E 6E 80 00 00", 0.02146044373512268),
    ("52 73 40 00 FF F6", -9.677928924560547),
    ("F6 3F CA F0 FF FF", -0.038089100271463394),
    ("AD F0 52 98 00 39", 57.67944828234613),
])
def test_fp1632_real_bytes(data: str, value: float) -> None:
    temp = decode_payload(H("08 12 06") + H(data))  # Temperature, FP16.32
    assert temp is not None
    assert temp[0].temperature_degc == pytest.approx(value, rel=1e-12)  # type: ignore[attr-defined]
    assert encode(MTData2(temp))[4:-1] == H("08 12 06") + H(data)


@pytest.mark.parametrize(("data", "value"), [
    ("03 9A DF 03", 57.67944622039795),
    ("FF 65 55 FE", -9.666505813598633),
])
def test_fp1220_real_bytes(data: str, value: float) -> None:
    temp = decode_payload(H("08 11 04") + H(data))
    assert temp is not None
    assert temp[0].temperature_degc == pytest.approx(value, rel=1e-12)  # type: ignore[attr-defined]
    assert encode(MTData2(temp))[4:-1] == H("08 11 04") + H(data)


def test_v1_false_preamble_inside_payload_is_not_a_frame() -> None:
    assert V1.count(0xFA) == 2  # the preamble and "...DC 9A FA 3F..."
    events = decode_all(Decoder, [b"\x00\x01" + V1 + V1[:30]])
    kinds = [e.kind if isinstance(e, FrameError) else type(e).__name__ for e in events]
    # tail: the cut frame is truncated, then its inner 0xFA is tried and fails too
    assert kinds == ["garbage", "MTData2", "truncated", "garbage"]
