"""UDP output: a non-blocking datagram sender and the NMEA-over-UDP sink.

One sentence per datagram (BlueOS' NMEA injector hands each datagram to
``pynmea2.parse``; ArduPilot and gpsd accept it too). Sending never blocks the
fusion loop and never raises: a full socket buffer, an unreachable host or an ICMP
"port unreachable" from the last datagram is counted in ``UdpStats`` and logged
(rate-limited), and the next epoch simply tries again.
"""

from __future__ import annotations

import errno
import socket
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import structlog

from navd.sinks.base import PredictFn, RateGate, UtcFn, epoch_time, predicted, utc_now
from navd.sinks.nmea import Fix, NmeaEncoder

__all__ = ["NmeaUdpSink", "UdpSender", "UdpStats"]

log = structlog.get_logger("navd.sinks.udp")


@dataclass(slots=True)
class UdpStats:
    """Counters of one sender."""

    datagrams_sent: int = 0
    bytes_sent: int = 0
    send_errors: int = 0
    dropped_would_block: int = 0
    resolve_errors: int = 0
    last_error: str = ""


class UdpSender:
    """Sends datagrams to one or more ``(host, port)`` destinations, never blocking.

    Host names are resolved when the sender is made (use IP addresses on a vehicle:
    a resolver that hangs would stall the caller); a destination that failed to
    resolve is retried on the next ``send``. One *connected* socket per
    destination: a connected UDP socket only accepts datagrams from its peer, so
    the daemon has no socket listening on the network (and ICMP errors from a
    missing receiver come back as counted send errors).
    """

    def __init__(self, destinations: Sequence[tuple[str, int]]) -> None:
        if not destinations:
            raise ValueError("no UDP destination")
        self.destinations = [(str(h), int(p)) for h, p in destinations]
        self.stats = UdpStats()
        self._socks: dict[int, socket.socket] = {}  # destination index -> socket
        self._addrs: list[tuple[int, Any] | None] = [self._resolve(d) for d in self.destinations]
        self._closed = False

    def _resolve(self, dest: tuple[str, int]) -> tuple[int, Any] | None:
        try:
            infos = socket.getaddrinfo(dest[0], dest[1], type=socket.SOCK_DGRAM,
                                       flags=socket.AI_NUMERICSERV)
        except (OSError, UnicodeError) as exc:
            self.stats.resolve_errors += 1
            self._note_error(f"resolve {dest[0]}:{dest[1]}: {exc}")
            return None
        family, _, _, _, sockaddr = infos[0]
        return family, sockaddr

    def _sock(self, i: int, family: int, sockaddr: Any) -> socket.socket:
        sock = self._socks.get(i)
        if sock is None:
            sock = socket.socket(family, socket.SOCK_DGRAM)
            try:
                sock.setblocking(False)
                sock.connect(sockaddr)
            except OSError:
                sock.close()
                raise
            self._socks[i] = sock
        return sock

    def _note_error(self, text: str) -> None:
        self.stats.last_error = text
        total = self.stats.send_errors + self.stats.resolve_errors
        if total <= 5 or total % 1000 == 0:
            log.warning("udp_send_failed", error=text, errors=total)

    def send(self, datagrams: Iterable[bytes]) -> None:
        """Send each datagram to every destination; errors are counted, never raised."""
        if self._closed:
            return
        payloads = list(datagrams)
        for i, addr in enumerate(self._addrs):
            if addr is None:
                addr = self._addrs[i] = self._resolve(self.destinations[i])
                if addr is None:
                    continue
            family, sockaddr = addr
            try:
                sock = self._sock(i, family, sockaddr)
            except OSError as exc:
                self.stats.send_errors += len(payloads)
                self._note_error(f"socket: {exc}")
                continue
            for data in payloads:
                try:
                    sock.send(data)
                except BlockingIOError:
                    self.stats.dropped_would_block += 1
                except OSError as exc:
                    self.stats.send_errors += 1
                    self._note_error(f"{sockaddr}: {errno.errorcode.get(exc.errno or 0, exc)}")
                else:
                    self.stats.datagrams_sent += 1
                    self.stats.bytes_sent += len(data)

    def close(self) -> None:
        """Close the sockets (idempotent)."""
        self._closed = True
        for sock in self._socks.values():
            sock.close()
        self._socks.clear()


class NmeaUdpSink:
    """The ``nmea_udp`` output: a burst of NMEA sentences at ``rate_hz``.

    Args:
        config: a ``navd.config.NmeaUdpOutput`` (host, port, rate_hz, profile,
            sentences, talker).
        predict: called with ``now`` to get the solution predicted to the time of
            sending; without it, position is extrapolated at constant velocity.
        utc: current UTC time (the sentence time stamps).
        origin_height_m: height of the NED origin, for the GGA altitude.
        sender: a ``UdpSender`` to use instead of one made from ``config``.
    """

    def __init__(self, config: Any, predict: PredictFn | None = None, utc: UtcFn = utc_now,
                 origin_height_m: float = 0.0, sender: UdpSender | None = None) -> None:
        self.encoder = NmeaEncoder(config.profile, config.talker, config.sentences)
        self.gate = RateGate(config.rate_hz)
        self.sender = sender or UdpSender([(config.host, config.port)])
        self._predict = predict
        self._utc = utc
        self._origin_height_m = origin_height_m
        self.epochs_sent = 0

    @property
    def stats(self) -> UdpStats:
        """The sender's counters."""
        return self.sender.stats

    def next_due(self) -> float:
        """When the rate next lets an epoch through (``FanOut.next_due``)."""
        return self.gate.next_due

    def wants(self, t: float, aiding_taken: int | None = None) -> bool:
        """True if a burst is due for an epoch at ``t`` (``FanOut.wants``)."""
        return self.gate.peek(t)

    def emit(self, solution: Any, now: float) -> None:
        """Send a burst if one is due at ``now``."""
        if not self.gate.due(epoch_time(solution, now)):
            return
        sol = predicted(solution, now, self._predict)
        fix = Fix.from_solution(sol, self._origin_height_m)
        self.sender.send(self.encoder.encode_bytes(fix, self._utc()))
        self.epochs_sent += 1

    def close(self) -> None:
        """Close the socket."""
        self.sender.close()
