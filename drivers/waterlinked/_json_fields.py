"""Tables mapping JSON objects to messages and back (DOCS-JSON §3-§5).

Each spec maps a JSON key to ``(attribute, converter, required)``. The same
tables drive decoding (``build``) and encoding (``to_object``). A known key with
a value of the wrong type raises :class:`Invalid`, which the decoder turns into a
``FrameError("malformed")``. Unknown keys go to ``extra``.

A json_v3 velocity report and its beams in their usual shape (every key, each
of its JSON type) skip the table walk: the same result with a few calls instead
of one per value, for the report the DVL sends several times a second.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any, Final

from drivers.waterlinked.messages import (
    Command,
    Covariance,
    Message,
    PositionLocal,
    Response,
    Transducer,
    UnknownReport,
    VelocityReport,
)


class Invalid(ValueError):
    """A known key holds a value of the wrong type or shape."""


Conv = Callable[[Any], Any]
Spec = dict[str, tuple[str, Conv, bool]]


#: §11: ints are accepted where floats are expected; for these ``float(v)`` is ``_float(v)``.
_NUMBER: Final = frozenset((float, int))


def _float(v: Any) -> float:
    # §11: accept ints where floats are expected ("vx":0, "altitude":-1); NaN and
    # Infinity literals arrive as float already (Python's json accepts them).
    t = type(v)
    if t is float:
        return v  # type: ignore[no-any-return]
    if t is int:
        return float(v)
    raise Invalid(f"expected a number, got {type(v).__name__}")


def _int(v: Any) -> int:
    if type(v) is int:
        return v
    if type(v) is float and v.is_integer():
        return int(v)
    raise Invalid(f"expected an integer, got {type(v).__name__}")


def _bool(v: Any) -> bool:
    if type(v) is bool:
        return v
    raise Invalid(f"expected a boolean, got {type(v).__name__}")


def _str(v: Any) -> str:
    if type(v) is str:
        return v
    raise Invalid(f"expected a string, got {type(v).__name__}")


def _any(v: Any) -> Any:
    return v


def _dict(v: Any) -> dict[str, Any]:
    if type(v) is dict:
        return v
    raise Invalid(f"expected an object, got {type(v).__name__}")


def _usual_covariance(v: Any) -> Covariance | None:
    """``v`` as floats if it is a 3x3 list of lists of numbers, else None."""
    if type(v) is list and len(v) == 3:
        r0, r1, r2 = v
        if (type(r0) is list and type(r1) is list and type(r2) is list
                and len(r0) == len(r1) == len(r2) == 3
                and _NUMBER.issuperset(map(type, r0 + r1 + r2))):
            return tuple(map(float, r0)), tuple(map(float, r1)), tuple(map(float, r2))
    return None


def _covariance(v: Any) -> tuple[tuple[float, ...], ...]:
    """3x3 list of lists, (m/s)^2, row-major (DOCS-JSON, json_v3+)."""
    usual = _usual_covariance(v)
    if usual is not None:
        return usual
    if type(v) is not list or len(v) != 3:
        raise Invalid("covariance must be a 3x3 list of lists")
    rows = []
    for row in v:
        if type(row) is not list or len(row) != 3:
            raise Invalid("covariance must be a 3x3 list of lists")
        rows.append((_float(row[0]), _float(row[1]), _float(row[2])))
    return tuple(rows)


TRANSDUCER: Final[Spec] = {
    "id": ("id", _int, True),
    "velocity": ("velocity", _float, True),
    "distance": ("distance", _float, True),
    "rssi": ("rssi", _float, False),
    "nsd": ("nsd", _float, False),
    "beam_valid": ("beam_valid", _bool, False),
}


_TRANSDUCER_KEYS: Final = frozenset(TRANSDUCER)


def _transducer(t: Any) -> Transducer:
    """One beam; the usual object (the six keys, each of its JSON type) without the
    table walk of ``build`` (the same result: four of these per DVL report)."""
    if type(t) is dict and t.keys() == _TRANSDUCER_KEYS:
        i, vel, dist, rssi, nsd, ok = (t["id"], t["velocity"], t["distance"], t["rssi"],
                                       t["nsd"], t["beam_valid"])
        if (type(i) is int and type(ok) is bool and type(vel) in _NUMBER
                and type(dist) in _NUMBER and type(rssi) in _NUMBER and type(nsd) in _NUMBER):
            return Transducer(i, float(vel), float(dist), float(rssi), float(nsd), ok)
    return build(Transducer, TRANSDUCER, _dict(t))  # type: ignore[no-any-return]


def _transducers(v: Any) -> tuple[Transducer, ...]:
    if type(v) is not list:
        raise Invalid("transducers must be a list")
    return tuple(map(_transducer, v))


#: Key order is the docs' example order (DOCS-JSON §3), used when encoding.
VELOCITY: Final[Spec] = {
    "time": ("time", _float, False),
    "vx": ("vx", _float, True),
    "vy": ("vy", _float, True),
    "vz": ("vz", _float, True),
    "fom": ("fom", _float, False),
    "covariance": ("covariance", _covariance, False),
    "altitude": ("altitude", _float, False),
    "transducers": ("transducers", _transducers, False),
    "velocity_valid": ("velocity_valid", _bool, True),
    "status": ("status", _int, False),
    "format": ("format", _str, False),
    "time_of_validity": ("time_of_validity", _int, False),
    "time_of_transmission": ("time_of_transmission", _int, False),
}

POSITION: Final[Spec] = {
    "ts": ("ts", _float, False),
    "x": ("x", _float, True),
    "y": ("y", _float, True),
    "z": ("z", _float, True),
    "std": ("std", _float, False),
    "roll": ("roll", _float, False),
    "pitch": ("pitch", _float, False),
    "yaw": ("yaw", _float, False),
    "status": ("status", _int, False),
    "format": ("format", _str, False),
}
#: Early json_v2 docs used ``pos_std`` and the typo ``jaw`` (DOCS c7dfcb1, §1).
POSITION_ALIASES: Final = {"pos_std": "std", "jaw": "yaw"}

RESPONSE: Final[Spec] = {
    "response_to": ("response_to", _str, True),
    "success": ("success", _bool, True),
    "error_message": ("error_message", _str, False),
    "result": ("result", _any, False),
    "format": ("format", _str, False),
}

COMMAND: Final[Spec] = {
    "command": ("command", _str, True),
    "parameters": ("parameters", _dict, False),
}

_SKIP: Final = frozenset({"type"})


_REQUIRED: dict[int, tuple[Spec, frozenset[str]]] = {}


def _required(spec: Spec) -> frozenset[str]:
    """The attributes ``spec`` requires (cached per spec table)."""
    hit = _REQUIRED.get(id(spec))
    if hit is None or hit[0] is not spec:
        hit = _REQUIRED[id(spec)] = (spec, frozenset(a for a, _, req in spec.values() if req))
    return hit[1]


def build(cls: type[Any], spec: Spec, obj: dict[str, Any], **fixed: Any) -> Any:
    """Construct ``cls`` from ``obj`` using ``spec``; unknown keys go to ``extra``."""
    kw: dict[str, Any] = {}
    extra: dict[str, Any] = {}
    get = spec.get
    for key, value in obj.items():
        entry = get(key)
        if entry is None:
            if key not in _SKIP:
                extra[key] = value
            continue
        attr, conv, required = entry
        if value is None and not required:
            continue
        kw[attr] = conv(value)
    missing = _required(spec).difference(kw)
    if missing:
        for key, (attr, _, required) in spec.items():
            if required and attr in missing:
                # json_v1 reports may lack velocity_valid: treat as not valid (§7 gating)
                if attr != "velocity_valid":
                    raise Invalid(f"missing required key {key!r}")
                kw[attr] = False
    if "error_message" in kw and kw["error_message"] is None:
        kw["error_message"] = ""
    return cls(**kw, extra=extra, **fixed)


#: Every key of a json_v3 velocity report (DOCS-JSON §3).
_V3_KEYS: Final = frozenset((*VELOCITY, "type"))


def _velocity(obj: dict[str, Any], water: bool = False) -> VelocityReport:
    """A velocity report; the usual json_v3 one without the table walk (same result)."""
    if obj.keys() == _V3_KEYS:
        t, vx, vy, vz, fom, alt = (obj["time"], obj["vx"], obj["vy"], obj["vz"], obj["fom"],
                                   obj["altitude"])
        valid, status, tov, tot, fmt = (obj["velocity_valid"], obj["status"],
                                        obj["time_of_validity"], obj["time_of_transmission"],
                                        obj["format"])
        cov, beams = _usual_covariance(obj["covariance"]), obj["transducers"]
        if (cov is not None and type(beams) is list and type(valid) is bool
                and type(status) is int and type(tov) is int and type(tot) is int
                and type(fmt) is str and type(t) in _NUMBER and type(vx) in _NUMBER
                and type(vy) in _NUMBER and type(vz) in _NUMBER and type(fom) in _NUMBER
                and type(alt) in _NUMBER):
            return VelocityReport(
                vx=float(vx), vy=float(vy), vz=float(vz), velocity_valid=valid, time=float(t),
                fom=float(fom), covariance=cov, altitude=float(alt),
                transducers=tuple(map(_transducer, beams)), status=status,
                time_of_validity=tov, time_of_transmission=tot, format=fmt, water=water)
    return build(VelocityReport, VELOCITY, obj, water=water)  # type: ignore[no-any-return]


def _position(obj: dict[str, Any]) -> PositionLocal:
    for old, new in POSITION_ALIASES.items():
        if old in obj and new not in obj:
            obj = {(new if k == old else k): v for k, v in obj.items()}
    return build(PositionLocal, POSITION, obj)  # type: ignore[no-any-return]


def _response(obj: dict[str, Any]) -> Response:
    return build(Response, RESPONSE, obj)  # type: ignore[no-any-return]


def _command(obj: dict[str, Any]) -> Command:
    return build(Command, COMMAND, obj)  # type: ignore[no-any-return]


#: Dispatch on ``type`` (DOCS-JSON; §11: velocity, velocity_water, position_local, response).
BY_TYPE: Final[dict[str, Callable[[dict[str, Any]], Message]]] = {
    "velocity": _velocity,
    "velocity_water": partial(_velocity, water=True),
    "position_local": _position,
    "response": _response,
}

#: Without ``type`` (json_v1, host commands) dispatch on key presence (§1: "time"/"vx"
#: means velocity). First matching row wins.
BY_KEYS: Final[tuple[tuple[tuple[str, ...], Callable[[dict[str, Any]], Message]], ...]] = (
    (("command",), _command),
    (("response_to",), _response),
    (("vx", "vy", "vz"), _velocity),
    (("x", "y", "z"), _position),
)


def from_object(obj: dict[str, Any]) -> Message:
    """The message for one decoded JSON object (raises :class:`Invalid`)."""
    kind = obj.get("type")
    if kind is not None:
        if type(kind) is not str:
            raise Invalid("'type' is not a string")
        maker = BY_TYPE.get(kind)
        return maker(obj) if maker else UnknownReport(kind, obj)
    for keys, maker in BY_KEYS:
        if all(k in obj for k in keys):
            return maker(obj)
    return UnknownReport(None, obj)


# ----------------------------------------------------------------------------- encode

def _put(out: dict[str, Any], msg: Any, spec: Spec) -> None:
    for key, (attr, _, _) in spec.items():
        value = getattr(msg, attr)
        if value is not None:
            out[key] = value


def _transducer_obj(t: Transducer) -> dict[str, Any]:
    out: dict[str, Any] = {}
    _put(out, t, TRANSDUCER)
    out.update((k, v) for k, v in t.extra.items() if k not in out)
    return out


#: Formats whose reports carry no ``type`` key (json_v1, §1).
UNTYPED_FORMATS: Final = frozenset({"json_v1"})


def to_object(msg: Message) -> dict[str, Any]:
    """The JSON object for ``msg`` (raises ``ValueError`` if it has no JSON form)."""
    out: dict[str, Any] = {}
    if isinstance(msg, VelocityReport):
        _put(out, msg, VELOCITY)
        if msg.covariance is not None:
            out["covariance"] = [list(r) for r in msg.covariance]
        out["transducers"] = [_transducer_obj(t) for t in msg.transducers]
        type_name: str | None = "velocity_water" if msg.water else "velocity"
        if msg.format in UNTYPED_FORMATS:
            type_name = None
    elif isinstance(msg, PositionLocal):
        _put(out, msg, POSITION)
        type_name = None if msg.format in UNTYPED_FORMATS else "position_local"
    elif isinstance(msg, Response):
        _put(out, msg, RESPONSE)
        out.setdefault("result", None)  # DOCS-JSON: result is JSON null when empty
        type_name = "response"
    elif isinstance(msg, Command):
        _put(out, msg, COMMAND)
        type_name = None
    elif isinstance(msg, UnknownReport):
        return dict(msg.data)
    else:
        raise ValueError(f"{type(msg).__name__} has no JSON form (serial only)")
    out.update((k, v) for k, v in msg.extra.items() if k not in out)
    if type_name is not None:
        out["type"] = type_name
    return out
