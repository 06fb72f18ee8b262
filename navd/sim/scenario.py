"""Load, merge and validate scenario YAML into :class:`Scenario` (frozen dataclasses).

A scenario is a built-in name (``rectangle``, ``lawnmower``: the YAML files in
``navd/scenarios/``) or a path. A file may say ``extends: NAME_OR_PATH`` and
override parts: mappings merge key by key, everything else replaces. ``overrides``
(a nested dict, or dotted keys like ``{"usbl.mode": "reverse"}``) apply last.
Unknown keys and wrong types raise :class:`~navd.errors.ConfigError` naming the
dotted key.
"""

from __future__ import annotations

import dataclasses
import types
from importlib import resources
from pathlib import Path
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

import yaml

from navd.errors import ConfigError, UsageError
from navd.sim.params import ScenarioParams

Scenario = ScenarioParams
"""The resolved scenario type (alias kept for the public API)."""

BUILTINS = ("rectangle", "lawnmower")
_PATTERN_KEYS = {
    "waypoints": {"waypoints"},
    "rectangle": {"length_m", "width_m", "laps", "heading_deg", "start_north_m", "start_east_m"},
    "lawnmower": {"length_m", "legs", "spacing_m", "heading_deg", "start_north_m",
                  "start_east_m"},
}
_MAX_EXTENDS = 8


def builtin_path(name: str) -> Path:
    """The YAML file of a built-in scenario."""
    return Path(str(resources.files("navd").joinpath("scenarios", f"{name}.yaml")))


def load_scenario(name_or_path: str | Path, overrides: dict[str, Any] | None = None) -> Scenario:
    """Resolve a built-in name or YAML path (plus ``overrides``) into a :class:`Scenario`.

    Raises:
        UsageError: the file is missing or not YAML.
        ConfigError: a key is unknown or has the wrong type or value.
    """
    doc = _resolve(str(name_or_path), depth=0)
    if overrides:
        doc = merge(doc, expand_dotted(overrides))
    doc.pop("extends", None)
    return build(doc)


def build(doc: dict[str, Any]) -> Scenario:
    """Validate a plain document (no ``extends``) into a :class:`Scenario`."""
    if not isinstance(doc, dict):
        raise ConfigError("<scenario>", "expected a mapping at the top level")
    traj = doc.get("trajectory")
    if isinstance(traj, list):  # shorthand: a bare list of waypoints
        doc = {**doc, "trajectory": {"pattern": "waypoints", "waypoints": traj}}
    sc = _convert(doc, ScenarioParams, "")
    _check(sc, doc)
    return sc


def to_dict(sc: Scenario) -> dict[str, Any]:
    """Plain-data form of a scenario (what ``scenario.yaml`` holds)."""
    def plain(v: Any) -> Any:
        if isinstance(v, tuple | list):
            return [plain(x) for x in v]
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        return v
    doc = plain(dataclasses.asdict(sc))
    tr = doc["trajectory"]
    doc["trajectory"] = {k: v for k, v in tr.items()
                         if k == "pattern" or k in _PATTERN_KEYS[tr["pattern"]]}
    return doc


def dump_yaml(sc: Scenario) -> str:
    """The resolved scenario as YAML text (stable key order)."""
    return yaml.safe_dump(to_dict(sc), sort_keys=False, default_flow_style=None, width=100)


def expand_dotted(d: dict[str, Any]) -> dict[str, Any]:
    """``{"a.b": 1}`` -> ``{"a": {"b": 1}}`` (nested dicts are expanded too)."""
    out: dict[str, Any] = {}
    for key, val in d.items():
        val = expand_dotted(val) if isinstance(val, dict) else val
        parts = str(key).split(".")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(str(key), "conflicts with a non-mapping override")
        node[parts[-1]] = merge(node[parts[-1]], val) if isinstance(node.get(parts[-1]), dict) \
            and isinstance(val, dict) else val
    return out


def merge(base: Any, over: Any) -> Any:
    """Deep merge: mappings merge key by key, anything else is replaced by ``over``."""
    if isinstance(base, dict) and isinstance(over, dict):
        out = dict(base)
        for k, v in over.items():
            out[k] = merge(base[k], v) if k in base else v
        return out
    return over


def _read(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"cannot read scenario {path}: {exc.strerror or exc}") from exc
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise UsageError(f"scenario {path} is not valid YAML: {exc}") from exc
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise ConfigError("<scenario>", f"{path}: expected a mapping at the top level")
    return doc


def _locate(ref: str, relative_to: Path | None) -> Path:
    if ref in BUILTINS:
        return builtin_path(ref)
    p = Path(ref)
    if not p.is_absolute() and relative_to is not None and not p.exists():
        p = relative_to / p
    if not p.exists():
        known = ", ".join(BUILTINS)
        raise UsageError(f"no scenario {ref!r} (built-ins: {known}; or give a YAML file)")
    return p


