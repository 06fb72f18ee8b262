"""Byte level: the devices' wire messages, encoded with the project's codecs.

This is the inverse of what ``navd.sources`` decodes; the full table of
conventions (frames, units, fields, time stamps) is ``navd/sim/conventions.md``.
In short:

* ``imu`` (stream 0, ``drivers.xsens``): one MTData2 per epoch, Float32, in
  LLCP order: PacketCounter, SampleTimeFine (10 kHz, wraps 864e6), Quaternion
  (S=FLU -> L=ENU), Acceleration, RateOfTurn, MagneticField (sensor frame FLU),
  StatusWord. NED/FRD: ``q_ned = q_c (x) q_enu (x) (0,1,0,0)``; vectors (x,-y,-z).
* ``dvl`` (stream 1, ``drivers.waterlinked``): json_v3.3 ``velocity`` reports;
  vx/vy/vz in the DVL frame = body FRD (no mounting offset); time_of_validity /
  time_of_transmission in Unix µs on the DVL clock (host t + ``dvl.clock_offset_s``).
* ``usbl`` (stream 2, ``drivers.seatrac``): CID_STATUS with ENVIRONMENT (depth
  dm) at the depth rate; ``relay``: CID_DAT_RECEIVE whose packet is a navfix
  (local north/east/depth cm, sigma cm, AGE_MS); ``reverse``: host->device
  CID_PING_SEND (a TX record), its ``$40`` echo, then CID_PING_RESP with an
  ACOFIX (range, USBL angles, position block = beacon minus vehicle, dm) or
  CID_PING_ERROR (RESP_TIMEOUT) for a missed fix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drivers import seatrac, waterlinked, xsens
from navd.sim.dvl import DvlData, beam_unit_vectors
from navd.sim.imu import ImuData
from navd.sim.params import ScenarioParams
from navd.sim.usbl import DepthData, UsblData, UsblWire

PING_TIMEOUT_S = 0.9  # a missed reverse ping reports CID_PING_ERROR this long after sending
DVL_FORMAT = "json_v3.3"


@dataclass(frozen=True, slots=True)
class Frames:
    """One stream's encoded messages (device -> host) and host -> device commands."""

    frames: list[bytes]
    t_rx: np.ndarray  #: receive time of each frame (sorted)
    tx: list[tuple[float, bytes]]  #: (host send time, bytes) written to the device


def imu_frames(d: ImuData) -> Frames:
    """Every MTData2 frame of the run."""
    f32 = xsens.Precision.Float32
    rows = zip(d.packet_counter.tolist(), d.sample_time_fine.tolist(),
               d.quaternion.astype(np.float64).tolist(), d.acc.astype(np.float64).tolist(),
               d.gyr.astype(np.float64).tolist(), d.mag.astype(np.float64).tolist(),
               d.status_word.tolist(), strict=True)
    out = [xsens.encode(xsens.MTData2(xsens.ahrs_packets(
        packet_counter=pc, sample_time_fine=stf, quaternion=q, acc=a, gyr=g, mag=m,
        status_word=sw, precision=f32, coord=xsens.Coord.ENU)))
        for pc, stf, q, a, g, m, sw in rows]
    return Frames(out, d.t_rx, [])


def dvl_frames(d: DvlData) -> Frames:
    """Every velocity report line of the run."""
    beams = beam_unit_vectors()
    v64 = d.velocity.astype(np.float64)
    beam_v = (v64 @ beams.T).astype(np.float32).astype(np.float64)
    dist = np.where(d.altitude[:, None] > 0, d.altitude[:, None].astype(np.float64)
                    / beams[None, :, 2], -1.0).astype(np.float32).astype(np.float64)
    out = []
    for i in range(len(d.t)):
        ok = bool(d.valid[i])
        s2 = float(d.sigma[i]) ** 2
        cov = ((s2, 0.0, 0.0), (0.0, s2, 0.0), (0.0, 0.0, s2))
        trans = tuple(waterlinked.Transducer(
            id=b, velocity=float(beam_v[i, b]) if ok else 0.0, distance=float(dist[i, b]),
            rssi=-35.0 - 2.0 * b, nsd=-95.0, beam_valid=ok) for b in range(4))
        msg = waterlinked.VelocityReport(
            vx=float(v64[i, 0]), vy=float(v64[i, 1]), vz=float(v64[i, 2]), velocity_valid=ok,
            time=round(float(d.time_ms[i]), 3), fom=float(d.fom[i]), covariance=cov,
            altitude=float(d.altitude[i]), transducers=trans, status=0,
            time_of_validity=int(d.time_of_validity_us[i]),
            time_of_transmission=int(d.time_of_transmission_us[i]), format=DVL_FORMAT)
        out.append(waterlinked.encode(msg))
    return Frames(out, d.t_rx, [])


