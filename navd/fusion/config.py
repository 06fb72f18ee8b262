"""Fusion parameters (the ``fusion:`` section of the daemon's YAML).

Every field is a plain float/int/bool/tuple with its unit in the name, so the
daemon's generic loader maps YAML keys onto it by name and type. Noise values
are 1-sigma; process noises are continuous-time spectral densities (variance
growth per second), discretised over each propagation interval (see
``models.process_noise``).
"""

from __future__ import annotations

from dataclasses import dataclass

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class FusionConfig:
    """Parameters of both fusion modes.

    Attributes:
        lever_arm_dvl_m: ``l_DVL``, IMU to DVL in body FRD (m), section 2.4, eq. (13).
        lever_arm_usbl_m: ``l_USBL``, IMU to USBL head in body FRD (m), section 2.4, eq. (15).
        dvl_scale: ``δk`` of eq. (13), the calibrated DVL scale factor (1 = none).
            The enhanced mode estimates a residual scale on top of it.
        tau_s: complementary-filter time constant τ of eq. (2) (s); used only when
            the IMU gives no orientation of its own.
        gravity_m_s2: g of eq. (1) (m/s²).
        mag_declination_deg: magnetic declination added to the magnetometer
            heading of eq. (1) to get true heading (deg, east positive).
        imu_yaw_std_deg: 1-sigma of the IMU heading (deg); the reported yaw std in
            paper mode, the yaw-noise floor in enhanced mode.
        q_position_m2_s: position process noise (m²/s): unmodelled motion (currents
            acting between DVL pings, attitude interpolation). Both modes.
        q_velocity_m2_s3: body-velocity random walk (m²/s³). An AUV at 1-2 m/s
            changes speed by ~0.05 m/s over a second in a manoeuvre; 0.05² keeps
            the velocity free to follow that between 8 Hz DVL pings. Both modes.
        dvl_std_m_s: DVL velocity noise per axis (m/s); a reported figure of merit
            replaces it when larger.
        usbl_std_m: horizontal USBL noise (m) when a fix reports no ``std_m``
            (SeaTrac X110: ~1° of a 100 m slant range ≈ 1.7 m, plus range noise).
        usbl_std_floor_m: lower bound on a fix's reported ``std_m`` (m).
        usbl_station_ned_m: enhanced, relay USBL: local NED (m) of the surface
            station that makes the fixes, or None if unknown. A USBL measures a
            range (Table 3: ±0.1 m) and two angles (~±1°), so a fix's error is an
            ellipse: small along the line from the station (the one a reverse fix
            names, ``UsblFix.beacon_ned_m``, or this one), ``std_m`` (the angles
            times the range) across it (``models.usbl_noise``). With neither, the
            fix's noise is the circle of ``std_m``.
        usbl_range_std_m: enhanced: 1-sigma of a fix along the line from the station
            (m): the USBL's range error (Table 3: ±0.1 m).
        usbl_range_scale_std: enhanced: relative range error, from the sound speed the
            USBL assumes (a sound speed known to ~3 m/s of 1500: 0.2 %).
        init_position_std_m: initial position 1-sigma before the first fix (m).
        init_velocity_std_m_s: initial body-velocity 1-sigma (m/s).
        init_heading_bias_std_deg: enhanced: initial heading-bias 1-sigma (deg).
        init_dvl_scale_std: enhanced: initial residual DVL-scale 1-sigma (-).
        q_heading_bias_rad2_s: enhanced: heading-bias random walk while holding a
            course (rad²/s): slow change with location (≈0.5° per 10 min).
        q_heading_bias_turn_rad2_rad: enhanced: extra variance of the constant
            heading-bias state b0 per radian turned (rad²/rad). The deviation's
            first and second harmonics are states of their own (``heading``,
            H1), so this only covers what they leave: higher harmonics and
            heeling error of a few tenths of a degree, which a quarter turn can
            change by their full size: (0.3°)² per π/2 rad ≈ 2e-5.
        init_deviation_std_deg: enhanced: prior 1-sigma of each deviation harmonic
            a1, b1, a2, b2 (deg). A swung (compensated) compass on a small AUV
            keeps its deviation within a couple of degrees; the prior also keeps
            the deviation at headings never visited near zero.
        q_deviation_rad2_s: enhanced: random walk of each deviation harmonic
            (rad²/s). The vehicle's magnetic signature is fixed up to payload or
            battery-current changes and the slowly varying local field, a fraction
            of a degree per hour: (0.2°)²/h ≈ 3.4e-9.
        q_dvl_scale_1_s: enhanced: residual DVL-scale random walk (1/s).
        gate_probability: enhanced: χ² gate probability for USBL and DVL innovations.
        gate_reacquire_count: enhanced: after this many consecutive rejected USBL
            fixes the position covariance is inflated by the innovation so the
            next fix is taken (a drifted filter is not locked out forever), provided
            those rejected fixes agree with each other (a real jump, not a burst of
            multipath outliers in random directions).
        init_consensus_count: enhanced: the position is initialised only when this
            many buffered USBL fixes, carried forward with the dead reckoning,
            agree within the χ² gate of their ``std_m``; until then the solution
            has no position (NaN). Fixes that disagree with the consensus are
            rejected.
        init_consensus_window: enhanced: most USBL fixes kept while waiting for a
            consensus (the oldest is dropped, as rejected, beyond it).
        init_align_std_m: enhanced: after the consensus, the position is still not
            reported (NaN, flag ALIGNING) until its horizontal 1-sigma (the major
            semi-axis of the error ellipse) is below this (m), or
            ``init_align_max_s`` has passed, as an INS reports no position before it
            has aligned. Three fixes of a far station can agree and still be several
            metres off across the line of sight; more fixes shrink that.
        init_align_max_s: enhanced: longest alignment after the consensus (s); the
            position is reported after it whatever its 1-sigma.
        timeout_imu_s: no IMU sample for this long sets IMU_TIMEOUT (s).
        timeout_dvl_s: no accepted DVL velocity for this long sets DVL_TIMEOUT (s).
        timeout_usbl_s: no accepted USBL fix for this long sets USBL_TIMEOUT (s).
        timeout_depth_s: no depth sample for this long sets DEPTH_TIMEOUT (s).
        reverse_heading_jacobian: enhanced, reverse-mode USBL: give the re-resolved
            fix its heading-error columns ``-J r f`` in H (``heading`` H4) instead
            of taking it as a position. Off by default: with one beacon the heading
            error is unobservable either way (its states are frozen, see
            ``enhanced``), and on the simulated trials the Jacobian form came out
            worse (mean error +15-25 %) than the plain one.
        history_s: enhanced: how far back a late USBL fix can be applied at its
            time of validity (s); older fixes are dropped and counted as rejected.
    """

    lever_arm_dvl_m: Vec3 = (0.0, 0.0, -0.05)
    lever_arm_usbl_m: Vec3 = (0.5, 0.0, 0.05)
    dvl_scale: float = 1.0
    tau_s: float = 2.0
    gravity_m_s2: float = 9.80665
    mag_declination_deg: float = 0.0
    imu_yaw_std_deg: float = 1.0
    q_position_m2_s: float = 0.01
    q_velocity_m2_s3: float = 0.0025
    dvl_std_m_s: float = 0.02
    usbl_std_m: float = 2.0
    usbl_std_floor_m: float = 0.3
    usbl_station_ned_m: Vec3 | None = None
    usbl_range_std_m: float = 0.1
    usbl_range_scale_std: float = 0.002
    init_position_std_m: float = 100.0
    init_velocity_std_m_s: float = 1.0
    init_heading_bias_std_deg: float = 5.0
    init_dvl_scale_std: float = 0.02
    q_heading_bias_rad2_s: float = 1.3e-7
    q_heading_bias_turn_rad2_rad: float = 2.0e-5
    init_deviation_std_deg: float = 2.0
    q_deviation_rad2_s: float = 3.4e-9
    q_dvl_scale_1_s: float = 1.0e-9
    gate_probability: float = 0.999
    gate_reacquire_count: int = 5
    init_consensus_count: int = 3
    init_consensus_window: int = 8
    init_align_std_m: float = 1.0
    init_align_max_s: float = 30.0
    timeout_imu_s: float = 0.5
    timeout_dvl_s: float = 3.0
    timeout_usbl_s: float = 15.0
    timeout_depth_s: float = 2.0
    history_s: float = 10.0
    reverse_heading_jacobian: bool = False

    def __post_init__(self) -> None:
        """Reject values the filters cannot use."""
        if not 0.0 < self.gate_probability < 1.0:
            raise ValueError("gate_probability must be in (0, 1)")
        if self.tau_s < 0.0 or self.history_s < 0.0 or self.init_align_max_s < 0.0:
            raise ValueError("tau_s, history_s and init_align_max_s must be >= 0")
        if self.usbl_range_scale_std < 0.0:
            raise ValueError("usbl_range_scale_std must be >= 0")
        if self.gate_reacquire_count < 1:
            raise ValueError("gate_reacquire_count must be >= 1")
        if not 1 <= self.init_consensus_count <= self.init_consensus_window:
            raise ValueError("need 1 <= init_consensus_count <= init_consensus_window")
        for name in ("dvl_std_m_s", "usbl_std_m", "usbl_std_floor_m", "init_position_std_m",
                     "init_velocity_std_m_s", "usbl_range_std_m", "init_align_std_m"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} must be > 0")
