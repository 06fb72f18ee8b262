"""navd.sinks: UDP sender, NMEA/JSON sinks over real loopback sockets, fan-out, gating."""

from __future__ import annotations

import dataclasses
import json
import socket
from collections.abc import Iterator

import pynmea2
import pytest

from navd.config import JsonUdpOutput, NmeaUdpOutput
from navd.fusion.solution import SensorTable
from navd.sinks import FanOut, RateGate, build_sinks
from navd.sinks.base import flag_names, has_flag, predicted
from navd.sinks.json_feed import JsonUdpSink, feed_document, sensor_entry
from navd.sinks.udp import NmeaUdpSink, UdpSender
from tests.daemon.conftest import UTC_T, FakeSolution, Flags


@pytest.fixture
def receiver() -> Iterator[socket.socket]:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(2.0)  # a deadline on a real event, not a sleep
    yield sock
    sock.close()


def _recv_all(sock: socket.socket, n: int) -> list[bytes]:
    return [sock.recv(65536) for _ in range(n)]


def test_rate_gate_keeps_the_grid_and_restarts_after_stall() -> None:
    gate = RateGate(10.0)
    fired = [t for t in (i * 0.02 for i in range(51)) if gate.due(t)]  # 50 Hz for 1 s
    assert fired == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
    assert gate.due(5.0)  # after a stall: fire now, then keep the new grid
    assert not gate.due(5.05)
    assert gate.due(5.1)
    with pytest.raises(ValueError, match="rate_hz"):
        RateGate(0)


def test_nmea_sink_one_sentence_per_datagram(receiver: socket.socket,
                                             solution: FakeSolution) -> None:
    port = receiver.getsockname()[1]
    cfg = NmeaUdpOutput(host="127.0.0.1", port=port, rate_hz=10, profile="strict")
    sink = NmeaUdpSink(cfg, utc=lambda: UTC_T)
    sink.emit(solution, solution.t)
    sink.emit(solution, solution.t + 0.02)  # not due yet at 10 Hz
    datagrams = _recv_all(receiver, 6)
    kinds = [pynmea2.parse(d.decode().strip(), check=True).sentence_type for d in datagrams]
    assert kinds == ["GGA", "RMC", "VTG", "HDT", "GST", "ZDA"]
    assert all(d.endswith(b"\r\n") and d.count(b"$") == 1 for d in datagrams)
    assert sink.stats.datagrams_sent == 6
    assert sink.epochs_sent == 1
    sink.close()
    sink.close()  # idempotent


def test_nmea_sink_predicts_to_time_of_sending(receiver: socket.socket,
                                               solution: FakeSolution) -> None:
    port = receiver.getsockname()[1]
    cfg = NmeaUdpOutput(port=port, sentences=("GGA",))
    asked: list[float] = []

    def predict(t: float) -> FakeSolution:
        asked.append(t)
        return FakeSolution(t=t, lat_deg=10.0, lon_deg=20.0)

    sink = NmeaUdpSink(cfg, predict=predict, utc=lambda: UTC_T)
    sink.emit(solution, 123.25)
    gga = pynmea2.parse(receiver.recv(1000).decode().strip())
    assert asked == [123.25]
    assert gga.latitude == pytest.approx(10.0)
    assert gga.longitude == pytest.approx(20.0)
    sink.close()


def test_constant_velocity_extrapolation_without_predictor(solution: FakeSolution) -> None:
    later = predicted(solution, solution.t + 0.5, None)
    dn = solution.vn_m_s * 0.5
    assert later.t == solution.t + 0.5
    assert (later.lat_deg - solution.lat_deg) * 111_320 == pytest.approx(dn, rel=0.01)
    assert later.lon_deg > solution.lon_deg  # moving east
    assert later.yaw_deg == solution.yaw_deg  # everything else passes through
    assert later.north_m == pytest.approx(solution.north_m + dn)
    assert predicted(solution, solution.t + 5.0, None) is solution  # too old: unchanged
    assert predicted(solution, solution.t - 1.0, None) is solution


