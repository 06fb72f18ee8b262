"""Local NED <-> WGS-84 around a configured origin (pymap3d).

``LocalFrame.to_geodetic`` / ``from_geodetic`` call pymap3d directly (about
0.1 ms each). The navigator needs latitude/longitude at 50 Hz, so
``to_latlon_fast`` evaluates a second-order Taylor expansion of pymap3d's own
``ned2geodetic`` around an anchor point (coefficients by central differences of
pymap3d, no hand-written ellipsoid formulas); the anchor moves to the query
point whenever that is more than ``reanchor_m`` from it, which bounds the
third-order error to well below a millimetre.
"""

from __future__ import annotations

import pymap3d

_H = 50.0  # finite-difference step (m)


class LocalFrame:
    """A local NED frame whose origin is (lat0, lon0, h0) on WGS-84.

    Args:
        lat0: origin latitude (deg).
        lon0: origin longitude (deg).
        h0: origin ellipsoidal height (m).
        reanchor_m: distance from the expansion point beyond which the fast path
            re-expands (m).
    """

    def __init__(self, lat0: float, lon0: float, h0: float = 0.0,
                 reanchor_m: float = 1000.0) -> None:
        if not -90.0 < lat0 < 90.0:
            raise ValueError("origin latitude must be inside (-90, 90) deg")
        self.lat0, self.lon0, self.h0 = float(lat0), float(lon0), float(h0)
        self.reanchor_m = reanchor_m
        self._anchor: tuple[float, float, float] | None = None
        self._coef: tuple[tuple[float, ...], tuple[float, ...]] = ((), ())

    def to_geodetic(self, north_m: float, east_m: float, down_m: float,
                    ) -> tuple[float, float, float]:
        """NED (m) -> (lat_deg, lon_deg, h_m), exact (pymap3d)."""
        lat, lon, h = pymap3d.ned2geodetic(north_m, east_m, down_m, self.lat0, self.lon0, self.h0)
        return float(lat), float(lon), float(h)

    def from_geodetic(self, lat_deg: float, lon_deg: float, h_m: float,
                      ) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, h_m) -> NED (m), exact (pymap3d)."""
        n, e, d = pymap3d.geodetic2ned(lat_deg, lon_deg, h_m, self.lat0, self.lon0, self.h0)
        return float(n), float(e), float(d)

    def _expand(self, n: float, e: float, d: float) -> None:
        """Quadratic coefficients of (lat, lon) in (Δn, Δe, Δd) around (n, e, d)."""
        def f(dn: float, de: float, dd: float) -> tuple[float, float]:
            lat, lon, _ = self.to_geodetic(n + dn, e + de, d + dd)
            return lat, lon

        axes = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
        f0 = f(0.0, 0.0, 0.0)
        coef: list[list[float]] = [[f0[0]], [f0[1]]]
        plus = [f(*(_H * a for a in ax)) for ax in axes]
        minus = [f(*(-_H * a for a in ax)) for ax in axes]
        for k in range(2):
            coef[k] += [(plus[i][k] - minus[i][k]) / (2 * _H) for i in range(3)]
            coef[k] += [(plus[i][k] - 2 * f0[k] + minus[i][k]) / (2 * _H * _H) for i in range(3)]
        for i, j in ((0, 1), (0, 2), (1, 2)):
            vals = []
            for si, sj in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
                v = [0.0, 0.0, 0.0]
                v[i], v[j] = si * _H, sj * _H
                vals.append(f(*v))
            for k in range(2):
                coef[k].append((vals[0][k] - vals[1][k] - vals[2][k] + vals[3][k]) / (4 * _H * _H))
        self._anchor = (n, e, d)
        self._coef = (tuple(coef[0]), tuple(coef[1]))

    def to_latlon_fast(self, north_m: float, east_m: float, down_m: float = 0.0,
                       ) -> tuple[float, float]:
        """NED (m) -> (lat_deg, lon_deg) from the anchored quadratic expansion (hot path)."""
        a = self._anchor
        if a is None or (abs(north_m - a[0]) + abs(east_m - a[1]) + abs(down_m - a[2])
                         > self.reanchor_m):
            self._expand(north_m, east_m, down_m)
            a = self._anchor
            assert a is not None
        x, y, z = north_m - a[0], east_m - a[1], down_m - a[2]
        out = []
        for c in self._coef:
            out.append(c[0] + c[1] * x + c[2] * y + c[3] * z + c[4] * x * x + c[5] * y * y
                       + c[6] * z * z + c[7] * x * y + c[8] * x * z + c[9] * y * z)
        return out[0], out[1]
