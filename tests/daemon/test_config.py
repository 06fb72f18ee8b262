"""navd.config: YAML -> frozen dataclasses, every error naming its dotted key."""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import pytest
import yaml

from navd.config import (
    Config,
    JsonUdpOutput,
    NmeaUdpOutput,
    config_from_dict,
    from_mapping,
    load_config,
)
from navd.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "config" / "navd.example.yaml"

MINIMAL = {"devices": {"imu": {"port": "/dev/ttyUSB0"}},
           "origin": {"lat_deg": 47.0, "lon_deg": 8.0}}


def _doc(**overrides: object) -> dict:
    doc = yaml.safe_load(yaml.safe_dump(MINIMAL))
    for dotted, value in overrides.items():
        node = doc
        *path, last = dotted.split("__")
        for part in path:
            node = node.setdefault(part, {})
        node[last] = value
    return doc


def _error(doc: dict, **kw: object) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        config_from_dict(doc, **kw)
    return info.value


def test_example_config_loads() -> None:
    cfg = load_config(EXAMPLE)
    assert cfg.devices.imu.port == "/dev/ttyUSB0"
    assert cfg.devices.dvl is not None
    assert cfg.devices.dvl.port == 16171
    assert cfg.devices.usbl is not None
    assert cfg.devices.usbl.mode == "reverse"
    assert cfg.devices.usbl.beacon is not None
    assert cfg.loop.rate_hz == 50
    kinds = [type(o) for o in cfg.outputs]
    assert kinds == [NmeaUdpOutput, NmeaUdpOutput, JsonUdpOutput]
    assert {o.profile for o in cfg.outputs if isinstance(o, NmeaUdpOutput)} == {"ardupilot",
                                                                                 "strict"}
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.loop.rate_hz = 10  # type: ignore[misc]


def test_minimal_config_gets_defaults() -> None:
    cfg = config_from_dict(MINIMAL)
    assert cfg.devices.dvl is None
    assert cfg.devices.usbl is None
    assert cfg.loop.rate_hz == Config().loop.rate_hz == 50
    assert cfg.outputs == ()
    assert cfg.logging.format == "auto"


@pytest.mark.parametrize(("doc", "key", "words"), [
    (_doc(devices__dvl={"port": "abc"}), "devices.dvl.port", "expected an integer, got 'abc'"),
    (_doc(devices__dvl={"prot": 1}), "devices.dvl.prot", "unknown key"),
    (_doc(bogus=1), "bogus", "unknown key"),
    (_doc(devices__imu__rates={"orientation": 100, "heading": 5}),
     "devices.imu.rates.heading", "unknown key"),
    (_doc(devices__imu__baudrate=True), "devices.imu.baudrate", "expected an integer"),
    (_doc(loop={"rate_hz": 0}), "loop.rate_hz", "out of range"),
    (_doc(loop={"rate_hz": "fast"}), "loop.rate_hz", "expected a number"),
    (_doc(devices__usbl={"mode": "forward", "beacon": {}}), "devices.usbl.mode",
     "one of 'reverse', 'relay'"),
    (_doc(devices__usbl={"mode": "reverse"}), "devices.usbl.beacon", "required in mode"),
    (_doc(devices__usbl={"mode": "relay", "beacon_id": 16}), "devices.usbl.beacon_id",
     "out of range"),
    (_doc(outputs=[{"type": "nmea_udp", "port": 1, "rate_hz": 20}]), "outputs[0].rate_hz",
     "out of range"),
    (_doc(outputs=[{"type": "nmea_udp", "sentences": ["GGA", "GLL"]}]),
     "outputs[0].sentences[1]", "one of"),
    (_doc(outputs=[{"type": "mavlink"}]), "outputs[0].type", "nmea_udp"),
    (_doc(outputs={"type": "json_udp"}), "outputs", "list"),
    (_doc(recorder={"fsync": "sometimes"}), "recorder.fsync", "one of"),
    (_doc(logging={"level": "loud"}), "logging.level", "one of"),
    (_doc(origin={"lat_deg": 95.0, "lon_deg": 0.0}), "origin.lat_deg", "out of range"),
    (_doc(origin={"lon_deg": 0.0}), "origin.lat_deg", "missing"),
    (_doc(fusion={"mode": "magic"}), "fusion.mode", "one of 'paper', 'enhanced'"),
])
def test_errors_name_the_key(doc: dict, key: str, words: str) -> None:
    err = _error(doc)
    assert err.key == key
    assert words in err.reason
    assert str(err).startswith(f"config error: {key}: ")
    assert err.exit_code == 2


def test_message_format_from_brief() -> None:
    err = _error(_doc(devices__dvl={"port": "abc"}))
    assert str(err) == "config error: devices.dvl.port: expected an integer, got 'abc'"


@pytest.mark.parametrize("doc", [
    {"origin": {"lat_deg": 1.0, "lon_deg": 2.0}},
    {"devices": {"dvl": {}}, "origin": {"lat_deg": 1.0, "lon_deg": 2.0}},
    {"devices": {"imu": None}, "origin": {"lat_deg": 1.0, "lon_deg": 2.0}},
])
def test_missing_imu(doc: dict) -> None:
    assert _error(doc).key == "devices.imu"


def test_imu_cannot_be_disabled() -> None:
    assert _error(_doc(devices__imu__enabled=False)).key == "devices.imu.enabled"


def test_disabled_device_is_none_but_still_checked() -> None:
    cfg = config_from_dict(_doc(devices__dvl={"enabled": False, "port": 9}))
    assert cfg.devices.dvl is None
    assert _error(_doc(devices__dvl={"enabled": False, "port": "x"})).key == "devices.dvl.port"


