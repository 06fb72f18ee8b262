"""Rebuild ``mti_g710_ahrs.cap`` (deterministic). See ``mti_g710_ahrs.cap.txt``.

Usage: ``python tests/data/xsens/make_mti_g710_ahrs.py`` then
``python tools/regen_golden.py xsens`` and review the diff.
"""

from __future__ import annotations

import math
from pathlib import Path

from drivers.xsens import (
    AltitudeEllipsoid,
    Coord,
    DeviceID,
    GoToConfigAck,
    GoToMeasurementAck,
    LatLon,
    MTData2,
    Precision,
    ProductCode,
    VelocityXYZ,
    WakeUp,
    encode,
    make_xdi,
)

H = bytes.fromhex
#: Real frames quoted in /work/shared/protocols/xsens.md §7 (V1, V2, V2b).
REAL = {
    "fw_rev": H("FA FF 13 0B 01 08 02 00 00 00 25 00 01 15 34 69"),
    "outcfg_ack": H("FA FF C1 28 10 20 FF FF 10 60 FF FF 20 10 00 64 40 20 01 90 80 20 01 90"
                    "C0 20 00 64 E0 20 FF FF 50 42 00 64 50 22 00 64 D0 12 00 64 72"),
    "v1": H("FA FF 36 31 10 20 02 DF C5 10 60 04 00 45 9D A0 40 20 0C BE DC 9A FA 3F 54 9F 37"
            "41 1C BB 70 80 20 0C BB AA 5C 80 3B 8C 55 01 BB 81 33 00 E0 20 04 00 00 00 81 45"),
    "scott_ex1": H(
        "faff368b102002a6551060040057472e2010103f7f7dc4bc10107d3ba15770bd7ec656402"
        "00cbda21af8be2a8e96411d27a240100cb94fc800b9da24003cc9288040300c3c02c89c3c"
        "35f6c83cdb0c0080200cbbb17d81bb9632003c01e8418030103f800000b6e33001b6c0400"
        "037264800c0200cbe999c243fb61b563f166aeb301004000186dee02004004000038b"),
    "scott_ex6": H("faff3626102002468210600401c4fc3e2010103f71ce6cbea56bcf3c613bd8bd691d25"
                   "e020040040000312"),
    "error_4": H("FA FF 42 01 04 BA"),
}
FP1632 = Precision.FP1632


def ahrs_frame(k: int) -> bytes:
    """The k-th 100 Hz AHRS frame: slow yaw turn, small roll, G-710 status 0x01800007."""
    yaw = math.radians(10.0 + 0.5 * k)
    roll = math.radians(2.0 * math.sin(k / 10))
    cy, sy, cr, sr = math.cos(yaw / 2), math.sin(yaw / 2), math.cos(roll / 2), math.sin(roll / 2)
    q = (cy * cr, cy * sr, sy * sr, sy * cr)  # qz(yaw) * qx(roll)
    extra = ()
    if k % 10 == 0:  # G-710 defaults: LatLon, altitude, velocity in FP16.32 (LLCP Table 2)
        extra = (LatLon(57.67944828234613, 11.9, make_xdi(LatLon, FP1632)),
                 AltitudeEllipsoid(42.25, make_xdi(AltitudeEllipsoid, FP1632)),
                 VelocityXYZ(0.02146044373512268, -0.038089100271463394, 0.0,
                             make_xdi(VelocityXYZ, FP1632, Coord.ENU)))
    msg = MTData2.from_values(packet_counter=57286 + k, sample_time_fine=4562436 + 100 * k,
                              quaternion=q, acc=(0.34 * math.sin(roll), 0.01, 9.79),
                              gyr=(0.0349 * math.cos(k / 10) / 5, 0.0, math.radians(50.0)),
                              mag=(0.31 * math.cos(yaw), -0.31 * math.sin(yaw), -0.45),
                              status_word=0x01800007, extra=extra)
    return encode(msg)


def build() -> bytes:
    """The capture bytes."""
    out = [b"\x00\xde\xde\x00",  # line noise at power-up
           encode(WakeUp()), encode(GoToConfigAck()), encode(DeviceID(0x077010E6)),
           encode(ProductCode("MTi-G-710-2A5G4")), REAL["fw_rev"], REAL["outcfg_ack"],
           encode(GoToMeasurementAck()), REAL["v1"]]
    for k in range(40):
        if k == 12:
            out.append(b"\xfa\xff\x36\x10garbage!")  # a false preamble claiming 16 bytes
        if k == 25:
            bad = bytearray(ahrs_frame(k))
            bad[20] ^= 0x04  # one flipped bit -> checksum error, then resync
            out.append(bytes(bad))
            continue
        out.append(ahrs_frame(k))
    out += [REAL["scott_ex1"], REAL["scott_ex6"], REAL["error_4"], ahrs_frame(40)[:30]]
    return b"".join(out)


if __name__ == "__main__":
    path = Path(__file__).with_name("mti_g710_ahrs.cap")
    path.write_bytes(build())
    print(f"{path}: {path.stat().st_size} bytes")
