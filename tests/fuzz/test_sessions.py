"""Sessions and device sims fed what the outside world can send.

A session's ``handle`` sees every message its decoder can produce, so the input
here is *decoded random frames*: valid framing (checksum, CRC, JSON) around
random payloads, decoded by the real decoder, mixed with the capture messages,
FrameErrors and timer ticks, at random (non-decreasing) times. A sim's command
parser gets random bytes and validly framed random commands. Invariants: no
exception, and every byte either side answers is a clean frame for the other
side's decoder (no FrameError), so a fuzzed peer can never make us emit garbage.
"""

from __future__ import annotations

import json
import math
from typing import Any

from hypothesis import given
from hypothesis import strategies as st

import drivers.seatrac as sea
import drivers.waterlinked as wl
import drivers.xsens as xs
from drivers._core import FrameError
from drivers.seatrac.framing import frame_line
from drivers.seatrac.session import HostSession, SessionConfig
from drivers.seatrac.sim import SimBeacon
from drivers.waterlinked.session import Session as DvlSession
from drivers.xsens import mids
from drivers.xsens.framing import build_frame
from drivers.xsens.session import StartupSession, State
from drivers.xsens.sim import DEFAULT_OUTPUT, SimulatedMTi
from tests.fuzz.corpus import FUZZ, seatrac_host_samples, wl_json_samples, xsens_samples

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**40), 2**40)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=10), inner,
                                                                 max_size=4),
    max_leaves=12)
steps = st.floats(0.0, 5.0) | st.sampled_from([0.0, 1e-3, 0.2, 0.5, 30.0])


def decode_clean(dec: Any, data: bytes) -> list[Any]:
    """Decode what a session or sim sent; it must be only whole, valid frames."""
    if not data:
        return []  # nothing sent (b"" would mean end of stream to the decoder)
    dec.receive_data(data)
    events = list(iter(dec.next_event, None))
    assert not [e for e in events if isinstance(e, FrameError)], (data, events)
    return events


def decode_events(dec_factory: Any, data: bytes) -> list[Any]:
    dec = dec_factory()
    dec.receive_data(data)
    dec.receive_data(b"")
    return list(iter(dec.next_event, None))


# --------------------------------------------------------------------------- random frames

XSENS_MIDS = [mids.WAKE_UP, mids.GO_TO_CONFIG_ACK, mids.GO_TO_MEASUREMENT_ACK, mids.ERROR,
              mids.OUTPUT_CONFIGURATION_ACK, mids.MTDATA2, mids.DEVICE_ID, mids.RESET_ACK,
              mids.BAUDRATE_ACK, mids.FIRMWARE_REV, mids.PRODUCT_CODE]
XSENS_HOST_MIDS = [mids.REQ_DID, mids.GO_TO_MEASUREMENT, mids.REQ_FW_REV, mids.BAUDRATE,
                   mids.REQ_PRODUCT_CODE, mids.GO_TO_CONFIG, mids.WAKE_UP_ACK, mids.RESET,
                   mids.OUTPUT_CONFIGURATION, 0x00, 0x7F]


@st.composite
def xsens_frames(draw: st.DrawFn, mid_pool: list[int]) -> bytes:
    """A valid Xbus frame with a known MID and a random payload (often a plausible size)."""
    mid = draw(st.sampled_from(mid_pool) | st.integers(0, 255))
    size = draw(st.sampled_from([0, 1, 2, 4, 8, 28]) | st.integers(0, 300))
    return build_frame(mid, draw(st.binary(min_size=size, max_size=size)),
                       draw(st.sampled_from([0xFF, 0x01])))


@st.composite
def seatrac_frames(draw: st.DrawFn, sync: bytes) -> bytes:
    """A valid SeaTrac line (CRC right) with a known CID and a random payload."""
    table = sea.RESPONSES if sync == b"$" else sea.COMMANDS
    cid = draw(st.sampled_from(sorted(table)) | st.integers(0, 255))
    return frame_line(sync, bytes((cid,)) + draw(st.binary(max_size=120)))


@st.composite
def dvl_lines(draw: st.DrawFn, commands: bool) -> bytes:
    """One JSON line: a response/report with random fields, or a random command."""
    if commands:
        obj: dict[str, Any] = {"command": draw(st.sampled_from(
            ["get_config", "set_config", "trigger_ping", "set_time_ntp", "set_time_manual",
             "force_sync_ntp", "get_time_status", "calibrate_gyro", "reset_dead_reckoning",
             "get_version_info", "get_time_ntp"]) | st.text(max_size=8))}
        if draw(st.booleans()):
            obj["parameters"] = draw(json_values)
    else:
        obj = {"type": draw(st.sampled_from(["response", "velocity", "position_local"])),
               "response_to": draw(st.sampled_from(["get_config", "set_config",
                                                    "get_version_info"])),
               "success": draw(st.booleans() | json_values), "error_message": draw(json_values),
               "result": draw(json_values), "format": "json_v3.1"}
    for key in draw(st.lists(st.sampled_from(sorted(obj)), max_size=2)):
        obj[key] = draw(json_values)  # wrong types on known keys
    return json.dumps(obj).encode() + b"\n"


def events_of(frames: list[bytes], factory: Any) -> list[Any]:
    return [e for f in frames for e in decode_events(factory, f)]


# --------------------------------------------------------------------------- sessions

@FUZZ
@given(st.lists(st.tuples(steps, st.booleans(), st.one_of(
    st.sampled_from(xsens_samples()), st.just(xs.GoToConfigAck()),
    st.just(xs.GoToMeasurementAck()), st.just(xs.OutputConfiguration(DEFAULT_OUTPUT)),
    st.builds(xs.Error, st.integers(0, 255)), st.just(xs.WakeUp()),
    xsens_frames(XSENS_MIDS))), max_size=40))
