"""The daemon's configuration: one YAML file mapped onto frozen dataclasses.

``load_config(path)`` reads the file and returns a ``Config``; anything wrong in
it raises ``navd.errors.ConfigError`` naming the dotted key (``devices.dvl.port:
expected an integer, got 'abc'``), so ``navd run`` exits with code 2 before any
device is opened. The mapping is generic (``from_mapping``): a dataclass's fields
and type hints say what a section accepts, ``field(metadata={"range": (lo, hi)})``
bounds a number, and a ``ValueError`` from the class's ``__post_init__`` becomes a
``ConfigError`` too. The ``fusion`` section is mapped the same way onto
``navd.fusion.config.FusionConfig``, whatever fields that class has.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import math
import re
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from navd.errors import ConfigError

__all__ = [
    "Config", "DvlConfig", "ImuConfig", "ImuRates", "JsonUdpOutput", "LoggingConfig",
    "LoopConfig", "NmeaUdpOutput", "Origin", "OutputConfig", "RecorderConfig", "UsblBeacon",
    "UsblConfig", "config_from_dict", "from_mapping", "load_config",
]


def _num(default: Any, lo: float | None = None, hi: float | None = None) -> Any:
    """A dataclass field with an inclusive valid range (checked by ``from_mapping``)."""
    return field(default=default, metadata={"range": (lo, hi)})


# --------------------------------------------------------------------------- sections

@dataclass(frozen=True, slots=True)
class ImuRates:
    """Xsens output rates per quantity, Hz (0 = off)."""

    orientation: int = _num(100, 0, 400)
    acceleration: int = _num(100, 0, 400)
    rate_of_turn: int = _num(100, 0, 400)
    magnetic_field: int = _num(100, 0, 100)
    sample_time_fine: int = _num(100, 0, 400)
    status_word: int = _num(100, 0, 400)


@dataclass(frozen=True, slots=True)
class ImuConfig:
    """The Xsens MTi on a serial port (required)."""

    port: str = "/dev/ttyUSB0"
    baudrate: int = _num(115200, 9600, 4_000_000)
    rates: ImuRates = field(default_factory=ImuRates)


@dataclass(frozen=True, slots=True)
class DvlConfig:
    """The Water Linked DVL over TCP. ``None`` parameters are left as the device has them."""

    enabled: bool = True
    host: str = "192.168.194.95"
    port: int = _num(16171, 1, 65535)
    reconnect_min_s: float = _num(0.5, 0.01, 60.0)
    reconnect_max_s: float = _num(10.0, 0.1, 600.0)
    speed_of_sound: float | None = _num(None, 1300.0, 1700.0)
    range_mode: str | None = None
    mounting_rotation_offset: float | None = _num(None, -360.0, 360.0)
    acoustic_enabled: bool | None = None
    dark_mode_enabled: bool | None = None
    periodic_cycling_enabled: bool | None = None

    def __post_init__(self) -> None:
        if self.reconnect_max_s < self.reconnect_min_s:
            raise ValueError("reconnect_max_s must be >= reconnect_min_s")
        if self.range_mode is not None and not re.fullmatch(
                r"auto|=?[0-4]|[0-4]<=?[0-4]", self.range_mode):
            raise ValueError(f"range_mode must be 'auto', '=N' or 'A<=B' (N 0..4), "
                             f"got {self.range_mode!r}")


@dataclass(frozen=True, slots=True)
class UsblBeacon:
    """Surveyed position of the fixed beacon (``reverse`` mode)."""

    lat_deg: float = _num(0.0, -90.0, 90.0)
    lon_deg: float = _num(0.0, -180.0, 180.0)
    depth_m: float = _num(0.0, -100.0, 11000.0)


@dataclass(frozen=True, slots=True)
class UsblConfig:
    """The SeaTrac USBL on a serial port.

    ``reverse``: the vehicle's X150 pings a fixed, surveyed beacon and computes its own
    position; ``relay``: a surface station fixes the vehicle and sends the fix down.
    """

    enabled: bool = True
    port: str = "/dev/ttyUSB1"
    baudrate: int = _num(115200, 9600, 4_000_000)
    mode: Literal["reverse", "relay"] = "reverse"
    beacon_id: int = _num(1, 1, 15)
    interval_s: float = _num(2.0, 0.2, 3600.0)
    timeout_s: float = _num(1.0, 0.05, 60.0)
    beacon: UsblBeacon | None = None

    def __post_init__(self) -> None:
        if self.enabled and self.mode == "reverse" and self.beacon is None:
            raise ValueError("beacon (the surveyed beacon position) is required in mode 'reverse'")


@dataclass(frozen=True, slots=True)
class DevicesConfig:
    """The three devices; only the IMU is required."""

    imu: ImuConfig = field(default_factory=ImuConfig)
    dvl: DvlConfig | None = None
    usbl: UsblConfig | None = None


@dataclass(frozen=True, slots=True)
class Origin:
    """Origin of the local NED frame (WGS-84)."""

    lat_deg: float = _num(0.0, -90.0, 90.0)
    lon_deg: float = _num(0.0, -180.0, 180.0)
    height_m: float = _num(0.0, -12000.0, 10000.0)


@dataclass(frozen=True, slots=True)
class LoopConfig:
    """The fixed-rate fusion loop.

    ``batch_serial_reads``: read the serial devices (IMU, USBL) once per tick
    instead of on every chunk (``navd.io.links.ReadGate``): far fewer wake-ups,
    up to one period of extra latency for those two. The DVL is always read on
    arrival.

    ``wake_every_tick``: wake for every tick. By default the loop steps every tick
    but wakes only for those whose result is needed: an output epoch, the tick
    before it (whose serial reads feed it), the tick after a DVL report or USBL
    fix arrives, and at least every 0.1 s. The ticks in between are stepped at
    the next wake-up, in order, with the same data (a replay is unchanged).
    """

    rate_hz: float = _num(50.0, 1.0, 1000.0)
    batch_serial_reads: bool = True
    wake_every_tick: bool = False


NmeaSentence = Literal["GGA", "RMC", "VTG", "HDT", "GST", "ZDA"]


@dataclass(frozen=True, slots=True)
class NmeaUdpOutput:
    """NMEA 0183 over UDP, one sentence per datagram (ArduPilot, BlueOS, gpsd)."""

    host: str = "127.0.0.1"
    port: int = _num(27000, 1, 65535)
    rate_hz: float = _num(10.0, 5.0, 10.0)
    profile: Literal["ardupilot", "strict"] = "ardupilot"
    sentences: tuple[NmeaSentence, ...] = ("GGA", "RMC", "VTG", "HDT", "GST", "ZDA")
    talker: str = "IN"

    def __post_init__(self) -> None:
        if not re.fullmatch(r"[A-Z]{2}", self.talker):
            raise ValueError(f"talker must be two upper-case letters, got {self.talker!r}")
        if not self.sentences:
            raise ValueError("sentences must not be empty")


@dataclass(frozen=True, slots=True)
class JsonUdpOutput:
    """One JSON datagram per epoch (status pages, loggers, ground station): at
    ``rate_hz``, and with ``on_aiding`` also at each epoch that used a DVL report or
    a USBL fix (``navd.sinks.json_feed``)."""

    host: str = "127.0.0.1"
    port: int = _num(27001, 1, 65535)
    rate_hz: float = _num(10.0, 0.1, 100.0)
    on_aiding: bool = True


OutputConfig = NmeaUdpOutput | JsonUdpOutput
OUTPUT_TYPES: dict[str, type[Any]] = {"nmea_udp": NmeaUdpOutput, "json_udp": JsonUdpOutput}


@dataclass(frozen=True, slots=True)
class RecorderConfig:
    """Raw-log recording of every device byte (``navd.recorder``). 0 disables a limit."""

    enabled: bool = True
    directory: str = "/var/lib/navd/recordings"
    rotate_mb: float = _num(100.0, 0.0, 1e6)
    rotate_s: float = _num(3600.0, 0.0, 1e7)
    fsync: Literal["never", "interval", "always"] = "interval"
    fsync_interval_s: float = _num(5.0, 0.0, 3600.0)


@dataclass(frozen=True, slots=True)
class LoggingConfig:
    """structlog output (``navd.logging``)."""

    level: Literal["debug", "info", "warning", "error"] = "info"
    format: Literal["auto", "json", "console"] = "auto"


@dataclass(frozen=True, slots=True)
class Config:
    """The whole configuration. ``fusion`` is a ``FusionConfig`` once that module exists."""

    devices: DevicesConfig = field(default_factory=DevicesConfig)
    origin: Origin = field(default_factory=Origin)
    loop: LoopConfig = field(default_factory=LoopConfig)
    fusion_mode: Literal["paper", "enhanced"] = "enhanced"
    fusion: Any = None
    outputs: tuple[OutputConfig, ...] = ()
    recorder: RecorderConfig = field(default_factory=RecorderConfig)
    logging: LoggingConfig = field(default_factory=LoggingConfig)


# --------------------------------------------------------------------------- generic mapper

_TYPE_WORDS = {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}
_FLOAT_RE = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _join(key: str, sub: str | int) -> str:
    return f"{key}[{sub}]" if isinstance(sub, int) else (f"{key}.{sub}" if key else sub)


def _describe(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if tp in _TYPE_WORDS:
        return _TYPE_WORDS[tp]
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(tp))
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    if origin in (tuple, list):
        return "a list"
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return "one of " + ", ".join(repr(m.name.lower()) for m in tp)
    return getattr(tp, "__name__", str(tp))


def _bad(key: str, tp: Any, value: Any) -> ConfigError:
    return ConfigError(key, f"expected {_describe(tp)}, got {value!r}")


def convert(tp: Any, value: Any, key: str) -> Any:
    """Check and convert one YAML value to the type hint ``tp``; raises ``ConfigError``."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any or tp is object:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None:
            if type(None) in args:
                return None
            raise ConfigError(key, f"expected {_describe(args[0])}, got null")
        members = [a for a in args if a is not type(None)]
        errors: list[ConfigError] = []
        for member in members:
            try:
                return convert(member, value, key)
            except ConfigError as exc:
                errors.append(exc)
        if len(members) == 1:
            raise errors[0]
        raise ConfigError(key, "expected " + " or ".join(_describe(m) for m in members)
                          + f", got {value!r}")
    if origin is Literal:
        if value in args and not isinstance(value, bool):
            return value
        raise _bad(key, tp, value)
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if not isinstance(value, Mapping):
            raise _bad(key, tp, value)
        return from_mapping(tp, value, key)
    if origin in (tuple, list):
        if not isinstance(value, list | tuple):
            raise _bad(key, tp, value)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise ConfigError(key, f"expected a list of {len(args)} items, got {len(value)}")
            items = [convert(a, v, _join(key, i)) for i, (a, v) in enumerate(zip(args, value,
                                                                                 strict=True))]
        else:
            item_tp = args[0] if args else Any
            items = [convert(item_tp, v, _join(key, i)) for i, v in enumerate(value)]
        return tuple(items) if origin is tuple else items
    if origin is dict or tp is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(key, f"expected a mapping, got {value!r}")
        val_tp = args[1] if len(args) == 2 else Any
        return {str(k): convert(val_tp, v, _join(key, str(k))) for k, v in value.items()}
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        for member in tp:
            if (isinstance(value, str) and value.upper() == member.name) or value == member.value:
                return member
        raise _bad(key, tp, value)
    return _scalar(tp, value, key)


