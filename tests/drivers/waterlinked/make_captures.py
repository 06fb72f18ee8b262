"""Rebuild the synthetic captures in tests/data/waterlinked/ (run once; see NAME.cap.txt).

Usage: ``python -m tests.drivers.waterlinked.make_captures``, then
``python tools/regen_golden.py dvl`` and review both diffs.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from drivers.waterlinked import (
    Response,
    Transducer,
    UnknownReport,
    VelocityReport,
    encode,
)
from tests.drivers.waterlinked import samples as s
from tests.drivers.waterlinked import vectors as v

DATA = Path(__file__).resolve().parents[2] / "data" / "waterlinked"


def _reports() -> list[bytes]:
    out = []
    tov = 1776409079000000
    for i in range(6):
        beams = tuple(Transducer(b, 0.3 * (1 if b in (0, 3) else -1) + 0.001 * i,
                                 12.5 + 0.1 * b, -60.0 - b, -98.5, True) for b in range(4))
        m = replace(s.VEL, vx=0.5 + 0.01 * i, vy=-0.02, vz=0.004, altitude=11.6 + 0.01 * i,
                    transducers=beams, time=190.0, time_of_validity=tov,
                    time_of_transmission=tov + 146700, format="json_v3.1")
        out.append(encode(m))
        if i == 2:
            out.append(encode(m))  # §7: duplicate report (same time_of_validity)
        tov += 190000
    return out


def tcp_capture() -> bytes:
    version = Response("get_version_info", True, "", {
        "chipid": "0xf1440c09140b99", "hardware_revision": 4, "product_id": 21037,
        "product_name": "DVL A125", "variant": "standard", "version_short": "2.7.2",
        "version": "2.7.2", "is_ready": True}, "json_v3.3")
    reports = _reports()
    nan_report = VelocityReport(vx=float("nan"), vy=float("inf"), vz=0.0, velocity_valid=False,
                                time=480.0, fom=2.661566972732544, altitude=-1.0, status=0,
                                format="json_v3.1")
    bad = bytearray(reports[4])
    bad[40] ^= 0x20  # one flipped bit: the line is no longer JSON
    parts = [

        v.GET_CONFIG + b"\r\n", v.VELOCITY + b"\r\n", v.POSITION + b"\r\n",
        v.SET_CONFIG + b"\r\n", v.SET_TIME_MANUAL + b"\r\n", v.VERSION_INFO + b"\r\n",
        v.FORCE_SYNC + b"\r\n",
        encode(version), *reports[:4],
        v.GET_CONFIG + reports[3],  # CHG 2.2.1: config response without its line ending
        bytes(bad), b"\x00\x00\xff", reports[5],
        encode(s.VEL_WATER), encode(nan_report), encode(s.POS),
        encode(UnknownReport("imu", {"type": "imu", "gx": 0.01, "format": "json_v3.1"})),
        b"\r\n", reports[0][:200],  # stream cut inside an object
    ]
    return b"".join(parts)


def serial_capture() -> bytes:
    lines = [v.WRZ, *v.WRU, *v.WRP, *v.WRX, *v.WRT, v.WRC, v.WRS_BAD, v.WRU_REAL, v.WRX7,
             v.WRX7_BAD, v.BOGUS, *v.COMMAND_LINES, *v.REPLY_LINES, v.TIME_STATUS]
    return b"".join(line + b"\r\n" for line in lines)


def main() -> None:
    """Write both captures."""
    (DATA / "a125_tcp.cap").write_bytes(tcp_capture())
    (DATA / "serial_a50.cap").write_bytes(serial_capture())


if __name__ == "__main__":
    main()
