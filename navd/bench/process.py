"""The daemon under test: its generated configuration, its process, its /proc figures.

The daemon runs as a separate process (``python -m navd run --config FILE``),
exactly as systemd would start it, so the bench measures the real thing: start-up,
device configuration over the ptys and TCP, outputs over UDP, SIGTERM. Set
``NAVD_BENCH_PROFILE=FILE`` to run it under cProfile (the profile is written when
it exits after SIGTERM; read it with ``python -m pstats FILE``).
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from navd.geodesy import LocalFrame
from navd.sim.params import ScenarioParams

CLK_TCK = os.sysconf("SC_CLK_TCK")
PR_SET_PDEATHSIG = 1  # prctl(2)


@dataclass(frozen=True, slots=True)
class Endpoints:
    """Where the daemon finds its devices and sends its outputs."""

    imu_port: str
    usbl_port: str
    dvl_port: int
    nmea_port: int
    json_port: int
    recorder_dir: str


def daemon_config(sc: ScenarioParams, ep: Endpoints, *, mode: str = "enhanced",
                  loop_hz: float = 50.0, nmea_hz: float = 10.0, json_hz: float | None = None,
                  log_level: str = "info") -> dict[str, Any]:
    """The YAML document for a daemon that talks to the simulated devices of ``sc``."""
    o = sc.origin
    imu_hz = round(sc.imu.rate_hz)
    usbl: dict[str, Any] = {
        "port": ep.usbl_port, "mode": sc.usbl.mode, "beacon_id": sc.station.beacon_id,
        "interval_s": round(1.0 / sc.usbl.rate_hz, 6), "timeout_s": 1.0}
    if sc.usbl.mode == "reverse":
        st = sc.station
        lat, lon, _ = LocalFrame(o.lat_deg, o.lon_deg, o.alt_m).to_geodetic(
            st.north_m, st.east_m, 0.0)
        usbl["beacon"] = {"lat_deg": float(lat), "lon_deg": float(lon), "depth_m": st.down_m}
    fusion: dict[str, Any] = {"mode": mode, "lever_arm_dvl_m": list(sc.lever_arms.dvl_m),
                              "lever_arm_usbl_m": list(sc.lever_arms.usbl_m)}
    if sc.usbl.mode == "relay":  # a moored surface station: its position is surveyed too
        st = sc.station
        fusion["usbl_station_ned_m"] = [st.north_m, st.east_m, st.down_m]
    return {
        "devices": {
            "imu": {"port": ep.imu_port, "baudrate": 115200,
                    "rates": dict.fromkeys(("orientation", "acceleration", "rate_of_turn",
                                            "magnetic_field", "sample_time_fine",
                                            "status_word"), imu_hz)},
            "dvl": {"host": "127.0.0.1", "port": ep.dvl_port, "reconnect_min_s": 0.1,
                    "reconnect_max_s": 1.0,
                    "speed_of_sound": sc.environment.sound_speed_m_s},  # -> set_config
            "usbl": usbl,
        },
        "origin": {"lat_deg": o.lat_deg, "lon_deg": o.lon_deg, "height_m": o.alt_m},
        "loop": {"rate_hz": loop_hz},
        "fusion": fusion,
        "outputs": [
            {"type": "nmea_udp", "host": "127.0.0.1", "port": ep.nmea_port, "rate_hz": nmea_hz,
             "profile": "strict"},
            {"type": "json_udp", "host": "127.0.0.1", "port": ep.json_port,
             "rate_hz": json_hz or loop_hz},
        ],
        "recorder": {"enabled": True, "directory": ep.recorder_dir, "fsync": "never"},
        "logging": {"level": log_level, "format": "json"},
    }


def write_config(doc: dict[str, Any], path: str | Path) -> Path:
    """Write ``doc`` as YAML to ``path``."""
    path = Path(path)
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


@dataclass(frozen=True, slots=True)
class ProcSample:
    """CPU time and memory of a process at one instant."""

    t: float  # host monotonic
    cpu_s: float  # utime + stime
    user_s: float  # utime alone (stime = cpu_s - user_s: syscalls, the kernel's share)
    vmrss_kb: int
    vmhwm_kb: int


def proc_sample(pid: int) -> ProcSample:
    """Read /proc/PID/stat (utime, stime) and /proc/PID/status (VmRSS, VmHWM).

    Raises:
        ProcessLookupError: the process is gone.
    """
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError as exc:
        raise ProcessLookupError(pid) from exc
    t = time.monotonic()
    fields = stat[stat.rindex(")") + 2:].split()  # comm may hold spaces; field 3 is state
    utime, stime = int(fields[11]), int(fields[12])  # fields 14 and 15 of proc(5)
    mem = {}
    for line in status.splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmHWM"):
            mem[key] = int(value.split()[0])
    return ProcSample(t, (utime + stime) / CLK_TCK, utime / CLK_TCK, mem.get("VmRSS", 0),
                      mem.get("VmHWM", 0))


def cpu_percent(a: ProcSample, b: ProcSample) -> float:
    """CPU use between two samples, % of one core."""
    return 100.0 * (b.cpu_s - a.cpu_s) / (b.t - a.t) if b.t > a.t else float("nan")


def user_percent(a: ProcSample, b: ProcSample) -> float:
    """User-mode CPU between two samples, % of one core (the rest is in the kernel)."""
    return 100.0 * (b.user_s - a.user_s) / (b.t - a.t) if b.t > a.t else float("nan")


#: ``navd`` under cProfile timed by CPU time (process_time), not wall time: a profile of
#: a mostly idle daemon by wall time blames whatever call the scheduler preempted.
_PROFILED = """\
import cProfile, sys, time
from navd.cli import main
out, sys.argv = sys.argv[1], ["navd", *sys.argv[2:]]
prof = cProfile.Profile(time.process_time)
try:
    code = prof.runcall(main)
