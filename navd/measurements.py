"""What the fusion core sees: sensor measurements in SI units, with times.

Every measurement carries ``t``, its time of validity in seconds on the host's
monotonic clock (or the replay/simulation clock standing in for it), and
``t_rx``, when the host received it. Frames are named in the field names:
``_body`` is the vehicle body frame (x forward, y starboard, z down, section 2.4
of the paper), ``_ned`` the local navigation frame (North, East, Down) around the
configured origin. They are named tuples: immutable, and cheap to build at
hundreds of thousands per replay. Device-specific units and frames (Xsens ENU, deci-degrees,
DVL mounting) are converted before a measurement is built (``navd.sources``).
"""

from __future__ import annotations

from typing import NamedTuple

Vec3 = tuple[float, float, float]


class ImuSample(NamedTuple):
    """One IMU epoch, body frame FRD (already converted from the device's ENU/FLU).

    ``roll``/``pitch``/``yaw`` (rad, NED, yaw clockwise from north) are the
    device's own orientation output if it gave one, else ``None`` and the core
    runs the complementary filter of eq. (1)-(2) on gyro, accel and mag.
    """

    t: float
    t_rx: float
    gyro_body_rad_s: Vec3
    accel_body_m_s2: Vec3 | None = None
    mag_body: Vec3 | None = None
    roll_rad: float | None = None
    pitch_rad: float | None = None
    yaw_rad: float | None = None


class DvlVelocity(NamedTuple):
    """DVL bottom-track velocity at the DVL, body frame FRD (m/s), before eq. (13).

    ``valid`` is the device's own validity flag; ``fom`` its figure of merit
    (m/s, 1-sigma-like) when it reports one.
    """

    t: float
    t_rx: float
    velocity_body_m_s: Vec3
    valid: bool = True
    fom_m_s: float | None = None
    altitude_m: float | None = None


class UsblFix(NamedTuple):
    """A USBL position of the vehicle's USBL head, local NED (m), before eq. (15).

    ``t`` is the time of validity (when the acoustic signal was received), which
    can be well before ``t_rx`` for a fix relayed from a surface station.
    ``std_m`` is the horizontal 1-sigma accuracy the device or model gives.

    A reverse-mode fix (the vehicle's USBL pinged a surveyed beacon) also
    carries ``beacon_ned_m``, the beacon's local NED (m), and
    ``heading_used_rad``, the heading (rad, clockwise from north, the device's
    own magnetic axes) with which the device resolved the beacon relative to
    itself, so the fusion core can re-resolve the fix with its own heading.
    Both are None for a fix that does not depend on the vehicle's heading.
    """

    t: float
    t_rx: float
    position_ned_m: Vec3
    std_m: float | None = None
    range_m: float | None = None
    beacon_ned_m: Vec3 | None = None
    heading_used_rad: float | None = None


class DepthSample(NamedTuple):
    """Depth of the vehicle from its pressure sensor (m, positive down)."""

    t: float
    t_rx: float
    depth_m: float


Measurement = ImuSample | DvlVelocity | UsblFix | DepthSample