def test_xsens_session_handles_any_decoded_message(ops: list[tuple[float, bool, Any]]) -> None:
    """``StartupSession.handle``/``poll`` never raise and only ever send clean frames."""
    session = StartupSession(DEFAULT_OUTPUT)
    check = xs.Decoder(bids=None)
    now = 0.0
    decode_clean(check, session.start(now))
    for dt, tick, item in ops:
        now += dt
        msgs = [item] if not isinstance(item, bytes) else [
            e for e in decode_events(xs.Decoder, item) if not isinstance(e, FrameError)]
        for msg in msgs:
            out = session.poll(now) if tick else session.handle(msg, now)
            assert isinstance(out, list)
            for frame in out:
                decode_clean(check, frame)
        assert isinstance(session.state, State)
        assert session.failed == (session.reason is not None)


@FUZZ
@given(st.lists(st.tuples(steps, st.integers(0, 5), st.one_of(
    st.sampled_from(wl_json_samples()), dvl_lines(commands=False),
    st.builds(FrameError, st.sampled_from(["garbage", "malformed"]), st.integers(1, 99)))),
    max_size=40))
def test_dvl_session_handles_any_decoded_event(ops: list[tuple[float, int, Any]]) -> None:
    """DVL ``Session.handle`` (messages, FrameErrors, ticks) never raises; sends commands."""
    session = DvlSession(wanted={"speed_of_sound": 1475.0, "range_mode": "auto"})
    check = wl.Decoder()
    now = 0.0
    sent = session.connect(now)
    for dt, op, item in ops:
        now += dt
        if op == 0:
            sent = session.handle(None, now)
        elif op == 1:
            session.disconnect()
            sent = session.connect(now)
        elif op == 2:
            sent = session.request(wl.Command("get_config"), now)
        else:
            evs = decode_events(wl.Decoder, item) if isinstance(item, bytes) else [item]
            sent = [b for ev in evs for b in session.handle(ev, now)]
        for frame in sent:
            assert all(isinstance(c, wl.Command) for c in decode_clean(check, frame))
        assert session.state in type(session.state)
        assert len(session.results) <= 32


@FUZZ
@given(st.integers(1, 15), st.sampled_from(["ping", "nav"]),
       st.lists(st.tuples(steps, st.booleans(), st.one_of(
           st.sampled_from(seatrac_host_samples()), seatrac_frames(b"$"))), max_size=40))
def test_seatrac_session_handles_any_decoded_message(beacon: int, mode: str,
                                                     ops: list[tuple[float, bool, Any]]) -> None:
    """SeaTrac ``HostSession.handle``/``poll`` never raise and send only clean commands."""
    session = HostSession(SessionConfig(beacon_id=beacon, mode=mode))  # type: ignore[arg-type]
    check = sea.Decoder("beacon")
    now = 0.0
    for dt, tick, item in ops:
        now += dt
        evs = decode_events(sea.Decoder, item) if isinstance(item, bytes) else [item]
        for ev in evs:
            out = session.poll(now) if tick else session.handle(ev, now)
            for frame in out:
                decode_clean(check, frame)
        deadline = session.next_deadline()
        assert not math.isnan(deadline)
        assert len(session.pop_fixes()) <= 16


# --------------------------------------------------------------------------- sims

@FUZZ
@given(st.lists(st.tuples(steps, st.one_of(st.binary(max_size=64),
                                           xsens_frames(XSENS_HOST_MIDS))), max_size=30),
       st.integers(1, 64))
def test_xsens_sim_parses_any_host_bytes(ops: list[tuple[float, bytes]], chunk: int) -> None:
    """The simulated MTi answers any host bytes with clean frames, and never raises."""
    sim = SimulatedMTi()
    check = xs.Decoder(bids=None)
    now = 0.0
    decode_clean(check, sim.power_on(now))
    for dt, data in ops:
        now += dt
        for i in range(0, len(data), chunk):
            decode_clean(check, sim.receive(data[i : i + chunk], now))
        decode_clean(check, sim.measurement(now, acc=(0.0, 0.0, 9.8), gyr=(0.0, 0.0, 0.0)))


@FUZZ
@given(st.lists(st.tuples(steps, st.one_of(st.binary(min_size=1, max_size=64),
                                           dvl_lines(commands=True))), max_size=20))
def test_dvl_sim_parses_any_host_bytes(ops: list[tuple[float, bytes]]) -> None:
    """The simulated DVL answers any host bytes with clean JSON responses.

    Empty chunks are left out: ``SimDvl.receive_data(b"")`` is end of stream (its
    decoder then refuses more data), unlike ``SimBeacon.feed(b"")``, a no-op.
    """
    sim = wl.SimDvl()
    check = wl.Decoder()
    now = 1.7e9
    for dt, data in ops:
        now += dt
        for ev in decode_clean(check, sim.receive_data(data, now)):
            assert isinstance(ev, wl.Response)


@FUZZ
@given(st.lists(st.tuples(steps, st.one_of(st.binary(max_size=64), seatrac_frames(b"#"))),
                max_size=30))
def test_seatrac_sim_parses_any_host_bytes(ops: list[tuple[float, bytes]]) -> None:
    """The simulated beacon answers any host bytes (and later polls) with clean frames."""
    sim = SimBeacon()
    check = sea.Decoder()
    now = 0.0
    for dt, data in ops:
        now += dt
        decode_clean(check, sim.feed(data, now))
        decode_clean(check, sim.poll(now))