finally:
    prof.dump_stats(out)
sys.exit(code)
"""


def pin_to(cpus: set[int] | None) -> None:
    """Run this process on ``cpus`` only (no-op for None or where unsupported)."""
    if cpus:
        with contextlib.suppress(OSError, AttributeError):
            os.sched_setaffinity(0, cpus)


def die_with_parent() -> None:
    """In the child before exec: SIGTERM it if the bench dies, even by SIGKILL (Linux)."""
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def child_preexec(cpus: set[int] | None) -> Callable[[], None]:
    """The pre-exec hook of a bench child: it dies with the bench and runs on ``cpus``."""

    def preexec() -> None:
        die_with_parent()
        pin_to(cpus)

    return preexec


async def stop_for_json(proc: asyncio.subprocess.Process, timeout_s: float = 5.0
                        ) -> dict[str, Any] | None:
    """SIGTERM a child that answers with a JSON line on stdout, and read it: its last line
    as an object, or None (no answer in time, or not JSON: then it is killed). Always
    reaped, its pipe read to the end."""
    if proc.returncode is None:
        with contextlib.suppress(ProcessLookupError):
            proc.send_signal(signal.SIGTERM)
    try:
        async with asyncio.timeout(timeout_s):
            out, _ = await proc.communicate()
        doc = json.loads(out.decode().strip().splitlines()[-1])
    except (TimeoutError, ValueError, IndexError):
        with contextlib.suppress(ProcessLookupError):
            proc.kill()
        await proc.communicate()
        return None
    return doc if isinstance(doc, dict) else None


class DaemonProcess:
    """``python -m navd run --config FILE`` as a child; reaped (``kill`` on error paths)."""

    def __init__(self, config: str | Path, log_path: str | Path,
                 env: dict[str, str] | None = None, cpus: set[int] | None = None) -> None:
        self.cpus = cpus  #: CPUs the daemon may run on (None: any)
        self.config = Path(config)
        self.log_path = Path(log_path)
        self.env = env
        self.proc: asyncio.subprocess.Process | None = None
        self.exit_code: int | None = None
        self.stop_s: float | None = None  # SIGTERM to exit

    @property
    def pid(self) -> int:
        """The child's pid."""
        assert self.proc is not None
        return self.proc.pid

    def command(self) -> list[str]:
        """The command line (under cProfile if ``NAVD_BENCH_PROFILE`` is set)."""
        env = self.env if self.env is not None else os.environ
        prof = env.get("NAVD_BENCH_PROFILE")
        args = ["run", "--config", str(self.config)]
        if prof:
            return [sys.executable, "-c", _PROFILED, prof, *args]
        return [sys.executable, "-m", "navd", *args]

    async def start(self) -> None:
        """Spawn the daemon; its stdout and stderr go to ``log_path``."""
        env = dict(os.environ if self.env is None else self.env)
        env.setdefault("PYTHONUNBUFFERED", "1")
        env.pop("NOTIFY_SOCKET", None)  # not ours to notify systemd with
        env.pop("WATCHDOG_USEC", None)
        with open(self.log_path, "ab") as log:
            self.proc = await asyncio.create_subprocess_exec(
                *self.command(), stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                env=env, preexec_fn=child_preexec(self.cpus))

    @property
    def running(self) -> bool:
        """True while the child has not exited."""
        return self.proc is not None and self.proc.returncode is None

    async def terminate(self, timeout_s: float = 10.0) -> int:
        """SIGTERM, wait up to ``timeout_s``, then SIGKILL; returns the exit code."""
        assert self.proc is not None
        if self.proc.returncode is None:
            t0 = time.monotonic()
            with contextlib.suppress(ProcessLookupError):
                self.proc.send_signal(signal.SIGTERM)
            try:
                async with asyncio.timeout(timeout_s):
                    await self.proc.wait()
                self.stop_s = time.monotonic() - t0
            except TimeoutError:
                self.kill()
                await self.proc.wait()
        self.exit_code = self.proc.returncode
        return int(self.exit_code)

    def kill(self) -> None:
        """SIGKILL if still running (error paths)."""
        if self.proc is not None and self.proc.returncode is None:
            with contextlib.suppress(ProcessLookupError):
                self.proc.kill()

    def log_tail(self, n: int = 4000) -> str:
        """The end of the daemon's log."""
        try:
            return self.log_path.read_text(errors="replace")[-n:]
        except OSError:
            return ""
