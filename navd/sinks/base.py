"""The sink interface: outputs are listeners fed one ``NavSolution`` per fusion epoch.

A sink decides for itself whether an epoch is due (``RateGate``), so the fusion loop
can run at 50 Hz while NMEA goes out at 10 Hz. ``emit`` must never raise for an I/O
problem (it counts it); ``FanOut`` also isolates the loop from a buggy sink.

The solution is duck-typed (``SolutionView`` lists what the sinks read) so these
modules do not depend on ``navd.fusion``; missing attributes read as ``None``.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Iterable
from datetime import UTC, datetime
from typing import Any, Protocol, runtime_checkable

import structlog

__all__ = [
    "FanOut", "PredictFn", "RateGate", "Sink", "SolutionView", "UtcFn", "build_sinks",
    "flag_names", "get", "has_flag", "predicted",
]

log = structlog.get_logger("navd.sinks")

PredictFn = Callable[[float], Any]
"""Given a time on the solution's clock, return the solution predicted to it."""
UtcFn = Callable[[], datetime]
"""Current UTC time (injected so tests and replays are deterministic)."""


@runtime_checkable
class Sink(Protocol):
    """An output. ``now`` is the time on the daemon clock (same base as ``solution.t``)."""

    def emit(self, solution: Any, now: float) -> None:
        """Consider ``solution`` for output at time ``now``; never raises on I/O errors."""
        ...

    # optional: ``wants(t, aiding_taken) -> bool``, True if ``emit`` would send for an
    # epoch at ``t`` (``FanOut.wants``); a sink without it is always given the epoch

    def close(self) -> None:
        """Release sockets/files; idempotent."""
        ...


class SolutionView(Protocol):
    """The attributes of ``navd.fusion.estimator.NavSolution`` the sinks read."""

    t: float
    lat_deg: float
    lon_deg: float
    down_m: float
    vn_m_s: float
    ve_m_s: float
    yaw_deg: float
    var_n_m2: float
    var_e_m2: float
    cov_ne_m2: float
    flags: enum.IntFlag


def get(obj: Any, *names: str, default: Any = None) -> Any:
    """The first of ``names`` that ``obj`` has (and is not ``None``), else ``default``."""
    for name in names:
        value = getattr(obj, name, None)
        if value is not None:
            return value
    return default


def finite(value: Any) -> float | None:
    """``value`` as a float if it is a finite number, else ``None``."""
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def finite_field(value: Any) -> float | None:
    """``finite`` for a solution field, the usual plain float checked without
    conversions (the sinks' hot path): the float if finite, else ``None``."""
    if type(value) is float:
        return value if value - value == 0.0 else None  # NaN and +-inf give NaN
    return None if value is None else finite(value)


_FLAG_NAMES: dict[tuple[type, int], tuple[str, ...]] = {}


def flag_names(flags: Any) -> list[str]:
    """Names of the single-bit members set in an ``IntFlag`` (or ``[]``), cached per value."""
    if not isinstance(flags, enum.Flag):
        return []
    key = (type(flags), int(flags))
    names = _FLAG_NAMES.get(key)
    if names is None:
        names = tuple(m.name for m in type(flags) if m.name and m.value and
                      (m.value & (m.value - 1)) == 0 and (flags & m) == m)
        if len(_FLAG_NAMES) < 4096:
            _FLAG_NAMES[key] = names
    return list(names)


def has_flag(flags: Any, name: str) -> bool:
    """True if ``flags`` is an enum flag with a member ``name`` that is set."""
    member = getattr(type(flags), name, None) if isinstance(flags, enum.Flag) else None
    return bool(member is not None and member.value and (flags & member) == member)


def predicted(solution: Any, now: float, predict: PredictFn | None,
              max_extrapolation_s: float = 1.0) -> Any:
    """The solution at ``now``: ``predict(now)`` if given, else ``solution`` itself.

    Without a predictor, position is extrapolated at constant NED velocity when the
    solution is at most ``max_extrapolation_s`` old (a now-cast for ArduPilot, whose
    GPS lag budget is 0-250 ms); older solutions are passed through unchanged.
    """
    if predict is not None:
        return predict(now)
    t = finite(get(solution, "t"))
    lat, lon = finite(get(solution, "lat_deg")), finite(get(solution, "lon_deg"))
    vn, ve = finite(get(solution, "vn_m_s")), finite(get(solution, "ve_m_s"))
    if None in (t, lat, lon, vn, ve):
        return solution
    dt = now - t  # type: ignore[operator]
    if not 0.0 < dt <= max_extrapolation_s:
        return solution
    return _Shifted(solution, now, vn * dt, ve * dt)  # type: ignore[operator]


