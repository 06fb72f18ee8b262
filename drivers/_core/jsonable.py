"""Turn decoded messages into plain JSON-ready values (for ``navd decode``).

Dataclasses become dicts with a leading ``"type"`` key holding the class name;
enums become their names; bytes become lowercase hex; NaN and infinities become
the strings ``"NaN"``, ``"Infinity"`` and ``"-Infinity"`` so that the output is
strict JSON. Integers stay integers.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import struct
from typing import Any

#: Enum classes whose members are identifiers, printed as their integer value
#: (e.g. SeaTrac beacon ids), not by name.
_AS_INT: set[type] = set()
_F32 = struct.Struct(">f")


def json_as_int(cls: type[enum.IntEnum]) -> type[enum.IntEnum]:
    """Class decorator: print this IntEnum's members as integers."""
    _AS_INT.add(cls)
    return cls


def shortest_f32(x: float) -> float:
    """The shortest decimal that is the same IEEE float32 as ``x``.

    A Float32 field widened to a Python float prints as e.g. 0.009999999776482582;
    the device sent 0.01 to float32 precision, and that is what the maker's tools
    show. Non-finite values pass through.
    """
    if not math.isfinite(x):
        return x
    want = _F32.pack(x)
    for digits in range(6, 10):
        y = float(f"{x:.{digits}g}")
        if _F32.pack(y) == want:
            return y
    return x


def to_jsonable(obj: Any) -> Any:
    """Recursively convert ``obj`` to JSON-ready builtins."""
    if isinstance(obj, enum.Enum):
        return int(obj) if type(obj) in _AS_INT else obj.name
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float):
        if math.isnan(obj):
            return "NaN"
        if math.isinf(obj):
            return "Infinity" if obj > 0 else "-Infinity"
        return obj
    if isinstance(obj, (bytes, bytearray, memoryview)):
        return bytes(obj).hex()
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        custom = getattr(obj, "to_json", None)
        if callable(custom):
            return to_jsonable(custom())
        out: dict[str, Any] = {"type": type(obj).__name__}
        for f in dataclasses.fields(obj):
            if f.name.startswith("_"):
                continue
            out[f.name] = to_jsonable(getattr(obj, f.name))
        return out
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):  # numpy scalars/arrays, should they appear
        return to_jsonable(obj.tolist())
    return str(obj)
