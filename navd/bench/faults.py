"""Fault injection for the bench: what can go wrong with the devices, on a schedule.

A fault is a *kind* (the ``FAULTS`` table: the device it hits, the USBL modes it
applies to, its default duration and its injector) placed at ``at_s`` wall
seconds after simulated ``t = 0``. Injectors act on the simulated devices
(``navd.bench.devices``) and their ports, never on the daemon:

* link faults: ``*_unplug`` (the pty closed and re-created behind the same path
  after ``duration_s``), ``dvl_restart`` (the TCP server goes away and comes back
  on the same port), ``dvl_stall`` (connection open, nothing sent);
* wire damage: ``*_garbage`` (random bursts between frames), ``*_corrupt`` (one bit
  flipped inside each of a few real frames; DVL: lines cut short, as TCP does not
  flip bits), ``*_oversize`` (an Xsens extended frame claiming 2048 bytes, a 100 kB
  DVL JSON line, a 5 kB SeaTrac line);
* bad data: ``dvl_lock_loss`` (velocity_valid false), ``dvl_nan`` (NaN/Infinity
  velocities flagged valid), ``dvl_clock_step`` (time of validity +1000 s, kept),
  ``usbl_outlier`` (multipath fixes tens of metres off), ``usbl_foreign`` /
  ``usbl_bad_navfix`` (relay: DATs from another source id, malformed navfixes),
  ``usbl_timeout`` / ``usbl_busy`` / ``usbl_wrong_beacon`` (reverse: no answer to
  pings, CST_XCVR_BUSY, another beacon's response);
* ``disk_full``: the recorder's directory (a small tmpfs the bench mounts) filled
  with a ballast file, freed after ``duration_s``.

Injected garbage and extra frames are written with ``injected=True`` so the
ports count them apart from the device's own data. Every fault's host-time
window (``t_start``, ``t_end``, ``t_back`` = device back) goes into its
``FaultRecord`` for the analysis (``navd.bench.faultreport``).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import os
import shutil
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import structlog
import yaml

from drivers import seatrac
from navd.bench.devices import edit_report, foreign_id

log = structlog.get_logger("navd.bench")

DEFAULT_EVERY_S = 5.0
DEFAULT_FIRST_S = 4.0


@dataclass(frozen=True, slots=True)
class FaultSpec:
    """One scheduled fault: ``kind`` at ``at_s`` wall seconds after simulated t = 0."""

    kind: str
    at_s: float
    duration_s: float


@dataclass
class FaultRecord:
    """What happened when a fault was injected (host monotonic times)."""

    spec: FaultSpec
    device: str
    t_start: float = math.nan
    t_end: float = math.nan
    t_back: float | None = None  # link faults: when the device was reachable again
    injected_bytes: int = 0
    details: dict[str, Any] = field(default_factory=dict)
    error: str = ""


@dataclass
class FaultContext:
    """What the injectors act on."""

    devices: dict[str, Any]
    rng: np.random.Generator
    disk: DiskFiller | None = None
    usbl_mode: str = "relay"
    beacon_id: int = 1
    vehicle_id: int = 2
    alive: Callable[[], bool] = lambda: True  # is the daemon still running?


Injector = Callable[[FaultContext, FaultRecord], Awaitable[None]]


@dataclass(frozen=True, slots=True)
class FaultKind:
    """A row of the fault table."""

    device: str
    duration_s: float
    inject: Injector
    modes: tuple[str, ...] = ("relay", "reverse")
    link: bool = False  # the device goes away and comes back (reconnect time applies)


# --------------------------------------------------------------------------- helpers

def _now() -> float:
    return time.monotonic()


async def _hold(rec: FaultRecord) -> None:
    await asyncio.sleep(rec.spec.duration_s)


def _count(limit: int) -> Callable[[Callable[[bytes], bytes]], Callable[[bytes], bytes | None]]:
    """A transform applied to the next ``limit`` frames only."""

    def wrap(fn: Callable[[bytes], bytes]) -> Callable[[bytes], bytes | None]:
        left = [limit]

        def tf(frame: bytes) -> bytes | None:
            if left[0] <= 0:
                return frame
            left[0] -= 1
            return fn(frame)

        return tf

    return wrap


async def _with_transform(dev: Any, tf: Callable[[bytes], bytes | None], rec: FaultRecord,
                          ) -> None:
    dev.transform = tf
    try:
        await _hold(rec)
    finally:
        dev.transform = None


def _flip_bit(rng: np.random.Generator, frame: bytes, lo: int = 1) -> bytes:
    b = bytearray(frame)
    hi = max(lo + 1, len(b) - 2)  # inside the frame: not its line ending
    i = int(rng.integers(lo, hi))
    b[i] ^= 1 << int(rng.integers(0, 8))
    return bytes(b)


async def _bursts(ctx: FaultContext, rec: FaultRecord, make: Callable[[], bytes],
                  n: int = 5) -> None:
    dev = ctx.devices[rec.device]
    gap = rec.spec.duration_s / n
    for _ in range(n):
        data = make()
        if dev.inject(data):
            rec.injected_bytes += len(data)
        await asyncio.sleep(gap)


# --------------------------------------------------------------------------- link faults

async def _unplug(ctx: FaultContext, rec: FaultRecord) -> None:
    dev = ctx.devices[rec.device]
    rec.details["unread_at_close"] = await dev.port.unplug()
    await dev.stop()
    await _hold(rec)
    await dev.start()
    rec.t_back = _now()


async def _dvl_restart(ctx: FaultContext, rec: FaultRecord) -> None:
    dvl = ctx.devices["dvl"]
    await dvl.server.stop(graceful=True)
    await _hold(rec)
    await dvl.server.start()
    rec.t_back = _now()


async def _dvl_stall(ctx: FaultContext, rec: FaultRecord) -> None:
    dvl = ctx.devices["dvl"]
    dvl.stalled = True
    try:
        await _hold(rec)
    finally:
        dvl.stalled = False
    rec.t_back = _now()


# --------------------------------------------------------------------------- wire damage

async def _garbage(ctx: FaultContext, rec: FaultRecord) -> None:
    def make() -> bytes:
        n = int(ctx.rng.integers(200, 1500))
        return ctx.rng.integers(0, 256, n, dtype=np.uint8).tobytes()

    await _bursts(ctx, rec, make)


async def _corrupt(ctx: FaultContext, rec: FaultRecord) -> None:
    dev = ctx.devices[rec.device]
    await _with_transform(dev, _count(5)(lambda f: _flip_bit(ctx.rng, f)), rec)


async def _dvl_corrupt(ctx: FaultContext, rec: FaultRecord) -> None:
    def cut(line: bytes) -> bytes:  # a line cut short: TCP itself does not flip bits
        return line[: int(ctx.rng.integers(10, max(11, len(line) // 2)))] + b"\r\n"

    await _with_transform(ctx.devices["dvl"], _count(5)(cut), rec)


def xsens_oversize(rng: np.random.Generator, n: int = 2048) -> bytes:
    """An Xbus extended-length frame claiming ``n`` data bytes of junk, bad checksum."""
    junk = rng.integers(0, 256, n, dtype=np.uint8).tobytes()
    body = bytes((0xFF, 0x36, 0xFF, n >> 8, n & 0xFF)) + junk
    return b"\xfa" + body + bytes(((-sum(body) + 1) & 0xFF,))


async def _imu_oversize(ctx: FaultContext, rec: FaultRecord) -> None:
    await _bursts(ctx, rec, lambda: xsens_oversize(ctx.rng), n=3)


async def _dvl_oversize(ctx: FaultContext, rec: FaultRecord) -> None:
    line = b'{"type":"velocity","junk":"' + b"x" * 100_000 + b'"}\r\n'
    await _bursts(ctx, rec, lambda: line, n=2)


async def _usbl_oversize(ctx: FaultContext, rec: FaultRecord) -> None:
    def make() -> bytes:
        return b"$" + ctx.rng.integers(0, 16, 5000).astype(np.uint8).tobytes().hex()[
            :5000].upper().encode() + b"\r\n"

    await _bursts(ctx, rec, make, n=3)


# --------------------------------------------------------------------------- bad data

async def _dvl_lock_loss(ctx: FaultContext, rec: FaultRecord) -> None:
    def unlock(line: bytes) -> bytes:
        return edit_report(line, lambda d: d.update(velocity_valid=False))

    await _with_transform(ctx.devices["dvl"], unlock, rec)


async def _dvl_nan(ctx: FaultContext, rec: FaultRecord) -> None:
    values = (math.nan, math.inf, -math.inf)

    def poison(line: bytes) -> bytes:
        def edit(d: dict[str, Any]) -> None:
            k = int(ctx.rng.integers(0, 3))
            d[("vx", "vy", "vz")[k]] = values[int(ctx.rng.integers(0, 3))]
            d["velocity_valid"] = True

        return edit_report(line, edit)

    await _with_transform(ctx.devices["dvl"], _count(8)(poison), rec)


async def _dvl_clock_step(ctx: FaultContext, rec: FaultRecord) -> None:
    ctx.devices["dvl"].clock_step_us += 1_000_000_000  # +1000 s, and it stays stepped
    await _hold(rec)


def _relay_edit(frame: bytes, edit: Callable[[seatrac.DatReceive], bytes | None]) -> bytes:
    dec = seatrac.Decoder()
    dec.receive_data(frame)
    msg = dec.next_event()
    if not isinstance(msg, seatrac.DatReceive):
        return frame
    out = edit(msg)
    return frame if out is None else out


def _moved_fix(msg: seatrac.DatReceive, dn: float, de: float, source: int | None = None
               ) -> bytes | None:
    fix = seatrac.decode_navfix(bytes(msg.packet_data))
    if fix is None or fix.north_m is None or fix.east_m is None:
        return None
    from dataclasses import replace

    new = replace(fix, north_m=round(fix.north_m + dn, 2), east_m=round(fix.east_m + de, 2),
                  **({"source_id": source} if source is not None else {}))
    aco = msg.fix if source is None else replace(msg.fix, src_id=source)
    return seatrac.encode(replace(msg, fix=aco, packet_data=seatrac.encode_navfix(new)))


async def _usbl_outlier(ctx: FaultContext, rec: FaultRecord) -> None:
    dev = ctx.devices["usbl"]
    off = (float(ctx.rng.choice([-1, 1]) * ctx.rng.uniform(20, 40)),
           float(ctx.rng.choice([-1, 1]) * ctx.rng.uniform(20, 40)))
    rec.details["offset_ne_m"] = [round(off[0], 1), round(off[1], 1)]
    if ctx.usbl_mode == "reverse":
        dev.fix_offset_ne = off
        try:
            await _hold(rec)
        finally:
            dev.fix_offset_ne = None
        return

    def move(frame: bytes) -> bytes:
        return _relay_edit(frame, lambda m: _moved_fix(m, *off))

    await _with_transform(dev, move, rec)


async def _inject_edited_dat(ctx: FaultContext, rec: FaultRecord,
                             edit: Callable[[seatrac.DatReceive], bytes | None]) -> None:
    """After each real DAT frame of the fault's span, inject a copy made by ``edit``."""
    dev = ctx.devices["usbl"]

    def extra(frame: bytes) -> bytes:
        copy = _relay_edit(frame, edit)
        if copy is not frame and dev.inject(copy):
            rec.injected_bytes += len(copy)
        return frame

    await _with_transform(dev, extra, rec)


