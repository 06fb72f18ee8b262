"""Screen measurements before the fusion core: non-finite values never reach it.

Wire data the codecs accept can still hold NaN or Infinity (the DVL's JSON
parser takes the literals; a float32 from a corrupted frame can pass its
checksum): one such value would poison the filter's state for good. The live
daemon (``navd.devices``) and ``navd replay`` (``navd.sources.Sources``) screen
with this same function, so a replay of a recording keeps matching the live run.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable

from navd.measurements import DepthSample, DvlVelocity, ImuSample, Measurement, UsblFix

_isfinite = math.isfinite


def _finite(values: Iterable[float | None]) -> bool:
    """True if every value that is not None is a finite number."""
    return all(v is None or _isfinite(v) for v in values)


def screen(m: Measurement, rejected: Counter[str]) -> Measurement | None:
    """A measurement fit for the fusion core, or None (counted in ``rejected``).

    Wire data the codecs accept can still hold NaN or Infinity (the DVL's JSON
    parser takes the literals; a float32 from a corrupted frame that passed its
    checksum): one such value would poison the filter's state for good. A DVL
    report with a non-finite velocity is passed on as *invalid* (the core then
    counts it and flags ``DVL_REJECTED``), a non-finite figure of merit or
    altitude is dropped; any other measurement with a non-finite value is not
    passed on at all.
    """
    if not _isfinite(m.t) or not _isfinite(m.t_rx):
        rejected["nonfinite_time"] += 1
        return None
    tp = type(m)
    if tp is ImuSample:  # 100 Hz: one sum instead of a check per value
        g = m.gyro_body_rad_s
        s = g[0] + g[1] + g[2]
        if (a := m.accel_body_m_s2) is not None:
            s += a[0] + a[1] + a[2]
        if (b := m.mag_body) is not None:
            s += b[0] + b[1] + b[2]
        if m.yaw_rad is not None:
            s += m.roll_rad + m.pitch_rad + m.yaw_rad  # type: ignore[operator]
        if s - s == 0.0:  # NaN or +-Inf anywhere (or an absurd overflow) fails this
            return m
        rejected["nonfinite"] += 1
        return None
    if tp is DvlVelocity:
        if m.valid and not _finite(m.velocity_body_m_s):
            rejected["nonfinite"] += 1
            m = m._replace(valid=False)
        if not _finite((m.fom_m_s, m.altitude_m)):
            m = m._replace(fom_m_s=m.fom_m_s if _finite((m.fom_m_s,)) else None,
                           altitude_m=m.altitude_m if _finite((m.altitude_m,)) else None)
        return m
    if tp is UsblFix:
        n, e, _ = m.position_ned_m  # down may be NaN: "depth unknown" in a relay fix
        if not (_isfinite(n) and _isfinite(e)):
            rejected["nonfinite"] += 1
            return None
        if not _finite((m.std_m, m.range_m)):
            m = m._replace(std_m=m.std_m if _finite((m.std_m,)) else None,
                           range_m=m.range_m if _finite((m.range_m,)) else None)
        return m
    if tp is DepthSample and not _isfinite(m.depth_m):
        rejected["nonfinite"] += 1
        return None
    return m
