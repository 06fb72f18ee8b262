"""One bench run: simulated devices + the daemon as a child process + its outputs, measured.

Sequence (every step under a deadline, everything torn down in ``finally``)::

    simulate(scenario, seed) -> devices on ptys/TCP -> UDP listeners -> config -> daemon
    -> the IMU sees GoToMeasurement: simulated t = 0 (clock start)
    -> devices play the scenario for `duration_s` of wall time; CPU sampled from
       w0 + settle_s to the end of the streams
    -> wait until the daemon has read every byte written -> SIGTERM -> exit code

``run_bench(options)`` returns a ``BenchRun`` holding the JSON-able ``report`` and
the live objects (devices, listener, paths) for tests.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
import os
import platform
import shutil
import sys
import tempfile
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from navd.bench import report as rep
from navd.bench.clock import SimClock
from navd.bench.devices import DvlDevice, ImuDevice, UsblDevice, scaled_result, stop_all
from navd.bench.faultreport import fault_report
from navd.bench.faults import DiskFiller, FaultContext, FaultRecord, FaultSpec, run_schedule
from navd.bench.idleloop import IdleLoop, IdleLoopResult
from navd.bench.outputs import OutputListener
from navd.bench.process import (
    DaemonProcess,
    Endpoints,
    ProcSample,
    cpu_percent,
    daemon_config,
    proc_sample,
    user_percent,
    write_config,
)
from navd.bench.stallprobe import StallProbe, Stalls
from navd.config import JsonUdpOutput
from navd.errors import NavdError
from navd.sim import SimResult, load_scenario, simulate


class BenchError(NavdError):
    """The bench could not complete a run (the daemon died, never configured a device...)."""

    exit_code = 1


@dataclass
class BenchOptions:
    """What to run (the ``navd bench`` options)."""

    scenario: str = "rectangle"
    duration_s: float = 60.0  # wall time of streaming, after the IMU is configured
    time_scale: float = 1.0
    seed: int = 1
    udp: tuple[str, int] | None = None
    mode: str = "enhanced"
    loop_hz: float = 50.0
    nmea_hz: float = 10.0
    #: the JSON feed's rate grid: the daemon's default (``JsonUdpOutput``), plus the
    #: epochs that used a DVL report or USBL fix (``on_aiding``): the latency figure
    json_hz: float | None = JsonUdpOutput().rate_hz
    overrides: dict[str, Any] = field(default_factory=dict)  # scenario overrides (dotted)
    workdir: Path | None = None  # kept after the run if given, else a temp dir
    startup_timeout_s: float = 30.0
    settle_s: float = 2.0  # CPU sampling starts this long after simulated t = 0
    stop_timeout_s: float = 10.0
    during: Callable[[BenchRun], Awaitable[None]] | None = None  # runs alongside the streams
    faults: list[FaultSpec] | None = None  # fault schedule (navd.bench.faults)
    baseline: dict[str, Any] | None = None  # a no-fault report to compare accuracy with
    disk_mb: int = 64  # size of the recorder's tmpfs when a disk_full fault is scheduled
    #: give the daemon a CPU of its own (``cpu_split``): on the vehicle the devices are
    #: hardware, not processes competing with navd for its computer's cores
    isolate_daemon: bool = True


@dataclass
class BenchRun:
    """A run's results and its parts."""

    options: BenchOptions
    workdir: Path
    sim: SimResult
    clock: SimClock
    devices: dict[str, Any]
    listener: OutputListener
    daemon: DaemonProcess
    config_path: Path
    recorder_dir: Path
    report: dict[str, Any] = field(default_factory=dict)
    samples: list[ProcSample] = field(default_factory=list)
    fault_records: list[FaultRecord] = field(default_factory=list)
    window: tuple[float, float] = (math.nan, math.nan)  # host time of the measured span
    stalls: Stalls = field(default_factory=Stalls)  # the machine's own stalls (stallprobe)
    #: the daemon's own last word per device (``navd_stop`` log event): bytes read and not
    #: recorded, after it read what its links still held at SIGTERM
    final_devices: dict[str, Any] = field(default_factory=dict)
    #: an empty asyncio loop ticking at the loop rate on the daemon's CPU over the same
    #: span (``navd.bench.idleloop``): the machine's floor for the daemon's CPU figure
    idle_loop: IdleLoopResult | None = None


def _sim(opts: BenchOptions) -> SimResult:
    over = {"duration_s": opts.duration_s * opts.time_scale + 2.0, **opts.overrides}
    sc = load_scenario(opts.scenario, over)
    return scaled_result(simulate(sc, opts.seed), opts.time_scale)