def _acofix(sc: ScenarioParams, w: UsblWire, i: int, blocks: bool, src: int, dest: int,
            msg_type: int) -> seatrac.AcoFix:
    yaw, pitch, roll = (int(v) / 10 for v in w.attitude_dd[i])
    rng = pos = usbl = None
    if blocks:
        rng = seatrac.AcoRange(int(w.range_time_100ns[i] * 16e3 / 1e7), w.range_time_100ns[i]
                               / 1e7, int(w.range_dm[i]) / 10)
        usbl = seatrac.AcoUsbl((-62.0, -61.5, -62.3, -61.8), int(w.azimuth_dd[i]) / 10,
                               int(w.elevation_dd[i]) / 10, 0.3)
        e, n, dd = (int(v) / 10 for v in w.rel_dm[i])
        pos = seatrac.AcoPosition(e, n, dd)
    return seatrac.AcoFix(dest_id=dest, src_id=src, flags=0, msg_type=msg_type, yaw_deg=yaw,
                          pitch_deg=pitch, roll_deg=roll,
                          depth_local_m=int(w.depth_local_dm[i]) / 10,
                          vos_mps=sc.environment.sound_speed_m_s, rssi_db=-60.0,
                          range=rng, usbl=usbl, position=pos)


def usbl_frames(sc: ScenarioParams, u: UsblData, w: UsblWire, dep: DepthData) -> Frames:
    """The vehicle SeaTrac's serial output (and the host's pings in reverse mode)."""
    st = sc.station
    items: list[tuple[float, int, bytes]] = []
    env_dm = np.round(dep.depth_m * 10).astype(np.int64)
    for i in range(len(dep.t)):
        env = seatrac.Environment(supply_mv=12000, temp_c=18.0,
                                  pressure_mbar=round(float(dep.pressure_mbar[i])),
                                  depth_m=int(env_dm[i]) / 10,
                                  vos_mps=sc.environment.sound_speed_m_s)
        msg = seatrac.Status(output=int(seatrac.StatusOutput.ENVIRONMENT),
                             timestamp_ms=int(dep.timestamp_ms[i]), environment=env)
        items.append((float(dep.t_rx[i]), 0, seatrac.encode(msg)))
    tx: list[tuple[float, bytes]] = []
    for i in range(len(u.t)):
        if sc.usbl.mode == "relay":
            if not u.ok[i]:
                continue
            fix = seatrac.NavFix(seq=i % 256, source_id=st.beacon_id,
                                 vehicle_id=st.vehicle_beacon_id, age_ms=int(w.age_ms[i]),
                                 north_m=int(w.north_cm[i]) / 100,
                                 east_m=int(w.east_cm[i]) / 100,
                                 depth_m=int(w.depth_cm[i]) / 100,
                                 sigma_h_m=int(w.sigma_cm[i]) / 100)
            aco = _acofix(sc, w, i, False, st.beacon_id, st.vehicle_beacon_id,
                          seatrac.AmsgType.MSG_OWAY)
            msg = seatrac.DatReceive(aco, 0, seatrac.encode_navfix(fix), 1)
            items.append((float(u.t_rx[i]), 1, seatrac.encode(msg)))
            continue
        t_ping = float(u.t_ping[i])
        tx.append((t_ping, seatrac.encode(seatrac.PingSendCmd(st.beacon_id,
                                                              seatrac.AmsgType.MSG_REQU))))
        echo = seatrac.PingSendResp(seatrac.Cst.OK, st.beacon_id)
        items.append((t_ping + 0.004, 1, seatrac.encode(echo)))
        if u.ok[i]:
            aco = _acofix(sc, w, i, True, st.beacon_id, st.vehicle_beacon_id,
                          seatrac.AmsgType.MSG_RESPU)
            items.append((float(u.t_rx[i]), 2, seatrac.encode(seatrac.PingResp(aco))))
        else:
            err = seatrac.PingError(seatrac.Cst.XCVR_RESP_TIMEOUT, st.beacon_id)
            items.append((t_ping + PING_TIMEOUT_S, 2, seatrac.encode(err)))
    items.sort(key=lambda it: (it[0], it[1]))
    t_rx = np.round(np.array([it[0] for it in items]) * 1e9) * 1e-9
    return Frames([it[2] for it in items], np.maximum.accumulate(t_rx), tx)
