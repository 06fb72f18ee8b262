"""Golden tests: every vector of notes §12, each field against the source text."""

from __future__ import annotations

import pytest

from drivers._core import FrameError
from drivers.waterlinked import (
    BeamDistances,
    Command,
    Decoder,
    PositionLocal,
    Response,
    SerialDecoder,
    SerialReply,
    Transducer,
    UnknownLine,
    VelocityReport,
    config_from_reply,
)
from tests.drivers.harness import assert_split_invariant, decode_all
from tests.drivers.waterlinked import vectors as v


def one_json(line: bytes) -> object:
    events = decode_all(Decoder, [line + b"\r\n"])
    assert len(events) == 1, events
    return events[0]


def one_serial(line: bytes) -> object:
    events = decode_all(SerialDecoder, [line + b"\r\n"])
    assert len(events) == 1, events
    return events[0]


def test_doc_velocity_every_field() -> None:
    m = one_json(v.VELOCITY)
    assert isinstance(m, VelocityReport)
    assert m.time == 106.3935775756836
    assert (m.vx, m.vy, m.vz) == (-3.713480691658333e-05, 5.703703573090024e-05,
                                  2.4990416932269e-05)
    assert m.fom == 0.00016016385052353144
    assert m.covariance == (
        (2.4471841442164077e-08, -3.3937477272871774e-09, -1.6659699175747278e-09),
        (-3.3937477272871774e-09, 1.4654466085062268e-08, 4.0409570134514183e-10),
        (-1.6659699175747278e-09, 4.0409570134514183e-10, 1.5971971523143225e-09))
    assert m.altitude == 0.4949815273284912
    assert m.transducers == (
        Transducer(0, 0.00010825289791682735, 0.5568000078201294, -30.494251251220703,
                   -88.73271179199219, True),
        Transducer(1, -1.4719001228513662e-05, 0.5663999915122986, -31.095735549926758,
                   -89.5116958618164, True),
        Transducer(2, 2.7863150535267778e-05, 0.537600040435791, -27.180519104003906,
                   -96.98075103759766, True),
        Transducer(3, 1.9419496311456896e-05, 0.5472000241279602, -28.006759643554688,
                   -88.32147216796875, True))
    assert m.velocity_valid is True
    assert m.status == 0
    assert not m.overheating
    assert m.format == "json_v3.3"
    assert m.water is False
    assert m.time_of_validity == 1638191471563017
    assert m.time_of_transmission == 1638191471752336
    assert m.time_of_transmission - m.time_of_validity == 189319  # §7: 189.3 ms
    assert m.extra == {}


def test_doc_position_every_field() -> None:
    m = one_json(v.POSITION)
    assert m == PositionLocal(
        ts=49056.809, x=12.43563613697886467, y=64.617631152402609587,
        z=1.767641898933798075, std=0.001959984190762043, roll=0.6173566579818726,
        pitch=0.6173566579818726, yaw=0.6173566579818726, status=0, format="json_v3.3")


def test_doc_responses() -> None:
    assert one_json(v.GET_CONFIG) == Response(
        "get_config", True, "", {"speed_of_sound": 1475.0, "acoustic_enabled": True,
                                 "dark_mode_enabled": False, "mounting_rotation_offset": 20.0,
                                 "range_mode": "auto", "periodic_cycling_enabled": True},
        "json_v3.3")
    assert one_json(v.SET_CONFIG) == Response("set_config", True, "", None, "json_v3.3")
    assert one_json(v.SET_TIME_MANUAL) == Response(
        "set_time_manual", False, "Manual time not allowed when NTP is synchronized", None,
        "json_v3.3")
    info = one_json(v.VERSION_INFO)
    assert isinstance(info, Response)
    assert info.result == {
        "chipid": "0xf1440c09140b04", "hardware_revision": 4, "product_id": 21035,
        "product_name": "DVL A50", "variant": "standard", "version_short": "2.7.2",
        "version": "2.7.2 (v2.7.1b-10-g44e26c7.2026-05-29T12:51:02.882778)", "is_ready": True}
    sync = one_json(v.FORCE_SYNC)
    assert isinstance(sync, Response)
    assert sync.success is True
    assert sync.result["success"] is False
    assert sync.result["message"] == "NTP force-sync not successful within timeout"
    assert sync.result["status"] == {"system_time": "2026-04-20T09:04:13Z",
                                     "ntp_synced": False, "ntp_synced_to": "",
                                     "ntp_seconds_since_last_sync": None}


def test_doc_commands() -> None:
    got = [one_json(c) for c in v.COMMANDS]
    assert got == [
        Command("get_config"),
        Command("set_config", {"speed_of_sound": 1480}),
        Command("set_config", {"range_mode": "wt"}),
        Command("set_time_manual", {"now": "2026-04-20T09:04:13Z"}),
        Command("force_sync_ntp", {"timeout_seconds": 10}),
    ]


def test_doc_json_stream_split_invariant() -> None:
    data = b"\r\n".join(v.DOC_JSON) + b"\r\n"
    assert len(assert_split_invariant(Decoder, data)) == 7


def test_wrz() -> None:
    assert one_serial(v.WRZ) == VelocityReport(
        vx=0.120, vy=-0.400, vz=2.000, velocity_valid=True, altitude=1.30, fom=1.855,
        covariance=((1e-07, 0.0, 1.4), (0.0, 1.2, 0.0), (0.2, 0.0, 1e09)),
        time_of_validity=7, time_of_transmission=14, time=123.00, status=1)


