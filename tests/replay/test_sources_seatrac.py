"""navd.sources, SeaTrac: relay fixes, reverse fixes, depth."""

from __future__ import annotations

import math

import pytest

from drivers import seatrac
from drivers.seatrac import (
    NAVFIX_LEN,
    AcoFix,
    AcoPosition,
    AcoRange,
    DatReceive,
    NavFix,
    PingResp,
    encode_navfix,
)
from drivers.seatrac.status import Environment, Status
from navd.measurements import DepthSample, UsblFix
from navd.sources import DAT_AIR_S_PER_BYTE, Sources


def _aco(position=None, rng=None, depth_local=3.0):
    return AcoFix(dest_id=2, src_id=1, flags=0x80, msg_type=3, yaw_deg=10.0, pitch_deg=0.0,
                  roll_deg=0.0, depth_local_m=depth_local, vos_mps=1500.0, rssi_db=-50.0,
                  range=rng, position=position)


def _one(src, t_rx, msg):
    out = src.feed("usbl", t_rx, seatrac.encode(msg))
    assert len(out) == 1
    return out[0]


def test_relay_fix_time_and_position():
    src = Sources(usbl_mode="relay", station_ned=(0.0, 0.0, 0.5))
    src.add_stream("usbl", "seatrac")
    payload = encode_navfix(NavFix(seq=1, source_id=1, vehicle_id=2, age_ms=250,
                                   north_m=120.0, east_m=-50.0, depth_m=3.2, sigma_h_m=1.7))
    m = _one(src, 100.0, DatReceive(_aco(), ack_flag=0, packet_data=payload))
    assert isinstance(m, UsblFix)
    assert m.position_ned_m == pytest.approx((120.0, -50.0, 3.2))
    assert m.std_m == pytest.approx(1.7)
    assert m.beacon_ned_m is None  # a relay fix needs no re-resolution
    assert m.heading_used_rad is None
    travel = math.sqrt(130.0**2 + 2.7**2) / 1500.0  # from the station at 0.5 m
    assert m.t == pytest.approx(100.0 - NAVFIX_LEN * DAT_AIR_S_PER_BYTE - travel - 0.25)
    assert m.t_rx == 100.0
    # The same fix (same station and sequence number) relayed again is dropped.
    assert src.feed("usbl", 102.0, seatrac.encode(
        DatReceive(_aco(), ack_flag=0, packet_data=payload))) == []
    # A foreign DAT packet is not a fix.
    assert src.feed("usbl", 101.0, seatrac.encode(
        DatReceive(_aco(), ack_flag=0, packet_data=b"hello"))) == []
    assert src.source("usbl").rejected == 2


def test_relay_geodetic_fix_needs_origin():
    origin = (31.0, 121.0, 0.0)
    src = Sources(usbl_mode="relay", origin=origin)
    src.add_stream("usbl", "seatrac")
    payload = encode_navfix(NavFix(seq=1, source_id=1, vehicle_id=2, age_ms=0,
                                   lat_deg=31.001, lon_deg=121.0, depth_m=2.0))
    m = _one(src, 50.0, DatReceive(_aco(rng=AcoRange(1, 0.1, 150.0)), ack_flag=0,
                                   packet_data=payload))
    assert m.position_ned_m[0] == pytest.approx(110.9, abs=0.5)
    assert m.position_ned_m[1] == pytest.approx(0.0, abs=0.01)
    assert m.range_m == pytest.approx(150.0)


def test_reverse_fix_is_beacon_minus_relative():
    beacon = (-50.0, -50.0, 10.0)
    src = Sources(usbl_mode="reverse", station_ned=beacon)
    src.add_stream("usbl", "seatrac")
    # Beacon 30 m north, 40 m east and 7 m deeper than the vehicle's X150 (at 3 m).
    aco = _aco(position=AcoPosition(easting_m=40.0, northing_m=30.0, depth_m=7.0),
               rng=AcoRange(800, 0.0667, 50.5))
    m = _one(src, 12.5, PingResp(aco))
    assert m.position_ned_m == pytest.approx((-80.0, -90.0, 3.0))
    assert m.std_m == pytest.approx(math.hypot(0.1, 50.5 * math.radians(1.0)))
    assert m.t == 12.5
    assert m.range_m == pytest.approx(50.5)
    # What the core needs to re-resolve it: the beacon and the ACOFIX header's yaw.
    assert m.beacon_ned_m == beacon
    assert m.heading_used_rad == pytest.approx(math.radians(10.0))



def test_reverse_without_beacon_rejects_fixes():
    src = Sources(usbl_mode="reverse")
    src.add_stream("usbl", "seatrac")
    aco = _aco(position=AcoPosition(easting_m=40.0, northing_m=30.0, depth_m=10.0))
    assert src.feed("usbl", 1.0, seatrac.encode(PingResp(aco))) == []
    assert src.source("usbl").rejected == 1


def test_reverse_without_position_block_is_rejected():
    src = Sources(usbl_mode="reverse", station_ned=(0.0, 0.0, 0.0))
    src.add_stream("usbl", "seatrac")
    assert src.feed("usbl", 1.0, seatrac.encode(PingResp(_aco()))) == []


def test_status_depth():
    src = Sources()
    src.add_stream("usbl", "seatrac")
    env = Environment(supply_mv=12000, temp_c=15.0, pressure_mbar=1300, depth_m=2.9,
                      vos_mps=1480.0)
    out = []
    for k in range(10):
        t = 3.0 + 0.2 * k
        out += src.feed("usbl", t + 0.003, seatrac.encode(
            Status(output=0x01, timestamp_ms=round((t + 77.0) * 1e3), environment=env)))
    m = out[-1]
    assert isinstance(m, DepthSample)
    assert m.depth_m == pytest.approx(2.9)
    assert m.t == pytest.approx(3.0 + 0.2 * 9 + 0.003, abs=1e-4)
