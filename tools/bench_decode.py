"""Decode throughput per codec, in messages per second (parse only, nothing printed).

Usage: ``python tools/bench_decode.py [-n MESSAGES] [--chunk BYTES] [CODEC ...]``.
Each entry of ``CODECS`` builds one typical frame with the codec's own ``encode``; the
frame is repeated, fed in chunks and drained through ``next_event``. A codec whose
package is missing or whose sample cannot be built is reported as skipped.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from collections.abc import Callable
from typing import Any

Sample = Callable[[Any], bytes]


def xsens_sample(mod: Any) -> bytes:
    """Typical 100 Hz AHRS MTData2: counter, STF, quaternion, acc, gyr, mag, status (Float32)."""
    return mod.encode(mod.MTData2.from_values(
        packet_counter=1234, sample_time_fine=4562336,
        quaternion=(0.99801278, -0.00879299, 0.00492375, -0.06220087),
        acc=(-0.079153, -0.16655955, 9.82217598), gyr=(-0.00541657, -0.0045836, 0.00792891),
        mag=(-0.30001938, 1.42270923, 0.58756894), status_word=0x00400003))


def waterlinked_sample(mod: Any) -> bytes:
    """One bottom-track velocity report (JSON line) with four beams."""
    beams = tuple(mod.Transducer(i, 0.01 * i, 1.5 + i, -45.0, -95.0, True) for i in range(4))
    return bytes(mod.encode(mod.VelocityReport(
        0.12, -0.03, 0.004, True, time=100.0, fom=0.002,
        covariance=((1e-6, 0.0, 0.0), (0.0, 1e-6, 0.0), (0.0, 0.0, 1e-6)), altitude=1.8,
        transducers=beams, status=0, time_of_validity=1_700_000_000_000_000,
        time_of_transmission=1_700_000_000_050_000, format="json_v3.1")))


def seatrac_sample(mod: Any) -> bytes:
    """CID_PING_RESP with range, USBL and position blocks (ACOFIX_T)."""
    fix = mod.AcoFix(
        dest_id=0, src_id=1, flags=0x07, msg_type=mod.AmsgType.MSG_REQU, yaw_deg=12.3,
        pitch_deg=-1.2, roll_deg=0.4, depth_local_m=0.5, vos_mps=1500.0, rssi_db=-60.0,
        range=mod.AcoRange(1234, 0.0771, 115.7),
        usbl=mod.AcoUsbl((-60.0, -61.0, -60.5, -62.0), 123.4, -12.5, 0.3),
        position=mod.AcoPosition(10.5, -20.25, 15.5))
    return bytes(mod.encode(mod.PingResp(fix)))


#: name -> (module, sample builder, decoder factory)
CODECS: dict[str, tuple[str, Sample, Callable[[Any], Any]]] = {
    "xsens": ("drivers.xsens", xsens_sample, lambda m: m.Decoder()),
    "waterlinked": ("drivers.waterlinked", waterlinked_sample, lambda m: m.Decoder()),
    "seatrac": ("drivers.seatrac", seatrac_sample, lambda m: m.Decoder()),
}


def bench(make_decoder: Callable[[], Any], frame: bytes, n: int, chunk: int) -> float:
    """Messages per second for ``n`` copies of ``frame`` fed ``chunk`` bytes at a time."""
    per_chunk = max(1, chunk // len(frame))
    block = frame * per_chunk
    dec = make_decoder()
    count = 0
    t0 = time.perf_counter()
    while count < n:
        dec.receive_data(block)
        while dec.next_event() is not None:
            count += 1
    elapsed = time.perf_counter() - t0
    errors = dec.stats.bytes_skipped
    if errors or dec.stats.messages != count:
        raise RuntimeError(f"sample did not decode cleanly ({errors} bytes skipped)")
    return count / elapsed


def main(argv: list[str]) -> int:
    """Run the selected benchmarks and print one line per codec."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("codecs", nargs="*", help=f"any of {', '.join(CODECS)} (default: all)")
    ap.add_argument("-n", type=int, default=200_000, help="messages per codec")
    ap.add_argument("--chunk", type=int, default=4096, help="bytes per receive_data call")
    args = ap.parse_args(argv)
    unknown = set(args.codecs) - set(CODECS)
    if unknown:
        ap.error(f"unknown codec(s): {', '.join(sorted(unknown))}")
    print(f"{'codec':<12} {'msg/s':>12} {'us/msg':>8} {'bytes':>6}")
    for name in args.codecs or CODECS:
        modname, sample, factory = CODECS[name]
        try:
            mod = importlib.import_module(modname)
            frame = sample(mod)
            rate = bench(lambda m=mod, f=factory: f(m), frame, args.n, args.chunk)
        except Exception as exc:  # a codec still being written must not stop the others
            print(f"{name:<12} skipped: {type(exc).__name__}: {exc}")
            continue
        print(f"{name:<12} {rate:>12,.0f} {1e6 / rate:>8.2f} {len(frame):>6}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