async def _until(aw: Awaitable[Any], daemon: DaemonProcess, timeout_s: float, what: str) -> Any:
    """Await ``aw`` unless the daemon exits first or ``timeout_s`` passes (-> BenchError)."""
    assert daemon.proc is not None
    task = asyncio.ensure_future(aw)
    died = asyncio.ensure_future(daemon.proc.wait())
    try:
        done, _ = await asyncio.wait({task, died}, timeout=timeout_s,
                                     return_when=asyncio.FIRST_COMPLETED)
    finally:
        for f in (died, task):
            if not f.done():
                f.cancel()
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await f
    if task in done:
        return task.result()
    if died in done or not daemon.running:
        raise BenchError(f"the daemon exited with {daemon.proc.returncode} while waiting for "
                         f"{what}; its log ends:\n{daemon.log_tail()}")
    raise BenchError(f"timed out after {timeout_s:g} s waiting for {what}; "
                     f"the daemon's log ends:\n{daemon.log_tail()}")


def cpu_split() -> tuple[set[int], set[int]] | None:
    """(the daemon's CPU, the bench's CPUs): the highest-numbered CPU this process may
    use for the daemon (and the stall probe, which watches that CPU), the rest for the
    simulated devices and the bench; None with fewer than two CPUs."""
    try:
        cpus = sorted(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return None
    return ({cpus[-1]}, set(cpus[:-1])) if len(cpus) >= 2 else None


async def run_bench(opts: BenchOptions) -> BenchRun:
    """Run the bench once (see the module docstring)."""
    tmp = None
    if opts.workdir is None:
        tmp = tempfile.mkdtemp(prefix="navd-bench-")
        workdir = Path(tmp)
    else:
        workdir = Path(opts.workdir)
        workdir.mkdir(parents=True, exist_ok=True)
    split = cpu_split() if opts.isolate_daemon else None
    before = os.sched_getaffinity(0) if split else None
    try:
        if split:
            os.sched_setaffinity(0, split[1])
        return await _run(opts, workdir, split)
    finally:
        if before is not None:
            with contextlib.suppress(OSError):
                os.sched_setaffinity(0, before)
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


async def _run(opts: BenchOptions, workdir: Path,
               split: tuple[set[int], set[int]] | None = None) -> BenchRun:
    res = _sim(opts)
    clock = SimClock(opts.time_scale)
    imu = ImuDevice(workdir / "imu", clock, res)
    dvl = DvlDevice(clock, res)
    usbl = UsblDevice(workdir / "usbl", clock, res)
    imu.on_measurement = clock.start
    devices = {"imu": imu, "dvl": dvl, "usbl": usbl}
    listener = OutputListener(opts.udp)
    rec_dir = workdir / "recordings"
    rec_dir.mkdir(exist_ok=True)
    cfg_path = workdir / "navd.yaml"
    daemon = DaemonProcess(cfg_path, workdir / "navd.log", cpus=split[0] if split else None)
    run = BenchRun(opts, workdir, res, clock, devices, listener, daemon, cfg_path, rec_dir)
    tasks: list[asyncio.Task[Any]] = []
    probe: StallProbe | None = None
    idle = IdleLoop(opts.loop_hz, split[0] if split else None)
    disk = DiskFiller(rec_dir, opts.disk_mb) if opts.faults else None
    try:
        if disk is not None and any(f.kind == "disk_full" for f in opts.faults or []):
            await disk.prepare()
        for d in devices.values():
            await d.start()
        await listener.start()
        ep = Endpoints(str(imu.port.path), str(usbl.port.path), dvl.server.port,
                       listener.nmea_port, listener.json_port, str(rec_dir))
        write_config(daemon_config(res.scenario, ep, mode=opts.mode, loop_hz=opts.loop_hz,
                                   nmea_hz=opts.nmea_hz, json_hz=opts.json_hz), cfg_path)
        await daemon.start()
        probe = StallProbe(cpus=split[0] if split else None, watch_pid=daemon.pid)
        await probe.start()
        await _until(clock.wait_started(), daemon, opts.startup_timeout_s,
                     "the daemon to configure the IMU (GoToMeasurement)")
        sim_end = opts.duration_s * opts.time_scale
        tasks = [asyncio.create_task(d.run(sim_end), name=f"bench-{n}")
                 for n, d in devices.items()]
        if opts.during is not None:
            tasks.append(asyncio.create_task(opts.during(run), name="bench-during"))
        if opts.faults:
            st = res.scenario.station
            ctx = FaultContext(devices, np.random.default_rng(opts.seed + 7919), disk,
                               res.scenario.usbl.mode, st.beacon_id, st.vehicle_beacon_id,
                               alive=lambda: daemon.running)
            tasks.append(asyncio.create_task(
                run_schedule(ctx, opts.faults, clock, run.fault_records), name="bench-faults"))
        await _until(listener.first_json.wait(), daemon, opts.startup_timeout_s,
                     "the first JSON output")
        settle = min(opts.settle_s, opts.duration_s / 4)
        await _until(clock.sleep_until(settle * opts.time_scale), daemon, settle + 5, "settling")
        run.samples.append(proc_sample(daemon.pid))
        await idle.start()
        await _until(asyncio.gather(*tasks[:3]), daemon, opts.duration_s + 30, "the streams")
        run.samples.append(proc_sample(daemon.pid))
        run.idle_loop = await idle.stop()
        for t in tasks[3:]:
            await _until(t, daemon, 60, t.get_name())
        await _wait_all_read(run)
        await daemon.terminate(opts.stop_timeout_s)
        run.stalls = await probe.stop()
        run.final_devices = _final_devices(daemon)
        run.window = (run.samples[0].t, run.samples[1].t)
        run.report = build_report(run)
        if opts.faults:
            run.report["faults"] = fault_report(run, run.fault_records, opts.baseline)
        return run
    finally:
        for t in tasks:
            t.cancel()
        for t in tasks:
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await t
        daemon.kill()
        await idle.stop()
        if probe is not None:
            await probe.abort()
        if daemon.proc is not None and daemon.proc.returncode is None:
            with contextlib.suppress(Exception):
                await asyncio.wait_for(daemon.proc.wait(), 5)
        await stop_all(list(devices.values()))
        listener.close()
        if disk is not None:
            await disk.release(keep=opts.workdir is not None)


def _bytes_rx(doc: dict[str, Any] | None) -> dict[str, int]:
    c = (doc or {}).get("counters") or {}
    return {n: int(c.get(f"{n}_bytes_rx") or 0) for n in ("imu", "dvl", "usbl")}


def _final_devices(daemon: DaemonProcess) -> dict[str, Any]:
    """The ``devices`` of the daemon's ``navd_stop`` log event (JSON logs), or {}."""
    for line in reversed(daemon.log_tail(20000).splitlines()):
        if '"navd_stop"' in line:
            try:
                doc = json.loads(line)
            except ValueError:
                return {}
            devices = doc.get("devices")
            return devices if isinstance(devices, dict) else {}
    return {}


async def _wait_all_read(run: BenchRun, timeout_s: float = 10.0) -> None:
    """Until a JSON epoch shows the daemon has read every byte the devices wrote."""
    written = {n: d.port.stats.bytes_written - d.port.stats.discarded_at_close
               for n, d in run.devices.items()}
    if all(_bytes_rx(run.listener.json.last)[n] >= written[n] for n in written):
        return
    with contextlib.suppress(TimeoutError):
        async with asyncio.timeout(timeout_s):
            await run.listener.wait_json(
                lambda doc: all(_bytes_rx(doc)[n] >= written[n] for n in written))


def _cpu_net(run: BenchRun, a: ProcSample, b: ProcSample) -> float | None:
    """The daemon's CPU % less what it was charged for machine stalls (None without a
    real-time probe watching it)."""
    s = run.stalls
    if not s.realtime or b.t <= a.t:
        return None
    return max(0.0, b.cpu_s - a.cpu_s - s.charged_within(a.t, b.t)) / (b.t - a.t) * 100.0


def build_report(run: BenchRun) -> dict[str, Any]:
    """The JSON-able report of a finished run."""
    opts, clock, lst = run.options, run.clock, run.listener
    a, b = run.samples[0], run.samples[-1]
    dvl: DvlDevice = run.devices["dvl"]
    lat = rep.latencies_ms(dvl.report_writes, lst.json, (a.t, b.t - 0.2))
    sim_end = opts.duration_s * opts.time_scale
    r: dict[str, Any] = {
        "scenario": opts.scenario, "usbl_mode": run.sim.scenario.usbl.mode, "seed": opts.seed,
        "mode": opts.mode, "duration_s": opts.duration_s, "time_scale": opts.time_scale,
        "sim_duration_s": sim_end, "loop_hz": opts.loop_hz,
        "json_rate_hz": opts.json_hz or opts.loop_hz,
        "accuracy": rep.accuracy(run.sim.truth, lst.json, clock, (0.0, sim_end)),
        "rates": rep.rates(lst.nmea, lst.json, (a.t, b.t)),
        "nmea_sentences": len(lst.nmea) + lst.nmea.parse_failures,
        "nmea_parse_failures": lst.nmea.parse_failures,
        "json_epochs": len(lst.json),
        "latency_ms": rep.percentiles(lat),
        "latency_net_ms": rep.percentiles(rep.latencies_ms(
            dvl.report_writes, lst.json, (a.t, b.t - 0.2), sent=True, stalls=run.stalls)
            if run.stalls.realtime else np.empty(0)),
        "daemon": {"cpu_percent": cpu_percent(a, b), "cpu_user_percent": user_percent(a, b),
                   "cpu_net_percent": _cpu_net(run, a, b),
                   "cpu_window_s": b.t - a.t,
                   "idle_loop_cpu_percent": run.idle_loop.cpu_percent if run.idle_loop
                   else None,
                   "vmrss_mb": b.vmrss_kb / 1024, "vmhwm_mb": b.vmhwm_kb / 1024,
                   "exit_code": run.daemon.exit_code, "stop_s": run.daemon.stop_s,
                   # the daemon runs on the bench's own interpreter (its build matters)
                   "python": f"{platform.python_version()} {os.path.realpath(sys.executable)}"},
        "devices": {n: d.summary() for n, d in run.devices.items()},
        "daemon_bytes_rx": _bytes_rx(lst.json.last),
        "machine": {**run.stalls.summary(), "daemon_cpus": sorted(run.daemon.cpus or [])},
        "forwarded_nmea": lst.forwarded,
    }
    r["targets"] = rep.targets(r, opts.loop_hz)
    return r
