"""Run the atheris fuzz targets for a bounded time each and summarise (not for CI).

Usage: ``.venv/bin/python tools/fuzz/run.py [--seconds N] [--timeout S] [TARGET ...]``

Each target runs as a libFuzzer subprocess with ``-max_total_time`` and
``-timeout`` (a single input slower than that is a hang). libFuzzer stops at the
first crash; the runner then restarts the target on the same corpus until its
time is used up, so one shallow bug does not hide the rest. Seeds come from
``tests/data/*/*.cap`` (whole, and cut into 4 KiB pieces), a raw log built from
them, and ``config/navd.example.yaml``. Per target it prints executions, crashes
(unique by exception and location), hangs and the final corpus size.
"""

from __future__ import annotations

import argparse
import io
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DATA = ROOT / "tests" / "data"
TARGETS = ["xsens", "waterlinked-json", "waterlinked-serial", "seatrac", "rawlog", "config"]
CAPS = {"xsens": ["xsens/*.cap"], "waterlinked-json": ["waterlinked/a125_tcp.cap"],
        "waterlinked-serial": ["waterlinked/serial_a50.cap"], "seatrac": ["seatrac/*.cap"]}
_EXECS = re.compile(r"^#(\d+)\s", re.M)
_WHERE = re.compile(r'File "([^"]+)", line (\d+), in (\S+)')


def have_atheris() -> bool:
    try:
        import atheris  # noqa: F401
    except ImportError:
        return False
    return True


def seed(target: str, corpus: Path) -> None:
    """Fill an empty corpus directory with the seeds for ``target``."""
    corpus.mkdir(parents=True, exist_ok=True)
    if any(corpus.iterdir()):
        return
    blobs: list[bytes] = []
    if target in CAPS:
        for pattern in CAPS[target]:
            for cap in sorted(DATA.glob(pattern)):
                raw = cap.read_bytes()
                blobs.append(b"\x3f" + raw)  # first byte: chunk size (targets.py)
                blobs += [b"\x07" + raw[i : i + 4096] for i in range(0, len(raw), 4096)]
    elif target == "rawlog":
        sys.path.insert(0, str(ROOT))
        from navd.rawlog import RawLogWriter, StreamInfo

        buf = io.BytesIO()
        w = RawLogWriter(buf, [StreamInfo(i, cap.stem, cap.parent.name)
                               for i, cap in enumerate(sorted(DATA.glob("*/*.cap")))])
        for i, cap in enumerate(sorted(DATA.glob("*/*.cap"))):
            raw = cap.read_bytes()
            for j in range(0, min(len(raw), 2048), 256):
                w.data(i, j, raw[j : j + 256])
        w.note(1, {"event": "end"})
        blobs += [b"\x03" + buf.getvalue(), b"\x00" + buf.getvalue()[:600]]
    elif target == "config":
        blobs.append((ROOT / "config" / "navd.example.yaml").read_bytes())
    for i, blob in enumerate(blobs):
        (corpus / f"seed-{i:03d}").write_bytes(blob)


def signature(log: str) -> str:
    """Exception type and innermost project frame of a crash, from libFuzzer's stderr."""
    frames = [m for m in _WHERE.finditer(log)
              if "/tools/fuzz/" not in m.group(1) and "site-packages" not in m.group(1)]
    exc = re.findall(r"^(\w+(?:Error|Exception)|AssertionError)\b[^\n]*", log, re.M)
    where = "?"
    if frames and frames[-1].group(1).startswith(str(ROOT)):
        f = frames[-1]
        where = f"{Path(f.group(1)).relative_to(ROOT)}:{f.group(2)} {f.group(3)}"
    return f"{exc[-1] if exc else 'crash'} at {where}"[:160]


def run_target(target: str, seconds: int, timeout: int, work: Path) -> dict[str, object]:
    corpus, art = work / target / "corpus", work / target / "artifacts"
    seed(target, corpus)
    art.mkdir(parents=True, exist_ok=True)
    execs, crashes, hangs, restarts = 0, 0, 0, 0
    sigs: dict[str, int] = {}
    deadline = time.monotonic() + seconds
    while (left := int(deadline - time.monotonic())) > 0 and restarts < 50:
        cmd = [sys.executable, str(HERE / "targets.py"), target, str(corpus),
               f"-max_total_time={left}", f"-timeout={timeout}", "-rss_limit_mb=2048",
               f"-artifact_prefix={art}/", "-print_final_stats=1", "-max_len=65536"]
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              errors="replace", check=False)
        log = proc.stdout  # atheris prints the Python traceback on stdout, libFuzzer on stderr
        found = _EXECS.findall(log)
        execs += int(found[-1]) if found else 0
        m = re.search(r"stat::number_of_executed_units:\s*(\d+)", log)
        if m and not found:
            execs += int(m.group(1))
        if proc.returncode == 0:
            break
        restarts += 1
        if "ERROR: libFuzzer: timeout" in log:
            hangs += 1
            sigs.setdefault("hang (-timeout)", 0)
            sigs["hang (-timeout)"] += 1
        else:
            crashes += 1
            sig = signature(log)
            sigs[sig] = sigs.get(sig, 0) + 1
    size = sum(1 for _ in corpus.iterdir())
    return {"target": target, "execs": execs, "crashes": crashes, "hangs": hangs,
            "corpus": size, "signatures": sigs, "artifacts": str(art)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("targets", nargs="*", metavar="TARGET", help=f"default: all of {TARGETS}")
    ap.add_argument("--seconds", type=int, default=60, help="time per target (default 60)")
    ap.add_argument("--timeout", type=int, default=10, help="seconds per input = hang")
    ap.add_argument("--workdir", type=Path, default=Path("/tmp/navd-fuzz"),
                    help="corpora and artifacts (default /tmp/navd-fuzz)")
    ap.add_argument("--fresh", action="store_true", help="start from the seeds again")
    args = ap.parse_args(argv)
    if not have_atheris():
        print("atheris is not installed; it is not a navd dependency. Install it with\n"
              "    .venv/bin/pip install atheris\n"
              "then run this again. (The hypothesis properties need no extra package:\n"
              "    .venv/bin/python -m pytest tests/fuzz)", file=sys.stderr)
        return 2
    bad = [t for t in args.targets if t not in TARGETS]
    if bad:
        ap.error(f"unknown target(s) {bad}; choose from {TARGETS}")
    if args.fresh and args.workdir.exists():
        shutil.rmtree(args.workdir)
    rows = [run_target(t, args.seconds, args.timeout, args.workdir)
            for t in (args.targets or TARGETS)]
    print(f"{'target':<20}{'execs':>10}{'crashes':>9}{'hangs':>7}{'corpus':>8}")
    for r in rows:
        print(f"{r['target']:<20}{r['execs']:>10}{r['crashes']:>9}{r['hangs']:>7}"
              f"{r['corpus']:>8}")
    for r in rows:
        for sig, n in r["signatures"].items():  # type: ignore[attr-defined]
            print(f"  {r['target']}: {n}x {sig}")
    print(f"artifacts and corpora under {args.workdir}")
    return 1 if any(r["crashes"] or r["hangs"] for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
