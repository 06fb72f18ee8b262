"""Field tables for the serial protocol (DOCS-SER; notes §6), both directions.

``parse(body)`` turns a checked line body (no CRC, no terminator) into a message;
``format_body(msg)`` is the reverse. Floats are written with ``repr`` so that an
encode -> decode round trip is exact (the device itself prints fixed decimals).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Final

from drivers.waterlinked.messages import (
    BeamDistances,
    Command,
    Covariance,
    Message,
    PositionLocal,
    SerialReply,
    Transducer,
    UnknownLine,
    VelocityReport,
)


class Invalid(ValueError):
    """A known serial tag with the wrong field count or an unparsable field."""


def _yn(s: str) -> bool:
    if s == "y":
        return True
    if s == "n":
        return False
    raise Invalid(f"expected y/n, got {s!r}")


def _f(x: float) -> str:
    return repr(float(x))


def _num(s: str) -> int | float:
    """A number as written: int if it has no point/exponent, else float."""
    try:
        return int(s)
    except ValueError:
        return float(s)


def _need(fields: Sequence[str], *counts: int) -> None:
    if len(fields) not in counts:
        raise Invalid(f"expected {' or '.join(map(str, counts))} fields, got {len(fields)}")


def _cov(s: str) -> Covariance:
    v = [float(x) for x in s.split(";")]
    if len(v) != 9:
        raise Invalid("covariance needs 9 values separated by ';'")
    return ((v[0], v[1], v[2]), (v[3], v[4], v[5]), (v[6], v[7], v[8]))


# ---------------------------------------------------------------- reports (wr*)

def _wrz(f: Sequence[str]) -> VelocityReport:
    """``wrz,vx,vy,vz,valid,altitude,fom,cov(9;),tov_us,tot_us,time_ms,status``."""
    _need(f, 11)
    return VelocityReport(
        vx=float(f[0]), vy=float(f[1]), vz=float(f[2]), velocity_valid=_yn(f[3]),
        altitude=float(f[4]), fom=float(f[5]), covariance=_cov(f[6]),
        time_of_validity=int(f[7]), time_of_transmission=int(f[8]), time=float(f[9]),
        status=int(f[10]))


def _wrs(f: Sequence[str]) -> Message:
    """``wrs`` is water-track velocity (10 fields) or the time-status reply (4)."""
    _need(f, 10, 4)  # §6: tell them apart by field count [inferred]
    if len(f) == 4:
        return SerialReply("s", tuple(f))
    return VelocityReport(
        vx=float(f[0]), vy=float(f[1]), vz=float(f[2]), velocity_valid=_yn(f[3]),
        fom=float(f[4]), covariance=_cov(f[5]),
        time_of_validity=int(f[6]), time_of_transmission=int(f[7]), time=float(f[8]),
        status=int(f[9]), water=True)


def _wru(f: Sequence[str]) -> Transducer:
    """``wru,id,velocity,distance,rssi,nsd`` (no beam_valid field, DOCS-SER)."""
    _need(f, 5)
    return Transducer(id=int(f[0]), velocity=float(f[1]), distance=float(f[2]),
                      rssi=float(f[3]), nsd=float(f[4]))


def _wrp(f: Sequence[str]) -> PositionLocal:
    """``wrp,time_stamp_s,x,y,z,pos_std,roll,pitch,yaw,status`` (DOCS-SER)."""
    _need(f, 9)
    return PositionLocal(ts=float(f[0]), x=float(f[1]), y=float(f[2]), z=float(f[3]),
                         std=float(f[4]), roll=float(f[5]), pitch=float(f[6]),
                         yaw=float(f[7]), status=int(f[8]))


def _wrx(f: Sequence[str]) -> VelocityReport:
    """Deprecated ``wrx,time,vx,vy,vz,fom,altitude,valid,status``; PYDVL's 7-field
    form has no status."""
    _need(f, 8, 7)
    return VelocityReport(
        time=float(f[0]), vx=float(f[1]), vy=float(f[2]), vz=float(f[3]), fom=float(f[4]),
        altitude=float(f[5]), velocity_valid=_yn(f[6]),
        status=int(f[7]) if len(f) == 8 else None)


def _wrt(f: Sequence[str]) -> BeamDistances:
    """Deprecated ``wrt,dist1..dist4`` (beams numbered 1-4 here)."""
    _need(f, 4)
    return BeamDistances((float(f[0]), float(f[1]), float(f[2]), float(f[3])))


def _reply(code: str) -> Callable[[Sequence[str]], SerialReply]:
    return lambda f: SerialReply(code, tuple(f))


#: Reply codes after ``wr`` (DOCS-SER): a ack, n nak, ? malformed, ! checksum,
#: v version, w product, c config, N NTP address, T force-sync result.
REPLY_CODES: Final = "an?!vwcNT"

# ---------------------------------------------------------------- commands (wc*)

#: Positional parameters of ``wcs`` and of the ``wrc`` reply (DOCS-SER).
CONFIG_FIELDS: Final = (
    ("speed_of_sound", "num"), ("mounting_rotation_offset", "num"),
    ("acoustic_enabled", "bool"), ("dark_mode_enabled", "bool"),
    ("range_mode", "str"), ("periodic_cycling_enabled", "bool"),
)

#: Serial command char -> (JSON-style command name, positional parameters, minimum
#: field count). Names with no JSON twin are serial-only (DOCS-SER §6).
SERIAL_COMMANDS: Final[dict[str, tuple[str, tuple[tuple[str, str], ...], int]]] = {
    "v": ("get_protocol_version", (), 0),
    "w": ("get_product_detail", (), 0),
    "c": ("get_config", (), 0),
    "s": ("set_config", CONFIG_FIELDS, 4),  # "the last two fields are optional"
    "r": ("reset_dead_reckoning", (), 0),
    "g": ("calibrate_gyro", (), 0),
    "x": ("trigger_ping", (), 0),
    "p": ("set_serial_protocol", (("protocol", "int"),), 1),
    "n": ("set_time_ntp", (("ntp_address", "str"),), 1),
    "N": ("get_time_ntp", (), 0),
    "m": ("set_time_manual", (("now", "int"),), 1),  # µs Unix epoch on serial
    "t": ("get_time_status", (), 0),
    "T": ("force_sync_ntp", (("timeout_seconds", "int"),), 1),
}
_BY_NAME: Final = {name: (ch, params) for ch, (name, params, _) in SERIAL_COMMANDS.items()}

_READ: Final[dict[str, Callable[[str], Any]]] = {
    "num": _num, "int": int, "bool": _yn, "str": str}


def _positional(f: Sequence[str], spec: Sequence[tuple[str, str]]) -> dict[str, Any]:
    """Empty fields are "left unchanged" (DOCS-SER ``wcs,,,,y,,``) and omitted."""
    return {key: _READ[kind](s) for (key, kind), s in zip(spec, f, strict=False) if s != ""}


def _command(ch: str) -> Callable[[Sequence[str]], Command]:
    name, spec, least = SERIAL_COMMANDS[ch]

    def parse(f: Sequence[str]) -> Command:
        if not least <= len(f) <= len(spec):
            raise Invalid(f"wc{ch} takes {least}-{len(spec)} fields, got {len(f)}")
        return Command(name, _positional(f, spec) if spec else None)

    return parse


def config_from_reply(reply: SerialReply) -> dict[str, Any]:
    """The ``get_config``-style dict of a ``wrc`` reply (4 or 6 fields)."""
    if reply.code != "c":
        raise ValueError("not a wrc config reply")
    return _positional(reply.fields, CONFIG_FIELDS)


PARSERS: Final[dict[str, Callable[[Sequence[str]], Message]]] = {
    "wrz": _wrz, "wrs": _wrs, "wru": _wru, "wrp": _wrp, "wrx": _wrx, "wrt": _wrt,
    **{"wr" + c: _reply(c) for c in REPLY_CODES},
    **{"wc" + c: _command(c) for c in SERIAL_COMMANDS},
}


def parse(body: str) -> Message:
    """Message for a CRC-checked line body (raises ``ValueError`` when malformed)."""
    tag, rest = body[:3], body[3:]
    parser = PARSERS.get(tag)
    if parser is None or (rest and rest[0] != ","):
        return UnknownLine(body)
    return parser(rest[1:].split(",") if rest else [])


# ---------------------------------------------------------------- encode

def _cov_text(v: VelocityReport) -> str:
    if v.covariance is None:
        raise ValueError("wrz/wrs need a covariance")
    return ";".join(_f(c) for row in v.covariance for c in row)


def _req(v: Any, name: str) -> Any:
    if v is None:
        raise ValueError(f"serial form needs {name}")
    return v


def _velocity_body(v: VelocityReport) -> str:
    head = [_f(v.vx), _f(v.vy), _f(v.vz), "y" if v.velocity_valid else "n"]
    if not v.water and (v.covariance is None or v.time_of_validity is None):
        f = [_f(_req(v.time, "time")), *head[:3], _f(_req(v.fom, "fom")),
             _f(_req(v.altitude, "altitude")), head[3]]
        return ",".join(["wrx", *f, *([] if v.status is None else [str(v.status)])])
    tail = [_f(_req(v.fom, "fom")), _cov_text(v), str(_req(v.time_of_validity, "tov")),
            str(_req(v.time_of_transmission, "tot")), _f(_req(v.time, "time")),
            str(_req(v.status, "status"))]
    if v.water:
        return ",".join(["wrs", *head, *tail])
    return ",".join(["wrz", *head, _f(_req(v.altitude, "altitude")), *tail])


def _write(kind: str, value: Any) -> str:
    if kind == "bool" or type(value) is bool:
        return "y" if value else "n"
    text = _f(value) if type(value) is float else str(value)
    if "," in text or "*" in text:
        raise ValueError(f"serial field may not contain ',' or '*': {text!r}")
    return text


def _command_body(c: Command) -> str:
    if c.command not in _BY_NAME:
        raise ValueError(f"command {c.command!r} has no serial form")
    ch, spec = _BY_NAME[c.command]
    params = dict(c.parameters or {})
    unknown = set(params) - {k for k, _ in spec}
    if unknown:
        raise ValueError(f"wc{ch} has no parameter(s) {sorted(unknown)}")
    fields = [_write(kind, params[k]) if k in params else "" for k, kind in spec]
    return ",".join([f"wc{ch}", *fields])


def _simple_body(msg: Message) -> str | None:
    if isinstance(msg, Transducer):
        return ",".join(["wru", str(msg.id), _f(msg.velocity), _f(msg.distance),
                         _f(_req(msg.rssi, "rssi")), _f(_req(msg.nsd, "nsd"))])
    if isinstance(msg, PositionLocal):
        vals = [msg.ts, msg.x, msg.y, msg.z, msg.std, msg.roll, msg.pitch, msg.yaw]
        return ",".join(["wrp", *(_f(_req(x, "dead-reckoning fields")) for x in vals),
                         str(_req(msg.status, "status"))])
    if isinstance(msg, BeamDistances):
        return ",".join(["wrt", *map(_f, msg.distances)])
    if isinstance(msg, SerialReply):
        return ",".join([f"wr{msg.code}", *msg.fields])
    if isinstance(msg, UnknownLine):
        return msg.text
    return None


def format_body(msg: Message) -> str:
    """The line body (no CRC) for ``msg``; ``ValueError`` if it has no serial form."""
    if isinstance(msg, VelocityReport):
        return _velocity_body(msg)
    if isinstance(msg, Command):
        return _command_body(msg)
    body = _simple_body(msg)
    if body is None:
        raise ValueError(f"{type(msg).__name__} has no serial form (JSON only)")
    return body
