"""``navd.geodesy.LocalFrame``: pymap3d round trips and the fast path's accuracy."""

from __future__ import annotations

import numpy as np
import pymap3d
import pytest

from navd.geodesy import LocalFrame


def test_origin_and_round_trip() -> None:
    f = LocalFrame(31.0268, 120.939, 3.0)
    assert f.to_geodetic(0.0, 0.0, 0.0) == pytest.approx((31.0268, 120.939, 3.0))
    lat, lon, h = f.to_geodetic(500.0, -300.0, 2.0)
    assert f.from_geodetic(lat, lon, h) == pytest.approx((500.0, -300.0, 2.0), abs=1e-6)
    assert (lat, lon, h) == pytest.approx(pymap3d.ned2geodetic(500.0, -300.0, 2.0,
                                                               31.0268, 120.939, 3.0))


def test_north_is_north() -> None:
    f = LocalFrame(59.0, 10.0, 0.0)
    lat, lon, _ = f.to_geodetic(1000.0, 0.0, 0.0)
    assert lat > 59.0
    assert lon == pytest.approx(10.0, abs=1e-9)


def test_fast_path_matches_pymap3d_within_a_millimetre() -> None:
    f = LocalFrame(-45.0, 170.0, 10.0)
    rng = np.random.default_rng(0)
    for n, e, d in rng.uniform([-8000, -8000, 0], [8000, 8000, 200], size=(200, 3)):
        la, lo = f.to_latlon_fast(n, e, d)
        rn, re, _ = f.from_geodetic(la, lo, f.to_geodetic(n, e, d)[2])
        assert (rn, re) == pytest.approx((n, e), abs=1e-3)


def test_rejects_pole() -> None:
    with pytest.raises(ValueError, match="latitude"):
        LocalFrame(90.0, 0.0)
