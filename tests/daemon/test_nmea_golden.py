"""navd.sinks.nmea's inline encoder: the bytes of the per-sentence formatting it replaced.

The bursts below were made by the earlier encoder (one helper call per field); they pin
the edge cases that the inline clamps and the folded checksum must keep: NaN and
infinite fields (clamped to the cap), minutes that carry into the degrees, a course or
heading that rounds to 360.00, -0.0, longitude wrapping, missing fields, no position.
"""

from __future__ import annotations

import random
from datetime import UTC, datetime

import pytest

from navd.sinks.nmea import Fix, NmeaEncoder, checksum, gga, gst, hdt, rmc, vtg, zda

NAN, INF = float("nan"), float("inf")
UTC_T = datetime(2031, 2, 28, 23, 59, 59, 999_999, tzinfo=UTC)

BURSTS = {
    "aided": (Fix(47.37701234, -8.5415678, -1.5, 0.5, 0.3, 123.4, 1.0, 2.0, 0.3), "ardupilot", [
        "$INGGA,235959.99,4722.620740,N,00832.494068,W,1,12,0.9,-1.50,M,,M,,*68\r\n",
        "$INRMC,235959.99,A,4722.620740,N,00832.494068,W,1.133,30.96,280231,,,A*51\r\n",
        "$INVTG,30.96,T,,M,1.133,N,2.099,K,A*13\r\n",
        "$INHDT,123.40,T*11\r\n",
        "$INGST,235959.99,1.73,1.44,0.96,74.5,1.00,1.41,*60\r\n",
        "$INZDA,235959.99,28,02,2031,00,00*7F\r\n"]),
    "dr_strict_edges": (Fix(-(10 + 59.99999999 / 60), -179.9999999, -123456.0, 1.0, -1e-9,
                            -0.004, 1e6, 4.0, -3.0, -0.0, dead_reckoning=True), "strict", [
        "$INGGA,235959.99,1100.000000,S,17959.999994,W,6,12,99.9,-99999.00,M,,M,,*4B\r\n",
        "$INRMC,235959.99,A,1100.000000,S,17959.999994,W,1.944,360.00,280231,,,E*7D\r\n",
        "$INVTG,360.00,T,,M,1.944,N,3.600,K,A*25\r\n",
        "$INHDT,360.00,T*10\r\n",
        "$INGST,235959.99,1000.00,1000.00,2.00,180.0,1000.00,2.00,-0.00*53\r\n",
        "$INZDA,235959.99,28,02,2031,00,00*7F\r\n"]),
    "nan_inf": (Fix(0.0, 540.0, NAN, 1.0, NAN, NAN, 4.0, NAN, NAN, INF), "ardupilot", [
        "$INGGA,235959.99,0000.000000,N,18000.000000,W,1,12,99.9,99999.00,M,,M,,*7B\r\n",
        "$INRMC,235959.99,A,0000.000000,N,18000.000000,W,999.000,9999.00,280231,,,A*57\r\n",
        "$INVTG,9999.00,T,,M,999.000,N,1999.000,K,A*2C\r\n",
        "$INHDT,9999.00,T*25\r\n",
        "$INGST,235959.99,9999.00,9999.00,9999.00,9999.0,2.00,9999.00,9999.00*44\r\n",
        "$INZDA,235959.99,28,02,2031,00,00*7F\r\n"]),
    "bare": (Fix(12.5, 179.99999999999), "strict", [
        "$INGGA,235959.99,1230.000000,N,18000.000000,E,1,12,1.0,,M,,M,,*46\r\n",
        "$INRMC,235959.99,A,1230.000000,N,18000.000000,E,,,280231,,,A*4C\r\n",
        "$INVTG,,T,,M,,N,,K,N*3C\r\n",
        "$INGST,235959.99,,,,,,,*68\r\n",
        "$INZDA,235959.99,28,02,2031,00,00*7F\r\n"]),
    "no_position": (Fix(None, 8.0, 1.0, 1.0, 1.0, 90.0, 1.0, 1.0, 0.0, 1.0, True), "strict", [
        "$INGGA,235959.99,,,,,0,00,,,M,,M,,*59\r\n",
        "$INRMC,235959.99,V,,,,,,,280231,,,N*66\r\n",
        "$INVTG,,T,,M,,N,,K,N*3C\r\n",
        "$INHDT,90.00,T*2C\r\n",
        "$INGST,235959.99,,,,,,,*68\r\n",
        "$INZDA,235959.99,28,02,2031,00,00*7F\r\n"]),
}


@pytest.mark.parametrize("case", list(BURSTS))
def test_bursts_are_the_earlier_encoders_bytes(case: str) -> None:
    fix, profile, expected = BURSTS[case]
    enc = NmeaEncoder(profile)  # type: ignore[arg-type]
    assert enc.encode(fix, UTC_T) == expected
    assert list(enc.encode_bytes(fix, UTC_T)) == [s.encode("ascii") for s in expected]
    # the per-sentence functions are the encoder's sentences
    singles = [gga(fix, UTC_T, profile), rmc(fix, UTC_T, profile),  # type: ignore[arg-type]
               vtg(fix, profile), hdt(fix), gst(fix, UTC_T), zda(UTC_T)]  # type: ignore[arg-type]
    assert [s for s in singles if s != "$INHDT,,T*0B\r\n"] == expected


def test_hdt_without_heading_is_an_empty_field() -> None:
    assert hdt(Fix(1.0, 2.0)) == "$INHDT,,T*0B\r\n"


def test_folded_checksum_at_every_length() -> None:
    """Talkers of 0 to 56 letters take each sentence's body through every length up to
    the 76 bytes of the 82-byte limit (and past it: the encoder raises)."""
    rng = random.Random(7)
    fix = Fix(-33.8567844, 151.2152967, -12.25, 0.4, -0.2, 271.5, 2.0, 3.0, -0.5, 0.1, True)
    names = ("GGA", "RMC", "VTG", "HDT", "GST", "ZDA")
    untalked = {name: len(NmeaEncoder("strict", "", [name]).encode(fix, UTC_T)[0]) - 6
                for name in names}
    lengths = set()
    for n in range(57):
        talker = "".join(rng.choice("ABCDEFGHIJKLMNOPQRSTUVWXYZ") for _ in range(n))
        for name in names:
            enc = NmeaEncoder("strict", talker, [name])
            if n + untalked[name] > 76:
                with pytest.raises(ValueError, match="longer than 82 bytes"):
                    enc.encode_bytes(fix, UTC_T)
                continue
            (sentence,) = enc.encode(fix, UTC_T)
            body, hh = sentence[1:-5], sentence[-4:-2]
            assert sentence[-5] == "*"
            assert hh == checksum(body)
            lengths.add(len(body))
    assert set(range(12, 77)) <= lengths
