"""navd.sinks.nmea: sentences that pynmea2, gpsd and ArduPilot accept."""

from __future__ import annotations

import math
from datetime import UTC, datetime

import pynmea2
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navd.sinks import nmea
from navd.sinks.nmea import Fix, NmeaEncoder, checksum, error_ellipse
from tests.daemon.conftest import UTC_T, FakeSolution, Flags


def _parse(sentence: str) -> pynmea2.NMEASentence:
    assert sentence.startswith("$")
    assert sentence.endswith("\r\n")
    assert len(sentence) <= nmea.MAX_SENTENCE_BYTES
    body, _, hh = sentence[1:-2].partition("*")
    assert hh == checksum(body)
    assert hh == hh.upper()
    return pynmea2.parse(sentence.strip(), check=True)


def _by_type(sentences: list[str]) -> dict[str, pynmea2.NMEASentence]:
    parsed = [_parse(s) for s in sentences]
    return {p.sentence_type: p for p in parsed}


def test_checksum_known_value() -> None:
    # A widely published GGA example; its checksum is *47.
    body = "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"
    assert checksum(body) == "47"
    assert nmea.frame(body) == f"${body}*47\r\n"


def test_frame_rejects_long_sentences() -> None:
    with pytest.raises(ValueError, match="82"):
        nmea.frame("INTXT," + "x" * 80)


@pytest.mark.parametrize("profile", ["ardupilot", "strict"])
def test_every_sentence_parses_and_round_trips(profile: str, solution: FakeSolution) -> None:
    fix = Fix.from_solution(solution, origin_height_m=1.0)
    out = NmeaEncoder(profile).encode(fix, UTC_T)  # type: ignore[arg-type]
    msgs = _by_type(out)
    assert list(msgs) == ["GGA", "RMC", "VTG", "HDT", "GST", "ZDA"]
    assert all(s.startswith("$IN") for s in out)
    gga, rmc, vtg, hdt = msgs["GGA"], msgs["RMC"], msgs["VTG"], msgs["HDT"]
    for m in (gga, rmc):
        assert m.latitude == pytest.approx(solution.lat_deg, abs=1e-7)
        assert m.longitude == pytest.approx(solution.lon_deg, abs=1e-7)
    assert gga.timestamp.strftime("%H:%M:%S.%f") == "10:11:12.340000"
    assert int(gga.gps_qual) == 1
    assert int(gga.num_sats) >= 6
    assert float(gga.horizontal_dil) <= 2.5
    assert float(gga.altitude) == pytest.approx(1.0 - 2.5)
    speed = math.hypot(solution.vn_m_s, solution.ve_m_s)
    course = math.degrees(math.atan2(solution.ve_m_s, solution.vn_m_s))
    assert rmc.status == "A"
    assert rmc.mode_indicator == "A"
    assert rmc.spd_over_grnd == pytest.approx(speed * 3600 / 1852, abs=1e-3)
    assert rmc.true_course == pytest.approx(course, abs=0.01)
    assert rmc.datestamp.isoformat() == "2024-12-12"
    assert float(vtg.true_track) == pytest.approx(course, abs=0.01)
    assert float(vtg.spd_over_grnd_kts) == pytest.approx(speed * 3600 / 1852, abs=1e-3)
    assert float(vtg.spd_over_grnd_kmph) == pytest.approx(speed * 3.6, abs=1e-3)
    assert vtg.faa_mode == "A"
    assert float(hdt.heading) == pytest.approx(solution.yaw_deg, abs=0.005)
    zda = msgs["ZDA"]
    assert (int(zda.day), int(zda.month), int(zda.year)) == (12, 12, 2024)


def test_dead_reckoning_ardupilot_profile(dr_solution: FakeSolution) -> None:
    """ArduPilot maps q=6 to NO_FIX: the DR solution stays q=1, RMC A/A."""
    msgs = _by_type(NmeaEncoder("ardupilot").encode(Fix.from_solution(dr_solution), UTC_T))
    assert int(msgs["GGA"].gps_qual) == 1
    assert msgs["RMC"].status == "A"
    assert msgs["RMC"].mode_indicator == "A"
    assert msgs["VTG"].faa_mode == "A"


