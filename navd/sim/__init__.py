"""The lake-trial simulator (Liu et al. 2024, section 4): truth, sensor errors, device bytes.

Measurement level (what the fusion core sees)::

    from navd.sim import load_scenario, simulate
    sc = load_scenario("rectangle", {"duration_s": 300})
    res = simulate(sc, seed=1)
    res.truth.north_m            # numpy arrays per truth.csv column, IMU rate
    res.measurements             # ImuSample/DvlVelocity/UsblFix/DepthSample, sorted by t_rx

Byte level: :func:`navd.sim.output.write_run` writes ``truth.csv``,
``scenario.yaml`` and ``raw.navdlog`` (the devices' byte streams through the
project's codecs, chunked as serial/TCP reads arrive); ``navd simulate`` wraps it.
Frames, units and timestamps on each wire: ``navd/sim/conventions.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

from navd.measurements import Measurement
from navd.sim.dvl import DvlData, simulate_dvl
from navd.sim.imu import ImuData, simulate_imu
from navd.sim.measure import all_measurements
from navd.sim.noise import streams
from navd.sim.scenario import BUILTINS, Scenario, dump_yaml, load_scenario
from navd.sim.truth import TRUTH_COLUMNS, Truth, make_truth
from navd.sim.usbl import DepthData, UsblData, UsblWire, simulate_depth, simulate_usbl, usbl_wire

__all__ = [
    "BUILTINS", "TRUTH_COLUMNS", "DeviceData", "Scenario", "SimResult", "Truth", "dump_yaml",
    "load_scenario", "simulate",
]


@dataclass(frozen=True, slots=True)
class DeviceData:
    """What each device sends, as arrays of wire values (input of the byte level)."""

    imu: ImuData
    dvl: DvlData
    usbl: UsblData
    usbl_wire: UsblWire
    depth: DepthData


@dataclass(frozen=True, slots=True)
class SimResult:
    """One simulated run."""

    scenario: Scenario
    seed: int
    truth: Truth
    measurements: list[Measurement]
    devices: DeviceData


def simulate(scenario: Scenario, seed: int) -> SimResult:
    """Simulate ``scenario`` with ``seed``: same inputs give identical results."""
    rng = streams(seed)
    truth = make_truth(scenario, rng)
    imu = simulate_imu(scenario, truth, rng)
    dvl = simulate_dvl(scenario, truth, rng)
    usbl = simulate_usbl(scenario, truth, rng)
    wire = usbl_wire(usbl)
    depth = simulate_depth(scenario, truth, rng)
    meas = all_measurements(scenario, imu, dvl, usbl, wire, depth)
    return SimResult(scenario, seed, truth, meas, DeviceData(imu, dvl, usbl, wire, depth))
