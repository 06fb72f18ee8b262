"""NAV file format: columns, fixed formatting, reader."""

from __future__ import annotations

import io

import numpy as np
import pytest

from navd.evaluation.navfile import (
    NAV_COLUMNS,
    NavFileError,
    NavWriter,
    format_origin,
    parse_origin,
    parse_table,
    read_nav,
    read_truth,
)
from tests.evaluation.helpers import solutions, straight_truth, write_nav, write_truth

EXPECTED = ("t,lat_deg,lon_deg,north_m,east_m,down_m,u_m_s,v_m_s,w_m_s,vn_m_s,ve_m_s,yaw_deg,"
            "var_n,var_e,cov_ne,var_u,var_v,var_w,flags,dr_north_m,dr_east_m,usbl_t,"
            "usbl_north_m,usbl_east_m")


def test_columns_exact():
    assert ",".join(NAV_COLUMNS) == EXPECTED


def _text(sols, meta=None):
    buf = io.StringIO()
    NavWriter(buf, meta or {"mode": "paper"}).write_many(sols)
    return buf.getvalue()


def test_header_and_fixed_formatting():
    t = np.array([0.0, 0.02])
    text = _text(solutions(t, np.array([1.23456789, 2.0]), np.array([0.0, -1.0]),
                           usbl={1: (0.01, 5.5, -6.25)}), {"mode": "enhanced", "log": "a.navdlog"})
    lines = text.splitlines()
    assert lines[0] == "# format: navd-nav v1"
    assert lines[1:3] == ["# mode: enhanced", "# log: a.navdlog"]
    assert lines[3] == EXPECTED
    row0 = lines[4].split(",")
    assert len(row0) == len(NAV_COLUMNS)
    assert row0[1] == "59.000000000"
    assert row0[3] == "1.2346"
    assert row0[-3:] == ["", "", ""]
    assert lines[5].split(",")[-3:] == ["0.010000", "5.5000", "-6.2500"]


def test_same_input_same_bytes():
    t = np.arange(0.0, 5.0, 0.02)
    sols = solutions(t, np.sin(t) * 1e3, np.cos(t) / 3, usbl={3: (0.01, 1 / 3, 2 / 3)})
    assert _text(sols) == _text(sols)


def test_round_trip(tmp_path):
    t = np.arange(0.0, 1.0, 0.1)
    path = write_nav(tmp_path / "r.nav.csv", solutions(t, t * 2, -t, usbl={2: (0.15, 1.0, 2.0)}))
    nav = read_nav(str(path))
    assert nav.meta["mode"] == "paper"
    assert len(nav) == t.size
    assert nav["north_m"] == pytest.approx(t * 2, abs=1e-4)
    assert np.isnan(nav["usbl_t"][0])
    assert nav["usbl_t"][2] == pytest.approx(0.15)
    assert np.isfinite(nav["usbl_t"]).sum() == 1


def test_none_fields_written_as_nan():
    t = np.array([0.0])
    sol = solutions(t, t, t)[0]
    sol.dr_north_m = None
    table = parse_table(_text([sol]))
    assert np.isnan(table["dr_north_m"][0])


def test_missing_column_and_missing_file(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("# x\nt,north_m\n0,1\n")
    with pytest.raises(NavFileError, match="missing column"):
        read_nav(str(p))
    with pytest.raises(NavFileError, match="cannot read"):
        read_nav(str(tmp_path / "nope.csv"))
    p.write_text("t,north_m\n0,abc\n")
    with pytest.raises(NavFileError, match="bad data"):
        read_table_any(p)


def read_table_any(p):
    from navd.evaluation.navfile import read_table

    return read_table(str(p))


def test_truth_reader(tmp_path):
    truth = read_truth(str(write_truth(tmp_path / "truth.csv", straight_truth(duration=1.0))))
    assert len(truth) == 11
    assert truth["vn_m_s"][0] == 1.0


def test_origin_text():
    o = (59.123456789, 10.5, -1.25)
    assert parse_origin(format_origin(o)) == pytest.approx(o)
    assert parse_origin("59,10") == (59.0, 10.0, 0.0)
    assert parse_origin("junk") is None
    assert parse_origin("lat_deg=31.0268 lon_deg=120.939 alt_m=3.0") == (31.0268, 120.939, 3.0)
    table = parse_table("# origin lat_deg=1.5 lon_deg=2.5 alt_m=0.0\nt\n0\n")
    assert parse_origin(table.meta["origin"]) == (1.5, 2.5, 0.0)
