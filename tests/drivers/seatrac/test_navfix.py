"""navd's compact fix payload: round trips, size budget, rejection of bad payloads."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import drivers.seatrac as s
from drivers.seatrac.navfix import MAGIC_VERSION, NavFix, decode_navfix, encode_navfix

GEO = NavFix(seq=7, source_id=2, vehicle_id=15, age_ms=420, lat_deg=43.5923456,
             lon_deg=-0.1234567, depth_m=54.3, sigma_h_m=1.25)
LOCAL = NavFix(seq=255, source_id=1, vehicle_id=3, age_ms=0, north_m=-1234.56, east_m=7.89)

opt_cm = st.none() | st.integers(0, 65534).map(lambda v: v / 100)
ids = st.integers(0, 15)
geo_fixes = st.builds(
    NavFix, st.integers(0, 255), ids, ids, st.integers(0, 65535),
    lat_deg=st.integers(-900_000_000, 900_000_000).map(lambda v: v / 1e7),
    lon_deg=st.integers(-1_800_000_000, 1_800_000_000).map(lambda v: v / 1e7),
    depth_m=opt_cm, sigma_h_m=opt_cm,
)
local_fixes = st.builds(
    NavFix, st.integers(0, 255), ids, ids, st.integers(0, 65535),
    north_m=st.integers(-(2**31), 2**31 - 1).map(lambda v: v / 100),
    east_m=st.integers(-(2**31), 2**31 - 1).map(lambda v: v / 100),
    depth_m=opt_cm, sigma_h_m=opt_cm,
)


@pytest.mark.parametrize("fix", [GEO, LOCAL], ids=["geodetic", "local"])
def test_round_trip_and_size(fix: NavFix) -> None:
    """18 bytes (<= 30, and fits a 31-byte DAT packet), decoded back unchanged."""
    payload = encode_navfix(fix)
    assert len(payload) == s.NAVFIX_LEN == 18
    assert payload[0] == MAGIC_VERSION
    assert decode_navfix(payload) == fix
    s.encode(s.DatSendCmd(s.Bid.BEACON_ID_3, s.AmsgType.MSG_OWAY, payload))  # fits


def test_known_bytes() -> None:
    """The documented layout, byte for byte (little-endian)."""
    # magic/version a1, flags 00, seq 07, ids 2f (source 2, vehicle 15), age 420 ms
    assert encode_navfix(GEO).hex() == "a100072fa401" + (
        (435923456).to_bytes(4, "little", signed=True).hex()
        + (-1234567).to_bytes(4, "little", signed=True).hex()
        + (5430).to_bytes(2, "little").hex() + (125).to_bytes(2, "little").hex())


@settings(max_examples=200, deadline=None)
@given(geo_fixes | local_fixes)
def test_random_round_trip(fix: NavFix) -> None:
    """Any representable fix survives encode -> decode exactly."""
    assert decode_navfix(encode_navfix(fix)) == fix


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=40))
def test_random_payloads_never_raise(data: bytes) -> None:
    """Foreign DAT payloads give a NavFix or None, never an exception."""
    assert decode_navfix(data) is None or len(data) == s.NAVFIX_LEN


@pytest.mark.parametrize(
    ("legend", "payload"),
    [
        ("empty", b""),
        ("short", encode_navfix(GEO)[:-1]),
        ("long", encode_navfix(GEO) + b"\x00"),
        ("bad magic", b"\xb1" + encode_navfix(GEO)[1:]),
        ("unknown version", b"\xa2" + encode_navfix(GEO)[1:]),
        ("reserved flag", encode_navfix(GEO)[:1] + b"\x02" + encode_navfix(GEO)[2:]),
        ("latitude > 90", encode_navfix(GEO)[:6] + (900_000_001).to_bytes(4, "little")
         + encode_navfix(GEO)[10:]),
        ("DUNE-style index/count header", bytes([0, 1]) + bytes(16)),
    ],
)
def test_rejects(legend: str, payload: bytes) -> None:
    """Payloads that are not a version-1 navfix decode to None."""
    assert decode_navfix(payload) is None, legend


def test_unknown_and_saturation() -> None:
    """None depth/sigma use 0xFFFF; sigma and age saturate; bad input raises."""
    fix = NavFix(1, 1, 2, 10**6, lat_deg=0.0, lon_deg=0.0, sigma_h_m=1e6)
    got = decode_navfix(encode_navfix(fix))
    assert got is not None
    assert got.age_ms == 65535
    assert got.sigma_h_m == 655.34
    assert got.depth_m is None
    with pytest.raises(ValueError, match="0-15"):
        encode_navfix(NavFix(1, 16, 2, 0, lat_deg=0.0, lon_deg=0.0))
    with pytest.raises(ValueError, match="655"):
        encode_navfix(NavFix(1, 1, 2, 0, lat_deg=0.0, lon_deg=0.0, depth_m=700.0))
    with pytest.raises(ValueError, match="exactly one"):
        NavFix(1, 1, 2, 0, lat_deg=1.0, lon_deg=2.0, north_m=3.0, east_m=4.0)
