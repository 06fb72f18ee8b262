"""The scenario schema: every parameter, its unit and its default, with the source.

Each dataclass is one YAML mapping; a field's name carries its unit. Defaults come
from Liu et al. 2024 (Table 3 sensor errors, section 2.4 lever arms, section 4 trials)
or, where the paper is silent, from the device datasheets / protocol briefs in
``/work/shared/protocols`` (named in the comment). ``docs/scenarios.md`` documents
the same table for users.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Origin:
    """Geodetic origin of the local NED frame."""

    lat_deg: float = 31.0268  # Dianshan Lake near Shanghai (the authors' area; illustrative)
    lon_deg: float = 120.9390
    alt_m: float = 3.0


@dataclass(frozen=True, slots=True)
class Trajectory:
    """The horizontal path: explicit waypoints or a built-in pattern.

    ``waypoints`` rows are ``[north_m, east_m]`` or ``[north_m, east_m, speed_m_s]``
    (the speed of the leg that starts there). Patterns: ``rectangle`` (``length_m``
    along ``heading_deg``, ``width_m`` to starboard, ``laps`` times round) and
    ``lawnmower`` (``legs`` legs of ``length_m`` joined by ``spacing_m`` steps).
    """

    pattern: Literal["waypoints", "rectangle", "lawnmower"] = "waypoints"
    waypoints: list[list[float]] = field(default_factory=list)
    length_m: float = 500.0
    width_m: float = 300.0
    laps: int = 1
    legs: int = 10
    spacing_m: float = 30.0
    heading_deg: float = 0.0
    start_north_m: float = 0.0
    start_east_m: float = 0.0


@dataclass(frozen=True, slots=True)
class Motion:
    """Vehicle dynamics along the path."""

    speed_m_s: float = 1.1  # section 4: 3.2 km / 2848 s = 1.12 m/s; 5.3 km / 4983 s = 1.06 m/s
    accel_m_s2: float = 0.05  # speed changes are acceleration limited
    max_turn_rate_deg_s: float = 5.0  # sets the turn radius speed / rate
    turn_smoothing_s: float = 4.0  # yaw-rate onset time (turns are C1, not corners)
    hold_start_s: float = 20.0  # stationary at the start (IMU/filter alignment)
    surge_noise_m_s: float = 0.02  # slow random speed variation (1-sigma)
    sideslip_std_deg: float = 1.0  # heading minus course (crab), slow Gauss-Markov
    sideslip_tau_s: float = 60.0
    roll_wave_deg: float = 0.8  # small roll oscillation amplitude
    roll_wave_period_s: float = 5.0
    pitch_wave_deg: float = 0.5
    pitch_wave_period_s: float = 7.0
    roll_per_turn_rate: float = 0.3  # deg of roll per deg/s of yaw rate (outward heel)


@dataclass(frozen=True, slots=True)
class Depth:
    """Depth profile: ``profile`` rows ``[t_s, depth_m]`` (linear, rate limited)."""

    profile: list[list[float]] = field(default_factory=lambda: [[0.0, 0.5], [60.0, 2.0]])
    max_rate_m_s: float = 0.2
    smoothing_s: float = 5.0


@dataclass(frozen=True, slots=True)
class Environment:
    """The lake."""

    bottom_depth_m: float = 12.0  # flat bottom; DVL altitude = bottom - depth
    sound_speed_m_s: float = 1480.0  # true speed of sound (acoustic travel times)
    water_density_kg_m3: float = 998.0  # fresh water
    gravity_m_s2: float = 9.794  # local g near 31 deg N
    atmosphere_mbar: float = 1013.0
    mag_inclination_deg: float = 46.0  # geomagnetic dip near Shanghai (IGRF, approx.)


@dataclass(frozen=True, slots=True)
class Station:
    """Surface X150 (``usbl.mode: relay``) or surveyed beacon (``reverse``), local NED."""

    north_m: float = -50.0
    east_m: float = -50.0
    down_m: float = 0.5  # relay: X150 hull-mounted below the RTK antenna (section 4)
    beacon_id: int = 1  # the station's SeaTrac id
    vehicle_beacon_id: int = 2  # the vehicle's SeaTrac id


@dataclass(frozen=True, slots=True)
class LeverArms:
    """Sensor positions relative to the IMU, body FRD (section 2.4)."""

    dvl_m: Vec3 = (0.0, 0.0, -0.05)  # l_DVL, section 2.4
    usbl_m: Vec3 = (0.5, 0.0, 0.05)  # l_USBL, section 2.4


@dataclass(frozen=True, slots=True)
class Link:
    """How bytes reach the host: latency and read chunking of one stream."""

    latency_s: float = 0.003  # fixed part (frame serialisation, driver)
    latency_jitter_s: float = 0.002  # mean of an exponential extra delay
    burst_prob: float = 0.02  # a message is held and delivered with the next one
    split_prob: float = 0.1  # a message arrives in two reads
    split_across_prob: float = 0.1  # a read ends inside the next message
    baud: int = 115200  # serial bit rate (8N1 => 10 bits per byte) for piece timing


@dataclass(frozen=True, slots=True)
class Imu:
    """Xsens MTi-G-700 model (section 4) and its heading error."""

    rate_hz: float = 100.0
    heading_bias_deg: float = 1.5  # constant; paper: average yaw error 1.41-2 deg (sec. 4)
    heading_rw_deg_sqrt_h: float = 0.5  # slow random walk of the heading error
    heading_noise_deg: float = 0.1  # white
    # Magnetic deviation a1 sin(psi) + b1 cos(psi) + a2 sin(2psi) + b2 cos(2psi), deg.
    deviation_deg: tuple[float, float, float, float] = (0.6, -0.4, 0.3, 0.2)
    roll_bias_deg: float = 0.1
    pitch_bias_deg: float = -0.15
    roll_pitch_noise_deg: float = 0.05  # white
    gyro_bias_instability_deg_h: float = 10.0  # Table 3: in-run bias stability 10 deg/h
    gyro_bias_tau_s: float = 300.0  # Gauss-Markov correlation time (assumed)
    gyro_noise_deg_s_sqrt_hz: float = 0.01  # MTi-G-700 datasheet noise density
    accel_bias_instability_ug: float = 15.0  # Table 3: in-run bias stability 15 ug
    accel_bias_tau_s: float = 300.0
    accel_noise_ug_sqrt_hz: float = 80.0  # MTi-G-700 datasheet noise density
    mag_noise: float = 0.005  # white, units of the normalised field (|B| = 1)
    clock_offset_s: float = 1234.5  # SampleTimeFine epoch: device time = host t + offset
    link: Link = field(default_factory=lambda: Link(latency_s=0.006, burst_prob=0.03))


@dataclass(frozen=True, slots=True)
class Dvl:
    """Water Linked DVL A125 model (section 4)."""

    rate_hz: float = 8.0  # paper: DVL 5-7 Hz typical; A125 2-15 Hz (dvl.md section 3)
    rate_jitter_s: float = 0.005
    scale_error: float = 0.0101  # Table 3: long-term accuracy 1.01 % of velocity
    noise_m_s: float = 0.008  # white, per axis
    dropout_prob: float = 0.003  # per report: a burst of missing reports starts
    dropout_mean_s: float = 3.0  # mean burst length (exponential)
    invalid_prob: float = 0.01  # report with velocity_valid false (lost lock)
    spike_prob: float = 0.002  # valid report with an outlier on one axis
    spike_m_s: float = 0.5  # spike magnitude (1-sigma)
    processing_s: float = 0.1  # time_of_transmission - time_of_validity (dvl.md 12.2: 189 ms)
    processing_jitter_s: float = 0.02
    clock_offset_s: float = 1.7e9  # DVL Unix clock = host t + offset (s)
    clock_drift_ppm: float = 0.0
    link: Link = field(default_factory=lambda: Link(
        latency_s=0.004, latency_jitter_s=0.002, burst_prob=0.0, split_prob=0.05,
        split_across_prob=0.0, baud=10_000_000))  # TCP: ~4 ms mean latency (dvl.md section 1)


@dataclass(frozen=True, slots=True)
class Usbl:
    """SeaTrac X150/X110 model (section 4)."""

    mode: Literal["relay", "reverse"] = "relay"
    rate_hz: float = 1.0  # paper: USBL 1-2 Hz typical
    range_std_m: float = 0.1  # Table 3: range resolution +-0.1 m
    angle_std_deg: float = 1.0  # Table 3: angular ~+-1 deg (typ 2 % of acoustic range)
    outlier_prob: float = 0.02  # multipath: fix tens of metres off
    outlier_min_m: float = 10.0
    outlier_max_m: float = 50.0
    miss_prob: float = 0.05  # no fix this cycle
    response_time_s: float = 0.01  # XCVR_RESP_TIME default 10 ms (seatrac.md section 2b)
    processing_s: float = 0.15  # relay: surface host computes and queues the fix
    dat_s_per_byte: float = 0.08  # relay: DAT air time ~80 ms per byte (seatrac.md, DG-p.116)
    ahrs_heading_bias_deg: float = 2.0  # reverse: vehicle X150 AHRS yaw error (rotates fix)
    ahrs_heading_noise_deg: float = 0.5
    clock_offset_s: float = 77.0  # SeaTrac TIMESTAMP epoch (ms since power-up) = t + offset
    link: Link = field(default_factory=lambda: Link(latency_s=0.004, burst_prob=0.0))


@dataclass(frozen=True, slots=True)
class DepthSensor:
    """SeaTrac pressure sensor, reported in CID_STATUS ENVIRONMENT (0.1 m resolution)."""

    rate_hz: float = 5.0  # STATUS_MODE 3 = 5 Hz (seatrac.md section 2a)
    bias_m: float = 0.03
    noise_m: float = 0.02


@dataclass(frozen=True, slots=True)
class ScenarioParams:
    """A whole scenario (the resolved YAML document)."""

    name: str = "custom"
    description: str = ""
    duration_s: float | None = None  # cut (or extend, stationary) the run
    origin: Origin = field(default_factory=Origin)
    trajectory: Trajectory = field(default_factory=Trajectory)
    motion: Motion = field(default_factory=Motion)
    depth: Depth = field(default_factory=Depth)
    environment: Environment = field(default_factory=Environment)
    station: Station = field(default_factory=Station)
    lever_arms: LeverArms = field(default_factory=LeverArms)
    imu: Imu = field(default_factory=Imu)
    dvl: Dvl = field(default_factory=Dvl)
    usbl: Usbl = field(default_factory=Usbl)
    depth_sensor: DepthSensor = field(default_factory=DepthSensor)
