"""The daemon's outputs as the bench hears them: NMEA and JSON datagrams on loopback UDP.

``OutputListener`` binds two UDP ports on 127.0.0.1 (ephemeral), stamps every
datagram with the host monotonic time it arrived, checks every NMEA sentence
with ``pynmea2`` (checksum included), keeps the JSON epochs' figures the report
needs, and forwards the NMEA datagrams unchanged to ``forward`` (``--udp``), e.g.
a gpsd, QGroundControl or BlueOS listening elsewhere.
"""

from __future__ import annotations

import asyncio
import json
import math
import socket
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import pynmea2

MAX_KEPT = 1_000_000  # epochs kept for the report (about 5.5 h at 50 Hz)

#: JSON feed fields kept per epoch: (group, key)
_FIELDS = (("position", "north_m"), ("position", "east_m"), ("velocity", "vn_m_s"),
           ("velocity", "ve_m_s"), ("attitude", "yaw_deg"))


@dataclass
class JsonEpochs:
    """The JSON epochs received: receive time, solution time, figures, DVL receive time."""

    t_recv: deque[float] = field(default_factory=lambda: deque(maxlen=MAX_KEPT))
    t: deque[float] = field(default_factory=lambda: deque(maxlen=MAX_KEPT))
    values: deque[tuple[float, ...]] = field(default_factory=lambda: deque(maxlen=MAX_KEPT))
    dvl_last_rx: deque[float] = field(default_factory=lambda: deque(maxlen=MAX_KEPT))
    #: per epoch: (flags_value, imu, dvl, usbl state, recorder_state, var_n + var_e)
    health: deque[tuple[int, str, str, str, str, float]] = field(
        default_factory=lambda: deque(maxlen=MAX_KEPT))
    seq: deque[int] = field(default_factory=lambda: deque(maxlen=MAX_KEPT))
    t_emit: deque[float] = field(default_factory=lambda: deque(maxlen=MAX_KEPT))
    #: per epoch: sent on the rate grid (True) or for an aiding measurement (False)
    on_grid: deque[bool] = field(default_factory=lambda: deque(maxlen=MAX_KEPT))
    last: dict[str, Any] | None = None
    bad: int = 0

    def __len__(self) -> int:
        return len(self.t_recv)


@dataclass
class NmeaSentences:
    """NMEA datagrams received, by sentence type, and those pynmea2 refused."""

    t_recv: deque[float] = field(default_factory=lambda: deque(maxlen=MAX_KEPT))
    kinds: deque[str] = field(default_factory=lambda: deque(maxlen=MAX_KEPT))
    by_type: Counter[str] = field(default_factory=Counter)
    gga: deque[tuple[float, float, float]] = field(default_factory=lambda: deque(
        maxlen=MAX_KEPT))  # (t_recv, lat, lon)
    parse_failures: int = 0
    failure_examples: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.t_recv)


def _num(x: Any) -> float:
    return float(x) if isinstance(x, int | float) and not isinstance(x, bool) else math.nan


class _Datagrams(asyncio.DatagramProtocol):
    def __init__(self, on_datagram: Callable[[bytes, float], None]) -> None:
        self.on_datagram = on_datagram

    def datagram_received(self, data: bytes, addr: Any) -> None:
        self.on_datagram(data, time.monotonic())


