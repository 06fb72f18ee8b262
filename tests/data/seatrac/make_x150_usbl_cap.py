"""Rebuild ``x150_usbl.cap`` (run from the repo root; see x150_usbl.cap.txt).

Real vectors are pasted verbatim from the notes' §8; the other frames come from
navd's own encoder. Then run ``python tools/regen_golden.py seatrac``.
"""

from __future__ import annotations

from pathlib import Path

import drivers.seatrac as s
from drivers.seatrac.navfix import NavFix, encode_navfix

B, T = s.Bid, s.AmsgType
OUT = Path(__file__).with_name("x150_usbl.cap")

HEADER = (b"# Name: x150_usbl - SeaTrac X150 host serial port, beacon -> host only\r\n"
          b"# Serial: 115200 8N1\r\n"
          b"# Provenance: x150_usbl.cap.txt (notes vectors + navd encoder frames)\r\n")
BANNER = b"\r\nSEATRAC X-SERIES BEACON (navd synthetic banner)\r\nBoot OK\r\nReady...\r\n"
V2 = b"$0234000000011B0301690E000000000000FF900301006901B7FAC5BFFF910301007A07750463A973BA\r\n"
V4 = b"$10078D48100000000000B930C2000800000000000000480DE3FD0DFD320303FF2B0400005EF273\r\n"
V9, V10, V13, V14 = b"$16000E60\r\n", b"$12000CA0\r\n", b"$400001C014\r\n", b"$43340266D5\r\n"


def fix(flags: int, src: int, mt: T, *blocks: object) -> s.AcoFix:
    """An ACOFIX_T as seen by local beacon 15 (yaw 123.4 deg, VOS 1498.7 m/s)."""
    return s.AcoFix(B.BEACON_ID_15, B(src), flags, mt, 1234 / 10, -15 / 10, 8 / 10, 4 / 10,
                    14987 / 10, -612 / 10, *blocks)  # type: ignore[arg-type]


def main() -> None:
    """Write the capture."""
    ping_resp = s.encode(s.PingResp(fix(
        0x80, 1, T.MSG_RESPU,  # reserved bit 7 set, as in live data (notes §3)
        s.AcoRange(4133, 1722000 / 1e7, 2581 / 10),
        s.AcoUsbl((-612 / 10, -608 / 10, -615 / 10, -610 / 10), 2153 / 10, -123 / 10, 35 / 100),
        s.AcoPosition(-1460 / 10, -2091 / 10, 543 / 10))))
    status = s.encode(s.Status(0x03, 1068149, s.Environment(12480, 195 / 10, 1013, 12 / 10,
                                                            14987 / 10),
                               s.Attitude(1234 / 10, -15 / 10, 8 / 10)))
    nav = s.encode(s.NavQueryResp(fix(
        0x08, 2, T.MSG_RESPX, s.AcoRange(3001, 1250000 / 1e7, 1874 / 10),
        s.AcoUsbl((-700 / 10, -702 / 10, -699 / 10, -705 / 10), 450 / 10, -301 / 10, 12 / 100),
        s.AcoPosition(1301 / 10, 1298 / 10, 1083 / 10)),
        0x09, remote_depth_m=1085 / 10, remote_attitude=s.Attitude(2701 / 10, 12 / 10, -33 / 10),
        local_flag=1))
    navfix = encode_navfix(NavFix(seq=7, source_id=2, vehicle_id=15, age_ms=420,
                                  lat_deg=435923456 / 1e7, lon_deg=-1234567 / 1e7,
                                  depth_m=54.3, sigma_h_m=1.25))
    dat = s.encode(s.DatReceive(fix(0x01, 2, T.MSG_OWAY, s.AcoRange(2000, 800000 / 1e7,
                                                                       1200 / 10)), 0, navfix, 1))
    bad_crc = bytearray(ping_resp)
    bad_crc[30] = ord("0") if bad_crc[30] != ord("0") else ord("1")  # valid hex, bad CRC
    lower = s.encode(s.PingError(s.Cst.XCVR_RESP_TIMEOUT, B.BEACON_ID_1)).lower()
    OUT.write_bytes(b"".join([
        HEADER, BANNER, V2, V10, V4, V13, ping_resp, status, V14,
        ping_resp[:40] + V13,  # PING_RESP cut short by the next '$': resync
        bytes(bad_crc), nav, V9, lower, dat,
        ping_resp[:30],  # the capture ends inside a frame: truncated
    ]))


if __name__ == "__main__":
    main()