class _Shifted:
    """A read-only view of a solution moved by (dn, de) metres, stamped ``t``."""

    _R_EARTH_M = 6_378_137.0

    def __init__(self, base: Any, t: float, dn: float, de: float) -> None:
        self._base = base
        self.t = t
        lat = float(base.lat_deg)
        self.lat_deg = lat + math.degrees(dn / self._R_EARTH_M)
        self.lon_deg = float(base.lon_deg) + math.degrees(
            de / (self._R_EARTH_M * max(math.cos(math.radians(lat)), 1e-9)))
        if finite(get(base, "north_m")) is not None:
            self.north_m = base.north_m + dn
            self.east_m = base.east_m + de

    def __getattr__(self, name: str) -> Any:
        return getattr(self._base, name)


def epoch_time(solution: Any, now: float) -> float:
    """The epoch's own time (``solution.t``, the loop tick) if it has one, else ``now``."""
    t = getattr(solution, "t", None)
    return t if type(t) is float and t - t == 0.0 else now


class RateGate:
    """Lets an epoch through at most every ``1/rate_hz`` s, without drifting."""

    def __init__(self, rate_hz: float) -> None:
        if rate_hz <= 0:
            raise ValueError("rate_hz must be > 0")
        self.period = 1.0 / rate_hz
        self._next: float | None = None

    @property
    def next_due(self) -> float:
        """The time of the next slot (-inf before the first epoch: due at once)."""
        return -math.inf if self._next is None else self._next - 1e-9

    def peek(self, now: float) -> bool:
        """True if ``due(now)`` would be, without scheduling anything."""
        return self._next is None or now >= self._next - 1e-9

    def due(self, now: float) -> bool:
        """True if an output is due at ``now`` (then the next slot is scheduled).

        Sinks pass the epoch's own time (the loop tick), not the wall clock, so
        that scheduling jitter cannot make an output rate equal to the loop rate
        drop an epoch.
        """
        if self.peek(now):
            # Stay on the grid while on time; restart it after a stall.
            base = self._next if self._next is not None and now - self._next < self.period \
                else now
            self._next = base + self.period
            return True
        return False


class FanOut:
    """Feeds every sink; a sink that raises is logged and counted, never propagated."""

    def __init__(self, sinks: Iterable[Sink]) -> None:
        self.sinks = list(sinks)
        self.errors = 0

    def wants(self, t: float, aiding_taken: int | None) -> bool:
        """True if any sink would send an epoch at ``t`` whose solution has used
        ``aiding_taken`` DVL reports and USBL fixes (the daemon builds the solution only
        then). A sink without ``wants``, or one that raises, always wants it."""
        for sink in self.sinks:
            wants = getattr(sink, "wants", None)
            if wants is None:
                return True
            try:
                if wants(t, aiding_taken):
                    return True
            except Exception:
                return True
        return False

    def next_due(self) -> float | None:
        """The earliest time at which some sink's rate would next send an epoch (its
        ``next_due()``), or None if a sink has no such time: every epoch may be one.
        An epoch an aiding measurement triggers (``wants``) is not foreseen here."""
        due = math.inf
        for sink in self.sinks:
            next_due = getattr(sink, "next_due", None)
            if next_due is None:
                return None
            try:
                t = next_due()
            except Exception:
                return None
            if t < due:
                due = t
        return due

    def emit(self, solution: Any, now: float) -> None:
        """Emit to each sink in turn."""
        for sink in self.sinks:
            try:
                sink.emit(solution, now)
            except Exception as exc:  # a bug in one output must not stop navigation
                self.errors += 1
                if self.errors <= 10 or self.errors % 1000 == 0:
                    log.error("sink_failed", sink=type(sink).__name__, error=repr(exc),
                              count=self.errors)

    def close(self) -> None:
        """Close every sink."""
        for sink in self.sinks:
            try:
                sink.close()
            except OSError as exc:
                log.warning("sink_close_failed", sink=type(sink).__name__, error=repr(exc))


def utc_now() -> datetime:
    """The system's UTC time."""
    return datetime.now(UTC)


def build_sinks(outputs: Iterable[Any], predict: PredictFn | None = None,
                utc: UtcFn = utc_now, origin_height_m: float = 0.0) -> FanOut:
    """Sinks for the ``outputs`` section of a ``navd.config.Config``."""
    from navd.config import JsonUdpOutput, NmeaUdpOutput
    from navd.sinks.json_feed import JsonUdpSink
    from navd.sinks.udp import NmeaUdpSink

    sinks: list[Sink] = []
    for out in outputs:
        if isinstance(out, NmeaUdpOutput):
            sinks.append(NmeaUdpSink(out, predict=predict, utc=utc,
                                     origin_height_m=origin_height_m))
        elif isinstance(out, JsonUdpOutput):
            # The JSON feed reports each epoch's own solution (t = the loop tick), so
            # that `navd replay` of the recording reproduces it exactly; NMEA, which
            # an autopilot steers by, is predicted to the time of sending.
            sinks.append(JsonUdpSink(out, utc=utc))
        else:
            raise TypeError(f"unknown output {out!r}")
    return FanOut(sinks)