class OutputListener:
    """Two UDP sockets (NMEA, JSON) on 127.0.0.1; after ``start()``, see the ``*_port``s."""

    def __init__(self, forward: tuple[str, int] | None = None) -> None:
        self.nmea = NmeaSentences()
        self.json = JsonEpochs()
        self.forward = forward
        self.forwarded = 0
        self.forward_errors = 0
        self.nmea_port = 0
        self.json_port = 0
        self.first_json = asyncio.Event()
        self._transports: list[asyncio.DatagramTransport] = []
        self._fwd: socket.socket | None = None
        self._waiters: list[tuple[Callable[[dict[str, Any]], bool], asyncio.Future[Any]]] = []

    async def start(self) -> None:
        """Bind both sockets (and the forwarding socket)."""
        loop = asyncio.get_running_loop()
        for on, attr in ((self._on_nmea, "nmea_port"), (self._on_json, "json_port")):
            tr, _ = await loop.create_datagram_endpoint(lambda on=on: _Datagrams(on),
                                                        local_addr=("127.0.0.1", 0))
            self._transports.append(tr)
            setattr(self, attr, int(tr.get_extra_info("sockname")[1]))
        if self.forward is not None:
            fam = socket.AF_INET6 if ":" in self.forward[0] else socket.AF_INET
            self._fwd = socket.socket(fam, socket.SOCK_DGRAM)
            self._fwd.setblocking(False)

    def close(self) -> None:
        """Close every socket (idempotent)."""
        for tr in self._transports:
            tr.close()
        self._transports.clear()
        if self._fwd is not None:
            self._fwd.close()
            self._fwd = None
        for _, fut in self._waiters:
            fut.cancel()
        self._waiters.clear()

    async def wait_json(self, predicate: Callable[[dict[str, Any]], bool]) -> dict[str, Any]:
        """The next JSON document for which ``predicate`` is true (wrap in a timeout)."""
        fut: asyncio.Future[Any] = asyncio.get_running_loop().create_future()
        entry = (predicate, fut)
        self._waiters.append(entry)
        try:
            return await fut  # type: ignore[no-any-return]
        finally:
            if entry in self._waiters:
                self._waiters.remove(entry)

    def _on_nmea(self, data: bytes, t: float) -> None:
        if self._fwd is not None and self.forward is not None:
            try:
                self._fwd.sendto(data, self.forward)
                self.forwarded += 1
            except OSError:
                self.forward_errors += 1
        n = self.nmea
        for line in data.decode("ascii", "replace").splitlines():
            if not line.strip():
                continue
            try:
                msg = pynmea2.parse(line.strip(), check=True)
            except (pynmea2.ParseError, ValueError, TypeError, AttributeError):
                n.parse_failures += 1
                if len(n.failure_examples) < 5:
                    n.failure_examples.append(line[:120])
                continue
            kind = msg.sentence_type
            n.t_recv.append(t)
            n.kinds.append(kind)
            n.by_type[kind] += 1
            if kind == "GGA" and getattr(msg, "lat", "") and int(msg.gps_qual or 0) > 0:
                n.gga.append((t, float(msg.latitude), float(msg.longitude)))

    def _on_json(self, data: bytes, t: float) -> None:
        j = self.json
        try:
            doc = json.loads(data)
            counters = doc.get("counters") or {}
            vals = tuple(_num((doc.get(g) or {}).get(k)) for g, k in _FIELDS)
            sol_t = _num(doc.get("t"))
            sensors = doc.get("sensors") or {}
            cov = doc.get("covariance") or {}
            health = (int(doc.get("flags_value") or 0),
                      *(str((sensors.get(n) or {}).get("state", "")) for n in
                        ("imu", "dvl", "usbl")),
                      str(counters.get("recorder_state", "")),
                      _num(cov.get("var_n_m2")) + _num(cov.get("var_e_m2")))
        except (ValueError, AttributeError, TypeError):
            j.bad += 1
            return
        j.t_recv.append(t)
        j.t.append(sol_t)
        j.values.append(vals)
        j.dvl_last_rx.append(_num(counters.get("dvl_last_rx")))
        j.health.append(health)  # type: ignore[arg-type]
        j.seq.append(int(doc.get("seq") or 0))
        j.t_emit.append(_num(counters.get("t_emit")))
        j.on_grid.append(doc.get("trigger", "rate") != "aiding")
        j.last = doc
        self.first_json.set()
        for pred, fut in list(self._waiters):
            if not fut.done() and pred(doc):
                fut.set_result(doc)
