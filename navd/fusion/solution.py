"""The navigator's output: ``NavSolution``, its flags and per-sensor status."""

from __future__ import annotations

import enum
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, fields


class NavFlags(enum.IntFlag):
    """Health of a solution (bits are stable: they go into logs and NMEA sinks)."""

    NONE = 0
    IMU_OK = 1 << 0
    """Attitude valid and an IMU sample within ``timeout_imu_s``."""
    DVL_AIDING = 1 << 1
    """A DVL velocity fused within ``timeout_dvl_s``."""
    USBL_AIDING = 1 << 2
    """A USBL fix fused within ``timeout_usbl_s``."""
    DEPTH_OK = 1 << 3
    """A depth sample within ``timeout_depth_s``."""
    DEAD_RECKONING = 1 << 4
    """No USBL aiding: position is integrated from velocity (covariance grows)."""
    DVL_TIMEOUT = 1 << 5
    USBL_TIMEOUT = 1 << 6
    IMU_TIMEOUT = 1 << 7
    DEPTH_TIMEOUT = 1 << 8
    USBL_REJECTED = 1 << 9
    """The latest USBL fix was gated out (enhanced mode) or too old to place."""
    DVL_REJECTED = 1 << 10
    """The latest DVL ping was invalid or gated out."""
    ENHANCED = 1 << 11
    """Produced by the ``enhanced`` mode."""
    ALIGNING = 1 << 12
    """Enhanced mode at start-up: no position yet (NaN). Waiting for the consensus of
    USBL fixes, then for the position's 1-sigma to come down (``init_align_*``)."""


@dataclass(frozen=True, slots=True)
class SensorStatus:
    """One sensor's state and counters.

    Attributes:
        state: ``'waiting'`` (nothing yet), ``'received'`` (data, none usable
            yet), ``'valid'`` (last one fused), ``'rejected'`` (last one invalid
            or gated out), ``'timeout'`` (nothing fused within its timeout).
        accepted: measurements fused (IMU/depth: samples used).
        rejected: measurements not fused (invalid, gated, too old).
    """

    state: str
    accepted: int
    rejected: int


SENSOR_NAMES = ("imu", "dvl", "usbl", "depth")


def aiding_count(accepted: Sequence[int], rejected: Sequence[int]) -> int:
    """DVL reports and USBL fixes fused or rejected, in all, from per-sensor counters in
    ``SENSOR_NAMES`` order: it changes at every epoch that used an aiding measurement."""
    return accepted[1] + rejected[1] + accepted[2] + rejected[2]


class SensorTable(Mapping[str, SensorStatus]):
    """Read-only ``name -> SensorStatus`` for ``imu``, ``dvl``, ``usbl``, ``depth``.

    Built once per solution from three tuples; the ``SensorStatus`` objects are
    made on access (the navigator emits 50 solutions a second).
    """

    __slots__ = ("_accepted", "_rejected", "_states")

    def __init__(self, states: tuple[str, ...], accepted: tuple[int, ...],
                 rejected: tuple[int, ...]) -> None:
        self._states, self._accepted, self._rejected = states, accepted, rejected

    def __getitem__(self, name: str) -> SensorStatus:
        try:
            i = SENSOR_NAMES.index(name)
        except ValueError:
            raise KeyError(name) from None
        return SensorStatus(self._states[i], self._accepted[i], self._rejected[i])

    def __iter__(self) -> Iterator[str]:
        return iter(SENSOR_NAMES)

    def __len__(self) -> int:
        return len(SENSOR_NAMES)

    def __repr__(self) -> str:
        return f"SensorTable({dict(self)!r})"

    def aiding_taken(self) -> int:
        """DVL reports and USBL fixes fused or rejected so far (``aiding_count``)."""
        return aiding_count(self._accepted, self._rejected)

    def state(self, name: str) -> str:
        """One sensor's state, without building its ``SensorStatus``."""
        try:
            return self._states[SENSOR_NAMES.index(name)]
        except ValueError:
            raise KeyError(name) from None

    def rows(self) -> Iterator[tuple[str, str, int, int]]:
        """``(name, state, accepted, rejected)`` per sensor, without building objects."""
        return zip(SENSOR_NAMES, self._states, self._accepted, self._rejected, strict=True)


@dataclass(frozen=True)
class NavSolution:
    """The navigation solution at time ``t``.

    Position is that of the IMU (the body origin) in the local NED frame and on
    WGS-84; ``down_m`` comes from the depth sensor. Body velocity (u, v, w) is
    FRD; (vn, ve) its horizontal NED components. Attitude is NED Euler (eq. 8),
    yaw true and clockwise from north in [0, 360) (bias-corrected in enhanced
    mode). ``var_*``/``cov_ne`` are the filter's covariances (m², m²/s²).

    ``dr_north_m``/``dr_east_m``: the DVL-only dead-reckoning baseline (IMU
    attitude and eq. 13 velocity integrated, no USBL; started at the first fix).
    ``usbl_fix``: (t_validity, north_m, east_m) of the raw fix (after eq. 15)
    consumed in this step, else None. ``heading_bias_deg``/``dvl_scale``: the
    enhanced mode's estimates (None in paper mode).
    """

    t: float
    north_m: float
    east_m: float
    down_m: float
    lat_deg: float
    lon_deg: float
    u_m_s: float
    v_m_s: float
    w_m_s: float
    vn_m_s: float
    ve_m_s: float
    roll_deg: float
    pitch_deg: float
    yaw_deg: float
    var_n_m2: float
    var_e_m2: float
    cov_ne_m2: float
    var_u_m2_s2: float
    var_v_m2_s2: float
    var_w_m2_s2: float
    yaw_std_deg: float
    flags: NavFlags
    sensors: Mapping[str, SensorStatus]
    dr_north_m: float
    dr_east_m: float
    usbl_fix: tuple[float, float, float] | None
    heading_bias_deg: float | None
    dvl_scale: float | None


_FIELDS = tuple(f.name for f in fields(NavSolution))
_new = object.__new__
_set = object.__setattr__


def make_solution(*values: object) -> NavSolution:
    """``NavSolution(*values)`` at half the cost, for the navigator's 50 Hz output.

    A frozen dataclass sets each field through ``object.__setattr__`` (~0.1 µs
    a field); this fills the instance dict in one go. The result is an ordinary
    ``NavSolution`` (equality, repr, ``dataclasses.asdict`` and frozenness
    unchanged); it has no ``__post_init__`` to skip.
    """
    sol = _new(NavSolution)
    _set(sol, "__dict__", dict(zip(_FIELDS, values, strict=True)))
    return sol