async def _usbl_foreign(ctx: FaultContext, rec: FaultRecord) -> None:
    other = foreign_id(ctx.beacon_id, ctx.vehicle_id)  # each real DAT, then a foreign one
    await _inject_edited_dat(ctx, rec, lambda m: _moved_fix(m, 150.0, -90.0, other))


async def _usbl_bad_navfix(ctx: FaultContext, rec: FaultRecord) -> None:
    from dataclasses import replace

    def bad(m: seatrac.DatReceive) -> bytes:
        data = bytearray(m.packet_data)
        data[0] ^= 0xFF  # wrong magic/version
        if ctx.rng.random() < 0.5:
            data = data[:-3]  # and sometimes short
        return seatrac.encode(replace(m, packet_data=bytes(data)))

    await _inject_edited_dat(ctx, rec, bad)


async def _ping_fault(ctx: FaultContext, rec: FaultRecord) -> None:
    dev = ctx.devices["usbl"]
    dev.ping_fault = rec.spec.kind.removeprefix("usbl_")
    try:
        await _hold(rec)
    finally:
        dev.ping_fault = None


# --------------------------------------------------------------------------- disk full

class DiskFiller:
    """The recorder directory on a small tmpfs, filled to ENOSPC and freed on demand.

    ``prepare`` mounts a ``size_mb`` tmpfs on the directory (root; falls back to
    nothing when ``mount`` is refused, and then the ``disk_full`` fault is
    skipped: filling the host's real disk is not an option).
    """

    def __init__(self, directory: Path, size_mb: int = 64) -> None:
        self.directory = Path(directory)
        self.size_mb = size_mb
        self.mounted = False
        self.reason = ""
        self._ballast = self.directory / ".ballast"

    async def prepare(self) -> bool:
        """Mount the tmpfs; True if done."""
        if shutil.which("mount") is None:
            self.reason = "no mount(8)"
            return False
        proc = await asyncio.create_subprocess_exec(
            "mount", "-t", "tmpfs", "-o", f"size={self.size_mb}m,mode=0755", "tmpfs",
            str(self.directory), stdout=asyncio.subprocess.DEVNULL,
            stderr=asyncio.subprocess.PIPE)
        _, err = await proc.communicate()
        if proc.returncode != 0:
            self.reason = f"mount refused: {err.decode(errors='replace').strip()}"
            return False
        self.mounted = True
        return True

    async def fill(self) -> int:
        """Make the filesystem full; returns the ballast bytes written.

        The tmpfs is first shrunk to what it holds plus a little (``remount``: no
        data moves), and only that little is filled with a ballast file: filling
        tens of MB would load the machine and blur the gap measurement.
        """
        st = os.statvfs(self.directory)
        used_kb = (st.f_blocks - st.f_bfree) * st.f_frsize // 1024
        await self._remount(f"size={used_kb + 256}k")
        return await asyncio.to_thread(self._fill)

    async def _remount(self, size: str) -> bool:
        proc = await asyncio.create_subprocess_exec(
            "mount", "-o", f"remount,{size}", str(self.directory),
            stdout=asyncio.subprocess.DEVNULL, stderr=asyncio.subprocess.DEVNULL)
        return await proc.wait() == 0

    def _fill(self) -> int:
        chunk = b"\0" * (64 << 10)
        n = 0
        fd = os.open(self._ballast, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        try:
            while True:
                try:
                    n += os.write(fd, chunk)
                except OSError:
                    if len(chunk) <= 512:
                        break
                    chunk = chunk[: len(chunk) // 8]  # fill the last blocks too
        finally:
            os.close(fd)
        return n

    async def free(self) -> None:
        """Delete the ballast and give the tmpfs its size back."""
        with contextlib.suppress(FileNotFoundError):
            await asyncio.to_thread(self._ballast.unlink)
        if self.mounted:
            await self._remount(f"size={self.size_mb}m")

    async def release(self, keep: bool = False) -> None:
        """Unmount (after the raw logs were read); idempotent. ``keep``: the files are
        moved to the directory underneath first."""
        if not self.mounted:
            return
        await self.free()
        saved = None
        if keep:
            saved = Path(await asyncio.to_thread(
                shutil.copytree, self.directory, self.directory.with_name(
                    self.directory.name + ".saved"), dirs_exist_ok=True))
        proc = await asyncio.create_subprocess_exec(
            "umount", "-l", str(self.directory), stdout=asyncio.subprocess.DEVNULL,
            stderr=asyncio.subprocess.DEVNULL)
        await proc.wait()
        self.mounted = False
        if saved is not None:
            await asyncio.to_thread(shutil.copytree, saved, self.directory, dirs_exist_ok=True)
            await asyncio.to_thread(shutil.rmtree, saved, True)


async def _disk_full(ctx: FaultContext, rec: FaultRecord) -> None:
    disk = ctx.disk
    if disk is None or not disk.mounted:
        rec.details["skipped"] = disk.reason if disk is not None else "no disk filler"
        return
    rec.details["ballast_kb"] = round(await disk.fill() / 1e3)
    try:
        await _hold(rec)
    finally:
        await disk.free()
    rec.t_back = _now()


# --------------------------------------------------------------------------- the table

FAULTS: dict[str, FaultKind] = {
    "imu_unplug": FaultKind("imu", 2.0, _unplug, link=True),
    "usbl_unplug": FaultKind("usbl", 2.0, _unplug, link=True),
    "dvl_restart": FaultKind("dvl", 2.0, _dvl_restart, link=True),
    "dvl_stall": FaultKind("dvl", 4.0, _dvl_stall),
    "imu_garbage": FaultKind("imu", 1.0, _garbage),
    "usbl_garbage": FaultKind("usbl", 1.0, _garbage),
    "dvl_garbage": FaultKind("dvl", 1.0, _garbage),
    "imu_corrupt": FaultKind("imu", 1.0, _corrupt),
    "usbl_corrupt": FaultKind("usbl", 3.0, _corrupt),
    "dvl_corrupt": FaultKind("dvl", 2.0, _dvl_corrupt),
    "imu_oversize": FaultKind("imu", 1.0, _imu_oversize),
    "dvl_oversize": FaultKind("dvl", 1.0, _dvl_oversize),
    "usbl_oversize": FaultKind("usbl", 1.0, _usbl_oversize),
    "dvl_lock_loss": FaultKind("dvl", 3.0, _dvl_lock_loss),
    "dvl_nan": FaultKind("dvl", 2.0, _dvl_nan),
    "dvl_clock_step": FaultKind("dvl", 2.0, _dvl_clock_step),
    "usbl_outlier": FaultKind("usbl", 4.0, _usbl_outlier),
    "usbl_foreign": FaultKind("usbl", 4.0, _usbl_foreign, modes=("relay",)),
    "usbl_bad_navfix": FaultKind("usbl", 3.0, _usbl_bad_navfix, modes=("relay",)),
    "usbl_timeout": FaultKind("usbl", 3.0, _ping_fault, modes=("reverse",)),
    "usbl_busy": FaultKind("usbl", 3.0, _ping_fault, modes=("reverse",)),
    "usbl_wrong_beacon": FaultKind("usbl", 3.0, _ping_fault, modes=("reverse",)),
    "disk_full": FaultKind("recorder", 3.0, _disk_full),
}


def kinds_for(mode: str, names: list[str] | None = None) -> list[str]:
    """The fault kinds that apply to USBL ``mode`` (all, or those in ``names``)."""
    unknown = [n for n in names or [] if n not in FAULTS]
    if unknown:
        raise ValueError(f"unknown fault kind(s) {', '.join(unknown)}; "
                         f"known: {', '.join(FAULTS)}")
    return [k for k in (names or list(FAULTS)) if mode in FAULTS[k].modes]


def schedule(kinds: list[str], every_s: float = DEFAULT_EVERY_S,
             first_s: float = DEFAULT_FIRST_S, repeat: int = 1) -> list[FaultSpec]:
    """One fault every ``every_s`` from ``first_s``, cycling through ``kinds`` ``repeat``
    times; each lasts its default duration, capped to leave 20 % of the slot for recovery."""
    out = []
    cap = max(0.2, 0.8 * every_s)
    for i, kind in enumerate(kinds * repeat):
        out.append(FaultSpec(kind, first_s + i * every_s, min(FAULTS[kind].duration_s, cap)))
    return out


def load_schedule(path: str | Path) -> list[FaultSpec]:
    """A YAML schedule: a list of ``{kind, at_s[, duration_s]}`` mappings.

    Raises:
        ValueError: not a list, an unknown kind, or a bad number.
    """
    doc = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    if not isinstance(doc, list):
        raise ValueError(f"{path}: expected a list of {{kind, at_s, duration_s}}")
    out = []
    for i, row in enumerate(doc):
        if not isinstance(row, dict) or row.get("kind") not in FAULTS:
            raise ValueError(f"{path}: entry {i}: kind must be one of {', '.join(FAULTS)}")
        try:
            at = float(row["at_s"])
            dur = float(row.get("duration_s", FAULTS[row["kind"]].duration_s))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{path}: entry {i}: needs numeric at_s (and duration_s)") from exc
        out.append(FaultSpec(str(row["kind"]), at, dur))
    return sorted(out, key=lambda f: f.at_s)


def schedule_span(specs: list[FaultSpec]) -> float:
    """Wall seconds from t = 0 to the end of the last fault."""
    return max((f.at_s + f.duration_s for f in specs), default=0.0)


async def run_schedule(ctx: FaultContext, specs: list[FaultSpec], clock: Any,
                       records: list[FaultRecord]) -> None:
    """Inject each fault at its time (wall seconds after simulated t = 0); faults run one
    after another (a late one starts when the previous one ends)."""
    await clock.wait_started()
    assert clock.w0 is not None
    for spec in specs:
        kind = FAULTS[spec.kind]
        rec = FaultRecord(spec, kind.device)
        records.append(rec)
        delay = clock.w0 + spec.at_s - _now()
        if delay > 0:
            await asyncio.sleep(delay)
        rec.t_start = _now()
        try:
            await kind.inject(ctx, rec)
        except Exception as exc:  # the bench must finish and report the fault as not injected
            rec.error = f"{type(exc).__name__}: {exc}"
            log.error("fault_injection_failed", kind=spec.kind, error=rec.error)
        rec.t_end = _now()
        rec.details["daemon_alive"] = ctx.alive()
