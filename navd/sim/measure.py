"""Wire values -> :mod:`navd.measurements`, the way ``navd.sources`` builds them.

Every value is taken from what the device puts on the wire (float32 for the MTi,
the DVL's float32 velocities, SeaTrac decimetres/centimetres), then converted
to navd's frames and SI units, so a measurement here equals the one decoded from
``raw.navdlog``. Times: ``t_rx`` is the receive time of the read that completes
the message (see :mod:`navd.sim.link`); ``t`` is the true time of validity on the
host clock, which a decoder recovers from the device's own timestamps (see
``navd/sim/conventions.md`` for each device's formula).
"""

from __future__ import annotations

import math

import numpy as np

from navd.measurements import DepthSample, DvlVelocity, ImuSample, Measurement, UsblFix
from navd.sim import frames
from navd.sim.dvl import DvlData
from navd.sim.imu import ImuData
from navd.sim.params import ScenarioParams
from navd.sim.usbl import DepthData, UsblData, UsblWire


def imu_samples(d: ImuData) -> list[ImuSample]:
    """ImuSample per epoch: FLU -> FRD vectors, ENU quaternion -> NED Euler."""
    q = d.quaternion.astype(np.float64)
    roll, pitch, yaw = frames.euler_from_xsens_quat(q)
    yaw = yaw % (2 * np.pi)  # 0..2pi clockwise from north, like truth.csv's yaw_deg
    flu = frames.D_FRD_FLU
    gyr = (d.gyr.astype(np.float64) @ flu).tolist()
    acc = (d.acc.astype(np.float64) @ flu).tolist()
    mag = (d.mag.astype(np.float64) @ flu).tolist()
    rows = zip(d.t.tolist(), d.t_rx.tolist(), gyr, acc, mag, roll.tolist(), pitch.tolist(),
               yaw.tolist(), strict=True)
    return [ImuSample(t, trx, tuple(g), tuple(a), tuple(m), r, p, y)  # type: ignore[arg-type]
            for t, trx, g, a, m, r, p, y in rows]


def dvl_velocities(d: DvlData) -> list[DvlVelocity]:
    """DvlVelocity per report (DVL frame = body FRD: no rotation)."""
    vel = d.velocity.astype(np.float64).tolist()
    alt = d.altitude.astype(np.float64).tolist()
    rows = zip(d.t.tolist(), d.t_rx.tolist(), vel, d.valid.tolist(),
               d.fom.astype(np.float64).tolist(), alt, strict=True)
    return [DvlVelocity(t, trx, tuple(v), bool(ok), fom, a if a >= 0 else None)  # type: ignore[arg-type]
            for t, trx, v, ok, fom, a in rows]


def reverse_std_m(range_m: float) -> float:
    """Horizontal 1-sigma for a reverse fix: Table 3's 0.1 m range and ~1 deg angle."""
    return float(np.hypot(0.1, range_m * np.radians(1.0)))


def usbl_fixes(sc: ScenarioParams, u: UsblData, w: UsblWire) -> list[UsblFix]:
    """UsblFix per delivered fix: the head's local NED position, before eq. (15)."""
    out: list[UsblFix] = []
    st = sc.station
    for i in np.flatnonzero(u.ok):
        if sc.usbl.mode == "relay":
            pos = (int(w.north_cm[i]) / 100, int(w.east_cm[i]) / 100, int(w.depth_cm[i]) / 100)
            # The wire has no range here; like navd.sources, derive it from the station.
            rng_m = math.sqrt((pos[0] - st.north_m) ** 2 + (pos[1] - st.east_m) ** 2
                              + (pos[2] - st.down_m) ** 2)
            out.append(UsblFix(float(u.t[i]), float(u.t_rx[i]), pos, int(w.sigma_cm[i]) / 100,
                               rng_m))
        else:
            e, n = int(w.rel_dm[i, 0]) / 10, int(w.rel_dm[i, 1]) / 10
            pos = (st.north_m - n, st.east_m - e, int(w.depth_local_dm[i]) / 10)
            rng_m = int(w.range_dm[i]) / 10
            out.append(UsblFix(float(u.t[i]), float(u.t_rx[i]), pos, reverse_std_m(rng_m),
                               rng_m))
    return out


def depth_samples(d: DepthData) -> list[DepthSample]:
    """DepthSample per STATUS report (ENV_DEPTH in decimetres)."""
    dm = np.round(d.depth_m * 10).astype(np.int64)
    return [DepthSample(t, trx, v / 10) for t, trx, v in
            zip(d.t.tolist(), d.t_rx.tolist(), dm.tolist(), strict=True)]


def all_measurements(sc: ScenarioParams, imu: ImuData, dvl: DvlData, usbl: UsblData,
                     wire: UsblWire, depth: DepthData) -> list[Measurement]:
    """Every measurement, sorted by ``t_rx`` (ties: IMU, DVL, USBL, depth; then ``t``)."""
    groups: list[list[Measurement]] = [imu_samples(imu), dvl_velocities(dvl),  # type: ignore[list-item]
                                       usbl_fixes(sc, usbl, wire), depth_samples(depth)]
    flat = [m for ms in groups for m in ms]
    t_rx = np.array([m.t_rx for m in flat])
    t = np.array([m.t for m in flat])
    group = np.concatenate([np.full(len(ms), g) for g, ms in enumerate(groups)])
    order = np.lexsort((np.arange(len(flat)), t, group, t_rx))
    return [flat[i] for i in order.tolist()]
