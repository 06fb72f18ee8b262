"""The bench: the daemon as a child process against simulated devices on real ptys and TCP.

``run_bench(BenchOptions(...))`` simulates a scenario (``navd.sim``), serves it
through devices that speak the real protocols (``navd.bench.devices``: an Xsens
and a SeaTrac on ptys, a Water Linked DVL as a TCP server), runs ``navd run``
against them, listens to its NMEA and JSON outputs over UDP and reports accuracy,
output rates, DVL-to-output latency, CPU and memory (``navd.bench.report``).
``navd bench`` is the command line.
"""

from __future__ import annotations

from navd.bench.clock import SimClock, play
from navd.bench.devices import DvlDevice, ImuDevice, UsblDevice, scaled_result
from navd.bench.outputs import OutputListener
from navd.bench.ports import PortStats, PtyPort, TcpServerPort
from navd.bench.process import DaemonProcess, Endpoints, daemon_config, proc_sample
from navd.bench.run import BenchError, BenchOptions, BenchRun, build_report, run_bench

__all__ = [
    "BenchError", "BenchOptions", "BenchRun", "DaemonProcess", "DvlDevice", "Endpoints",
    "ImuDevice", "OutputListener", "PortStats", "PtyPort", "SimClock", "TcpServerPort",
    "UsblDevice", "build_report", "daemon_config", "play", "proc_sample", "run_bench",
    "scaled_result",
]