def test_dead_reckoning_strict_profile(dr_solution: FakeSolution) -> None:
    """gpsd: q=6 and RMC mode E give status DR; RMC must stay A, VTG mode A."""
    msgs = _by_type(NmeaEncoder("strict").encode(Fix.from_solution(dr_solution), UTC_T))
    assert int(msgs["GGA"].gps_qual) == 6
    assert msgs["RMC"].status == "A"
    assert msgs["RMC"].mode_indicator == "E"
    assert msgs["VTG"].faa_mode == "A"
    assert int(msgs["GGA"].num_sats) >= 4  # gpsd 3.22: sats < 3 => no fix, any talker


@pytest.mark.parametrize("profile", ["ardupilot", "strict"])
@pytest.mark.parametrize("bad", [
    {"lat_deg": float("nan")}, {"lon_deg": None}, {"flags": Flags.INVALID}])
def test_no_solution_is_flagged_invalid(profile: str, bad: dict) -> None:
    sol = FakeSolution(**bad)
    out = NmeaEncoder(profile).encode(Fix.from_solution(sol), UTC_T)  # type: ignore[arg-type]
    msgs = _by_type(out)
    assert int(msgs["GGA"].gps_qual) == 0
    assert msgs["GGA"].lat == ""
    assert msgs["RMC"].status == "V"
    assert msgs["RMC"].mode_indicator == "N"
    assert msgs["VTG"].faa_mode == "N"
    assert not msgs["GST"].std_dev_latitude


def test_hdt_omitted_without_heading() -> None:
    out = NmeaEncoder().encode(Fix(47.0, 8.0), UTC_T)
    assert [s[3:6] for s in out] == ["GGA", "RMC", "VTG", "GST", "ZDA"]


def test_sentence_selection_and_talker() -> None:
    out = NmeaEncoder("strict", "GP", ["RMC", "GGA"]).encode(Fix(1.0, 2.0), UTC_T)
    assert [s[:6] for s in out] == ["$GPRMC", "$GPGGA"]
    with pytest.raises(ValueError, match="GLL"):
        NmeaEncoder(sentences=["GLL"])


def test_southern_western_hemispheres_and_dateline() -> None:
    for lat, lon in [(-33.8567844, 151.2152967), (-0.000001, -0.000001), (12.5, 179.9999999),
                     (-89.999, -179.9999999)]:
        msgs = _by_type(NmeaEncoder().encode(Fix(lat, lon), UTC_T))
        assert msgs["GGA"].latitude == pytest.approx(lat, abs=1e-7)
        assert msgs["GGA"].longitude == pytest.approx(lon, abs=1e-7)


def test_minute_rounding_never_gives_60() -> None:
    # 59.9999999' rounds up into the next degree, not to "60.000000".
    out = nmea.gga(Fix(10.0 + 59.99999999 / 60, 20.0), UTC_T)
    assert "1100.000000,N" in out


# ---------------------------------------------------------------- GST from covariance

def test_error_ellipse_known_values() -> None:
    # Axis-aligned: larger variance east => major axis east (90 deg).
    assert error_ellipse(1.0, 4.0, 0.0) == pytest.approx((2.0, 1.0, 90.0))
    assert error_ellipse(9.0, 1.0, 0.0) == pytest.approx((3.0, 1.0, 0.0))
    # Correlated equal variances: eigenvalues 1 +- 0.5, major axis NE (45 deg).
    smaj, smin, orient = error_ellipse(1.0, 1.0, 0.5)
    assert (smaj, smin, orient) == pytest.approx((math.sqrt(1.5), math.sqrt(0.5), 45.0))
    # Negative correlation: major axis NW-SE, reported in [0, 180) as 135.
    assert error_ellipse(1.0, 1.0, -0.5)[2] == pytest.approx(135.0)


def test_gst_sentence_from_covariance() -> None:
    fix = Fix(47.0, 8.0, var_n=4.0, var_e=1.0, cov_ne=0.0, var_d=0.25)
    gst = _parse(nmea.gst(fix, UTC_T))
    assert float(gst.rms) == pytest.approx(math.sqrt(5.0), abs=0.005)
    assert float(gst.std_dev_major) == pytest.approx(2.0)
    assert float(gst.std_dev_minor) == pytest.approx(1.0)
    assert float(gst.orientation) == pytest.approx(0.0)
    assert float(gst.std_dev_latitude) == pytest.approx(2.0)
    assert float(gst.std_dev_longitude) == pytest.approx(1.0)
    assert float(gst.std_dev_altitude) == pytest.approx(0.5)
    assert gst.timestamp.strftime("%H:%M:%S.%f") == "10:11:12.340000"


