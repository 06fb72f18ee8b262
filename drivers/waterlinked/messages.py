"""Water Linked DVL A50/A125 messages: one frozen, slotted dataclass per message.

Field names follow the device's JSON keys (so they read like the docs); units are
the device's and are given on each field. Sources are the keys of
``/work/shared/protocols/dvl.md`` §0 (DOCS-JSON, DOCS-SER, ...).

The same classes serve both transports where the content is the same: a serial
``wrz``/``wrs``/``wrx`` line decodes to a :class:`VelocityReport`, ``wru`` to a
:class:`Transducer`, ``wrp`` to a :class:`PositionLocal` and ``wc*`` to a
:class:`Command`. Fields a transport or protocol version does not carry are
``None``. Keys the decoder does not know are kept in ``extra`` (never fatal).
The ``extra``/``parameters``/``result``/``data`` dicts are the decoder's own
copies: treat them as read-only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

Covariance = tuple[tuple[float, float, float], tuple[float, float, float],
                   tuple[float, float, float]]


class Message:
    """Base of every Water Linked message (decoded or to be encoded)."""

    __slots__ = ()


@dataclass(frozen=True, slots=True)
class Transducer(Message):
    """One beam of a velocity report (JSON ``transducers[i]``, serial ``wru``).

    DOCS-JSON §3 / DOCS-SER ``wru``: an invalid beam has ``distance`` -1 and
    ``velocity`` 0. ``wru`` has no ``beam_valid`` field, so it is ``None`` there.
    """

    id: int  #: beam number 0-3 (= drawing number - 1, DOCS-AXES)
    velocity: float  #: m/s along the beam
    distance: float  #: m along the beam (not vertical); -1 when nothing decoded
    rssi: float | None = None  #: dBm
    nsd: float | None = None  #: dBm, noise spectral density
    beam_valid: bool | None = None
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class VelocityReport(Message):
    """Velocity-and-transducer report: JSON ``type`` ``velocity``/``velocity_water``.

    One class for both tracking modes: ``water`` is False for bottom track
    (``"velocity"``, serial ``wrz``/``wrx``) and True for water track
    (``"velocity_water"``, serial ``wrs``; DOCS-JSON, DOCS-WT). Gate consumers on
    ``velocity_valid``: vx/vy/vz are often non-zero while it is false (MRDVL).
    json_v1/v2 reports and serial ``wrx`` lack covariance and the two
    timestamps (``None``).
    """

    vx: float  #: m/s, body (or vehicle, if a mounting offset is set) frame
    vy: float  #: m/s
    vz: float  #: m/s, z down
    velocity_valid: bool
    time: float | None = None  #: ms since the previous velocity report (not a timestamp)
    fom: float | None = None  #: figure of merit, m/s
    covariance: Covariance | None = None  #: 3x3 row-major, (m/s)^2
    altitude: float | None = None  #: m along z; -1 invalid; None absent (water track)
    transducers: tuple[Transducer, ...] = ()
    status: int | None = None  #: 8-bit mask; bit0 = high temperature
    time_of_validity: int | None = None  #: Unix time, µs: centre of the ping
    time_of_transmission: int | None = None  #: Unix time, µs: just before sending
    format: str | None = None  #: e.g. "json_v3.3"; None when absent (v1? serial)
    water: bool = False  #: True = "velocity_water" (water tracking, json_v3.2+)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def overheating(self) -> bool:
        """Status bit0: high temperature, thermal shutdown imminent (DOCS-JSON)."""
        return bool((self.status or 0) & 0x01)


@dataclass(frozen=True, slots=True)
class PositionLocal(Message):
    """Dead-reckoning report, JSON ``type`` ``position_local`` / serial ``wrp``."""

    x: float  #: m, frame of the last reset (DOCS-DR)
    y: float  #: m
    z: float  #: m, down
    ts: float | None = None  #: s ("Unix timestamp in seconds", DOCS-JSON)
    std: float | None = None  #: m, std of the X-Y position
    roll: float | None = None  #: degrees
    pitch: float | None = None  #: degrees
    yaw: float | None = None  #: degrees, heading relative to the reset frame
    status: int | None = None  #: 0 = OK, 1 = issue
    format: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class Response(Message):
    """Command response (JSON ``type`` ``response``; DOCS-JSON §5).

    Responses carry no request id: correlate by ``response_to`` and FIFO order.
    ``result`` is JSON null (``None``) except for get-style commands.
    """

    response_to: str
    success: bool
    error_message: str = ""
    result: Any = None
    format: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class Command(Message):
    """Host command: JSON ``{"command": ..., "parameters": {...}}`` or serial ``wc*``.

    ``parameters`` is ``None`` when the command has none. Serial-only commands use
    the names in :data:`drivers.waterlinked.serial_codec.SERIAL_COMMANDS`.
    """

    command: str
    parameters: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class UnknownReport(Message):
    """A JSON object of unknown ``type`` (or no recognisable keys), kept whole."""

    report_type: str | None  #: the object's ``type`` (None when it had none)
    data: dict[str, Any]  #: the whole object as parsed


@dataclass(frozen=True, slots=True)
class BeamDistances(Message):
    """Deprecated serial ``wrt``: four beam distances in m, beams numbered 1-4."""

    distances: tuple[float, float, float, float]


@dataclass(frozen=True, slots=True)
class SerialReply(Message):
    """A serial reply line ``wr<code>,fields...`` (DOCS-SER), fields kept verbatim.

    ``code`` is the character after ``wr``: ``a`` ack, ``n`` nak, ``?`` malformed,
    ``!`` checksum mismatch, ``v`` version, ``w`` product, ``c`` config,
    ``N`` NTP address, ``T`` force-sync result, ``s`` time status (4 fields).
    """

    code: str
    fields: tuple[str, ...] = ()

    @property
    def success(self) -> bool:
        """False for the error replies ``wrn``, ``wr?`` and ``wr!``."""
        return self.code not in ("n", "?", "!")


@dataclass(frozen=True, slots=True)
class UnknownLine(Message):
    """A serial line starting ``w`` that matches no known tag (e.g. ``wrbogous``)."""

    text: str  #: the line without terminator and CRC