def test_sender_counts_errors_never_raises(receiver: socket.socket,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    port = receiver.getsockname()[1]
    # 255.255.255.255 without SO_BROADCAST: sendto fails with EACCES on every call.
    sender = UdpSender([("255.255.255.255", 9), ("127.0.0.1", port)])
    sender.send([b"a", b"b"])
    assert sender.stats.send_errors == 2
    assert sender.stats.datagrams_sent == 2  # the good destination still got both
    assert _recv_all(receiver, 2) == [b"a", b"b"]

    def no_dns(*_: object, **__: object) -> None:
        raise socket.gaierror(socket.EAI_NONAME, "Name or service not known")

    monkeypatch.setattr(socket, "getaddrinfo", no_dns)
    bad = UdpSender([("vehicle.invalid", 1)])
    bad.send([b"x"])
    assert bad.stats.resolve_errors == 2  # at start, then retried on send
    assert "vehicle.invalid" in bad.stats.last_error
    bad.close()
    bad.send([b"y"])  # closed: silently nothing
    sender.close()


def test_sender_ipv6_loopback() -> None:
    if not socket.has_ipv6:
        pytest.skip("no IPv6 in this kernel")
    try:
        rx = socket.socket(socket.AF_INET6, socket.SOCK_DGRAM)
        rx.bind(("::1", 0))
    except OSError as exc:
        pytest.skip(f"no IPv6 loopback: {exc}")
    rx.settimeout(2.0)
    sender = UdpSender([("::1", rx.getsockname()[1])])
    sender.send([b"six"])
    assert rx.recv(100) == b"six"
    sender.close()
    rx.close()


def test_json_feed_document(solution: FakeSolution, dr_solution: FakeSolution) -> None:
    doc = feed_document(dr_solution, 7, "2024-12-12T10:11:12.345+00:00", {"x": 1})
    assert doc["seq"] == 7
    assert doc["position"]["lat_deg"] == dr_solution.lat_deg
    assert doc["velocity"]["u_m_s"] == dr_solution.u_m_s
    assert doc["attitude"]["yaw_std_deg"] == 0.5
    assert doc["covariance"]["cov_ne_m2"] == 0.3
    assert doc["flags"] == ["DVL_AIDING", "DEAD_RECKONING", "USBL_TIMEOUT"]
    assert doc["flags_value"] == int(dr_solution.flags)
    assert doc["sensors"]["usbl"] == {"state": "rejected", "age_s": 1.5, "rejected": 2}
    assert doc["sensors"]["dvl"]["state"] == "valid"
    assert doc["counters"] == {"x": 1}
    assert doc["ellipse"]["smaj_m"] >= doc["ellipse"]["smin_m"]
    json.dumps(doc, allow_nan=False)
    nan_doc = feed_document(FakeSolution(lat_deg=float("nan"), sensors={}), 0)
    assert nan_doc["position"]["lat_deg"] is None
    json.dumps(nan_doc, allow_nan=False)


@pytest.mark.parametrize(("status", "state"), [
    ("VALID", "valid"), (Flags.DVL_AIDING, "dvl_aiding"), ({"state": "rejected", "n": 3},
                                                           "rejected"),
    ({"age_s": 1.0}, "unknown"), (3, "3")])
def test_sensor_entry_shapes(status: object, state: str) -> None:
    assert sensor_entry(status)["state"] == state


def test_json_sink_over_udp(receiver: socket.socket, solution: FakeSolution) -> None:
    cfg = JsonUdpOutput(host="127.0.0.1", port=receiver.getsockname()[1], rate_hz=5)
    sink = JsonUdpSink(cfg, utc=lambda: UTC_T)
    for i in range(10):  # 50 Hz for 0.18 s: one datagram at 5 Hz
        sink.emit(solution, 100.0 + i * 0.02)
    doc = json.loads(receiver.recv(65536))
    assert doc["type"] == "navd.solution"
    assert doc["utc"] == "2024-12-12T10:11:12.345+00:00"
    assert sink.seq == 1
    sink.close()


def test_json_sink_also_sends_each_epoch_that_used_an_aiding_measurement(
        receiver: socket.socket, solution: FakeSolution) -> None:
    """``on_aiding``: the epoch that fused (or rejected) a DVL report or a USBL fix goes
    out at once, marked ``"aiding"``; IMU samples do not count; the 1 Hz grid stays."""
    cfg = JsonUdpOutput(host="127.0.0.1", port=receiver.getsockname()[1], rate_hz=1)

    def at(t: float, dvl: int, usbl: int, imu: int = 0, dvl_rej: int = 0) -> FakeSolution:
        table = SensorTable(("valid",) * 4, (imu, dvl, usbl, 0), (0, dvl_rej, 0, 0))
        return dataclasses.replace(solution, t=t, sensors=table)

    epochs = [at(0.0, 0, 0), at(0.02, 0, 0, imu=2), at(0.04, 1, 0), at(0.06, 1, 0, imu=6),
              at(0.08, 1, 1), at(0.10, 1, 1, dvl_rej=1), at(0.12, 1, 1, dvl_rej=1),
              at(1.0, 1, 1, dvl_rej=1)]
    sink = JsonUdpSink(cfg, utc=lambda: UTC_T)
    for sol in epochs:
        sink.emit(sol, sol.t)
    docs = [json.loads(d) for d in _recv_all(receiver, 5)]
    assert [(d["t"], d["trigger"]) for d in docs] == [
        (0.0, "rate"), (0.04, "aiding"), (0.08, "aiding"), (0.10, "aiding"), (1.0, "rate")]
    assert docs[1]["sensors"]["dvl"]["accepted"] == 1
    assert sink.seq == 5
    sink.close()

    plain = JsonUdpSink(dataclasses.replace(cfg, on_aiding=False), utc=lambda: UTC_T)
    for sol in epochs:
        plain.emit(sol, sol.t)
    docs = [json.loads(d) for d in _recv_all(receiver, 2)]
    assert [(d["t"], d["trigger"]) for d in docs] == [(0.0, "rate"), (1.0, "rate")]
    assert plain.seq == 2
    plain.close()


def test_fanout_isolates_a_failing_sink(solution: FakeSolution) -> None:
    class Broken:
        closed = False

        def emit(self, solution: object, now: float) -> None:
            raise RuntimeError("bug")

        def close(self) -> None:
            self.closed = True

    got: list[float] = []

    class Good:
        def emit(self, solution: object, now: float) -> None:
            got.append(now)

        def close(self) -> None:
            pass

    broken = Broken()
    fan = FanOut([broken, Good()])
    fan.emit(solution, 1.0)
    fan.emit(solution, 2.0)
    assert got == [1.0, 2.0]
    assert fan.errors == 2
    fan.close()
    assert broken.closed


def test_fanout_wants_an_epoch_when_any_sink_would_send_it(
        receiver: socket.socket, solution: FakeSolution) -> None:
    """The daemon builds a solution only if ``FanOut.wants`` it: exactly the epochs a
    sink then sends, and always for a sink that cannot say (no ``wants``, or a bug)."""
    port = receiver.getsockname()[1]
    nmea = NmeaUdpSink(NmeaUdpOutput(host="127.0.0.1", port=port, rate_hz=10),
                       utc=lambda: UTC_T)
    js = JsonUdpSink(JsonUdpOutput(host="127.0.0.1", port=port, rate_hz=5), utc=lambda: UTC_T)
    fan = FanOut([nmea, js])
    table = SensorTable(("valid",) * 4, (50, 0, 0, 0), (0, 0, 0, 0))  # no aiding yet
    sent: list[float] = []
    for k in range(50):  # 1 s at 50 Hz: aiding counts unchanged
        t = k / 50.0
        if fan.wants(t, 0):
            fan.emit(dataclasses.replace(solution, t=t, sensors=table), t)
            sent.append(t)
            assert not fan.wants(t, 0)  # the send scheduled each gate's next slot
    assert sent == pytest.approx([k / 10.0 for k in range(10)])  # NMEA's 10 Hz grid
    assert js.seq == 5  # and the JSON sink sent on its own 5 Hz one
    assert not fan.wants(0.21, 0)
    assert fan.wants(0.21, 7)  # the JSON sink's on_aiding: a new DVL/USBL count
    fan.close()

    class Opaque:
        def emit(self, solution: object, now: float) -> None:
            pass

        def close(self) -> None:
            pass

    class Buggy(Opaque):
        def wants(self, t: float, aiding_taken: int | None) -> bool:
            raise RuntimeError("bug")

    assert FanOut([Opaque()]).wants(0.21, 0)
    assert FanOut([Buggy()]).wants(0.21, 0)
    assert not FanOut([]).wants(0.21, 0)


def test_build_sinks_from_config(receiver: socket.socket, solution: FakeSolution) -> None:
    port = receiver.getsockname()[1]
    outs = (NmeaUdpOutput(port=port, sentences=("GGA",)), JsonUdpOutput(port=port))
    fan = build_sinks(outs, utc=lambda: UTC_T, origin_height_m=10.0)
    assert [type(s) for s in fan.sinks] == [NmeaUdpSink, JsonUdpSink]
    fan.emit(solution, solution.t)
    first, second = _recv_all(receiver, 2)
    gga = pynmea2.parse(first.decode().strip())
    assert float(gga.altitude) == pytest.approx(10.0 - solution.down_m)
    assert json.loads(second)["seq"] == 0
    fan.close()


def test_flag_helpers() -> None:
    assert flag_names(Flags.DEAD_RECKONING | Flags.USBL_TIMEOUT) == ["DEAD_RECKONING",
                                                                     "USBL_TIMEOUT"]
    assert flag_names(None) == []
    assert has_flag(Flags.DEAD_RECKONING, "DEAD_RECKONING")
    assert not has_flag(Flags.DVL_AIDING, "DEAD_RECKONING")
    assert not has_flag(Flags.DVL_AIDING, "NO_SUCH_FLAG")
    assert not has_flag(5, "DEAD_RECKONING")


def _real_solution(**overrides: object) -> object:
    sol_mod = pytest.importorskip("navd.fusion.solution")
    flags = sol_mod.NavFlags
    status = sol_mod.SensorStatus
    values: dict[str, object] = dict(
        t=10.0, north_m=1.0, east_m=2.0, down_m=3.0, lat_deg=47.5, lon_deg=8.25,
        u_m_s=1.0, v_m_s=0.0, w_m_s=0.0, vn_m_s=1.0, ve_m_s=0.0, roll_deg=0.0,
        pitch_deg=0.0, yaw_deg=90.0, var_n_m2=4.0, var_e_m2=1.0, cov_ne_m2=0.0,
        var_u_m2_s2=0.01, var_v_m2_s2=0.01, var_w_m2_s2=0.01, yaw_std_deg=1.0,
        flags=flags.IMU_OK | flags.DVL_AIDING | flags.DEAD_RECKONING | flags.USBL_TIMEOUT,
        sensors={"imu": status("valid", 100, 0), "dvl": status("valid", 8, 1),
                 "usbl": status("timeout", 3, 2)},
        dr_north_m=1.0, dr_east_m=2.0, usbl_fix=None, heading_bias_deg=None, dvl_scale=None)
    values.update(overrides)
    return sol_mod.NavSolution(**values)


def test_real_navsolution_through_both_sinks() -> None:
    from navd.sinks.nmea import Fix, NmeaEncoder

    sol = _real_solution()
    fix = Fix.from_solution(sol, origin_height_m=0.0)
    assert fix.dead_reckoning
    assert (fix.var_n, fix.var_e, fix.cov_ne) == (4.0, 1.0, 0.0)
    strict = {pynmea2.parse(s.strip()).sentence_type: pynmea2.parse(s.strip())
              for s in NmeaEncoder("strict").encode(fix, UTC_T)}
    assert int(strict["GGA"].gps_qual) == 6
    assert float(strict["GST"].std_dev_latitude) == pytest.approx(2.0)
    assert float(strict["HDT"].heading) == pytest.approx(90.0)
    doc = feed_document(sol, 1)
    assert "DEAD_RECKONING" in doc["flags"]
    assert doc["sensors"]["usbl"] == {"state": "timeout", "accepted": 3, "rejected": 2}
    assert doc["covariance"]["var_n_m2"] == 4.0
    json.dumps(doc, allow_nan=False)


def test_real_navsolution_before_first_usbl_fix_is_no_fix() -> None:
    from navd.sinks.nmea import Fix, NmeaEncoder

    sol_mod = pytest.importorskip("navd.fusion.solution")
    sensors = {"imu": sol_mod.SensorStatus("valid", 1, 0),
               "usbl": sol_mod.SensorStatus("waiting", 0, 0)}
    fix = Fix.from_solution(_real_solution(sensors=sensors))
    assert not fix.valid
    gga = pynmea2.parse(NmeaEncoder("ardupilot").encode(fix, UTC_T)[0].strip())
    assert int(gga.gps_qual) == 0
    no_imu = Fix.from_solution(_real_solution(flags=sol_mod.NavFlags.IMU_TIMEOUT))
    assert no_imu.heading_deg is None


def test_navsolution_fast_path_gives_the_generic_document() -> None:
    """``feed_document`` reads a ``NavSolution`` straight from its fields; any other object
    goes through the generic attribute lookup: both must give the same document."""
    sol_mod = pytest.importorskip("navd.fusion.solution")
    nan = float("nan")
    table = sol_mod.SensorTable(("valid", "rejected", "waiting", "timeout"), (9, 8, 0, 1),
                                (0, 2, 0, 5))
    cases = [_real_solution(), _real_solution(sensors=table),
             _real_solution(north_m=nan, east_m=nan, lat_deg=nan, lon_deg=nan, var_n_m2=nan,
                            var_e_m2=nan, cov_ne_m2=nan, sensors=table,
                            flags=sol_mod.NavFlags.ALIGNING | sol_mod.NavFlags.IMU_OK)]

    class Other:
        """Not a NavSolution: the generic path."""

    for sol in cases:
        other = Other()
        other.__dict__.update(sol.__dict__)
        counters = {"steps": 5, "t_emit": 1.5, "bad": nan}
        fast = feed_document(sol, 3, "2026-01-01T00:00:00.000+00:00", counters)
        slow = feed_document(other, 3, "2026-01-01T00:00:00.000+00:00", counters)
        assert json.dumps(fast) == json.dumps(slow)
        assert fast["counters"]["bad"] is None
    assert feed_document(cases[1], 0)["sensors"]["usbl"] == {"state": "waiting", "accepted": 0,
                                                            "rejected": 0}


def test_the_feed_is_strict_json_whatever_a_counter_holds(
        receiver: socket.socket, solution: FakeSolution) -> None:
    """The datagram parses as strict JSON (no NaN/Infinity tokens) and equals the
    document; counters a sink did not make itself (numpy scalars, NaN, an object) are
    written as numbers, null and text rather than breaking the feed."""
    import numpy as np

    from navd.sinks.json_feed import dumps

    def strict(text: bytes) -> dict[str, object]:
        def refuse(token: str) -> None:
            raise AssertionError(f"not strict JSON: {token}")
        return json.loads(text, parse_constant=refuse)

    cfg = JsonUdpOutput(host="127.0.0.1", port=receiver.getsockname()[1], rate_hz=10)
    sink = JsonUdpSink(cfg, utc=lambda: UTC_T)
    sink.counters_source = lambda: {"n": np.int64(7), "x": np.float64(0.25),
                                    "bad": float("nan"), "obj": object}
    sink.emit(solution, solution.t)
    doc = strict(_recv_all(receiver, 1)[0])
    assert doc["counters"]["n"] == 7
    assert doc["counters"]["x"] == 0.25
    assert doc["counters"]["bad"] is None
    assert doc["counters"]["obj"] == str(object)
    assert doc["position"]["lat_deg"] == solution.lat_deg
    expected = feed_document(solution, 0, doc["utc"], doc["counters"])
    assert doc == strict(dumps(expected))
    assert strict(dumps({"v": [float("inf"), np.float32(1.5)]})) == {"v": [None, 1.5]}
    sink.close()