def _scalar(tp: Any, value: Any, key: str) -> Any:
    if tp is bool:
        if isinstance(value, bool):
            return value
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif tp is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            if not math.isfinite(value):
                raise ConfigError(key, f"expected a finite number, got {value!r}")
            return float(value)
        # PyYAML reads 1e-3 (no dot) as a string: accept what is plainly a number.
        if isinstance(value, str) and _FLOAT_RE.fullmatch(value.strip()):
            number = float(value)
            if not math.isfinite(number):  # 1e999 overflows to infinity
                raise ConfigError(key, f"expected a finite number, got {value!r}")
            return number
    elif tp is str:
        if isinstance(value, str):
            return value
    elif isinstance(tp, type):
        if isinstance(value, tp):
            return value
    else:
        return value  # a hint we cannot check (TypeVar, Protocol...): pass it through
    raise _bad(key, tp, value)


def _check_range(f: dataclasses.Field[Any], value: Any, key: str) -> None:
    lo, hi = f.metadata.get("range", (None, None))
    if not isinstance(value, int | float) or isinstance(value, bool):
        return
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ConfigError(key, f"{value!r} is out of range [{lo}, {hi}]")


def from_mapping(cls: type[Any], data: Mapping[str, Any] | None, key: str = "") -> Any:
    """Build dataclass ``cls`` from a YAML mapping, checking every key.

    Args:
        cls: a dataclass; its fields and (resolved) type hints define what is accepted.
        data: the mapping read from YAML (``None`` = empty).
        key: dotted key of this section, used in error messages.

    Returns:
        An instance of ``cls``; fields absent from ``data`` keep their defaults.

    Raises:
        ConfigError: unknown key, wrong type, out-of-range value, missing required field,
            or a ``ValueError``/``TypeError`` raised by ``cls.__post_init__``.
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(key or "<top>", f"expected a mapping, got {data!r}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    hints = typing.get_type_hints(cls)
    for name in data:
        if name not in fields:
            known = ", ".join(sorted(fields))
            raise ConfigError(_join(key, str(name)), f"unknown key (known: {known})")
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        sub = _join(key, name)
        kwargs[name] = convert(hints.get(name, Any), value, sub)
        _check_range(fields[name], kwargs[name], sub)
    for name, f in fields.items():
        if (name not in kwargs and f.default is dataclasses.MISSING
                and f.default_factory is dataclasses.MISSING):
            raise ConfigError(_join(key, name), "required key is missing")
    try:
        return cls(**kwargs)
    except (ValueError, TypeError) as exc:
        # "gate_probability must be in (0, 1)": name the field the message starts with.
        first = re.split(r"[^A-Za-z0-9_]", str(exc), maxsplit=1)[0]
        raise ConfigError(_join(key, first) if first in fields else key or "<top>",
                          str(exc)) from exc


# --------------------------------------------------------------------------- top level

def _fusion_class() -> type[Any] | None:
    try:
        mod = importlib.import_module("navd.fusion.config")
    except ModuleNotFoundError as exc:
        if exc.name in ("navd.fusion", "navd.fusion.config"):
            return None
        raise
    return getattr(mod, "FusionConfig", None)


def _section(doc: Mapping[str, Any], name: str, key: str) -> Any:
    value = doc.get(name)
    if value is not None and not isinstance(value, Mapping):
        raise ConfigError(_join(key, name), f"expected a mapping, got {value!r}")
    return value


def _outputs(value: Any) -> tuple[OutputConfig, ...]:
    if value is None:
        return ()
    if not isinstance(value, list):
        raise ConfigError("outputs", f"expected a list of outputs, got {value!r}")
    result = []
    for i, item in enumerate(value):
        key = f"outputs[{i}]"
        if not isinstance(item, Mapping):
            raise ConfigError(key, f"expected a mapping, got {item!r}")
        kind = item.get("type")
        if not isinstance(kind, str) or kind not in OUTPUT_TYPES:
            raise ConfigError(f"{key}.type", f"expected one of {', '.join(map(repr, OUTPUT_TYPES))}"
                                             f", got {kind!r}")
        body = {k: v for k, v in item.items() if k != "type"}
        result.append(from_mapping(OUTPUT_TYPES[kind], body, key))
    return tuple(result)


_TOP_KEYS = ("devices", "origin", "loop", "fusion", "outputs", "recorder", "logging")


def config_from_dict(doc: Mapping[str, Any] | None,
                     fusion_cls: type[Any] | None = None) -> Config:
    """Build a ``Config`` from an already-parsed document (see ``load_config``).

    Args:
        doc: the parsed YAML document.
        fusion_cls: dataclass for the ``fusion`` section; default
            ``navd.fusion.config.FusionConfig`` (the section is kept as a plain dict while
            that module does not exist).
    """
    doc = doc or {}
    if not isinstance(doc, Mapping):
        raise ConfigError("<top>", f"expected a mapping of sections, got {doc!r}")
    for name in doc:
        if name not in _TOP_KEYS:
            raise ConfigError(str(name), f"unknown key (known: {', '.join(_TOP_KEYS)})")
    devices_doc = _section(doc, "devices", "")
    if not devices_doc or devices_doc.get("imu") is None:
        raise ConfigError("devices.imu", "required device is missing")
    devices = from_mapping(DevicesConfig, devices_doc, "devices")
    if _section(doc, "origin", "") is None:
        raise ConfigError("origin", "required section is missing (lat_deg, lon_deg, height_m)")
    for name in ("lat_deg", "lon_deg"):
        if name not in doc["origin"]:
            raise ConfigError(f"origin.{name}", "required key is missing")
    fusion_doc = dict(_section(doc, "fusion", "") or {})
    mode = convert(typing.get_type_hints(Config)["fusion_mode"],
                   fusion_doc.pop("mode", "enhanced"), "fusion.mode")
    cls = fusion_cls if fusion_cls is not None else _fusion_class()
    if cls is None:
        fusion: Any = types.MappingProxyType(fusion_doc)
    else:
        if "mode" in {f.name for f in dataclasses.fields(cls)}:
            fusion_doc["mode"] = mode  # the class takes the mode itself: its hint converts it
        fusion = from_mapping(cls, fusion_doc, "fusion")
    return Config(
        devices=DevicesConfig(  # a disabled device is checked, then dropped
            imu=devices.imu, dvl=devices.dvl if devices.dvl and devices.dvl.enabled else None,
            usbl=devices.usbl if devices.usbl and devices.usbl.enabled else None),
        origin=from_mapping(Origin, doc["origin"], "origin"),
        loop=from_mapping(LoopConfig, _section(doc, "loop", ""), "loop"),
        fusion_mode=mode,
        fusion=fusion,
        outputs=_outputs(doc.get("outputs")),
        recorder=from_mapping(RecorderConfig, _section(doc, "recorder", ""), "recorder"),
        logging=from_mapping(LoggingConfig, _section(doc, "logging", ""), "logging"),
    )


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys (a silent override is a config bug)."""


