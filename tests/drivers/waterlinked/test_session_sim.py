"""Session <-> simulated DVL over bytes (sans-IO pair, after h11's ConnectionPair)."""

from __future__ import annotations

import json

import pytest

from drivers.waterlinked import (
    Command,
    Decoder,
    PositionLocal,
    Response,
    Session,
    SimDvl,
    State,
    VelocityReport,
    encode,
)
from tests.drivers.harness import chunked, decode_all

WANTED = {"speed_of_sound": 1480, "mounting_rotation_offset": 180.0, "range_mode": "auto",
          "periodic_cycling_enabled": False}


def pump(session: Session, sim: SimDvl, out: list[bytes], now: float = 0.0,
         chunk: int = 5) -> None:
    """Carry bytes both ways, in small chunks, until nobody has anything to say."""
    dec = Decoder()
    while out:
        reply = b"".join(sim.receive_data(piece, now) for b in out for piece in chunked(b, chunk))
        out = []
        for piece in chunked(reply, chunk):
            dec.receive_data(piece)
            while (ev := dec.next_event()) is not None:
                out += session.handle(ev, now)


def test_configure_plan_reaches_ready() -> None:
    sim, session = SimDvl(), Session(WANTED)
    pump(session, sim, session.connect(0.0))
    assert session.state is State.READY
    assert list(sim.commands) == ["get_config", "get_version_info", "set_config", "get_config"]
    assert session.version["product_name"] == "DVL A125"
    assert session.config["speed_of_sound"] == 1480.0
    assert session.config["periodic_cycling_enabled"] is False
    assert session.next_deadline() is None


def test_set_config_refused_fails_session() -> None:
    sim, session = SimDvl(), Session({"speed_of_sound": 5000})
    pump(session, sim, session.connect(0.0))
    assert session.state is State.FAILED
    assert "set_config failed" in session.error_message
    assert "1000-2000" in session.error_message


def test_old_firmware_without_version_info_still_configures() -> None:
    sim, session = SimDvl(), Session(WANTED)
    del sim._handlers["get_version_info"]  # firmware before 2.7.2
    pump(session, sim, session.connect(0.0))
    assert session.state is State.READY
    assert session.version == {}


def test_config_read_back_mismatch_fails() -> None:
    sim, session = SimDvl(), Session({"range_mode": "=2"})
    sim._handlers["set_config"] = lambda p, now: ("", None)  # claims success, changes nothing
    pump(session, sim, session.connect(0.0))
    assert session.state is State.FAILED
    assert session.error_message == "config not applied: range_mode"


def test_timeout_fails_and_deadline_reported() -> None:
    session = Session()
    (first,) = session.connect(100.0)
    assert json.loads(first) == {"command": "get_config"}
    assert session.next_deadline() == 105.0
    assert session.handle(None, 104.9) == []
    assert session.state is State.STARTING
    assert session.handle(None, 105.0) == []
    assert session.state is State.FAILED
    assert "no response to get_config" in session.error_message


def test_calibrate_gyro_gets_a_long_timeout_and_user_results() -> None:
    sim, session = SimDvl(), Session(version_info=False)
    pump(session, sim, session.connect(0.0))
    assert session.state is State.READY
    (sent,) = session.request(Command("calibrate_gyro"), 10.0)
    assert session.next_deadline() == 30.0  # notes §11: >= 20 s
    assert session.request(Command("reset_dead_reckoning"), 10.0) == []  # one in flight
    pump(session, sim, [sent], 11.0)
    assert [r.response_to for r in session.results] == ["calibrate_gyro",
                                                        "reset_dead_reckoning"]
    assert (sim.gyro_calibrations, sim.dr_resets) == (1, 1)


def test_unexpected_response_and_reports_ignored() -> None:
    session = Session(version_info=False)
    session.connect(0.0)
    assert session.handle(Response("set_config", True), 1.0) == []
    assert session.unexpected == 1
    assert session.handle(VelocityReport(0, 0, 0, True), 1.0) == []
    assert session.state is State.STARTING
    session.disconnect()
    assert session.state is State.IDLE


def responses(sim: SimDvl, *cmds: Command, now: float = 0.0) -> list[Response]:
    return decode_all(Decoder, [sim.receive_data(b"".join(encode(c) for c in cmds), now)])


def test_sim_answers_like_an_a125() -> None:
    sim = SimDvl()
    (info,) = responses(sim, Command("get_version_info"))
    assert info.success is True
    assert info.result["product_name"] == "DVL A125"
    assert info.format == "json_v3.1"
    (unknown,) = responses(sim, Command("fly_to_moon"))
    assert unknown.success is False
    assert unknown.error_message
    assert unknown.result is None


def test_sim_command_without_newline() -> None:
    sim = SimDvl()
    out = sim.receive_data(b'{"command": "get_config"}')
    (resp,) = decode_all(Decoder, [out])
    assert resp.result == sim.config


def test_sim_trigger_ping_rules() -> None:
    sim = SimDvl()
    (r,) = responses(sim, Command("trigger_ping"))
    assert r.success is False  # acoustics still on
    responses(sim, Command("set_config", {"acoustic_enabled": False}))
    got = responses(sim, *[Command("trigger_ping")] * 16)
    assert [x.success for x in got] == [True] * 15 + [False]  # queue of 15


def test_sim_time_commands() -> None:
    sim = SimDvl()
    sim.ntp_synced = True
    manual, status, sync = responses(
        sim, Command("set_time_manual", {"now": "2026-04-20T09:04:13Z"}),
        Command("get_time_status"), Command("force_sync_ntp", {"timeout_seconds": 10}),
        now=1776675853.0)
    assert manual.error_message == "Manual time not allowed when NTP is synchronized"
    assert status.result["system_time"] == "2026-04-20T09:04:13Z"
    assert sync.success is True
    assert sync.result["success"] is True


@pytest.mark.parametrize("fmt", ["json_v1", "json_v2", "json_v3.1", "json_v3.3"])
def test_sim_reports_in_each_format(fmt: str) -> None:
    sim = SimDvl(fmt)
    data = sim.velocity(0.5, 0.0, 0.01, tov_us=1776409079000000, altitude=10.0) + \
        sim.position(1.0, 2.0, 3.0, ts=1776409079.0)
    vel, pos = decode_all(Decoder, [data])
    assert isinstance(vel, VelocityReport)
    assert isinstance(pos, PositionLocal)
    assert vel.format == pos.format == fmt
    assert (vel.time_of_validity is None) == (fmt in ("json_v1", "json_v2"))
    assert (b'"type"' in data) == (fmt != "json_v1")


def test_sim_water_tracking_reports() -> None:
    sim = SimDvl("json_v3.2")
    responses(sim, Command("set_config", {"range_mode": "wt"}))
    (vel,) = decode_all(Decoder, [sim.velocity(0.2, 0.0, 0.0, tov_us=1, altitude=3.0)])
    assert vel.water is True
    assert vel.altitude is None