def test_hdop_from_covariance() -> None:
    assert nmea.hdop(Fix(0, 0, var_n=2.0, var_e=2.0)) == pytest.approx(2.0 / nmea.HDOP_REF_M)
    assert nmea.hdop(Fix(0, 0, var_n=1e9, var_e=1e9)) == 99.9
    assert nmea.hdop(Fix(0, 0, var_n=0.0, var_e=0.0)) == 0.5


# ---------------------------------------------------------------- property test

_finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(lat=st.floats(-89.9999, 89.9999), lon=st.floats(-180.0, 180.0),
       vn=st.floats(-300, 300), ve=st.floats(-300, 300), hdg=st.floats(-720, 720),
       var=st.floats(0, 1e8), cov=st.floats(-1e3, 1e3), alt=st.floats(-11000, 9000),
       dr=st.booleans(), profile=st.sampled_from(["ardupilot", "strict"]),
       micro=st.integers(0, 999_999))
def test_any_fix_gives_valid_short_sentences(lat: float, lon: float, vn: float, ve: float,
                                             hdg: float, var: float, cov: float, alt: float,
                                             dr: bool, profile: str, micro: int) -> None:
    fix = Fix(lat, lon, alt, vn, ve, hdg, var, var * 0.5, min(cov, var * 0.7), var,
              dead_reckoning=dr)
    utc = datetime(2031, 2, 28, 23, 59, 59, micro, tzinfo=UTC)
    for s in NmeaEncoder(profile).encode(fix, utc):  # type: ignore[arg-type]
        msg = _parse(s)
        if msg.sentence_type == "GGA":
            assert msg.latitude == pytest.approx(lat, abs=2e-8)
            wrapped = (lon + 180.0) % 360.0 - 180.0
            assert abs(msg.longitude - wrapped) < 2e-8 or abs(abs(msg.longitude) - 180) < 2e-8
        if msg.sentence_type == "HDT":
            assert 0.0 <= float(msg.heading) <= 360.0


@pytest.mark.parametrize("mode", ["paper", "enhanced"])
def test_the_navigators_own_solutions_read_as_the_generic_path_reads_them(mode: str) -> None:
    """``Fix.from_solution`` reads a ``NavSolution`` straight from its fields: the same
    ``Fix`` as the attribute-by-attribute reading of any solution-like object, for the
    navigator's real output (aligning, NaN position, aided, DR, IMU timeout)."""
    import dataclasses
    from types import SimpleNamespace

    from navd.fusion import FusionConfig, NavFlags, Navigator
    from navd.fusion.solution import SensorTable
    from tests.fusion.simgen import make_run, replay

    run = make_run(seed=31, duration_s=40.0, outlier_prob=0.05)
    sols = replay(run, mode)[::7]
    waiting = Navigator(FusionConfig(), mode, (0.0, 0.0, 0.0)).step(0.02)
    variants = [waiting, *sols]
    for s in sols[-3:]:
        variants += [dataclasses.replace(s, flags=s.flags | NavFlags.IMU_TIMEOUT),
                     dataclasses.replace(s, flags=s.flags | NavFlags.DEAD_RECKONING),
                     dataclasses.replace(s, lat_deg=math.inf, vn_m_s=math.nan)]
    kinds = set()
    for sol in variants:
        assert type(sol.sensors) is SensorTable
        plain = SimpleNamespace(**{f.name: getattr(sol, f.name)
                                   for f in dataclasses.fields(sol)})
        fast = Fix.from_solution(sol, 3.0)
        assert fast == Fix.from_solution(plain, 3.0)
        kinds.add((fast.valid, fast.dead_reckoning, fast.heading_deg is None))
    assert len(kinds) >= 3  # not one kind of fix over and over
    assert not Fix.from_solution(waiting).valid  # no USBL fix yet: not sent as a fix
