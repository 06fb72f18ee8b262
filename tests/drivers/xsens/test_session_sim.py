"""Start-up session against the simulated MTi, in memory, with manual time."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from drivers.xsens import (
    Baudrate,
    Decoder,
    DeviceID,
    Error,
    FirmwareRev,
    GoToConfig,
    GoToMeasurementAck,
    MTData2,
    OutputConfiguration,
    ProductCode,
    Quaternion,
    ReqBaudrate,
    ReqDID,
    ReqFWRev,
    ReqProductCode,
    Reset,
    ResetAck,
    SampleTimeFine,
    SetBaudrate,
    SetOutputConfiguration,
    Unknown,
    WakeUp,
    encode,
)
from drivers.xsens.session import StartupSession, State
from drivers.xsens.sim import SimulatedMTi
from tests.drivers.harness import decode_all, messages

AHRS = [(0x1020, 0xFFFF), (0x1060, 0xFFFF), (0x2010, 100), (0x4020, 100), (0x8020, 100),
        (0xC020, 100), (0xE020, 0xFFFF)]
Link = Callable[[bytes], bytes]


def run(session: StartupSession, sim: SimulatedMTi, first: bytes, now: float = 0.0,
        link: Link = lambda b: b, until: float = 5.0) -> float:
    """Shuttle bytes both ways, advancing manual time to each deadline."""
    host = Decoder()
    to_dev = [first]
    while now < until and not (session.done or session.failed):
        reply = b"".join(sim.receive(link(b), now) for b in to_dev)
        to_dev = []
        host.receive_data(reply)
        for ev in messages(list(host.events())):
            to_dev += session.handle(ev, now)
        if not to_dev:
            deadline = session.next_deadline()
            if deadline is None:
                break
            now = max(now, deadline)
            to_dev = session.poll(now)
    return now


def test_wakeup_then_full_startup() -> None:
    sim, session = SimulatedMTi(), StartupSession(AHRS)
    wake = sim.power_on(0.0)
    assert decode_all(Decoder, [wake]) == [WakeUp()]
    session.start(0.0)  # bytes dropped: the device is still booting in this story
    out = session.handle(WakeUp(), 0.01)
    assert out[0] == bytes.fromhex("FAFF3F00C2")
    assert out[1] == encode(GoToConfig())
    run(session, sim, b"".join(out), now=0.01)
    assert session.state is State.RUNNING
    assert session.reason is None
    assert sim.state == "measurement"
    assert session.applied == tuple(AHRS)
    assert session.adjusted == []
    frame = sim.measurement(1.25, quaternion=(1, 0, 0, 0), acc=(0, 0, 9.81), gyr=(0, 0, 0),
                            mag=(1, 0, 0), status_word=3)
    (msg,) = decode_all(Decoder, [frame])
    assert isinstance(msg, MTData2)
    assert [p.xdi for p in msg.packets] == [x for x, _ in AHRS]
    assert msg.get(SampleTimeFine) == SampleTimeFine(12500)
    assert msg.get(Quaternion) == Quaternion(1.0, 0.0, 0.0, 0.0)


def test_startup_while_device_streams() -> None:
    sim, session = SimulatedMTi(), StartupSession(AHRS)
    sim.power_on(0.0)
    sim.poll(0.6)  # no WakeUpAck in 500 ms -> Measurement (LLCP p.10)
    assert sim.state == "measurement"
    stream = sim.measurement(0.6, quaternion=(1, 0, 0, 0))
    (msg,) = decode_all(Decoder, [stream])
    assert session.start(0.6) == encode(GoToConfig())
    assert session.handle(msg, 0.61) == []  # MTData2 while waiting: ignored
    run(session, sim, encode(GoToConfig()), now=0.61)
    assert session.done


def test_device_never_answers_fails_with_reason() -> None:
    session = StartupSession(AHRS, config_timeout_s=0.2, config_retries=4)
    session.start(10.0)
    sent = 1
    while (d := session.next_deadline()) is not None:
        sent += len(session.poll(d))
    assert session.failed
    assert sent == 4
    assert session.reason == "no answer to GoToConfig after 4 tries"
    assert session.poll(100.0) == []
    assert session.handle(WakeUp(), 100.0) == []


def test_device_error_reply_fails() -> None:
    sim, session = SimulatedMTi(), StartupSession([(0x7770, 100)])  # unknown XDI
    sim.power_on(0.0)
    run(session, sim, session.start(0.0))
    assert session.failed
    assert session.reason == ("device replied Error 33 (InvalidParameter) "
                              "to SetOutputConfiguration")


def test_ack_with_other_xdis_fails_and_rate_change_is_recorded() -> None:
    s = StartupSession([(0x2010, 100), (0x3010, 100)])
    s.start(0.0)
    s.handle(messages(decode_all(Decoder, [bytes.fromhex("FAFF3100D0")]))[0], 0.0)
    assert s.state is State.OUTPUT
    s.handle(OutputConfiguration([(0x2010, 100), (0x3010, 50)]), 0.1)
    assert s.state is State.MEASURE
    assert s.adjusted == [(0x3010, 100, 50)]
    s2 = StartupSession([(0x2010, 100)])
    s2.start(0.0)
    s2.handle(messages(decode_all(Decoder, [bytes.fromhex("FAFF3100D0")]))[0], 0.0)
    s2.handle(OutputConfiguration([(0x2014, 100)]), 0.1)
    assert s2.failed
    assert "not applied" in (s2.reason or "")


def test_retries_recover_over_a_lossy_link() -> None:
    sim, session = SimulatedMTi(), StartupSession(AHRS)
    sim.power_on(0.0)
    sim.poll(1.0)
    dropped = {"n": 0}

    def lossy(b: bytes) -> bytes:  # corrupt the first two host transmissions
        dropped["n"] += 1
        return bytes([b[0], b[1] ^ 0x10, *b[2:]]) if dropped["n"] <= 2 else b

    run(session, sim, session.start(1.0), now=1.0, link=lossy)
    assert session.done
    assert sim.errors  # the device saw the damaged frames as FrameErrors


def test_sim_replies_to_requests() -> None:
    sim = SimulatedMTi()
    sim.power_on(0.0)
    sim.receive(encode(GoToConfig()), 0.1)
    reqs = [ReqDID(), ReqProductCode(), ReqFWRev(), ReqBaudrate(), Unknown(0x77, 0xFF, b""),
            SetBaudrate(0x55), SetBaudrate(0x80), ReqDID(bid=0x01)]
    got = decode_all(Decoder, [sim.receive(b"".join(map(encode, reqs)), 0.2)])
    assert got[:4] == [DeviceID(0x077010E6), ProductCode("MTi-G-710"),
                       FirmwareRev(1, 8, 2, 37, 70964), Baudrate(0x02)]
    assert got[4] == Error(4)
    assert got[5] == Error(32)
    assert got[7] == DeviceID(0x077010E6, bid=0x01)  # replies with the addressed BID
    assert sim.baud_code == 0x02
    assert sim.pending_baud == 0x80
    reset = decode_all(Decoder, [sim.receive(encode(Reset()), 0.3)])
    assert reset == [ResetAck(), WakeUp()]
    assert sim.baud_code == 0x80


def test_sim_echoes_applied_output_and_rejects_in_measurement() -> None:
    sim = SimulatedMTi()
    sim.power_on(0.0)
    sim.receive(encode(GoToConfig()), 0.1)
    ack = decode_all(Decoder, [sim.receive(encode(SetOutputConfiguration(
        [(0x1020, 5), (0x2010, 0), (0xE020, 100)])), 0.2)])
    assert ack == [OutputConfiguration([(0x1020, 0xFFFF), (0x2010, 0xFFFF), (0xE020, 0xFFFF)])]
    assert sim.measurement(0.3) == b""  # still in Config
    sim.receive(encode(Unknown(0x10, 0xFF, b"")), 0.4)
    assert sim.state == "measurement"
    assert decode_all(Decoder, [sim.receive(encode(ReqDID()), 0.5)]) == [Error(4)]
    assert decode_all(Decoder, [sim.receive(encode(Unknown(0x10, 0xFF, b"")), 0.5)]) == [
        Error(4)]


@pytest.mark.parametrize("n", [1, 3])
def test_sim_measurement_counter_counts(n: int) -> None:
    sim = SimulatedMTi()
    sim.power_on(0.0)
    frames = b"".join(sim.measurement(0.5 + k / 100) for k in range(n))
    got = decode_all(Decoder, [frames])
    assert [m.packets[0].counter for m in got] == list(range(n))  # type: ignore[attr-defined]
    assert not any(isinstance(m, GoToMeasurementAck) for m in got)