def test_wru() -> None:
    got = [one_serial(line) for line in (*v.WRU, v.WRU_REAL)]
    assert got == [Transducer(0, 0.070, 1.10, -40.0, -95.0), Transducer(1, -0.500, 1.25, -62.0,
                   -104.0), Transducer(2, 2.200, 1.40, -56.0, -98.0),
                   Transducer(3, 1.800, 1.35, -58.0, -96.0),
                   Transducer(0, -0.005, 0.06, -37.0, -83.0)]
    assert all(t.beam_valid is None for t in got)  # §6: wru has no beam_valid


def test_wrp() -> None:
    got = [one_serial(line) for line in v.WRP]
    expect = [(49056.809, 0.41, 0.15, 0), (49057.269, 0.39, 0.18, 0),
              (49056.809, 0.41, 0.15, 1), (49057.269, 0.39, 0.18, 1)]
    for m, (ts, x, y, status) in zip(got, expect, strict=True):
        assert m == PositionLocal(ts=ts, x=x, y=y, z=1.23, std=0.4, roll=53.9, pitch=13.0,
                                  yaw=19.3, status=status)


def test_wrx() -> None:
    got = [one_serial(line) for line in v.WRX]
    expect = [(112.83, 0.007, 0.017, 0.006, 0.0, 0.93, True, 0),
              (140.43, 0.008, 0.021, 0.012, 0.0, 0.92, True, 0),
              (118.47, 0.009, 0.020, 0.013, 0.0, 0.92, True, 0),
              (1075.51, 0.0, 0.0, 0.0, 2.707, -1.0, False, 1),
              (1249.29, 0.0, 0.0, 0.0, 2.707, -1.0, False, 1),
              (1164.94, 0.0, 0.0, 0.0, 2.707, -1.0, False, 1)]
    for m, (t, vx, vy, vz, fom, alt, valid, status) in zip(got, expect, strict=True):
        assert m == VelocityReport(vx=vx, vy=vy, vz=vz, velocity_valid=valid, time=t, fom=fom,
                                   altitude=alt, status=status)
    assert one_serial(v.WRX7) == VelocityReport(
        vx=0.05, vy=0.01, vz=0.001, velocity_valid=True, time=125.0, fom=0.5, altitude=0.1)


def test_wrt() -> None:
    got = [one_serial(line) for line in v.WRT]
    assert got == [BeamDistances((15.0, 15.2, 14.9, 14.2)), BeamDistances((14.9, 15.1, 14.8, 14.1)),
                   BeamDistances((14.9, 15.1, 14.8, -1.0)), BeamDistances((15.0, 15.2, 14.9, -1.0))]


def test_wrc_four_field_config() -> None:
    m = one_serial(v.WRC)
    assert m == SerialReply("c", ("1480", "20", "n", "y"))
    assert config_from_reply(m) == {"speed_of_sound": 1480, "mounting_rotation_offset": 20,
                                    "acoustic_enabled": False, "dark_mode_enabled": True}


@pytest.mark.parametrize("line", [v.WRS_BAD, v.WRX7_BAD])
def test_bad_crc_vectors_are_checksum_errors(line: bytes) -> None:
    ev = one_serial(line)
    assert isinstance(ev, FrameError)
    assert ev.kind == "checksum"
    assert ev.skipped == len(line) + 1  # the line and its terminator (CR; LF is blank)


def test_wrs_with_corrected_crc_is_water_velocity() -> None:
    assert one_serial(v.WRS_FIXED) == VelocityReport(
        vx=0.120, vy=-0.400, vz=2.000, velocity_valid=True, fom=1.855,
        covariance=((1e-07, 0.0, 1.4), (0.0, 1.2, 0.0), (0.2, 0.0, 1e09)),
        time_of_validity=7, time_of_transmission=14, time=123.0, status=1, water=True)


def test_time_status_without_crc() -> None:
    assert one_serial(v.TIME_STATUS) == SerialReply("s", ("1776409079", "0", "", ""))
    strict = SerialDecoder(require_crc=True)
    strict.receive_data(v.TIME_STATUS + b"\n")
    ev = strict.next_event()
    assert isinstance(ev, FrameError)
    assert ev.kind == "checksum"


def test_bogus_is_kept_unknown() -> None:
    assert one_serial(v.BOGUS) == UnknownLine("wrbogous")


def test_command_and_reply_lines() -> None:
    assert [one_serial(c) for c in v.COMMAND_LINES] == [
        Command("get_protocol_version"), Command("get_config"), Command("reset_dead_reckoning"),
        Command("calibrate_gyro"), Command("trigger_ping"),
        Command("set_serial_protocol", {"protocol": 3}),
        Command("set_config", {"dark_mode_enabled": True})]
    replies = [one_serial(r) for r in v.REPLY_LINES]
    assert replies == [SerialReply("a"), SerialReply("n"), SerialReply("?"), SerialReply("!")]
    assert [r.success for r in replies] == [True, False, False, False]


def test_serial_stream_split_invariant() -> None:
    lines = (v.WRZ, *v.WRU, *v.WRP, *v.WRX, *v.WRT, v.WRC, v.WRS_BAD, v.WRU_REAL, v.WRX7,
             v.WRX7_BAD, v.BOGUS, *v.COMMAND_LINES, *v.REPLY_LINES)
    got = assert_split_invariant(SerialDecoder, b"\r\n".join(lines) + b"\n")
    assert len(got) == len(lines) - 2
