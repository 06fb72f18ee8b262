"""Shared fixtures: a stand-in for ``navd.fusion.estimator.NavSolution``."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import pytest


class Flags(enum.IntFlag):
    """The flag names the sinks look for (a subset of the estimator's)."""

    NONE = 0
    DVL_AIDING = 1
    USBL_AIDING = 2
    DEAD_RECKONING = 4
    DVL_TIMEOUT = 8
    USBL_TIMEOUT = 16
    INVALID = 32


class SensorState(enum.Enum):
    RECEIVED = "received"
    VALID = "valid"
    WAITING = "waiting"
    REJECTED = "rejected"


@dataclass(frozen=True)
class SensorStatus:
    state: SensorState
    age_s: float
    rejected: int = 0


@dataclass(frozen=True)
class FakeSolution:
    """Same attribute names as NavSolution."""

    t: float = 100.0
    north_m: float = 10.0
    east_m: float = -5.0
    down_m: float = 2.5
    lat_deg: float = 47.37701234
    lon_deg: float = -8.5415678
    u_m_s: float = 0.6
    v_m_s: float = 0.0
    w_m_s: float = 0.0
    vn_m_s: float = 0.5
    ve_m_s: float = 0.3
    roll_deg: float = 1.0
    pitch_deg: float = -2.0
    yaw_deg: float = 123.4
    var_n_m2: float = 1.0
    var_e_m2: float = 2.0
    cov_ne_m2: float = 0.3
    var_u_m2_s2: float = 0.01
    var_v_m2_s2: float = 0.01
    var_w_m2_s2: float = 0.02
    yaw_std_deg: float = 0.5
    flags: Flags = Flags.DVL_AIDING | Flags.USBL_AIDING
    sensors: dict[str, Any] = field(default_factory=lambda: {
        "imu": SensorStatus(SensorState.VALID, 0.01),
        "dvl": SensorStatus(SensorState.VALID, 0.2),
        "usbl": SensorStatus(SensorState.REJECTED, 1.5, rejected=2),
    })


UTC_T = datetime(2024, 12, 12, 10, 11, 12, 345678, tzinfo=UTC)


@pytest.fixture
def solution() -> FakeSolution:
    return FakeSolution()


@pytest.fixture
def dr_solution() -> FakeSolution:
    return FakeSolution(flags=Flags.DVL_AIDING | Flags.DEAD_RECKONING | Flags.USBL_TIMEOUT)