def test_several_outputs_and_float_strings() -> None:
    cfg = config_from_dict(_doc(
        outputs=[{"type": "nmea_udp", "host": "10.0.0.1", "port": 1, "rate_hz": 5},
                 {"type": "nmea_udp", "host": "10.0.0.2", "port": 2, "profile": "strict"},
                 {"type": "json_udp", "port": 3, "rate_hz": "1e1"}]))
    assert [o.port for o in cfg.outputs] == [1, 2, 3]
    assert cfg.outputs[2].rate_hz == 10.0


def test_yaml_syntax_error_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("devices:\n  imu:\n    port: /dev/x\n  dvl: [1, 2\norigin: {}\n")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert "line " in str(info.value)
    assert str(path) in str(info.value)


def test_yaml_duplicate_key_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "dup.yaml"
    path.write_text("devices:\n  imu: {port: /dev/x}\norigin: {lat_deg: 1, lon_deg: 2}\n"
                    "loop: {rate_hz: 10}\nloop: {rate_hz: 20}\n")
    with pytest.raises(ConfigError, match=r"line 5.*duplicate key 'loop'"):
        load_config(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "nope.yaml")


# ---------------------------------------------------------------- generic mapper (fusion)

class Gate(enum.Enum):
    CHI2 = "chi2"
    NONE = "none"


@dataclass(frozen=True)
class InnerNoise:
    sigma: float = 0.1


@dataclass(frozen=True)
class FakeFusionConfig:
    """Stands in for navd.fusion.config.FusionConfig (any fields must work)."""

    mode: Literal["paper", "enhanced"] = "paper"
    q_vel: float = 0.01
    window: int = field(default=5, metadata={"range": (1, 50)})
    lever_arm_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gains: tuple[float, ...] = ()
    gate: Gate = Gate.CHI2
    timeout_s: float | None = None
    noise: InnerNoise = field(default_factory=InnerNoise)
    enabled: bool = True

    def __post_init__(self) -> None:
        if self.q_vel < 0:
            raise ValueError("q_vel must be >= 0")


def test_fusion_mapped_generically() -> None:
    cfg = config_from_dict(_doc(fusion={
        "mode": "enhanced", "q_vel": 1, "window": 7, "lever_arm_m": [0.1, 0, -0.2],
        "gains": [1, 2.5], "gate": "none", "timeout_s": 2, "noise": {"sigma": 0.5}}),
        fusion_cls=FakeFusionConfig)
    f = cfg.fusion
    assert isinstance(f, FakeFusionConfig)
    assert cfg.fusion_mode == "enhanced"
    assert f.mode == "enhanced"
    assert f.q_vel == 1.0
    assert isinstance(f.q_vel, float)
    assert f.lever_arm_m == (0.1, 0.0, -0.2)
    assert f.gains == (1.0, 2.5)
    assert f.gate is Gate.NONE
    assert f.timeout_s == 2.0
    assert f.noise.sigma == 0.5


@pytest.mark.parametrize(("fusion", "key"), [
    ({"q_vel": "lots"}, "fusion.q_vel"),
    ({"unknown_gain": 1}, "fusion.unknown_gain"),
    ({"window": 0}, "fusion.window"),
    ({"lever_arm_m": [1, 2]}, "fusion.lever_arm_m"),
    ({"lever_arm_m": [1, "x", 3]}, "fusion.lever_arm_m[1]"),
    ({"gate": "kalman"}, "fusion.gate"),
    ({"noise": {"sigma": "x"}}, "fusion.noise.sigma"),
    ({"enabled": "yes"}, "fusion.enabled"),
    ({"q_vel": -1.0}, "fusion.q_vel"),  # __post_init__ ValueError
])
def test_fusion_errors_name_the_key(fusion: dict, key: str) -> None:
    assert _error(_doc(fusion=fusion), fusion_cls=FakeFusionConfig).key == key


def test_fusion_without_class_keeps_mapping(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("navd.config._fusion_class", lambda: None)
    cfg = config_from_dict(_doc(fusion={"mode": "paper", "x": 1}))
    assert cfg.fusion_mode == "paper"
    assert dict(cfg.fusion) == {"x": 1}


def test_real_fusion_config() -> None:
    fc = pytest.importorskip("navd.fusion.config")
    cfg = config_from_dict(_doc(fusion={"mode": "paper"}))
    assert isinstance(cfg.fusion, fc.FusionConfig)
    assert cfg.fusion_mode == "paper"
    assert cfg.fusion == fc.FusionConfig()
    assert _error(_doc(fusion={"no_such_field_xyz": 1})).key == "fusion.no_such_field_xyz"
    for f in dataclasses.fields(fc.FusionConfig):  # every field is reachable from YAML
        value = getattr(fc.FusionConfig(), f.name)
        got = config_from_dict(_doc(fusion={f.name: list(value) if isinstance(value, tuple)
                                            else value}))
        assert getattr(got.fusion, f.name) == value


def test_post_init_error_names_the_field() -> None:
    @dataclass(frozen=True)
    class Gated:
        gate_probability: float = 0.9

        def __post_init__(self) -> None:
            if not 0 < self.gate_probability < 1:
                raise ValueError("gate_probability must be in (0, 1)")

    err = _error(_doc(fusion={"gate_probability": 2.0}), fusion_cls=Gated)
    assert err.key == "fusion.gate_probability"
    assert "(0, 1)" in err.reason


def test_from_mapping_required_field() -> None:
    @dataclass(frozen=True)
    class Needs:
        host: str

    with pytest.raises(ConfigError, match=r"x\.host: required key is missing"):
        from_mapping(Needs, {}, "x")
