"""MTData2 (MID 0x36) payload codec: the XDI table and cached whole-payload layouts.

Payload = packet*, packet = XDI (U2 BE) | SIZE (U1) | SIZE bytes (LLCP p.46, Fig. 4).
Order and presence are not fixed, unknown XDIs are skipped by SIZE (LLCP p.46) and
kept here as :class:`RawPacket`. A known XDI whose SIZE does not match its type is
kept raw too (never an exception); a packet running past the payload end makes the
whole payload malformed (``decode_payload`` returns None).

Speed: a payload's (XDI, SIZE) signature is compiled once into one ``struct.Struct``
that unpacks headers and values together. The last layout seen for each payload
length is tried first and confirmed by comparing the unpacked headers, so a
repeated layout costs one ``unpack_from`` and one tuple compare. The decoder keeps
the unpacked values (``unpack_payload``) and builds packet objects only when asked.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterable
from operator import itemgetter
from typing import Any

from drivers._core.jsonable import shortest_f32
from drivers.xsens.gnss import GnssPvtData, GnssSatInfo
from drivers.xsens.packet_base import Packet, Precision, StatusBits, value_names
from drivers.xsens.packets import (
    ITOW,
    Acceleration,
    AccelerationHR,
    AltitudeEllipsoid,
    BaroPressure,
    DeltaQ,
    DeltaV,
    DeviceId,
    EulerAngles,
    FreeAcceleration,
    GnssPvtPulse,
    LatLon,
    LocationId,
    MagneticField,
    PacketCounter,
    PositionEcef,
    Quaternion,
    RateOfTurn,
    RateOfTurnHR,
    RawAccGyrMagTemp,
    RawGyroTemp,
    RawPacket,
    RotationMatrix,
    SampleTimeCoarse,
    SampleTimeFine,
    StatusByte,
    StatusWord,
    Temperature,
    UtcTime,
    VelocityXYZ,
)

#: Every modelled packet type (notes §3.2; LLCP Table 16 p.32-33).
PACKET_TYPES: tuple[type[Packet], ...] = (
    Temperature, UtcTime, PacketCounter, ITOW, SampleTimeFine, SampleTimeCoarse, Quaternion,
    RotationMatrix, EulerAngles, BaroPressure, DeltaV, Acceleration, FreeAcceleration,
    AccelerationHR, AltitudeEllipsoid, PositionEcef, LatLon, GnssPvtData, GnssSatInfo,
    GnssPvtPulse, RateOfTurn, DeltaQ, RateOfTurnHR, RawAccGyrMagTemp, RawGyroTemp,
    MagneticField, VelocityXYZ, StatusByte, StatusWord, DeviceId, LocationId,
)
#: XDI with the format nibble cleared -> packet class (``base = xdi & 0xFFF0``, notes §3.1).
XDI_TABLE: dict[int, type[Packet]] = {c.BASE: c for c in PACKET_TYPES}
XDI_NAMES: dict[int, str] = {b: c.__name__ for b, c in XDI_TABLE.items()}

#: Per precision (xdi & 3): struct code of one element and its size (LLCP p.31, p.34-35).
_REAL_CODE = ("f", "i", "Ih", "d")
REAL_SIZE = (4, 4, 6, 8)
_FP1220 = float(1 << 20)  # FP12.20: int32 / 2^20 (LLCP p.34)
_FP1632 = float(1 << 32)  # FP16.32: uint32 frac then int16 integer part (LLCP p.35)
_MAX_CACHE = 256

Build = Callable[[int, tuple[Any, ...]], Packet]


def packet_class(xdi: int) -> type[Packet] | None:
    """The class decoding ``xdi``; None if unknown (format bits only on real types)."""
    cls = XDI_TABLE.get(xdi & 0xFFF0)
    if cls is None or (not cls.REAL and xdi & 0xF):
        return None
    return cls


def make_xdi(cls: type[Packet], precision: Precision = Precision.Float32, coord: int = 0) -> int:
    """XDI of ``cls`` in ``precision`` and coordinate system ``coord`` (a :class:`Coord`)."""
    if not cls.REAL:
        return cls.BASE
    return cls.BASE | int(coord) | int(precision)


def _fp1220(xdi: int, v: tuple[Any, ...], cls: Any) -> Packet:
    return cls(*[x / _FP1220 for x in v], xdi)


def _fp1632(xdi: int, v: tuple[Any, ...], cls: Any) -> Packet:
    return cls(*[v[k + 1] + v[k] / _FP1632 for k in range(0, len(v), 2)], xdi)


def _segment(xdi: int, size: int) -> tuple[str, int, type[Packet], Any]:
    """(struct code, raw value count, class, converter or None) for one packet."""
    cls = packet_class(xdi)
    if cls is not None and cls.REAL:
        prec = xdi & 3
        if size == cls.REAL * REAL_SIZE[prec]:
            conv = (None, _fp1220, _fp1632, None)[prec]
            return _REAL_CODE[prec] * cls.REAL, cls.REAL * (2 if prec == 2 else 1), cls, conv
    elif cls is not None and cls.FMT:
        if size == struct.calcsize(">" + cls.FMT):
            return cls.FMT, len(struct.unpack(">" + cls.FMT, bytes(size))), cls, None
    elif cls is not None:  # custom layout (GNSS structs, DeviceId)
        return f"{size}s", 1, cls, lambda x, v, c: c.from_bytes(x, v[0])
    return f"{size}s", 1, RawPacket, lambda x, v, c: RawPacket(x, v[0])


def _compile_builder(plan: list[tuple[Any, Any, int, int, int]]) -> Callable[..., Any]:
    """Generate ``build(vals) -> tuple[Packet, ...]`` for one layout.

    Parsed packets skip ``__init__`` (as h11's ``_parsed=True`` skips re-validation):
    each is ``object.__new__`` plus one slot-descriptor store per field, straight
    from the unpacked tuple. Only indices appear in the generated source; classes,
    setters and XDIs are passed in the namespace (same technique as ``dataclasses``).
    """
    ns: dict[str, Any] = {"new": object.__new__}
    lines = ["def build(vals):"]
    for k, (cls, conv, xdi, a, b) in enumerate(plan):
        ns[f"C{k}"], ns[f"X{k}"] = cls, xdi
        if conv is not None:
            ns[f"F{k}"] = conv
            lines.append(f" p{k} = F{k}(X{k}, vals[{a}:{b}], C{k})")
            continue
        lines.append(f" p{k} = new(C{k})")
        names = value_names(cls)
        for j, name in enumerate((*names, "xdi")):
            ns[f"S{k}_{j}"] = cls.__dict__[name].__set__
            src = f"vals[{a + j}]" if j < len(names) else f"X{k}"
            lines.append(f" S{k}_{j}(p{k}, {src})")
    lines.append(" return (" + "".join(f"p{k}, " for k in range(len(plan))) + ")")
    exec("\n".join(lines), ns)  # noqa: S102 -- source built from indices only
    return ns["build"]  # type: ignore[no-any-return]


class _Layout:
    """A compiled payload signature: one Struct for headers and values together.

    ``pick(classes)`` gives a function ``vals -> ((values, xdi) | None, ...)``: the
    raw values of the first packet of each class, for a reader that needs a few
    fields and no packet objects (``MTData2.pick``): ``CONVERT`` for a packet whose
    values need converting (fixed point), to be read from its packet object.
    """

    __slots__ = ("_picks", "_plan", "build", "expected", "getter", "st")

    def __init__(self, sig: tuple[tuple[int, int], ...]) -> None:
        fmt, plan, hdr_idx, expected = [">"], [], [], []
        pos = 0
        for xdi, size in sig:
            code, nvals, cls, conv = _segment(xdi, size)
            fmt.append("HB" + code)
            hdr_idx += (pos, pos + 1)
            expected += (xdi, size)
            plan.append((cls, conv, xdi, pos + 2, pos + 2 + nvals))
            pos += 2 + nvals
        self.st = struct.Struct("".join(fmt))
        self.build = _compile_builder(plan)
        self.getter = itemgetter(*hdr_idx) if hdr_idx else None
        self.expected = tuple(expected)
        self._plan = plan
        self._picks: dict[tuple[type[Packet], ...], Callable[[tuple[Any, ...]], Any]] = {}

    def pick(self, classes: tuple[type[Packet], ...]) -> Callable[[tuple[Any, ...]], Any]:
        """The picker of ``classes`` for this layout (compiled once, then cached)."""
        fn = self._picks.get(classes)
        if fn is None:
            fn = self._picks[classes] = _compile_picker(self._plan, classes)
        return fn


def _compile_picker(plan: list[tuple[Any, Any, int, int, int]],
                    classes: tuple[type[Packet], ...]) -> Callable[[tuple[Any, ...]], Any]:
    """Generate ``pick(vals) -> ((vals[a:b], xdi) | None, ...)``, one item per class."""
    items = []
    for want in classes:
        hit = next(((a, b, xdi, conv) for cls, conv, xdi, a, b in plan if cls is want), None)
        if hit is None:
            items.append("None")
        elif hit[3] is not None:  # its values need converting: from the packet object
            items.append("CONVERT")
        else:
            items.append(f"(vals[{hit[0]}:{hit[1]}], {hit[2]})")
    src = "def pick(vals):\n return (" + "".join(f"{i}, " for i in items) + ")"
    ns: dict[str, Any] = {"CONVERT": CONVERT}
    exec(src, ns)  # noqa: S102 -- source built from indices only
    return ns["pick"]  # type: ignore[no-any-return]


#: what a layout's picker gives for a packet whose values need converting
CONVERT = object()

_BY_LEN: dict[int, _Layout] = {}
_BY_SIG: dict[tuple[tuple[int, int], ...], _Layout] = {}


def _signature(buf: bytes | bytearray, off: int, length: int) -> tuple[tuple[int, int], ...] | None:
    """Walk the packet headers; None if a packet runs past the payload (LLCP p.46)."""
    i, end, sig = off, off + length, []
    while i < end:
        if i + 3 > end:
            return None
        size = buf[i + 2]
        sig.append(((buf[i] << 8) | buf[i + 1], size))
        i += 3 + size
    return tuple(sig) if i == end else None


def decode_payload(buf: bytes | bytearray, off: int = 0,
                   length: int | None = None) -> tuple[Packet, ...] | None:
    """Packets of the MTData2 payload ``buf[off:off+length]``; None if malformed."""
    got = unpack_payload(buf, off, length)
    return None if got is None else got[0].build(got[1])


def unpack_payload(buf: bytes | bytearray, off: int = 0, length: int | None = None,
                   ) -> tuple[_Layout, tuple[Any, ...]] | None:
    """The payload's layout and its unpacked values, packets not built yet; None if
    malformed. ``layout.build(values)`` gives the packets of ``decode_payload``."""
    if length is None:
        length = len(buf) - off
    lay = _BY_LEN.get(length)
    if lay is not None:
        vals = lay.st.unpack_from(buf, off)
        if lay.getter is None or lay.getter(vals) == lay.expected:
            return lay, vals
    sig = _signature(buf, off, length)
    if sig is None:
        return None
    lay = _BY_SIG.get(sig)
    if lay is None:
        if len(_BY_SIG) >= _MAX_CACHE:
            _BY_SIG.clear()
        lay = _BY_SIG[sig] = _Layout(sig)
    if len(_BY_LEN) >= _MAX_CACHE:
        _BY_LEN.clear()
    _BY_LEN[length] = lay
    return lay, lay.st.unpack_from(buf, off)


def _values(p: Packet) -> list[Any]:
    return [getattr(p, n) for n in value_names(type(p))]


def _real_bytes(p: Packet) -> bytes:
    prec, vals = p.xdi & 3, _values(p)
    if prec == 1:
        ints = [round(v * _FP1220) for v in vals]
        if not all(-(1 << 31) <= i < (1 << 31) for i in ints):
            raise ValueError(f"{type(p).__name__}: value out of FP12.20 range")
        return struct.pack(f">{len(ints)}i", *ints)
    if prec == 2:
        out = []
        for v in vals:
            i = round(v * _FP1632)
            if not -(1 << 47) <= i < (1 << 47):
                raise ValueError(f"{type(p).__name__}: value out of FP16.32 range")
            out += (i & 0xFFFFFFFF, i >> 32)
        return struct.pack(">" + "Ih" * len(vals), *out)
    return struct.pack(f">{len(vals)}{_REAL_CODE[prec]}", *vals)


def packet_bytes(p: Packet) -> bytes:
    """Data bytes of one packet (without its XDI/SIZE header)."""
    if isinstance(p, RawPacket):
        return bytes(p.data)
    if packet_class(p.xdi) is not type(p):
        raise ValueError(f"{type(p).__name__} cannot carry XDI 0x{p.xdi:04X}")
    if p.REAL:
        return _real_bytes(p)
    if p.FMT:
        return struct.pack(">" + p.FMT, *_values(p))
    return p.to_bytes()  # type: ignore[attr-defined]


def encode_payload(packets: Iterable[Packet]) -> bytes:
    """MTData2 payload for ``packets`` (in the given order)."""
    parts = []
    for p in packets:
        data = packet_bytes(p)
        if len(data) > 255:
            raise ValueError(f"packet 0x{p.xdi:04X} has {len(data)} bytes (max 255)")
        parts.append(struct.pack(">HB", p.xdi, len(data)) + data)
    return b"".join(parts)


def packet_json(p: Packet) -> dict[str, Any]:
    """Flat JSON view of one packet, as MT Manager names it."""
    out: dict[str, Any] = {"name": XDI_NAMES.get(p.xdi & 0xFFF0, "Unknown"),
                           "xdi": f"0x{p.xdi:04X}"}
    if isinstance(p, RawPacket):
        out["data"] = bytes(p.data).hex()
        if (p.xdi & 0xFFF0) in XDI_NAMES:
            out["note"] = "size does not match type; kept raw"
        return out
    if p.REAL:
        out["precision"] = p.precision.name  # type: ignore[union-attr]
        if (coord := p.coord) is not None:
            out["coord"] = coord.name
    f32 = p.REAL and p.precision is Precision.Float32  # type: ignore[union-attr]
    for name in value_names(type(p)):
        v = getattr(p, name)
        out[name] = shortest_f32(v) if f32 and isinstance(v, float) else v
    if isinstance(p, StatusBits):
        out["status_hex"] = f"0x{p.status:08X}"
        out["flags"] = p.flags()
    return out