def _mapping_no_duplicates(loader: _StrictLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    seen: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        k = loader.construct_object(key_node, deep=True)
        if not isinstance(k, str | int | float | bool) and k is not None:
            raise yaml.constructor.ConstructorError(
                None, None, f"a key must be a plain scalar, not {type(k).__name__}",
                key_node.start_mark)
        if k in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {k!r}", key_node.start_mark)
        seen[k] = loader.construct_object(value_node, deep=True)
    return seen


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                              _mapping_no_duplicates)


def load_config(path: str | Path, fusion_cls: type[Any] | None = None) -> Config:
    """Read and check the YAML configuration file at ``path``.

    Raises:
        ConfigError: the file cannot be read, is not valid YAML (the message gives the
            line and column), or holds a bad value (the message names the dotted key).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), f"cannot read the file: {exc}") from exc
    try:
        doc = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown line"
        raise ConfigError(str(path), f"YAML syntax error at {where}: {exc.problem}") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(str(path), f"YAML error: {exc}") from exc
    except RecursionError as exc:
        raise ConfigError(str(path), "YAML nested too deeply") from exc
    except (ValueError, TypeError) as exc:  # e.g. `!!float abc`, an int over 4300 digits
        raise ConfigError(str(path), f"YAML value error: {str(exc)[:200]}") from exc
    return config_from_dict(doc, fusion_cls)
