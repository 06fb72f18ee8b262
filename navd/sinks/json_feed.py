"""The JSON feed: one UTF-8 JSON object per datagram per epoch, for status pages,
ground stations and loggers (``nc -ul 27001`` shows it).

Document (``"type": "navd.solution"``, ``"version": 1``)::

    seq, trigger, t, utc   trigger: "rate" (the rate grid) or "aiding" (see below)
    position    lat_deg lon_deg north_m east_m down_m
    velocity    vn_m_s ve_m_s u_m_s v_m_s w_m_s (u/v/w: body frame)
    attitude    roll_deg pitch_deg yaw_deg yaw_std_deg
    covariance  var_n_m2 var_e_m2 cov_ne_m2 var_d_m2 var_u_m2_s2 var_v_m2_s2 var_w_m2_s2
    ellipse     smaj_m smin_m orient_deg (1-sigma, from the position covariance)
    flags       names of the flags set, flags_value their integer
    sensors     {name: {"state": received|valid|waiting|rejected|..., ...details}}
    counters    the solution's counters plus this sink's own

Datagrams go at ``rate_hz`` on the loop's grid and, with ``on_aiding`` (the
default), also at every epoch that fused or rejected a DVL report or a USBL fix:
a consumer sees the effect of a measurement one loop tick after it arrived, not
up to a rate period later. Such extra epochs do not move the rate grid.

Per-sensor states follow the aiding-sensor model of commercial INS (iXblue PHINS
"algorithm status": RECEIVED / VALID / WAITING / REJECTED). Numbers that are not
finite are written as ``null``: the output is strict JSON.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Callable, Mapping
from operator import attrgetter
from typing import Any

import orjson

from navd.fusion.solution import NavSolution, SensorStatus, SensorTable
from navd.sinks.base import (
    PredictFn,
    RateGate,
    UtcFn,
    epoch_time,
    finite_field,
    flag_names,
    get,
    utc_now,
)
from navd.sinks.nmea import error_ellipse
from navd.sinks.udp import UdpSender, UdpStats

__all__ = ["JsonUdpSink", "feed_document", "jsonable", "sensor_entry"]

_GROUPS: dict[str, tuple[tuple[str, tuple[str, ...]], ...]] = {
    "position": (("lat_deg", ("lat_deg",)), ("lon_deg", ("lon_deg",)),
                 ("north_m", ("north_m",)), ("east_m", ("east_m",)), ("down_m", ("down_m",))),
    "velocity": (("vn_m_s", ("vn_m_s",)), ("ve_m_s", ("ve_m_s",)),
                 ("u_m_s", ("u_m_s", "u_body_m_s", "u")), ("v_m_s", ("v_m_s", "v_body_m_s", "v")),
                 ("w_m_s", ("w_m_s", "w_body_m_s", "w"))),
    "attitude": (("roll_deg", ("roll_deg",)), ("pitch_deg", ("pitch_deg",)),
                 ("yaw_deg", ("yaw_deg",)), ("yaw_std_deg", ("yaw_std_deg", "std_yaw_deg"))),
    "covariance": (("var_n_m2", ("var_n_m2", "var_n")), ("var_e_m2", ("var_e_m2", "var_e")),
                   ("cov_ne_m2", ("cov_ne_m2", "cov_ne")), ("var_d_m2", ("var_d_m2", "var_d")),
                   ("var_u_m2_s2", ("var_u_m2_s2", "var_u")),
                   ("var_v_m2_s2", ("var_v_m2_s2", "var_v")),
                   ("var_w_m2_s2", ("var_w_m2_s2", "var_w"))),
}


def jsonable(value: Any, depth: int = 0) -> Any:
    """``value`` as plain JSON data: enums by name, dataclasses and mappings as objects,
    non-finite floats as ``None``, anything else unknown as its ``str``."""
    if depth > 6:
        return str(value)
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, enum.Flag):
        return flag_names(value)
    if isinstance(value, enum.Enum):
        return value.name.lower()
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name), depth + 1)
                for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): jsonable(v, depth + 1) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v, depth + 1) for v in value]
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        return jsonable(value.item(), depth + 1)
    return str(value)


def dumps(doc: Any) -> bytes:
    """``doc`` as compact strict JSON. orjson: 2 us for a feed document where the
    standard library's ``json.dumps`` takes 27 (16 a second from the daemon). A feed
    document is plain data already (non-finite numbers are ``None``); a numpy scalar
    is written as its number and anything else goes through ``jsonable``."""
    return orjson.dumps(doc, default=jsonable, option=orjson.OPT_SERIALIZE_NUMPY)


def sensor_entry(status: Any) -> dict[str, Any]:
    """One sensor's entry: ``{"state": ..., ...}`` from whatever the estimator reports.

    A bare enum or string is the state; an object's ``state`` attribute (or key) is the
    state and its other fields are kept as details.
    """
    if type(status) is SensorStatus:  # the navigator's own: no introspection needed
        return {"state": status.state, "accepted": status.accepted, "rejected": status.rejected}
    if isinstance(status, str):
        return {"state": status.lower()}
    doc = jsonable({"state": status} if isinstance(status, enum.Enum) else status)
    if not isinstance(doc, dict):
        return {"state": str(doc)}
    state = doc.pop("state", None)
    if isinstance(state, list):  # a flag set (PHINS-style bits): first set bit, all bits kept
        doc["bits"] = [str(b).lower() for b in state]
        state = doc["bits"][0] if state else "none"
    return {"state": str(state).lower() if state is not None else "unknown", **doc}


_PLAIN = frozenset((int, float, str, bool, type(None)))
_FLOAT_ONLY = frozenset((float,))
#: the ``NavSolution`` fields of a document, in the order ``_nav_document`` unpacks them
_doc_fields = attrgetter(
    "t", "lat_deg", "lon_deg", "north_m", "east_m", "down_m", "vn_m_s", "ve_m_s", "u_m_s",
    "v_m_s", "w_m_s", "roll_deg", "pitch_deg", "yaw_deg", "yaw_std_deg", "var_n_m2",
    "var_e_m2", "cov_ne_m2", "var_u_m2_s2", "var_v_m2_s2", "var_w_m2_s2")


def _value(solution: Any, names: tuple[str, ...]) -> float | None:
    for name in names:
        v = getattr(solution, name, None)
        if v is not None:
            return finite_field(v)
    return None


def _plain_counters(base: Any) -> dict[str, Any]:
    if isinstance(base, Mapping) and set(map(type, base.values())) <= _PLAIN:
        return {str(k): (v if type(v) is not float or v - v == 0.0 else None)
                for k, v in base.items()}
    doc = jsonable(base)
    return doc if isinstance(doc, dict) else {}


def _nav_document(sol: NavSolution, seq: int, utc_iso: str | None,
                  counters: Mapping[str, Any] | None, trigger: str) -> dict[str, Any]:
    """``feed_document`` for the navigator's own ``NavSolution`` (the daemon's 50 Hz
    path): the same document, read straight from the fields (tested equal)."""
    values = _doc_fields(sol)
    # all plain finite floats (the usual case): one check for the lot, not one a field
    if not (set(map(type, values)) == _FLOAT_ONLY and (total := sum(values)) - total == 0.0):
        values = tuple(map(finite_field, values))
    (t, lat, lon, north, east, down, vn_m_s, ve_m_s, u, v, w, roll, pitch, yaw, yaw_std,
     var_n, var_e, cov_ne, var_u, var_v, var_w) = values
    cov = {"var_n_m2": var_n, "var_e_m2": var_e, "cov_ne_m2": cov_ne, "var_d_m2": None,
           "var_u_m2_s2": var_u, "var_v_m2_s2": var_v, "var_w_m2_s2": var_w}
    ellipse = None
    if var_n is not None and var_e is not None:
        smaj, smin, orient = error_ellipse(var_n if var_n >= 0.0 else 0.0,
                                           var_e if var_e >= 0.0 else 0.0, cov_ne or 0.0)
        ellipse = {"smaj_m": smaj, "smin_m": smin, "orient_deg": orient}
    flags = sol.flags
    sensors = sol.sensors
    if type(sensors) is SensorTable:
        table = {name: {"state": st, "accepted": acc, "rejected": rej}
                 for name, st, acc, rej in sensors.rows()}
    else:
        table = ({str(k): sensor_entry(v) for k, v in sensors.items()}
                 if isinstance(sensors, Mapping) else {})
    return {
        "type": "navd.solution", "version": 1, "seq": seq, "trigger": trigger, "t": t,
        "utc": utc_iso,
        "position": {"lat_deg": lat, "lon_deg": lon, "north_m": north, "east_m": east,
                     "down_m": down},
        "velocity": {"vn_m_s": vn_m_s, "ve_m_s": ve_m_s, "u_m_s": u, "v_m_s": v, "w_m_s": w},
        "attitude": {"roll_deg": roll, "pitch_deg": pitch, "yaw_deg": yaw,
                     "yaw_std_deg": yaw_std},
        "covariance": cov, "ellipse": ellipse,
        "flags": flag_names(flags), "flags_value": int(flags) if isinstance(flags, int) else None,
        "sensors": table,
        "counters": _plain_counters(counters) if counters else {},
    }


def feed_document(solution: Any, seq: int, utc_iso: str | None = None,
                  counters: Mapping[str, Any] | None = None, trigger: str = "rate",
                  ) -> dict[str, Any]:
    """The JSON feed document for one epoch (see the module docstring)."""
    if type(solution) is NavSolution:
        return _nav_document(solution, seq, utc_iso, counters, trigger)
    doc: dict[str, Any] = {"type": "navd.solution", "version": 1, "seq": seq,
                           "trigger": trigger, "t": _value(solution, ("t",)), "utc": utc_iso}
    for group, items in _GROUPS.items():
        doc[group] = {out: _value(solution, names) for out, names in items}
    cov = doc["covariance"]
    if cov["var_n_m2"] is not None and cov["var_e_m2"] is not None:
        smaj, smin, orient = error_ellipse(max(cov["var_n_m2"], 0.0), max(cov["var_e_m2"], 0.0),
                                           cov["cov_ne_m2"] or 0.0)
        doc["ellipse"] = {"smaj_m": smaj, "smin_m": smin, "orient_deg": orient}
    else:
        doc["ellipse"] = None
    flags = get(solution, "flags")
    doc["flags"] = flag_names(flags)
    doc["flags_value"] = int(flags) if isinstance(flags, int) else None
    sensors = get(solution, "sensors", "sensor_status", "status", default={})
    doc["sensors"] = ({str(k): sensor_entry(v) for k, v in sensors.items()}
                      if isinstance(sensors, Mapping) else {})
    doc["counters"] = {**_plain_counters(get(solution, "counters", default={})),
                       **_plain_counters(dict(counters or {}))}
    return doc


def aiding_taken(solution: Any) -> int | None:
    """DVL reports and USBL fixes the solution has used (fused or rejected), in all;
    None if it does not say."""
    sensors = get(solution, "sensors", default=None)
    if type(sensors) is SensorTable:
        return sensors.aiding_taken()
    if not isinstance(sensors, Mapping):
        return None
    total = 0
    for name in ("dvl", "usbl"):
        entry = sensors.get(name)
        for attr in ("accepted", "rejected"):
            n = getattr(entry, attr, None) if not isinstance(entry, Mapping) else entry.get(attr)
            if isinstance(n, int):
                total += n
    return total


class JsonUdpSink:
    """The ``json_udp`` output: ``feed_document`` as one datagram at ``rate_hz``, and at
    each epoch that used an aiding measurement if ``on_aiding`` (module doc)."""

    def __init__(self, config: Any, predict: PredictFn | None = None, utc: UtcFn = utc_now,
                 sender: UdpSender | None = None) -> None:
        self.gate = RateGate(config.rate_hz)
        self.on_aiding = bool(getattr(config, "on_aiding", False))
        self._aiding: int | None = None  # aiding_taken() of the last datagram sent
        self.sender = sender or UdpSender([(config.host, config.port)])
        self._predict = predict
        self._utc = utc
        self.seq = 0
        #: called for the daemon's own counters when a datagram is due (lazy: at 50 Hz
        #: building them for epochs that are not sent would be waste)
        self.counters_source: Callable[[], Mapping[str, Any]] | None = None

    @property
    def stats(self) -> UdpStats:
        """The sender's counters."""
        return self.sender.stats

    def encode(self, solution: Any, trigger: str = "rate") -> bytes:
        """The datagram for ``solution`` (also used by tests and a future HTTP page)."""
        stats = self.sender.stats
        # counters_source builds a fresh dict per call: extended here, not copied
        extra = self.counters_source() if self.counters_source is not None else {}
        extra = extra if type(extra) is dict else dict(extra)
        extra["json_datagrams_sent"] = stats.datagrams_sent
        extra["json_send_errors"] = stats.send_errors
        doc = feed_document(solution, self.seq, self._utc().isoformat(timespec="milliseconds"),
                            extra, trigger)
        return dumps(doc)

    def next_due(self) -> float:
        """When the rate next lets an epoch through (``FanOut.next_due``)."""
        return self.gate.next_due

    def wants(self, t: float, aiding_taken: int | None = None) -> bool:
        """True if ``emit`` would send for an epoch at ``t`` whose solution has used
        ``aiding_taken`` aiding measurements (``FanOut.wants``)."""
        return self.gate.peek(t) or (self.on_aiding and aiding_taken is not None
                                     and aiding_taken != self._aiding)

    def emit(self, solution: Any, now: float) -> None:
        """Send one datagram if due at ``now`` or, with ``on_aiding``, if ``solution``
        used an aiding measurement since the last one (the solution as it is; JSON is
        not a now-cast unless ``predict`` is given)."""
        taken = aiding_taken(solution) if self.on_aiding else None
        if self.gate.due(epoch_time(solution, now)):
            trigger = "rate"
        elif taken is not None and taken != self._aiding:
            trigger = "aiding"
        else:
            return
        self._aiding = taken
        sol = self._predict(now) if self._predict is not None else solution
        self.sender.send([self.encode(sol, trigger)])
        self.seq += 1

    def close(self) -> None:
        """Close the socket."""
        self.sender.close()