def _resolve(ref: str, depth: int, relative_to: Path | None = None) -> dict[str, Any]:
    if depth > _MAX_EXTENDS:
        raise ConfigError("extends", f"more than {_MAX_EXTENDS} levels (a cycle?)")
    path = _locate(ref, relative_to)
    doc = _read(path)
    parent = doc.pop("extends", None)
    if parent is None:
        return doc
    if not isinstance(parent, str):
        raise ConfigError("extends", f"expected a scenario name or path, got {parent!r}")
    base = _resolve(parent, depth + 1, path.parent)
    if isinstance(doc.get("trajectory"), list):
        doc["trajectory"] = {"pattern": "waypoints", "waypoints": doc["trajectory"]}
        base.pop("trajectory", None)  # a waypoint list replaces the parent's pattern
    return merge(base, doc)


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp)).replace("typing.", "")


def _convert(value: Any, tp: Any, key: str) -> Any:
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return _convert(value, inner, key)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(key or "<scenario>", f"expected a mapping, got {value!r}")
        hints = get_type_hints(tp)
        names = {f.name for f in dataclasses.fields(tp)}
        kwargs = {}
        for k, v in value.items():
            sub = f"{key}.{k}" if key else str(k)
            if k not in names:
                raise ConfigError(sub, "unknown key")
            kwargs[k] = _convert(v, hints[k], sub)
        return tp(**kwargs)
    if origin is Literal:
        if value not in get_args(tp):
            raise ConfigError(key, f"expected one of {list(get_args(tp))}, got {value!r}")
        return value
    if origin is tuple:
        args = get_args(tp)
        if not isinstance(value, list | tuple) or len(value) != len(args):
            raise ConfigError(key, f"expected a list of {len(args)} numbers, got {value!r}")
        return tuple(_convert(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args,
                                                                                    strict=True)))
    if origin is list:
        (inner,) = get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(key, f"expected a list, got {value!r}")
        return [_convert(v, inner, f"{key}[{i}]") for i, v in enumerate(value)]
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(key, f"expected a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(key, f"expected an integer, got {value!r}")
        return value
    if tp in (bool, str):
        if not isinstance(value, tp):
            raise ConfigError(key, f"expected {_type_name(tp)}, got {value!r}")
        return value
    raise ConfigError(key, f"unsupported type {_type_name(tp)}")  # a schema bug


def _positive(key: str, v: float, zero_ok: bool = False) -> None:
    if v < 0 or (v == 0 and not zero_ok):
        raise ConfigError(key, f"must be {'>= 0' if zero_ok else '> 0'}, got {v}")


def _prob(key: str, v: float) -> None:
    if not 0.0 <= v <= 1.0:
        raise ConfigError(key, f"must be a probability in [0, 1], got {v}")


def _check(sc: Scenario, doc: dict[str, Any]) -> None:
    """Value checks the types cannot express."""
    tr = sc.trajectory
    given = set((doc.get("trajectory") or {}).keys()) - {"pattern"}
    extra = given - _PATTERN_KEYS[tr.pattern]
    if extra:
        raise ConfigError(f"trajectory.{sorted(extra)[0]}", f"not used by pattern {tr.pattern!r}")
    if tr.pattern == "waypoints":
        if len(tr.waypoints) < 2:
            raise ConfigError("trajectory.waypoints", "need at least 2 waypoints")
        for i, w in enumerate(tr.waypoints):
            if len(w) not in (2, 3):
                raise ConfigError(f"trajectory.waypoints[{i}]",
                                  "expected [north_m, east_m] or [north_m, east_m, speed_m_s]")
    for i, row in enumerate(sc.depth.profile):
        if len(row) != 2:
            raise ConfigError(f"depth.profile[{i}]", "expected [t_s, depth_m]")
    if not sc.depth.profile:
        raise ConfigError("depth.profile", "need at least one [t_s, depth_m] row")
    if sc.duration_s is not None:
        _positive("duration_s", sc.duration_s)
    for sec in ("imu", "dvl", "usbl", "depth_sensor"):
        _positive(f"{sec}.rate_hz", getattr(sc, sec).rate_hz)
    _positive("motion.speed_m_s", sc.motion.speed_m_s)
    _positive("motion.accel_m_s2", sc.motion.accel_m_s2)
    _positive("motion.max_turn_rate_deg_s", sc.motion.max_turn_rate_deg_s)
    _positive("depth.max_rate_m_s", sc.depth.max_rate_m_s)
    for sec, names in (("dvl", ("dropout_prob", "invalid_prob", "spike_prob")),
                       ("usbl", ("outlier_prob", "miss_prob"))):
        for n in names:
            _prob(f"{sec}.{n}", getattr(getattr(sc, sec), n))
    for sec in ("imu", "dvl", "usbl"):
        link = getattr(sc, sec).link
        for n in ("burst_prob", "split_prob", "split_across_prob"):
            _prob(f"{sec}.link.{n}", getattr(link, n))
        _positive(f"{sec}.link.baud", link.baud)
    if sc.usbl.outlier_max_m < sc.usbl.outlier_min_m:
        raise ConfigError("usbl.outlier_max_m", "must be >= usbl.outlier_min_m")
