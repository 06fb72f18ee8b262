"""The usual-shape velocity report and beam (``_json_fields``' shortcut) decode to
what the table walk (``build``) gives, bit for bit, and anything else still goes
through the table walk with its errors."""

from __future__ import annotations

import json
import struct
from typing import Any

import pytest

from drivers.waterlinked import Decoder, VelocityReport
from drivers.waterlinked._json_fields import VELOCITY, Invalid, _velocity, build
from tests.drivers.harness import decode_all
from tests.drivers.waterlinked import vectors as v


def bits(x: Any) -> Any:
    """``x`` with every float as its bytes and every value tagged with its type."""
    if type(x) is float:
        return ("float", struct.pack(">d", x))
    if type(x) in (list, tuple):
        return (type(x).__name__, [bits(i) for i in x])
    if type(x) is dict:
        return ("dict", [(k, bits(i)) for k, i in x.items()])
    return (type(x).__name__, x)


OBJ = json.loads(v.VELOCITY)


def variants() -> list[dict[str, Any]]:
    """The docs' report, and the same with one value changed or one key removed/added."""
    out = [OBJ, {**OBJ, "type": "velocity_water"}, {**OBJ, "tracking_mode": "bottom"}]
    for key in OBJ:
        out.append({k: x for k, x in OBJ.items() if k != key})
        for value in (None, 0, -1, 2.5, True, "x", [], {}, 2**70, [[1, 2, 3]] * 3,
                      [[1, 2]] * 3, [[0.5, "a", 1]] * 3, [1, {"id": 0}]):
            out.append({**OBJ, key: value})
    beams = OBJ["transducers"]
    for key in beams[0]:
        for value in (None, 0, -1, 1.5, True, "x"):
            out.append({**OBJ, "transducers": [beams[0], {**beams[1], key: value}]})
    return out


def made(fn: Any, obj: dict[str, Any]) -> Any:
    try:
        return bits(_fields(fn(dict(obj))))
    except Invalid as exc:
        return f"Invalid: {exc}"


def _fields(m: Any) -> Any:
    if isinstance(m, tuple):
        return [_fields(x) for x in m]
    if hasattr(m, "__slots__") and not isinstance(m, (str, bytes)):
        return [(f, _fields(getattr(m, f))) for f in m.__slots__]
    return m


@pytest.mark.parametrize("obj", variants())
def test_velocity_shortcut_is_the_table_walk(obj: dict[str, Any]) -> None:
    water = obj.get("type") == "velocity_water"
    assert made(lambda o: _velocity(o, water), obj) == made(
        lambda o: build(VelocityReport, VELOCITY, o, water=water), obj)


def test_usual_report_with_ints_decodes_to_floats() -> None:
    line = json.dumps({**OBJ, "vx": 0, "altitude": -1, "covariance": [[1, 0, 0]] * 3,
                       "transducers": [{**OBJ["transducers"][0], "velocity": 0,
                                        "distance": -1}]}).encode() + b"\n"
    (m,) = decode_all(Decoder, [line])
    assert isinstance(m, VelocityReport)
    assert (type(m.vx), type(m.altitude), type(m.covariance[0][0])) == (float, float, float)
    assert type(m.transducers[0].distance) is float
